/* The reference engine against the known answers of METHOD §10.
 *
 * Every statistical check compares a Monte Carlo mean with an exact value (or
 * zero) within 4 standard errors, on fixed seeds.  For a normal error a single
 * 4-SE check fails by chance with probability 6.3e-5; this file makes about
 * 70 such checks, so a correct engine fails it by chance about once in 200
 * runs of *different* seeds — with the fixed seeds here it either always
 * passes or always fails.  The exact (non-statistical) checks are equalities.
 *
 * Statistics are taken over per-history scores (polmc_reference_history), so
 * sums over several channels (e.g. Σ_f A_f E_avg,f) get their correct
 * variance, with the covariance between channels included.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "check.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"
#include "polmc/tally.h"

#define NSIGMA 4.0
static const double PI = 3.14159265358979323846;

/* Running mean and standard error of a per-history quantity. */
typedef struct { double s, ss; uint64_t n; } acc;
static void acc_add(acc *a, double x) { a->s += x, a->ss += x * x, a->n++; }
static double acc_mean(const acc *a) { return a->s / (double)a->n; }
static double acc_se(const acc *a)
{
    double m = acc_mean(a), v = a->ss / (double)a->n - m * m;
    return sqrt(fmax(v, 0) / (double)a->n);
}

/* |mean − expected| ≤ NSIGMA·SE, reported with the pull. */
static void check_within(const char *what, const acc *a, double expected)
{
    double m = acc_mean(a), se = acc_se(a);
    CHECK(se > 0 && isfinite(se), "%s: SE = %g", what, se);
    CHECK(fabs(m - expected) <= NSIGMA * se, "%s: %.6g ± %.2g, expected %.6g (%.1f SE)", what, m,
          se, expected, (m - expected) / se);
}

/* METHOD §10: direct illuminance of a Lambertian disk (radius R, flux Φ) at a
 * point of a parallel plane at distance h, lateral offset s from the axis. */
static double direct_exact(double flux, double R, double h, double s)
{
    double h2 = h * h, s2 = s * s, R2 = R * R;
    return flux / (PI * R2) * 0.5 * (1 - (h2 + s2 - R2) / sqrt((h2 + s2 + R2) * (h2 + s2 + R2) - 4 * R2 * s2));
}

static void test_direct(void)
{
    /* rho_d = 0: every history ends at its first collision, so the run
     * measures the direct term alone, cheaply; the DIRECT channel does not
     * depend on the walls anyway.  Nine floor detectors plus off-axis points
     * on the floor and on a work plane at z = 0.8 (facing the source). */
    enum { NGRID = 9 + 12 };
    double pos[NGRID][3], nrm[NGRID][3];
    for (int i = 0; i < 9; i++) {
        pos[i][0] = 0.1 * (i + 1), pos[i][1] = 0.5, pos[i][2] = 0;
    }
    const double off[12][3] = {
        { 0.5, 0.5, 0.8 }, { 0.55, 0.5, 0.8 }, { 0.7, 0.6, 0.8 }, { 0.02, 0.98, 0.8 },
        { 0.5, 0.52, 0.95 }, { 0.3, 0.3, 0.5 }, { 0.9, 0.1, 0.2 }, { 0.0, 0.0, 0.0 },
        { 1.0, 0.5, 0.0 }, { 0.25, 0.75, 0.0 }, { 0.5, 0.5, 0.99 }, { 0.47, 0.51, 0.995 },
    };
    memcpy(pos[9], off, sizeof off);
    for (int i = 0; i < NGRID; i++) nrm[i][0] = nrm[i][1] = 0, nrm[i][2] = 1;

    polmc_scene s = fixture_paper_room(0.0, 0.0, 1.5, POLMC_FRESNEL, 0);
    s.source.flux = 2.5;  /* the estimate must scale with Φ */
    s.image_order = 0;    /* a = 0: the chains are zero; skip their cost */
    fixture_set_detectors(&s, NGRID, (const double (*)[3])pos, (const double (*)[3])nrm);
    int nchan = polmc_nchan(s.ndet);
    double *x = malloc((size_t)nchan * sizeof *x);
    acc a[NGRID];
    memset(a, 0, sizeof a);
    const uint64_t N = 1000000;
    for (uint64_t h = 0; h < N; h++) {
        polmc_reference_history(&s, 11, h, x);
        for (int d = 0; d < NGRID; d++) acc_add(&a[d], x[polmc_chan_det(d, POLMC_D_DIRECT)]);
    }
    for (int d = 0; d < NGRID; d++) {
        double h = 1.0 - pos[d][2];
        double sx = pos[d][0] - 0.5, sy = pos[d][1] - 0.5;
        double exact = direct_exact(s.source.flux, s.source.radius, h, sqrt(sx * sx + sy * sy));
        char what[96];
        snprintf(what, sizeof what, "direct at (%.3g,%.3g,%.3g)", pos[d][0], pos[d][1], pos[d][2]);
        check_within(what, &a[d], exact);
    }
    /* METHOD §10's quoted value under the centre. */
    CHECK(fabs(direct_exact(1, 0.05, 1, 0) - 0.317516) < 5e-7, "E/Φ under the centre = %.7f",
          direct_exact(1, 0.05, 1, 0));
    free(x);
    polmc_scene_free(&s);
}

