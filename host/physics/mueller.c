/* Stokes and Mueller algebra (METHOD §2, §3); conventions in mueller.h. */
#include <complex.h>
#include <math.h>
#include "physics/mueller.h"
#include "physics/vec3.h"

#undef I   /* complex.h's imaginary unit; here I is the Stokes intensity */

void polmc_fresnel_amplitudes(double cos_i, double n, double *r_s, double *r_p)
{
    double sin2_i = 1.0 - cos_i * cos_i;
    double cos_t = sqrt(1.0 - sin2_i / (n * n));  /* n > 1: never negative */
    *r_s = (cos_i - n * cos_t) / (cos_i + n * cos_t);
    *r_p = (n * cos_i - cos_t) / (n * cos_i + cos_t);
}

/* METHOD §3.2, complex case: with N = n + ik and u = N·cosθ_t =
 * sqrt(N² − sin²θ) on the principal branch (Im(N² − sin²θ) = 2nk > 0, so
 * Re u > 0 and Im u > 0: the transmitted wave decays into the face),
 * r_s = (cosθ − u)/(cosθ + u) and r_p = (N² cosθ − u)/(N² cosθ + u), the
 * real formulas multiplied through by N. */
static void amplitudes_complex(double cos_i, double n, double k, double complex *r_s,
                               double complex *r_p)
{
    double complex N = CMPLX(n, k), N2 = N * N;
    double complex u = csqrt(N2 - (1.0 - cos_i * cos_i));
    *r_s = (cos_i - u) / (cos_i + u);
    *r_p = (N2 * cos_i - u) / (N2 * cos_i + u);
}

void polmc_fresnel_amplitudes_nk(double cos_i, double n, double k, double rs[2], double rp[2])
{
    if (k == 0) {
        polmc_fresnel_amplitudes(cos_i, n, &rs[0], &rp[0]);
        rs[1] = rp[1] = 0;
        return;
    }
    double complex a, b;
    amplitudes_complex(cos_i, n, k, &a, &b);
    rs[0] = creal(a), rs[1] = cimag(a);
    rp[0] = creal(b), rp[1] = cimag(b);
}

polmc_fresnel_block polmc_fresnel_mueller(double cos_i, double n)
{
    double rs, rp;
    polmc_fresnel_amplitudes(cos_i, n, &rs, &rp);
    polmc_fresnel_block M;
    M.A = 0.5 * (rp * rp + rs * rs);
    M.B = 0.5 * (rp * rp - rs * rs);
    M.C = rs * rp;
    M.S = 0;
    return M;
}

polmc_fresnel_block polmc_fresnel_mueller_nk(double cos_i, double n, double k)
{
    if (k == 0) return polmc_fresnel_mueller(cos_i, n);
    double complex rs, rp;
    amplitudes_complex(cos_i, n, k, &rs, &rp);
    double Rs = creal(rs * conj(rs)), Rp = creal(rp * conj(rp));
    /* U' − iV' = r_p r_s*·(U − iV) with V = 2 Im(E_p* E_s) (METHOD §3.2) */
    double complex w = rp * conj(rs);
    polmc_fresnel_block M;
    M.A = 0.5 * (Rp + Rs);
    M.B = 0.5 * (Rp - Rs);
    M.C = creal(w);
    M.S = cimag(w);
    return M;
}

polmc_fresnel_block polmc_specular_mueller(const polmc_material *m, double cos_i)
{
    polmc_fresnel_block M = polmc_fresnel_mueller_nk(cos_i, m->n, m->k);
    if (m->model == POLMC_FRESNEL_NORMALIZED) {
        /* A > 0 for every cos_i: R_s > 0 off normal incidence when n > 1, and
         * always for k > 0; R_s = R_p > 0 at normal incidence. */
        double k = m->rho_s / M.A;
        M.A = m->rho_s;
        M.B *= k;
        M.C *= k;
        M.S *= k;
    }
    return M;
}

void polmc_rotate_stokes(double S[4], const double e[3], const double e2[3], const double l[3])
{
    double ex[3];
    v3_cross(e, e2, ex);
    double c = v3_dot(e, e2), s = v3_dot(ex, l);
    double r = c * c + s * s;           /* = 1 up to rounding */
    double c2 = (c * c - s * s) / r, s2 = 2 * c * s / r;
    double Q = S[1], U = S[2];
    S[1] = c2 * Q + s2 * U;
    S[2] = -s2 * Q + c2 * U;
}

void polmc_apply_block(const polmc_fresnel_block *M, double S[4])
{
    double I = S[0], Q = S[1], U = S[2], V = S[3];
    S[0] = M->A * I + M->B * Q;
    S[1] = M->B * I + M->A * Q;
    if (M->S == 0) {
        /* a dielectric: the operations of the real block, so that k = 0
         * computes what it always did */
        S[2] = M->C * U;
        S[3] = M->C * V;
    } else {
        S[2] = M->C * U + M->S * V;
        S[3] = M->C * V - M->S * U;
    }
}

void polmc_any_perpendicular(const double l[3], double e[3])
{
    /* Cross with the axis least aligned with l: |l × axis| ≥ sqrt(2/3). */
    double ax[3] = { 0, 0, 0 };
    double al[3] = { fabs(l[0]), fabs(l[1]), fabs(l[2]) };
    int k = (al[0] <= al[1] && al[0] <= al[2]) ? 0 : (al[1] <= al[2] ? 1 : 2);
    ax[k] = 1;
    v3_cross(l, ax, e);
    v3_scale(e, 1.0 / v3_norm(e));
}

double polmc_reflect_specular(const polmc_material *m, const double N[3], double l[3], double e[3],
                              double S[4])
{
    double cos_i = -v3_dot(N, l);
    double s[3], p[3], lr[3];
    v3_cross(l, N, s);
    double ns = v3_norm(s);
    if (ns > 1e-12) {
        v3_scale(s, 1.0 / ns);
        v3_cross(s, l, p);
    } else {
        /* Normal incidence: any s ⊥ l will do (METHOD §3.2); take p = e so that
         * no rotation is needed, and s = l × p to keep (p, s, l) right-handed. */
        v3_copy(p, e);
        v3_cross(l, p, s);
    }
    for (int k = 0; k < 3; k++) lr[k] = l[k] + 2 * cos_i * N[k];
    polmc_rotate_stokes(S, e, p, l);
    polmc_fresnel_block M = polmc_specular_mueller(m, cos_i > 1 ? 1 : cos_i);
    polmc_apply_block(&M, S);
    v3_cross(s, lr, e);       /* p' = s × l' */
    v3_scale(e, 1.0 / v3_norm(e));
    v3_copy(l, lr);
    return M.A;
}
