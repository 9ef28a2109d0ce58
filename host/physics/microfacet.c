/* Rough specular and polarizing diffuse reflection; see microfacet.h and
 * METHOD §3.4–3.5. */
#include <math.h>
#include <string.h>
#include "physics/microfacet.h"
#include "physics/mueller.h"
#include "physics/vec3.h"
#include "util/gauss.h"

static const double PI = 3.14159265358979323846;

double polmc_ggx_d(double alpha, double cos_h)
{
    if (!(cos_h > 0)) return 0;
    double a2 = alpha * alpha, t = cos_h * cos_h * (a2 - 1) + 1;
    return a2 / (PI * t * t);
}

double polmc_ggx_lambda(double alpha, double cos_t)
{
    if (!(cos_t > 0)) return INFINITY;
    if (cos_t >= 1) return 0;
    /* (√(1 + x) − 1)/2 = x/(2(√(1 + x) + 1)), x = α² tan²θ: no cancellation */
    double x = alpha * alpha * (1 - cos_t * cos_t) / (cos_t * cos_t);
    return x / (2 * (sqrt(1 + x) + 1));
}

double polmc_ggx_g1(double alpha, double cos_t)
{
    return 1 / (1 + polmc_ggx_lambda(alpha, cos_t));
}

double polmc_ggx_g2(double alpha, double cos_i, double cos_o)
{
    return 1 / (1 + polmc_ggx_lambda(alpha, cos_i) + polmc_ggx_lambda(alpha, cos_o));
}

void polmc_ggx_sample_visible(double alpha, const double wi[3], double u1, double u2, double h[3])
{
    /* the view direction on the hemisphere configuration (α = 1) */
    double vh[3] = { alpha * wi[0], alpha * wi[1], wi[2] };
    v3_scale(vh, 1 / v3_norm(vh));
    double lensq = vh[0] * vh[0] + vh[1] * vh[1], t1v[3], t2v[3];
    if (lensq > 0) {
        double il = 1 / sqrt(lensq);
        t1v[0] = -vh[1] * il, t1v[1] = vh[0] * il, t1v[2] = 0;
    } else {
        t1v[0] = 1, t1v[1] = 0, t1v[2] = 0;
    }
    v3_cross(vh, t1v, t2v);
    /* a point of the projected disk, its lower half squeezed toward the
     * part of the hemisphere the view sees */
    double r = sqrt(u1), phi = 2 * PI * u2;
    double t1 = r * cos(phi), t2 = r * sin(phi), s = 0.5 * (1 + vh[2]);
    t2 = (1 - s) * sqrt(1 - t1 * t1) + s * t2;
    double tz = sqrt(fmax(0, 1 - t1 * t1 - t2 * t2)), nh[3];
    for (int k = 0; k < 3; k++) nh[k] = t1 * t1v[k] + t2 * t2v[k] + tz * vh[k];
    h[0] = alpha * nh[0], h[1] = alpha * nh[1], h[2] = fmax(0, nh[2]);
    v3_scale(h, 1 / v3_norm(h));
}

void polmc_face_to_local(int k, double sg, const double w[3], double loc[3])
{
    loc[0] = w[(k + 1) % 3];
    loc[1] = w[(k + 2) % 3];
    loc[2] = sg * w[k];
}

void polmc_face_to_world(int k, double sg, const double loc[3], double w[3])
{
    w[(k + 1) % 3] = loc[0];
    w[(k + 2) % 3] = loc[1];
    w[k] = sg * loc[2];
}

double polmc_rough_pbrdf_apply(const polmc_material *m, const double N[3], const double l[3],
                               const double e[3], const double u[3], double S[4], double e_out[3],
                               double *A_out)
{
    *A_out = 0;
    double cos_i = -v3_dot(N, l), cos_o = v3_dot(N, u);
    double h[3] = { u[0] - l[0], u[1] - l[1], u[2] - l[2] };   /* ω_i + ω_o, ω_i = −l */
    double nh = v3_norm(h);
    if (!(cos_i > 0) || !(cos_o > 0) || !(nh > 0)) {
        S[0] = S[1] = S[2] = S[3] = 0;
        polmc_any_perpendicular(u, e_out);
        return 0;
    }
    v3_scale(h, 1 / nh);
    double lc[3], A;
    v3_copy(lc, l);
    v3_copy(e_out, e);
    A = polmc_reflect_specular(m, h, lc, e_out, S);   /* the facet's reflection: S about p′ */
    double f = polmc_ggx_d(m->roughness, v3_dot(N, h)) * polmc_ggx_g2(m->roughness, cos_i, cos_o) /
               (4 * cos_i * cos_o);
    for (int k = 0; k < 4; k++) S[k] *= f;
    *A_out = A;
    return f;
}