/* Energy: the expected absorbed weight over all faces is Φ, for any material. */
static void check_energy(const char *what, polmc_scene *s, uint64_t N, uint64_t seed)
{
    int nchan = polmc_nchan(s->ndet);
    double *x = malloc((size_t)nchan * sizeof *x);
    acc pol = { 0 }, sca = { 0 };
    double worst = 0;
    for (uint64_t h = 0; h < N; h++) {
        int capped = polmc_reference_history(s, seed, h, x);
        CHECK(!capped, "%s: history %llu capped", what, (unsigned long long)h);
        acc_add(&pol, x[polmc_chan_global(s->ndet, POLMC_G_ABS_POL)]);
        acc_add(&sca, x[polmc_chan_global(s->ndet, POLMC_G_ABS_SCA)]);
        double sum = 0;
        for (int f = 0; f < POLMC_NFACES; f++)
            sum += x[polmc_chan_face(s->ndet, f, POLMC_F_ABS_POL)];
        worst = fmax(worst, fabs(sum - x[polmc_chan_global(s->ndet, POLMC_G_ABS_POL)]));
    }
    char w[128];
    snprintf(w, sizeof w, "%s: absorbed (polarized)", what);
    check_within(w, &pol, s->source.flux);
    snprintf(w, sizeof w, "%s: absorbed (scalar)", what);
    check_within(w, &sca, s->source.flux);
    /* The per-face channels add up to the total, history by history. */
    CHECK(worst <= 1e-12 * s->source.flux, "%s: |Σ faces − total| up to %g", what, worst);
    free(x);
}

static void test_energy(void)
{
    struct { const char *what; double rho, a, n; int model; double rho_s; int absorbing; } c[] = {
        { "lambertian rho 0.5", 0.5, 0.0, 1.5, POLMC_FRESNEL, 0, 0 },
        { "fresnel a 0.6", 0.5, 0.6, 1.5, POLMC_FRESNEL, 0, 0 },
        { "fresnel a 1", 0.5, 1.0, 1.5, POLMC_FRESNEL, 0, 0 },
        { "fresnel a 1 n 4", 0.3, 1.0, 4.0, POLMC_FRESNEL, 0, 0 },
        { "normalized a 0.6", 0.8, 0.6, 1.5, POLMC_FRESNEL_NORMALIZED, 0.5, 0 },
        { "normalized a 1", 0.5, 1.0, 1.5, POLMC_FRESNEL_NORMALIZED, 0.5, 0 },
        { "absorbing disk", 0.9, 0.3, 1.5, POLMC_FRESNEL, 0, 1 },
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        polmc_scene s = fixture_paper_room(c[i].rho, c[i].a, c[i].n, c[i].model, c[i].rho_s);
        s.image_order = 0;  /* absorption does not depend on the images; keep it cheap */
        s.source.absorbing = c[i].absorbing;
        s.source.flux = 1.7;
        check_energy(c[i].what, &s, 60000, 100 + i);
        polmc_scene_free(&s);
    }
}

/* METHOD §10: an all-Lambertian room of reflectance ρ with a reflecting disk has
 * Σ_f A_f E_avg,f = Φ/(1−ρ) (every unit of flux hits 1/(1−ρ) times). */
