/* The rough and polarizing-diffuse pBRDFs (host/physics/microfacet.h,
 * METHOD §3.4–3.5) against formulations written here, apart from them.
 *
 * 1. Jones calculus at the microfacet: the field E = E1·e + E2·(l×e) split
 *    on the facet's s = (l×h)/|l×h|, p = s×l, rebuilt as
 *    E′ = r_s(E·s)s + r_p(E·p)p′ with p′ = s×u, r_s and r_p written here in
 *    complex arithmetic, and read on an output basis chosen here; the
 *    coherency matrix C′ = J C J† gives the Mueller matrix, times GGX's
 *    D·G2/(4 cosθ_i cosθ_o) written here in its tan form.  1000 random
 *    geometries each for glass (1.5), aluminium (0.96 + 6.69i) and the four
 *    unit input states: every element within 1e-12 of M00.
 * 2. The scalar twin (the function's return) is M00 and, for unpolarized
 *    light, the scalar microfacet BRDF D·G2·(R_s + R_p)/2/(4 cos cos).
 * 3. Reciprocity: with the reverse path's frames the forward ones
 *    (in along −u about e_out, out along −l about e_in),
 *    M(−u → −l) = P·M(l → u)ᵀ·P, P = diag(1, 1, −1, 1) (the Jones relation
 *    J_rev = Jᵀ in bases (e, l×e), whose second vector flips with l).
 * 3b. The same for the whole pBRDF of a collision (polarizing diffuse and rough),
 *    and a polarizing diffuse albedo below ρ_d for every state (T̄·max(T_p, T_s) ≤ 1).
 * 4. Realisable: DoP ≤ 1 + 1e-12 of F·S for random pure S, random angles,
 *    rough, polarizing diffuse and both together.
 * 5. White furnace: a nearly lossless conductor (N = 1 + 1000i, R ≥
 *    0.999996) sampled by visible normals (the walk's estimator, weight
 *    A·G2/G1) against GGX's single-scattering albedo computed by quadrature
 *    over the microfacet distribution, at α = 0.1, 0.5, 1 and three angles:
 *    within 4 SE + 2e-4 (the quadrature's horizon error); and every input
 *    state's albedo ≤ 1 + 4 SE.
 * 6. Transmission: Ta, Tb from t_s, t_p written here (T = n cosθ_t/cosθ |t|²)
 *    to 1e-13; T̄ against Simpson's rule.
 * Fixed seeds. */
#include <complex.h>
#include <math.h>
#include <string.h>
#include "check.h"
#include "physics/microfacet.h"
#include "physics/mueller.h"
#include "physics/vec3.h"
#include "splitmix.h"

static const double PI = 3.14159265358979323846;
static uint64_t rng = 0x9E3779B97F4A7C15ull;
static double uni(void) { return splitmix_uniform_open(&rng); }

static void unit(double v[3]) { v3_scale(v, 1 / v3_norm(v)); }

/* a random unit vector with N·v of sign sg, N = +z */
static void random_dir(double v[3], double sg)
{
    double z = uni(), ph = 2 * PI * uni(), r = sqrt(1 - z * z);
    v[0] = r * cos(ph), v[1] = r * sin(ph), v[2] = sg * z;
}

static void perp(const double l[3], double e[3])
{
    double a[3] = { uni() - 0.5, uni() - 0.5, uni() - 0.5 }, c = v3_dot(a, l);
    for (int k = 0; k < 3; k++) e[k] = a[k] - c * l[k];
    unit(e);
}

/* GGX in the tan form: D = 1/(π α² cos⁴θ (1 + tan²θ/α²)²), Λ = (√(1 + α² tan²θ) − 1)/2 */
static double D_tan(double a, double c)
{
    double t2 = (1 - c * c) / (c * c), q = 1 + t2 / (a * a);
    return 1 / (PI * a * a * c * c * c * c * q * q);
}
static double Lam(double a, double c) { return (sqrt(1 + a * a * (1 - c * c) / (c * c)) - 1) / 2; }

