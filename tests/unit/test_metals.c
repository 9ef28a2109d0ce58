/* Metals: the Fresnel block for a complex index N = n + ik (METHOD §3.2).
 *
 * The reference's block (host/physics/mueller.c) against numbers this file computes
 * on its own from the complex Fresnel equations in complex.h:
 *   - normal incidence: R = ((n−1)² + k²)/((n+1)² + k²), B = S = 0, C = −R;
 *   - grazing incidence: R_s, R_p → 1;
 *   - the principal angle (retardance 90°: C = 0, S ≠ 0) and the
 *     pseudo-Brewster angle (the minimum of R_p) for aluminium-like
 *     (0.96 + 6.69i) and silver-like (0.12 + 3.3i) indices, found here by
 *     bisection and golden-section search on the test's own amplitudes and
 *     on the reference's block;
 *   - a physical matrix: A² = B² + C² + S² (a pure Jones matrix) and
 *     I² ≥ Q² + U² + V² of M·S for random unit Stokes vectors, random n, k,
 *     angles; fresnel-normalized never reflects more than it receives;
 *   - k = 0 is bitwise the dielectric block.
 * Then polarization, with the sign convention of V (METHOD §3.2: V =
 * 2 Im(E₁* E₂) on (e, l×e), time factor exp(−iωt)): reflections of a
 * linearly polarized ray on the floor and the ceiling of a room through
 * polmc_reflect_specular (frames, rotations and all), against the field
 * reflected here in the lab frame (E' = r_s (E·s) s + r_p (E·p) p') and
 * against closed forms: at the principal angle, linear light with
 * tan α = |r_p/r_s| becomes circular with V = +I; twice at the angle of 45°
 * retardance, tan α = |r_p/r_s|², circular, V = +I; twice at the principal
 * angle, linear at 45° stays linear (a half-wave retarder: V = 0,
 * U = −sin 2α·|r_s r_p|², not circular).
 * Last, energy: in a room of aluminium, silver and glass faces (a = 0.6 and
 * 1) the absorbed flux, polarized and scalar, is Φ within 4 SE (a correct
 * engine fails one of the two by chance with p ≈ 1.3e-4).
 * Deterministic apart from the energy check (fixed seed).
 */
#include <complex.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "splitmix.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"
#include "physics/mueller.h"
#include "polmc/tally.h"
#include "physics/vec3.h"

typedef double complex cplx;

static const double PI = 3.14159265358979323846;
static const cplx AL = 0.96 + 6.69 * I, AG = 0.12 + 3.3 * I;

/* The test's own Fresnel amplitudes for the incidence cosine c (Born &
 * Wolf, time factor exp(−iωt)): q = N cosθ_t = √(N² − sin²θ), the principal
 * root (Im q > 0: the wave decays into the metal), r_s = (c − q)/(c + q),
 * r_p = (N² c − q)/(N² c + q). */
static void amps_c(double c, cplx N, cplx *rs, cplx *rp)
{
    cplx q = csqrt(N * N - (1 - c * c));
    *rs = (c - q) / (c + q);
    *rp = (N * N * c - q) / (N * N * c + q);
}

/* The same at the incidence angle th. */
static void amps(double th, cplx N, cplx *rs, cplx *rp) { amps_c(cos(th), N, rs, rp); }

static polmc_fresnel_block block_of(double th, cplx N)
{
    return polmc_fresnel_mueller_nk(cos(th), creal(N), cimag(N));
}

