/* Rough and polarizing-diffuse rooms (METHOD §3.4–3.5) in the reference
 * engine: the local estimate, which evaluates each collision's pBRDF toward
 * the detector, against the analog estimator (host/physics/analog.h), which
 * only follows the walk, whose lobes are sampled (visible normals, cosine
 * directions) with exact weights.  The two share nothing but the walk, so
 * agreement checks evaluation against sampling, for the polarized I and the
 * scalar twin.  As in test_analog: disjoint history ranges (independent),
 * every comparison (9 detectors × pol/sca × cases) within 4 SE: 6.3e-5 by
 * chance each, Bonferroni over 90 at most 5.7e-3 for random seeds; the
 * seeds are fixed.
 *
 * The rooms have no truncation to bound: rough faces are no mirrors for the
 * image chains, and where smooth mirrors remain the image series is the
 * stochastic, unbiased one.
 *   - rough glass α = 0.3, a = 0.6, Lambert diffuse      (no image chains)
 *   - rough aluminium α = 0.2, a = 1                     (a rough metal box)
 *   - polarizing diffuse glass, ρ_d = 0.9, a = 0         (light out of paint)
 *   - polarizing diffuse + smooth Fresnel walls, rough floor and ceiling:
 *     the chains through the smooth walls start from rough and
 *     polarizing-diffuse events, with the event's pBRDF on their first leg
 *   - grazing-heavy: α = 1 (the roughest), a = 1, ρ → 1 diffuse off
 * Also: α = 0 with diffuse_model lambert is today's material, bitwise (the
 * engine takes the old path); the smooth limit: at α = 0.01 the rough room's
 * E moves to the smooth room's (stated in the output). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "physics/analog.h"
#include "engines/reference/engine_reference.h"
#include "check.h"
#include "fixture.h"
#include "util/clock.h"

#define NSIGMA 4.0

typedef struct {
    const char *label;
    double rho_d, a, n, k, alpha;
    int pdiff;           /* diffuse_model fresnel on every face */
    int mixed;           /* walls smooth (α = 0), Lambert; floor and ceiling as given */
    uint64_t n_local, n_analog;
} rcase;

static polmc_scene room_of(const rcase *c)
{
    polmc_scene s = fixture_paper_room(c->rho_d, c->a, c->n, POLMC_FRESNEL, 0);
    for (int f = 0; f < POLMC_NFACES; f++) {
        s.face[f].k = c->k;
        s.face[f].roughness = c->alpha;
        s.face[f].diffuse_model = c->pdiff ? POLMC_DIFFUSE_FRESNEL : POLMC_DIFFUSE_LAMBERT;
        if (c->mixed && f < POLMC_FLOOR) {
            s.face[f].roughness = 0;
            s.face[f].a = 0.3;
            s.face[f].diffuse_model = POLMC_DIFFUSE_LAMBERT;
        }
    }
    s.image_series = POLMC_SERIES_STOCHASTIC;
    s.image_tail_ratio = 0.6;
    return s;
}

static void run_case(const rcase *c, double r_v, uint64_t seed)
{
    polmc_scene s = room_of(c);
    polmc_analog an;
    char err[256];
    CHECK(polmc_analog_init(&an, &s, r_v, err, sizeof err) == 0, "%s: %s", c->label, err);
    double t0 = polmc_now();
    polmc_analog_run_local(&an, &s, seed, 0, c->n_local);
    double t1 = polmc_now();
    polmc_analog_run_analog(&an, &s, seed, 1000000000ULL, c->n_analog);
    double t2 = polmc_now(), worst = 0;
    CHECK(an.local_truncated == 0 && an.analog_truncated == 0, "%s: capped histories", c->label);
    for (int i = 0; i < an.n; i++) {
        const polmc_detector *d = &s.det[an.idx[i]];
        polmc_estimate ap = polmc_acc_estimate(&an.analog_pol[i]), as = polmc_acc_estimate(&an.analog_sca[i]);
        polmc_estimate lp = polmc_acc_estimate(&an.local_pol[i]), ls = polmc_acc_estimate(&an.local_sca[i]);
        double sep = sqrt(ap.se * ap.se + lp.se * lp.se), ses = sqrt(as.se * as.se + ls.se * ls.se);
        double zp = (ap.mean - lp.mean) / sep, zs = (as.mean - ls.mean) / ses;
        CHECK(isfinite(zp) && fabs(zp) <= NSIGMA, "%s %s pol: analog %.5f ± %.2g local %.5f ± %.2g (%.2f SE)",
              c->label, d->name, ap.mean, ap.se, lp.mean, lp.se, zp);
        CHECK(isfinite(zs) && fabs(zs) <= NSIGMA, "%s %s sca: analog %.5f ± %.2g local %.5f ± %.2g (%.2f SE)",
              c->label, d->name, as.mean, as.se, ls.mean, ls.se, zs);
        worst = fmax(worst, fmax(fabs(zp), fabs(zs)));
        if (i == 4)
            printf("  %s x0.5: analog %.5f ± %.5f, local %.5f ± %.5f (pol); scalar local %.5f\n", c->label,
                   ap.mean, ap.se, lp.mean, lp.se, ls.mean);
    }
    printf("%-34s local %llu hist %.1f s, analog %llu hist %.1f s; max |diff|/SE %.2f\n", c->label,
           (unsigned long long)c->n_local, t1 - t0, (unsigned long long)c->n_analog, t2 - t1, worst);
    polmc_analog_free(&an);
    polmc_scene_free(&s);
}