/* the Mueller matrix M[4][4] of the facet reflection l → u by Jones calculus, out about eo */
static void jones_mueller(double complex Nidx, double alpha, const double l[3], const double e[3],
                          const double u[3], const double eo[3], double M[4][4])
{
    double h[3] = { u[0] - l[0], u[1] - l[1], u[2] - l[2] };
    unit(h);
    double s[3], p[3], pp[3], le[3], ue[3];
    v3_cross(l, h, s);
    unit(s);
    v3_cross(s, l, p);
    v3_cross(s, u, pp);
    v3_cross(l, e, le);
    v3_cross(u, eo, ue);
    double ci = -v3_dot(h, l), si2 = 1 - ci * ci;
    double complex w = csqrt(Nidx * Nidx - si2);
    double complex rs = (ci - w) / (ci + w), rp = (Nidx * Nidx * ci - w) / (Nidx * Nidx * ci + w);
    /* J: (E1, E2) → (E1′, E2′) */
    double complex J[2][2];
    const double *in[2] = { e, le };
    for (int b = 0; b < 2; b++) {
        double Es = v3_dot(in[b], s), Ep = v3_dot(in[b], p);
        double complex Eo[3];
        for (int k = 0; k < 3; k++) Eo[k] = rs * Es * s[k] + rp * Ep * pp[k];
        J[0][b] = Eo[0] * eo[0] + Eo[1] * eo[1] + Eo[2] * eo[2];
        J[1][b] = Eo[0] * ue[0] + Eo[1] * ue[1] + Eo[2] * ue[2];
    }
    double N[3] = { 0, 0, 1 }, cI = -v3_dot(N, l), cO = v3_dot(N, u), cH = v3_dot(N, h);
    double f = D_tan(alpha, cH) / (1 + Lam(alpha, cI) + Lam(alpha, cO)) / (4 * cI * cO);
    for (int j = 0; j < 4; j++) {
        double S[4] = { 0, 0, 0, 0 };
        S[j] = 1;
        if (j > 0) S[0] = 0;
        /* C = <E_a E_b*>: C11 = (I+Q)/2, C22 = (I−Q)/2, C12 = (U − iV)/2 */
        double complex C[2][2] = { { (S[0] + S[1]) / 2, (S[2] - I * S[3]) / 2 },
                                   { (S[2] + I * S[3]) / 2, (S[0] - S[1]) / 2 } }, T[2][2], Co[2][2];
        for (int a = 0; a < 2; a++)
            for (int b = 0; b < 2; b++) T[a][b] = J[a][0] * C[0][b] + J[a][1] * C[1][b];
        for (int a = 0; a < 2; a++)
            for (int b = 0; b < 2; b++) Co[a][b] = T[a][0] * conj(J[b][0]) + T[a][1] * conj(J[b][1]);
        M[0][j] = f * creal(Co[0][0] + Co[1][1]);
        M[1][j] = f * creal(Co[0][0] - Co[1][1]);
        M[2][j] = f * 2 * creal(Co[0][1]);
        M[3][j] = f * -2 * cimag(Co[0][1]);
    }
}

/* the code's matrix, out about eo */
static double code_mueller(const polmc_material *m, const double l[3], const double e[3], const double u[3],
                           const double eo[3], double M[4][4])
{
    double N[3] = { 0, 0, 1 }, f00 = 0;
    for (int j = 0; j < 4; j++) {
        double S[4] = { 0, 0, 0, 0 }, er[3];
        S[j] = 1;
        double A, f = polmc_rough_pbrdf_apply(m, N, l, e, u, S, er, &A);
        if (j == 0) f00 = A * f;
        polmc_rotate_stokes(S, er, eo, u);
        for (int i = 0; i < 4; i++) M[i][j] = S[i];
    }
    return f00;
}

static polmc_material mat(double n, double k, double alpha)
{
    polmc_material m;
    memset(&m, 0, sizeof m);
    m.rho_d = 0.5, m.a = 1, m.n = n, m.k = k, m.model = POLMC_FRESNEL, m.roughness = alpha;
    return m;
}