double polmc_rough_reflect(const polmc_material *m, int k, double sg, double u1, double u2,
                           double l[3], double e[3], double S[4], double *w)
{
    double wi[3], wl[3], hl[3], h[3];
    for (int i = 0; i < 3; i++) wi[i] = -l[i];
    polmc_face_to_local(k, sg, wi, wl);
    double cos_i = wl[2];
    polmc_ggx_sample_visible(m->roughness, wl, u1, u2, hl);
    polmc_face_to_world(k, sg, hl, h);
    double A = polmc_reflect_specular(m, h, l, e, S);
    double cos_o = sg * l[k];
    if (!(cos_o > 0) || !(cos_i > 0)) {
        S[0] = S[1] = S[2] = S[3] = 0;
        *w = 0;
        return 0;
    }
    /* f·cosθ_o/pdf = F·G2/G1(ω_i) for the visible-normal sample; w as I:
     * (A·w)·g, so that unpolarized light keeps I = w bit for bit */
    double g = polmc_ggx_g2(m->roughness, cos_i, cos_o) / polmc_ggx_g1(m->roughness, cos_i);
    for (int i = 0; i < 4; i++) S[i] *= g;
    *w = (A * *w) * g;
    return A * g;
}

void polmc_fresnel_transmission(double cos_t, double n, double *Ta, double *Tb)
{
    double rs, rp;
    polmc_fresnel_amplitudes(cos_t, n, &rs, &rp);
    double Rs = rs * rs, Rp = rp * rp;
    *Ta = 1 - 0.5 * (Rs + Rp);
    *Tb = 0.5 * (Rs - Rp);
}

double polmc_fresnel_transmission_mean(double n)
{
    enum { NGL = 64 };
    double x[NGL], w[NGL], sum = 0;
    polmc_gauss_legendre(NGL, x, w);
    for (int i = 0; i < NGL; i++) {
        double mu = 0.5 * (x[i] + 1), Ta, Tb;
        polmc_fresnel_transmission(mu, n, &Ta, &Tb);
        sum += 0.5 * w[i] * 2 * Ta * mu;
    }
    return sum;
}

/* The unit reference vector in the plane of N and the ray d, ⊥ d; 0 when
 * d ∥ N (then the plane is undefined and the light's Tb is 0). */
static int plane_reference(const double N[3], const double d[3], double p[3])
{
    double c = v3_dot(N, d);
    for (int k = 0; k < 3; k++) p[k] = N[k] - c * d[k];
    double np = v3_norm(p);
    if (!(np > 1e-12)) return 0;
    v3_scale(p, 1 / np);
    return 1;
}

double polmc_pdiff_inside(double n, const double N[3], const double l[3], const double e[3],
                          const double S[4], double *ta_i)
{
    double cos_i = -v3_dot(N, l), Ta, Tb, p[3];
    if (!(cos_i > 0)) return *ta_i = 0;
    polmc_fresnel_transmission(cos_i > 1 ? 1 : cos_i, n, &Ta, &Tb);
    *ta_i = Ta;
    if (!plane_reference(N, l, p)) return Ta * S[0];
    double Sp[4] = { S[0], S[1], S[2], S[3] };
    polmc_rotate_stokes(Sp, e, p, l);
    return Ta * S[0] + Tb * Sp[1];
}

double polmc_pdiff_out(double n, const double N[3], const double u[3], double S_out[4], double e_out[3])
{
    double cos_o = v3_dot(N, u), Ta = 0, Tb = 0;
    if (cos_o > 0) polmc_fresnel_transmission(cos_o > 1 ? 1 : cos_o, n, &Ta, &Tb);
    if (!plane_reference(N, u, e_out)) polmc_any_perpendicular(u, e_out);
    S_out[0] = Ta, S_out[1] = Tb, S_out[2] = S_out[3] = 0;
    return Ta;
}

void polmc_event_pbrdf(const polmc_material *m, const double N[3], const double l[3], const double e[3],
                       const double S[4], double w, const double u[3], double S_out[4], double e_out[3],
                       double *w_out)
{
    S_out[0] = S_out[1] = S_out[2] = S_out[3] = 0;
    *w_out = 0;
    int framed = 0;
    if (!(v3_dot(N, u) > 0)) {
        polmc_any_perpendicular(u, e_out);
        return;
    }
    double kd = (1 - m->a) * m->rho_d / PI;
    if (kd > 0 && m->diffuse_model == POLMC_DIFFUSE_FRESNEL) {
        double ta_i, in = polmc_pdiff_inside(m->n, N, l, e, S, &ta_i), So[4];
        double ta_o = polmc_pdiff_out(m->n, N, u, So, e_out);
        for (int k = 0; k < 4; k++) S_out[k] = kd * in * So[k];
        *w_out = kd * (ta_i * w) * ta_o;   /* I's operations: (kd·(Ta_i·I))·Ta_o */
        framed = 1;
    } else if (kd > 0) {
        S_out[0] = kd * S[0];
        *w_out = kd * w;
    }
    if (m->a > 0 && m->roughness > 0) {
        double Sr[4] = { S[0], S[1], S[2], S[3] }, er[3], A;
        double f = polmc_rough_pbrdf_apply(m, N, l, e, u, Sr, er, &A);
        if (framed) polmc_rotate_stokes(Sr, er, e_out, u);
        else v3_copy(e_out, er), framed = 1;
        for (int k = 0; k < 4; k++) S_out[k] += m->a * Sr[k];
        *w_out += m->a * ((A * w) * f);   /* I's operations: a·((A·I)·f) */
    }
    if (!framed) polmc_any_perpendicular(u, e_out);
}