static void test_enclosure(void)
{
    struct { double rho, L[3]; } c[] = {
        { 0.5, { 1, 1, 1 } }, { 0.8, { 1, 1, 1 } }, { 0.7, { 2.0, 1.0, 0.7 } },
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        polmc_scene s = fixture_paper_room(c[i].rho, 0.0, 1.5, POLMC_FRESNEL, 0);
        memcpy(s.size, c[i].L, sizeof s.size);
        s.image_order = 0;  /* a = 0: no chains */
        s.source.center[0] = c[i].L[0] / 2, s.source.center[1] = c[i].L[1] / 2;
        s.source.center[2] = c[i].L[2];
        for (int d = 0; d < s.ndet; d++) s.det[d].pos[0] *= c[i].L[0], s.det[d].pos[1] = c[i].L[1] / 2;
        int nchan = polmc_nchan(s.ndet);
        double *x = malloc((size_t)nchan * sizeof *x);
        acc a = { 0 };
        for (uint64_t h = 0; h < 60000; h++) {
            polmc_reference_history(&s, 7 + i, h, x);
            double sum = 0;
            for (int f = 0; f < POLMC_NFACES; f++)
                sum += polmc_face_area(&s, f) * x[polmc_chan_face(s.ndet, f, POLMC_F_INC_POL)];
            acc_add(&a, sum);
        }
        char w[96];
        snprintf(w, sizeof w, "enclosure rho %.1f room %gx%gx%g", c[i].rho, c[i].L[0], c[i].L[1],
                 c[i].L[2]);
        check_within(w, &a, s.source.flux / (1 - c[i].rho));
        free(x);
        polmc_scene_free(&s);
    }
}

/* a = 0: the polarized and scalar weights are the same numbers, so every
 * polarized channel equals its scalar twin exactly, history by history. */
static void test_a0_exact(void)
{
    int models[2] = { POLMC_FRESNEL, POLMC_FRESNEL_NORMALIZED };
    for (int m = 0; m < 2; m++) {
        polmc_scene s = fixture_paper_room(0.7, 0.0, 1.5, models[m], 0.4);
        int nchan = polmc_nchan(s.ndet), bad = 0;
        double *x = malloc((size_t)nchan * sizeof *x);
        for (uint64_t h = 0; h < 3000; h++) {
            polmc_reference_history(&s, 3, h, x);
            for (int d = 0; d < s.ndet; d++) {
                bad += x[polmc_chan_det(d, POLMC_D_TOT_POL)] != x[polmc_chan_det(d, POLMC_D_TOT_SCA)];
                bad += x[polmc_chan_det(d, POLMC_D_DIF_POL)] != x[polmc_chan_det(d, POLMC_D_DIF_SCA)];
                bad += x[polmc_chan_det(d, POLMC_D_IMG_POL)] != 0;
            }
            for (int f = 0; f < POLMC_NFACES; f++)
                bad += x[polmc_chan_face(s.ndet, f, POLMC_F_INC_POL)] !=
                       x[polmc_chan_face(s.ndet, f, POLMC_F_INC_SCA)];
        }
        CHECK(bad == 0, "a = 0, model %d: %d polarized/scalar channels differ", m, bad);
        free(x);
        polmc_scene_free(&s);
    }
}

/* The paper's room is symmetric under x ↔ 1−x: detectors x and 1−x agree.
 * The per-history difference has mean 0; its SE includes their correlation. */
static void test_symmetry(void)
{
    struct { double a; int model; uint64_t N; } c[] = {
        { 0.0, POLMC_FRESNEL, 60000 }, { 0.6, POLMC_FRESNEL, 20000 },
        { 1.0, POLMC_FRESNEL_NORMALIZED, 20000 },
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        polmc_scene s = fixture_paper_room(0.5, c[i].a, 1.5, c[i].model, 0.5);
        int nchan = polmc_nchan(s.ndet);
        double *x = malloc((size_t)nchan * sizeof *x);
        acc dp[4], ds[4];
        memset(dp, 0, sizeof dp), memset(ds, 0, sizeof ds);
        for (uint64_t h = 0; h < c[i].N; h++) {
            polmc_reference_history(&s, 21 + i, h, x);
            for (int d = 0; d < 4; d++) {
                acc_add(&dp[d], x[polmc_chan_det(d, POLMC_D_TOT_POL)] -
                                    x[polmc_chan_det(8 - d, POLMC_D_TOT_POL)]);
                acc_add(&ds[d], x[polmc_chan_det(d, POLMC_D_TOT_SCA)] -
                                    x[polmc_chan_det(8 - d, POLMC_D_TOT_SCA)]);
            }
        }
        for (int d = 0; d < 4; d++) {
            char w[96];
            snprintf(w, sizeof w, "a %.1f: E_pol(x0.%d) − E_pol(x0.%d)", c[i].a, d + 1, 9 - d);
            check_within(w, &dp[d], 0);
            snprintf(w, sizeof w, "a %.1f: E_sca(x0.%d) − E_sca(x0.%d)", c[i].a, d + 1, 9 - d);
            check_within(w, &ds[d], 0);
        }
        free(x);
        polmc_scene_free(&s);
    }
}

/* The tally's statistics: the mean and SE from polmc_results equal those
 * computed here from the same histories, and the totals are the sums of the
 * components. */