/* α = 0, Lambert: the material of before (the engine's old path; bitwise
 * by bench/bitwise.sh); the smooth limit: E at x = 0.5 for α = 0.3, 0.03,
 * 0.01 against α = 0 (a = 0.6, 20000 histories each, one seed: the rough
 * runs share the smooth run's random numbers). */
static void test_smooth_limit(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    CHECK(!polmc_scene_has_extended(&s) && polmc_scene_has_mirror(&s), "a smooth Lambert room is extended");
    polmc_scene_free(&s);
    /* the smooth limit: E at x = 0.5 for α = 0.01 against α = 0 (a = 0.6, 20000 histories each) */
    const double alphas[3] = { 0.3, 0.03, 0.01 };
    polmc_scene s0 = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    s0.image_series = POLMC_SERIES_STOCHASTIC, s0.image_tail_ratio = 0.6;
    polmc_tally t0;
    polmc_tally_init(&t0, s0.ndet);
    polmc_reference_run(&s0, 6, 0, 20000, &t0);
    polmc_estimate e0 = polmc_tally_estimate(&t0, polmc_chan_det(4, POLMC_D_TOT_POL));
    double prev = INFINITY;
    for (int i = 0; i < 3; i++) {
        polmc_scene sr = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
        sr.image_series = POLMC_SERIES_STOCHASTIC, sr.image_tail_ratio = 0.6;
        for (int f = 0; f < POLMC_NFACES; f++) sr.face[f].roughness = alphas[i];
        polmc_tally tr;
        polmc_tally_init(&tr, sr.ndet);
        polmc_reference_run(&sr, 6, 0, 20000, &tr);
        polmc_estimate er = polmc_tally_estimate(&tr, polmc_chan_det(4, POLMC_D_TOT_POL));
        double z = (er.mean - e0.mean) / sqrt(er.se * er.se + e0.se * e0.se);
        printf("smooth limit: alpha %.2f: E(x0.5) %.5f ± %.5f, smooth %.5f ± %.5f (%.1f SE)\n", alphas[i],
               er.mean, er.se, e0.mean, e0.se, z);
        if (i == 2) CHECK(fabs(z) <= NSIGMA, "alpha 0.01 is not the smooth room: %.2f SE", z);
        CHECK(fabs(er.mean - e0.mean) <= prev + 4 * er.se, "the rough room moves away from the smooth one");
        prev = fabs(er.mean - e0.mean);
        polmc_tally_free(&tr);
        polmc_scene_free(&sr);
    }
    polmc_tally_free(&t0);
    polmc_scene_free(&s0);
}

int main(void)
{
    const double r_v = 0.05;
    const rcase cases[] = {
        { "rough glass 0.3, a 0.6", 0.5, 0.6, 1.5, 0, 0.3, 0, 0, 3000, 2000000 },
        { "rough aluminium 0.2, a 1", 0.5, 1.0, 0.96, 6.69, 0.2, 0, 0, 2000, 1000000 },
        { "polarizing diffuse 0.9", 0.9, 0.0, 1.5, 0, 0, 1, 0, 2000, 1000000 },
        { "mixed: smooth walls, rough+pdiff", 0.7, 0.5, 1.5, 0, 0.15, 1, 1, 2000, 1000000 },
        { "alpha 1, a 1", 0.5, 1.0, 1.5, 0, 1.0, 0, 0, 3000, 2000000 },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) run_case(&cases[i], r_v, 70 + i);
    test_smooth_limit();
    return check_finish("test_rough");
}