static void test_jones_and_reciprocity(void)
{
    double complex idx[2] = { 1.5, 0.96 + 6.69 * I };
    for (int c = 0; c < 2; c++) {
        double worst = 0, worst_rec = 0, worst_scalar = 0;
        for (int t = 0; t < 1000; t++) {
            double alpha = 0.02 + 0.98 * uni(), l[3], u[3], e[3], eo[3];
            random_dir(l, -1);
            random_dir(u, +1);
            perp(l, e);
            perp(u, eo);
            polmc_material m = mat(creal(idx[c]), cimag(idx[c]), alpha);
            double J[4][4], M[4][4];
            jones_mueller(idx[c], alpha, l, e, u, eo, J);
            double f00 = code_mueller(&m, l, e, u, eo, M);
            for (int i = 0; i < 4; i++)
                for (int j = 0; j < 4; j++) worst = fmax(worst, fabs(M[i][j] - J[i][j]) / J[0][0]);
            /* the scalar twin is M00, and the scalar microfacet BRDF */
            double N[3] = { 0, 0, 1 }, h[3] = { u[0] - l[0], u[1] - l[1], u[2] - l[2] }, rs[2], rp[2];
            unit(h);
            polmc_fresnel_amplitudes_nk(-v3_dot(h, l), m.n, m.k, rs, rp);
            double F = 0.5 * (rs[0] * rs[0] + rs[1] * rs[1] + rp[0] * rp[0] + rp[1] * rp[1]);
            double scalar = D_tan(alpha, v3_dot(N, h)) * F /
                            (1 + Lam(alpha, -l[2]) + Lam(alpha, u[2])) / (4 * -l[2] * u[2]);
            worst_scalar = fmax(worst_scalar, fmax(fabs(f00 / M[0][0] - 1), fabs(scalar / f00 - 1)));
            /* reciprocity: the reverse path −u → −l, in about eo, out about e */
            double lr[3] = { -u[0], -u[1], -u[2] }, ur[3] = { -l[0], -l[1], -l[2] }, R[4][4];
            code_mueller(&m, lr, eo, ur, e, R);
            const double P[4] = { 1, 1, -1, 1 };
            for (int i = 0; i < 4; i++)
                for (int j = 0; j < 4; j++)
                    worst_rec = fmax(worst_rec, fabs(R[i][j] - P[i] * M[j][i] * P[j]) / M[0][0]);
        }
        printf("%s: Mueller against Jones %.2g, scalar twin %.2g, reciprocity %.2g (relative to M00)\n",
               c ? "aluminium" : "glass", worst, worst_scalar, worst_rec);
        CHECK(worst < 1e-12, "rough pBRDF against Jones: %.3g", worst);
        CHECK(worst_scalar < 1e-12, "scalar twin: %.3g", worst_scalar);
        CHECK(worst_rec < 1e-12, "reciprocity: %.3g", worst_rec);
    }
}

/* The whole pBRDF of a collision (polmc_event_pbrdf: polarizing diffuse,
 * rough, both) obeys the same reciprocity, and a polarizing diffuse face's
 * albedo stays below ρ_d for every input state: ρ_d·T̄·(Ta + |Tb|) with
 * max(Ta + |Tb|) = max(T_p, T_s) ≤ 1 and T̄ ≤ 1. */
static void test_event_reciprocity(void)
{
    double worst = 0;
    for (int t = 0; t < 3000; t++) {
        polmc_material m = mat(1.3 + uni(), 0, t % 3 == 0 ? 0 : 0.05 + 0.9 * uni());
        m.a = t % 3 == 1 ? 0 : 0.2 + 0.6 * uni();
        m.diffuse_model = t % 3 == 2 ? POLMC_DIFFUSE_LAMBERT : POLMC_DIFFUSE_FRESNEL;
        double N[3] = { 0, 0, 1 }, l[3], u[3], e[3], eo[3], M[4][4], R[4][4];
        random_dir(l, -1);
        random_dir(u, +1);
        perp(l, e);
        perp(u, eo);
        double lr[3] = { -u[0], -u[1], -u[2] }, ur[3] = { -l[0], -l[1], -l[2] };
        for (int j = 0; j < 4; j++) {
            double S[4] = { 0, 0, 0, 0 }, So[4], er[3], w;
            S[j] = 1;
            polmc_event_pbrdf(&m, N, l, e, S, 1, u, So, er, &w);
            polmc_rotate_stokes(So, er, eo, u);
            for (int i = 0; i < 4; i++) M[i][j] = So[i];
            double T[4] = { 0, 0, 0, 0 }, To[4];
            T[j] = 1;
            polmc_event_pbrdf(&m, N, lr, eo, T, 1, ur, To, er, &w);
            polmc_rotate_stokes(To, er, e, ur);
            for (int i = 0; i < 4; i++) R[i][j] = To[i];
        }
        const double P[4] = { 1, 1, -1, 1 };
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) worst = fmax(worst, fabs(R[i][j] - P[i] * M[j][i] * P[j]) / M[0][0]);
    }
    printf("event pBRDF (polarizing diffuse and rough): reciprocity %.2g\n", worst);
    CHECK(worst < 1e-12, "event pBRDF reciprocity: %.3g", worst);
    double top = 0;
    for (double n = 1.1; n < 3; n += 0.1)
        for (int t = 0; t <= 1000; t++) {
            double Ta, Tb;
            polmc_fresnel_transmission(t / 1000.0, n, &Ta, &Tb);
            top = fmax(top, (Ta + fabs(Tb)) * polmc_fresnel_transmission_mean(n));
        }
    CHECK(top <= 1, "polarizing diffuse albedo bound %.6f > 1", top);
    printf("polarizing diffuse: the largest albedo per unit rho_d over states and angles %.4f\n", top);
}