/* Bisection for the root of f in [lo, hi] (f(lo) < 0 < f(hi)) to the last bit. */
static double bisect(double (*f)(double, cplx), cplx N, double lo, double hi)
{
    for (int i = 0; i < 200 && hi - lo > 0; i++) {
        double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break;
        if (f(mid, N) < 0) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* Golden-section minimum of f on [lo, hi]. */
static double golden(double (*f)(double, cplx), cplx N, double lo, double hi)
{
    const double g = 0.5 * (sqrt(5.0) - 1);
    double a = lo, b = hi, x1 = b - g * (b - a), x2 = a + g * (b - a);
    double f1 = f(x1, N), f2 = f(x2, N);
    for (int i = 0; i < 200 && b - a > 1e-15; i++) {
        if (f1 < f2) b = x2, x2 = x1, f2 = f1, x1 = b - g * (b - a), f1 = f(x1, N);
        else a = x1, x1 = x2, f1 = f2, x2 = a + g * (b - a), f2 = f(x2, N);
    }
    return 0.5 * (a + b);
}

static double own_C(double th, cplx N)
{
    cplx rs, rp;
    amps(th, N, &rs, &rp);
    return creal(rp * conj(rs));
}
static double own_Rp(double th, cplx N)
{
    cplx rs, rp;
    amps(th, N, &rs, &rp);
    return creal(rp * conj(rp));
}
static double ref_C(double th, cplx N) { return block_of(th, N).C; }
static double ref_Rp(double th, cplx N)
{
    polmc_fresnel_block M = block_of(th, N);
    return M.A + M.B;
}

/* The block against the test's amplitudes at angle th. */
static void check_block_at(const char *what, double th, cplx N)
{
    cplx rs, rp;
    amps(th, N, &rs, &rp);
    double Rs = creal(rs * conj(rs)), Rp = creal(rp * conj(rp));
    cplx w = rp * conj(rs);
    polmc_fresnel_block M = block_of(th, N);
    CHECK(check_rel(M.A, 0.5 * (Rp + Rs), 1e-14, 0) && check_rel(M.B, 0.5 * (Rp - Rs), 1e-13, 1e-14) &&
              check_rel(M.C, creal(w), 1e-13, 1e-14) && check_rel(M.S, cimag(w), 1e-13, 1e-14),
          "%s: block (%.17g %.17g %.17g %.17g) vs (%.17g %.17g %.17g %.17g)", what, M.A, M.B, M.C, M.S,
          0.5 * (Rp + Rs), 0.5 * (Rp - Rs), creal(w), cimag(w));
}

static void test_closed_forms(void)
{
    const struct { const char *name; cplx N; } mats[] = {
        { "aluminium 0.96+6.69i", AL }, { "silver 0.12+3.3i", AG }, { "gold-like 0.27+2.9i", 0.27 + 2.9 * I },
        { "weak absorber 1.5+0.01i", 1.5 + 0.01 * I }, { "n < 1, k small 0.5+0.1i", 0.5 + 0.1 * I },
    };
    for (size_t i = 0; i < sizeof mats / sizeof *mats; i++) {
        double n = creal(mats[i].N), k = cimag(mats[i].N);
        double R0 = ((n - 1) * (n - 1) + k * k) / ((n + 1) * (n + 1) + k * k);
        polmc_fresnel_block M = polmc_fresnel_mueller_nk(1.0, n, k);
        CHECK(check_rel(M.A, R0, 1e-14, 0) && fabs(M.B) <= 1e-15 && check_rel(M.C, -R0, 1e-14, 0) &&
                  fabs(M.S) <= 1e-15,
              "%s, normal incidence: A %.17g B %.3g C %.17g S %.3g, R = %.17g", mats[i].name, M.A, M.B,
              M.C, M.S, R0);
        for (int j = 0; j < 3; j++) {
            double c = j == 0 ? 1e-3 : j == 1 ? 1e-6 : 1e-9;
            M = polmc_fresnel_mueller_nk(c, n, k);
            /* 1 − R ∝ cosθ near grazing */
            CHECK(M.A <= 1 && 1 - M.A < 40 * c && fabs(M.B) < 40 * c && 1 - M.C < 40 * c &&
                      fabs(M.S) < 40 * c,
                  "%s, grazing cos %g: A %.17g B %.3g C %.17g S %.3g", mats[i].name, c, M.A, M.B, M.C, M.S);
        }
        M = polmc_fresnel_mueller_nk(0.0, n, k);
        CHECK(fabs(M.A - 1) <= 1e-15 && fabs(M.B) <= 1e-15 && fabs(M.C - 1) <= 1e-15 && fabs(M.S) <= 1e-15,
              "%s, cos 0: A %.17g B %g C %.17g S %g", mats[i].name, M.A, M.B, M.C, M.S);
        for (double th = 0.05; th < 1.55; th += 0.1) check_block_at(mats[i].name, th, mats[i].N);
    }
}

/* Principal angle and pseudo-Brewster angle, own and reference. */
static void test_angles(void)
{
    const struct { const char *name; cplx N; } mats[] = { { "aluminium", AL }, { "silver", AG } };
    for (size_t i = 0; i < 2; i++) {
        cplx N = mats[i].N;
        double hi = 0.5 * PI - 1e-9;
        double thP = bisect(own_C, N, 0, hi), thPr = bisect(ref_C, N, 0, hi);
        double thB = golden(own_Rp, N, 0, hi), thBr = golden(ref_Rp, N, 0, hi);
        polmc_fresnel_block M = block_of(thP, N);
        cplx rs, rp;
        amps(thP, N, &rs, &rp);
        printf("%s: principal angle %.10f deg (reference %.10f), S there %.6f; pseudo-Brewster "
               "%.8f deg (reference %.8f), R_p min %.10f, R_s %.10f there\n",
               mats[i].name, thP * 180 / PI, thPr * 180 / PI, M.S, thB * 180 / PI, thBr * 180 / PI,
               own_Rp(thB, N), creal(rs * conj(rs)));
        CHECK(fabs(thP - thPr) <= 1e-12, "%s: principal angles %.17g vs %.17g", mats[i].name, thP, thPr);
        /* retardance 90°: C = 0, S = −|r_s r_p| (METHOD §3.2: S < 0 for a metal) */
        CHECK(fabs(M.C) <= 1e-14 && check_rel(M.S, -cabs(rs) * cabs(rp), 1e-13, 0),
              "%s: at the principal angle C %.3g S %.17g, −|r_s r_p| %.17g", mats[i].name, M.C, M.S,
              -cabs(rs) * cabs(rp));
        CHECK(check_rel(carg(rp / rs), -0.5 * PI, 1e-12, 0), "%s: phase of r_p/r_s %.17g", mats[i].name,
              carg(rp / rs));
        /* the minimum of R_p: angles to the search's resolution (R_p is flat
         * there), values to rounding */
        CHECK(fabs(thB - thBr) <= 1e-7 && check_rel(own_Rp(thB, N), ref_Rp(thBr, N), 1e-13, 0),
              "%s: pseudo-Brewster %.17g vs %.17g, R_p %.17g vs %.17g", mats[i].name, thB, thBr,
              own_Rp(thB, N), ref_Rp(thBr, N));
        CHECK(own_Rp(thB, N) > 0 && own_Rp(thB, N) < own_Rp(thB - 1e-3, N) &&
                  own_Rp(thB, N) < own_Rp(thB + 1e-3, N) && thB < thP,
              "%s: a minimum of R_p > 0 below the principal angle", mats[i].name);
    }
}

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double uniform(void) { return splitmix_uniform(&rng_state); }

/* A² = B² + C² + S², and the image of every unit Stokes vector is physical. */
static void test_physical(void)
{
    double worst_pure = 0, worst_img = 0, worst_norm = -1;
    for (int t = 0; t < 20000; t++) {
        double n = 0.02 + 5 * uniform(), k = 1e-3 + 10 * uniform(), c = uniform();
        polmc_fresnel_block M = polmc_fresnel_mueller_nk(c, n, k);
        double pol = sqrt(M.B * M.B + M.C * M.C + M.S * M.S);
        worst_pure = fmax(worst_pure, fabs(M.A - pol) / M.A);
        CHECK(M.A > 0 && M.A <= 1 && M.A >= pol * (1 - 1e-14),
              "n %g k %g cos %g: A %.17g, sqrt(B²+C²+S²) %.17g", n, k, c, M.A, pol);
        /* a unit Stokes vector, uniform on the Poincaré sphere */
        double z = 2 * uniform() - 1, ph = 2 * PI * uniform(), r = sqrt(1 - z * z);
        double S[4] = { 1, r * cos(ph), r * sin(ph), z };
        polmc_apply_block(&M, S);
        double p = sqrt(S[1] * S[1] + S[2] * S[2] + S[3] * S[3]);
        worst_img = fmax(worst_img, (p - S[0]) / S[0]);
        CHECK(S[0] > 0 && p <= S[0] * (1 + 1e-13), "n %g k %g cos %g: image (%g %g %g %g)", n, k, c, S[0],
              S[1], S[2], S[3]);
        /* fresnel-normalized, ρ_s = 0.5: M00 + |row 0| ≤ 1 (METHOD §3.3) */
        polmc_material m = { "metal", 0.5, 1, n, POLMC_FRESNEL_NORMALIZED, 0.5, k, 0, 0 };
        polmc_fresnel_block Nm = polmc_specular_mueller(&m, c);
        worst_norm = fmax(worst_norm, Nm.A + fabs(Nm.B) - 1);
        CHECK(Nm.A + fabs(Nm.B) <= 1 + 1e-15 && check_rel(Nm.S / Nm.A, M.S / M.A, 1e-14, 1e-300),
              "normalized n %g k %g cos %g: A %.17g B %.17g", n, k, c, Nm.A, Nm.B);
    }
    printf("physical: max |A − sqrt(B²+C²+S²)|/A %.1e, max (|(Q,U,V)| − I)/I of images %.1e, "
           "normalized max A+|B|−1 %.2f\n", worst_pure, worst_img, worst_norm);
}

/* k = 0 is the dielectric block, bit for bit, and so is its action. */
static void test_k0_bitwise(void)
{
    int same = 1;
    for (int t = 0; t < 5000; t++) {
        double n = 1 + 1e-4 + 4 * uniform(), c = uniform();
        polmc_fresnel_block a = polmc_fresnel_mueller(c, n), b = polmc_fresnel_mueller_nk(c, n, 0);
        double rs, rp, zs[2], zp[2];
        polmc_fresnel_amplitudes(c, n, &rs, &rp);
        polmc_fresnel_amplitudes_nk(c, n, 0, zs, zp);
        if (memcmp(&a, &b, sizeof a) || b.S != 0 || memcmp(&rs, &zs[0], sizeof rs) ||
            memcmp(&rp, &zp[0], sizeof rp) || zs[1] != 0 || zp[1] != 0)
            same = 0;
        double S[4] = { 1, 0.3, -0.4, 0.5 }, T[4] = { 1, 0.3, -0.4, 0.5 };
        polmc_apply_block(&b, S);
        /* the dielectric action, written out: U and V scaled by C */
        double I0 = T[0], Q0 = T[1];
        T[0] = a.A * I0 + a.B * Q0, T[1] = a.B * I0 + a.A * Q0, T[2] *= a.C, T[3] *= a.C;
        if (memcmp(S, T, sizeof S)) same = 0;
    }
    CHECK(same, "k = 0 differs from the dielectric block");
}

/* ---- polarization through reflections ------------------------------------------- */

/* Stokes vector of a field E (complex, in the lab frame) on the frame
 * (e, l×e): V = 2 Im(E₁* E₂) (METHOD §3.2). */
static void stokes_of(const cplx E[3], const double l[3], const double e[3], double out[4])
{
    double e2[3];
    v3_cross(l, e, e2);
    cplx E1 = 0, E2 = 0;
    for (int c = 0; c < 3; c++) E1 += E[c] * e[c], E2 += E[c] * e2[c];
    out[0] = creal(E1 * conj(E1) + E2 * conj(E2));
    out[1] = creal(E1 * conj(E1) - E2 * conj(E2));
    out[2] = 2 * creal(E1 * conj(E2));
    out[3] = 2 * cimag(conj(E1) * E2);
}

/* The field reflected in the lab frame: E' = r_s (E·s) s + r_p (E·p) p'. */
static void reflect_field(cplx E[3], double l[3], const double N[3], cplx Nidx)
{
    double s[3], p[3], lr[3], pr[3], ci = -v3_dot(N, l);
    v3_cross(l, N, s);
    v3_scale(s, 1 / v3_norm(s));
    v3_cross(s, l, p);
    for (int c = 0; c < 3; c++) lr[c] = l[c] + 2 * ci * N[c];
    v3_cross(s, lr, pr);
    cplx rs, rp, Es = 0, Ep = 0;
    amps_c(ci, Nidx, &rs, &rp);
    for (int c = 0; c < 3; c++) Es += E[c] * s[c], Ep += E[c] * p[c];
    for (int c = 0; c < 3; c++) E[c] = rs * Es * s[c] + rp * Ep * pr[c];
    v3_copy(l, lr);
}

/* A ray at angle th in the xz plane, reflected nref times (floor, ceiling,
 * floor, …), starting linearly polarized at azimuth alpha from p (towards
 * s) of the first reflection; the reference's Stokes vector at the end in
 * its frame, and the field's on that frame. */
static void chain(double th, cplx Nidx, double alpha, int nref, double ref[4], double jones[4])
{
    polmc_material m = { "metal", 0, 1, creal(Nidx), POLMC_FRESNEL, 0, cimag(Nidx), 0, 0 };
    double l[3] = { sin(th), 0, -cos(th) }, Nf[3] = { 0, 0, 1 }, s[3], e[3];
    v3_cross(l, Nf, s);
    v3_scale(s, 1 / v3_norm(s));
    v3_cross(s, l, e);   /* p of the first reflection: the reference vector */
    double S[4] = { 1, cos(2 * alpha), sin(2 * alpha), 0 };
    cplx E[3];
    double lj[3];
    v3_copy(lj, l);
    for (int c = 0; c < 3; c++) E[c] = cos(alpha) * e[c] + sin(alpha) * s[c];
    for (int r = 0; r < nref; r++) {
        double N[3] = { 0, 0, r % 2 ? -1.0 : 1.0 };
        polmc_reflect_specular(&m, N, l, e, S);
        reflect_field(E, lj, N, Nidx);
    }
    memcpy(ref, S, sizeof S);
    stokes_of(E, l, e, jones);
}

static void check_chain(const char *what, double th, cplx N, double alpha, int nref, const double want[4])
{
    double ref[4], jo[4];
    chain(th, N, alpha, nref, ref, jo);
    printf("%s: reference (%.10f %.10f %.10f %.10f), field (%.10f %.10f %.10f %.10f), closed form "
           "(%.10f %.10f %.10f %.10f)\n", what, ref[0], ref[1], ref[2], ref[3], jo[0], jo[1], jo[2],
           jo[3], want[0], want[1], want[2], want[3]);
    for (int c = 0; c < 4; c++) {
        CHECK(fabs(ref[c] - jo[c]) <= 1e-13 * ref[0], "%s: component %d reference %.17g, field %.17g",
              what, c, ref[c], jo[c]);
        CHECK(fabs(ref[c] - want[c]) <= 1e-12 * want[0], "%s: component %d reference %.17g, closed form %.17g",
              what, c, ref[c], want[c]);
    }
}

static double phase_minus(double th, cplx N)
{
    cplx rs, rp;
    amps(th, N, &rs, &rp);
    return carg(rp * conj(rs)) + 0.25 * PI;   /* 0 at a retardance of 45° above the principal angle */
}

static void test_circular(void)
{
    const struct { const char *name; cplx N; } mats[] = { { "aluminium", AL }, { "silver", AG } };
    for (size_t i = 0; i < 2; i++) {
        cplx N = mats[i].N, rs, rp;
        double thP = bisect(own_C, N, 0, 0.5 * PI - 1e-9);
        char what[96];
        /* one reflection at the principal angle: tan α = |r_p/r_s| balances
         * the two amplitudes, and the phase of −90° makes them circular */
        amps(thP, N, &rs, &rp);
        double a1 = atan(cabs(rp) / cabs(rs)), I1 = 2 * cabs(rp) * cabs(rp) * cos(a1) * cos(a1);
        const double w1[4] = { I1, 0, 0, I1 };
        snprintf(what, sizeof what, "%s, once at the principal angle", mats[i].name);
        check_chain(what, thP, N, a1, 1, w1);
        /* twice at the angle of 45° retardance each (phase of r_p r_s* −45°) */
        double th45 = bisect(phase_minus, N, thP, 0.5 * PI - 1e-9);
        amps(th45, N, &rs, &rp);
        double Rs = creal(rs * conj(rs)), Rp = creal(rp * conj(rp));
        double a2 = atan(Rp / Rs), I2 = 2 * Rp * Rp * cos(a2) * cos(a2);
        const double w2[4] = { I2, 0, 0, I2 };
        snprintf(what, sizeof what, "%s, twice at %.4f deg (45 deg retardance each)", mats[i].name,
                 th45 * 180 / PI);
        check_chain(what, th45, N, a2, 2, w2);
        /* twice at the principal angle, linear at 45°: half-wave, linear again:
         * (r_p cos α, r_s sin α) → (r_p² , r_s²)/√2 with r_p² conj(r_s²) = −|r_p r_s|² */
        amps(thP, N, &rs, &rp);
        Rs = creal(rs * conj(rs)), Rp = creal(rp * conj(rp));
        const double w3[4] = { 0.5 * (Rp * Rp + Rs * Rs), 0.5 * (Rp * Rp - Rs * Rs), -Rp * Rs, 0 };
        snprintf(what, sizeof what, "%s, twice at the principal angle from 45 deg", mats[i].name);
        check_chain(what, thP, N, 0.25 * PI, 2, w3);
    }
}

/* ---- energy in a metal room --------------------------------------------------------- */

static void test_energy(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    const double pos[1][3] = { { 0.5, 0.5, 0 } }, nrm[1][3] = { { 0, 0, 1 } };
    fixture_set_detectors(&s, 1, pos, nrm);
    s.image_order = 0;   /* absorption does not depend on the images */
    s.source.flux = 1.3;
    polmc_material *fl = &s.face[POLMC_FLOOR], *cl = &s.face[POLMC_CEILING], *wx = &s.face[POLMC_WALL_X0];
    fl->n = creal(AL), fl->k = cimag(AL), fl->a = 1;                  /* aluminium mirror */
    cl->n = creal(AG), cl->k = cimag(AG), cl->a = 0.6;                /* silver, glossy */
    wx->n = creal(AL), wx->k = cimag(AL), wx->a = 0.6, wx->rho_d = 0.3;
    wx->model = POLMC_FRESNEL_NORMALIZED, wx->rho_s = 0.5;            /* and normalized */
    const uint64_t N = 60000;
    polmc_tally t;
    polmc_tally_init(&t, s.ndet);
    polmc_reference_run(&s, 77, 0, N, &t);
    polmc_estimate pol = polmc_tally_estimate(&t, polmc_chan_global(s.ndet, POLMC_G_ABS_POL));
    polmc_estimate sca = polmc_tally_estimate(&t, polmc_chan_global(s.ndet, POLMC_G_ABS_SCA));
    printf("energy, metal room, %llu histories: absorbed %.6f ± %.6f (polarized), %.6f ± %.6f "
           "(scalar), flux %.6f: %.2f and %.2f SE\n", (unsigned long long)N, pol.mean, pol.se, sca.mean,
           sca.se, s.source.flux, (pol.mean - s.source.flux) / pol.se, (sca.mean - s.source.flux) / sca.se);
    CHECK(t.truncated == 0, "capped histories");
    CHECK(pol.se > 0 && fabs(pol.mean - s.source.flux) <= 4 * pol.se, "absorbed (polarized) %.8f ± %.8f",
          pol.mean, pol.se);
    CHECK(sca.se > 0 && fabs(sca.mean - s.source.flux) <= 4 * sca.se, "absorbed (scalar) %.8f ± %.8f",
          sca.mean, sca.se);
    polmc_tally_free(&t);
    polmc_scene_free(&s);
}

int main(void)
{
    test_closed_forms();
    test_angles();
    test_physical();
    test_k0_bitwise();
    test_circular();
    test_energy();
    return check_finish("test_metals");
}