static void test_tally_consistency(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    polmc_tally t;
    CHECK(polmc_tally_init(&t, s.ndet) == 0, "tally init");
    polmc_reference_run(&s, 5, 0, 5000, &t);
    polmc_results r;
    CHECK(polmc_results_from_tally(&s, &t, &r) == 0, "results");
    int nchan = polmc_nchan(s.ndet);
    double *x = malloc((size_t)nchan * sizeof *x);
    acc tot = { 0 };
    for (uint64_t h = 0; h < 5000; h++) {
        polmc_reference_history(&s, 5, h, x);
        acc_add(&tot, x[polmc_chan_det(4, POLMC_D_TOT_POL)]);
        double parts = x[polmc_chan_det(4, POLMC_D_DIRECT)] + x[polmc_chan_det(4, POLMC_D_IMG_POL)] +
                       x[polmc_chan_det(4, POLMC_D_DIF_POL)];
        CHECK(fabs(parts - x[polmc_chan_det(4, POLMC_D_TOT_POL)]) <= 1e-12 * fabs(parts),
              "history %llu: total %g != parts %g", (unsigned long long)h,
              x[polmc_chan_det(4, POLMC_D_TOT_POL)], parts);
    }
    CHECK(check_rel(r.det[4].E_pol.mean, acc_mean(&tot), 1e-12, 0), "E_pol %g vs %g",
          r.det[4].E_pol.mean, acc_mean(&tot));
    CHECK(check_rel(r.det[4].E_pol.se, acc_se(&tot), 1e-9, 0), "SE %g vs %g", r.det[4].E_pol.se,
          acc_se(&tot));
    CHECK(r.photons == 5000, "photons %llu", (unsigned long long)r.photons);
    free(x);
    polmc_results_free(&r);
    polmc_tally_free(&t);
    polmc_scene_free(&s);
}

/* The SE of Δ = P/S − 1 (delta method) against a two-pass computation of
 * Var(x_pol − q·x_sca) from the same histories.  At a = 1 with physical
 * Fresnel x_pol and x_sca differ by ~1e-3 per history and the one-pass
 * product-moment form cancelled to exactly 0; the tallies' squared-difference
 * form must reproduce the two-pass value. */
static void test_rel_diff_se(void)
{
    const double avals[2] = { 1.0, 0.6 };
    for (int k = 0; k < 2; k++) {
        polmc_scene s = fixture_paper_room(0.5, avals[k], 1.5, POLMC_FRESNEL, 0);
        const uint64_t N = k == 0 ? 20000 : 4000;
        polmc_tally t;
        polmc_tally_init(&t, s.ndet);
        polmc_reference_run(&s, 9, 0, N, &t);
        polmc_results r;
        polmc_results_from_tally(&s, &t, &r);
        int nchan = polmc_nchan(s.ndet);
        double *x = malloc((size_t)nchan * sizeof *x);
        double *res = calloc((size_t)s.ndet, sizeof *res);
        for (uint64_t h = 0; h < N; h++) {
            polmc_reference_history(&s, 9, h, x);
            for (int d = 0; d < s.ndet; d++) {
                double P = r.det[d].E_pol.mean, S = r.det[d].E_sca.mean, q = P / S;
                double z = (x[polmc_chan_det(d, POLMC_D_TOT_POL)] - P) -
                           q * (x[polmc_chan_det(d, POLMC_D_TOT_SCA)] - S);
                res[d] += z * z;
            }
        }
        for (int d = 0; d < s.ndet; d++) {
            double S = r.det[d].E_sca.mean;
            double se = sqrt(res[d] / (double)N / (double)N) / S;
            CHECK(se > 0 && check_rel(r.det[d].rel_diff.se, se, 1e-4, 0),
                  "a %.1f %s: SE(Δ) %.6g, two-pass %.6g", avals[k], s.det[d].name,
                  r.det[d].rel_diff.se, se);
        }
        free(res);
        free(x);
        polmc_results_free(&r);
        polmc_tally_free(&t);
        polmc_scene_free(&s);
    }
}

static void timed(const char *name, void (*fn)(void))
{
    clock_t t0 = clock();
    fn();
    printf("%-24s %.2f s\n", name, (double)(clock() - t0) / CLOCKS_PER_SEC);
}

int main(void)
{
    timed("direct", test_direct);
    timed("energy", test_energy);
    timed("enclosure", test_enclosure);
    timed("a0_exact", test_a0_exact);
    timed("symmetry", test_symmetry);
    timed("tally_consistency", test_tally_consistency);
    timed("rel_diff_se", test_rel_diff_se);
    return check_finish("test_reference_physics");
}