static double dop_excess(const double S[4])
{
    return sqrt(S[1] * S[1] + S[2] * S[2] + S[3] * S[3]) - S[0] * (1 + 1e-12);
}

static void test_realisable(void)
{
    double worst = -1;
    int neg = 0;
    for (int t = 0; t < 20000; t++) {
        polmc_material m = mat(1.2 + 1.3 * uni(), t % 3 == 0 ? 5 * uni() : 0, 0.01 + uni() * 0.99);
        m.a = (t % 4) / 3.0;
        m.diffuse_model = m.k == 0 && t % 2 ? POLMC_DIFFUSE_FRESNEL : POLMC_DIFFUSE_LAMBERT;
        double N[3] = { 0, 0, 1 }, l[3], u[3], e[3], eo[3], w_out;
        random_dir(l, -1);
        random_dir(u, +1);
        perp(l, e);
        double q = 2 * uni() - 1, ps = 2 * PI * uni(), r = sqrt(1 - q * q);
        double S[4] = { 1, q, r * cos(ps), r * sin(ps) }, So[4];
        polmc_event_pbrdf(&m, N, l, e, S, 1, u, So, eo, &w_out);
        worst = fmax(worst, dop_excess(So));
        neg += So[0] < 0 || w_out < 0;
    }
    printf("realisable: the largest |(Q,U,V)| - I of an output %.3g, negative I %d\n", worst, neg);
    CHECK(worst <= 0 && neg == 0, "an unphysical output: excess %.3g, %d negative", worst, neg);
}

/* GGX's single-scattering albedo of a lossless mirror at cosθ_i = ci by
 * quadrature: ∫ D(h) G2 (ω_i·h)/cosθ_i dω_h over the h whose reflection
 * stays above the face, with θ_h = atan(α √(ξ/(1 − ξ))) (D cosθ_h dω_h =
 * dξ dψ) by the midpoint rule. */
static double albedo_quadrature(double alpha, double ci)
{
    enum { NX = 4000, NP = 512 };
    double wi[3] = { sqrt(1 - ci * ci), 0, ci }, sum = 0;
    for (int a = 0; a < NX; a++) {
        double xi = (a + 0.5) / NX, th = atan(alpha * sqrt(xi / (1 - xi))), ch = cos(th), sh = sin(th);
        for (int b = 0; b < NP; b++) {
            double ps = 2 * PI * (b + 0.5) / NP, h[3] = { sh * cos(ps), sh * sin(ps), ch };
            double d = v3_dot(wi, h);
            if (!(d > 0)) continue;
            double co = 2 * d * h[2] - wi[2];
            if (!(co > 0)) continue;
            sum += (1 / (1 + Lam(alpha, ci) + Lam(alpha, co))) * d / ci / ch;
        }
    }
    return sum / ((double)NX * NP);
}

static void test_white_furnace(void)
{
    const double alphas[3] = { 0.1, 0.5, 1.0 }, cosines[3] = { 1.0, 0.5, 0.1 };
    for (int ia = 0; ia < 3; ia++)
        for (int ic = 0; ic < 3; ic++) {
            polmc_material m = mat(1.0, 1000.0, alphas[ia]);
            double ci = cosines[ic], acc[5] = { 0 }, acc2[5] = { 0 };
            long w_mismatch = 0;
            const int n = 200000;
            /* input states: unpolarized, ±Q, +U, +V */
            const double st[5][4] = { { 1, 0, 0, 0 }, { 1, 1, 0, 0 }, { 1, -1, 0, 0 }, { 1, 0, 1, 0 }, { 1, 0, 0, 1 } };
            for (int t = 0; t < n; t++) {
                double u1 = uni(), u2 = uni();
                for (int k = 0; k < 5; k++) {
                    double l[3] = { sqrt(1 - ci * ci), 0, -ci }, e[3] = { 0, 1, 0 }, S[4];
                    memcpy(S, st[k], sizeof S);
                    double w = 1, wgt = polmc_rough_reflect(&m, 2, 1.0, u1, u2, l, e, S, &w);
                    w_mismatch += w != wgt;
                    double x = k == 0 ? wgt : S[0];
                    acc[k] += x, acc2[k] += x * x;
                }
            }
            CHECK(w_mismatch == 0, "rough_reflect: the scalar weight differs from its return %ld times", w_mismatch);
            double mean = acc[0] / n, se = sqrt((acc2[0] / n - mean * mean) / n);
            double q = albedo_quadrature(alphas[ia], ci);
            double R0 = polmc_fresnel_mueller_nk(1, 1.0, 1000.0).A;
            printf("white furnace alpha %.1f cos %.1f: sampled %.5f +- %.5f, quadrature %.5f (x R %.6f), "
                   "energy lost to single scattering %.4f\n",
                   alphas[ia], ci, mean, se, q, R0, 1 - q);
            CHECK(fabs(mean - q) <= 4 * se + 2e-4, "albedo %.5f +- %.5f vs quadrature %.5f", mean, se, q);
            for (int k = 1; k < 5; k++) {
                double mk = acc[k] / n, sk = sqrt((acc2[k] / n - mk * mk) / n);
                CHECK(mk <= 1 + 4 * sk, "state %d: albedo %.5f +- %.5f above 1", k, mk, sk);
            }
        }
}

static void test_transmission(void)
{
    double worst = 0;
    for (int t = 0; t <= 1000; t++) {
        double c = t / 1000.0, n = 1.1 + 2.0 * uni(), s2 = 1 - c * c, ct = sqrt(1 - s2 / (n * n));
        double ts = 2 * c / (c + n * ct), tp = 2 * c / (n * c + ct);
        double Ts = c > 0 ? n * ct / c * ts * ts : 0, Tp = c > 0 ? n * ct / c * tp * tp : 0, Ta, Tb;
        polmc_fresnel_transmission(c, n, &Ta, &Tb);
        worst = fmax(worst, fmax(fabs(Ta - (Tp + Ts) / 2), fabs(Tb - (Tp - Ts) / 2)));
    }
    CHECK(worst < 1e-13, "transmittances against t_s, t_p: %.3g", worst);
    for (double n = 1.2; n < 3; n += 0.4) {
        enum { NS = 20000 };
        double sum = 0;
        for (int i = 0; i <= NS; i++) {
            double mu = (double)i / NS, Ta, Tb, wgt = (i == 0 || i == NS) ? 1 : (i % 2 ? 4 : 2);
            polmc_fresnel_transmission(mu, n, &Ta, &Tb);
            sum += wgt * 2 * Ta * mu;
        }
        sum /= 3.0 * NS;
        double g = polmc_fresnel_transmission_mean(n);
        CHECK(fabs(g - sum) < 1e-10, "T-bar(%.1f) %.14f vs Simpson %.14f", n, g, sum);
        if (fabs(n - 1.6) < 1e-9 || fabs(n - 1.2) < 1e-9) printf("T-bar(%.1f) = %.6f\n", n, g);
    }
    /* what leaves a polarizing diffuse face is p-polarized, the more the
     * more grazing, and unpolarized along the normal */
    double N[3] = { 0, 0, 1 }, S[4], e[3], prev = -1;
    int mono = 1;
    for (int t = 0; t <= 9; t++) {
        double c = 1 - t / 10.0, u[3] = { sqrt(1 - c * c), 0, c };
        polmc_pdiff_out(1.5, N, u, S, e);
        double dop = S[1] / S[0];
        if (t == 0) CHECK(fabs(dop) < 1e-15, "DoP along the normal %.3g", dop);
        if (!(dop >= prev)) mono = 0;
        prev = dop;
    }
    CHECK(mono && prev > 0.25, "exit DoP does not rise toward grazing (%.3g at cos 0.1)", prev);
}

int main(void)
{
    test_jones_and_reciprocity();
    test_realisable();
    test_event_reciprocity();
    test_transmission();
    test_white_furnace();
    return check_finish("test_microfacet");
}
