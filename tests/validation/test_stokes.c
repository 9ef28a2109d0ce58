/* The polarization state at the detectors (METHOD §5.1), reference engine.
 *
 *  1. Unpolarized where it must be: the source's light (a = 0: Q = U = V = 0
 *     in every history, DoP 0) and every local estimate at a collision (a > 0
 *     but no image chains: the photons are polarized, the scores are not).
 *  2. One reflection at the Brewster angle θ_B = atan n polarizes fully
 *     along s ⊥ the plane of incidence: the order-1 floor chain from the
 *     source centre to detectors placed on the Brewster cone has, in the
 *     detector frame, Q/I = cos 2ψ and U/I = sin 2ψ with ψ the angle of s
 *     from the frame's first axis e' (computed here from the geometry:
 *     e' by spherical coordinates, METHOD §5.1), to 1e-12; DoP = 1.
 *  3. With fewer than two specular faces Δ = 0 exactly (every chain and
 *     every photon meets at most one specular reflection, and the first
 *     reflection of unpolarized light scales I as the scalar weight), yet the
 *     light is polarized: DoP > 10 SE.  Two specular faces: Δ ≠ 0.
 *  4. DoP ≤ 1: every history's total Stokes vector is physical
 *     (I ≥ |(Q, U, V)|, a sum of physical vectors), on random rooms,
 *     materials and detectors; so is the run's, within 4 SE and exactly.
 *  5. The frame: turning a detector's reference axis by 90° about its normal
 *     flips Q and U and keeps I, V and DoP; by 45° maps (Q, U) to (−U, Q);
 *     history by history, to rounding (1e-12 of |Q| + |U|).
 *  6. The default reference axis.
 * Fixed seeds.  The statistical checks: 3 of "> 10 SE" and 4-SE upper bounds
 * on DoP (one per detector, 30 in all) that hold exactly; a correct engine
 * fails none of them by chance (the 4-SE ones cannot fail, the 10-SE ones
 * have a chance below 1e-20 given the measured margins).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"
#include "physics/image_tail.h"
#include "physics/images.h"
#include "scale/runner.h"
#include "physics/stokes.h"
#include "stokes_scenes.h"

/* ---- 1 ---------------------------------------------------------------------- */

static void unpolarized(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0, 1.5, POLMC_FRESNEL, 0);
    int nc = polmc_nchan(s.ndet);
    double *x = malloc((size_t)nc * sizeof *x);
    int nonzero = 0;
    for (uint64_t h = 0; h < 2000; h++) {
        polmc_reference_history(&s, 3, h, x);
        for (int d = 0; d < s.ndet; d++)
            for (int c = POLMC_D_Q; c <= POLMC_D_V; c++) nonzero += x[polmc_chan_det(d, c)] != 0;
    }
    CHECK(nonzero == 0, "a = 0: %d history scores of Q, U, V are not 0", nonzero);
    polmc_tally t;
    polmc_tally_init(&t, s.ndet);
    polmc_reference_run(&s, 3, 0, 2000, &t);
    polmc_results r;
    polmc_results_from_tally(&s, &t, &r);
    int dop0 = 1;
    for (int d = 0; d < s.ndet; d++) dop0 &= r.det[d].dop.mean == 0 && isnan(r.det[d].aop_deg.mean);
    CHECK(dop0, "a = 0: DoP is not exactly 0 (or AoP is defined) somewhere");
    polmc_results_free(&r);
    polmc_tally_free(&t);

    /* a = 0.6 without image chains: specular reflections polarize the
     * photons, but a collision scores only through its diffuse part */
    s.face[0].a = s.face[1].a = s.face[2].a = s.face[3].a = s.face[4].a = s.face[5].a = 0.6;
    s.image_order = 0;
    s.image_series = POLMC_SERIES_DETERMINISTIC;
    nonzero = 0;
    for (uint64_t h = 0; h < 2000; h++) {
        polmc_reference_history(&s, 4, h, x);
        for (int d = 0; d < s.ndet; d++)
            for (int c = POLMC_D_Q; c <= POLMC_D_V; c++) nonzero += x[polmc_chan_det(d, c)] != 0;
    }
    CHECK(nonzero == 0, "a = 0.6, no image chains: %d history scores of Q, U, V are not 0", nonzero);
    printf("unpolarized: a = 0, and a = 0.6 without image chains: Q = U = V = 0 in every history\n");
    free(x);
    polmc_scene_free(&s);
}

/* ---- 2 ---------------------------------------------------------------------- */

static void brewster(void)
{
    double v[3][3];
    polmc_scene s = brewster_scene(v);
    const double c0[3] = { BREWSTER_SRC_X, BREWSTER_SRC_Y, 1 }, Np[3] = { 0, 0, -1 };
    const double rho = 1.5 * (1 + BREWSTER_ZD);
    double worst = 0;
    for (int i = 0; i < 3; i++) {
        const polmc_detector *d = &s.det[i];
        polmc_image_term t = polmc_image_chain_one(&s, c0, Np, d, 0, 0, -1);
        double qx, ux;
        brewster_expected(d, v[i], &qx, &ux);
        double q = t.q / t.pol, u = t.u / t.pol, vv = t.v / t.pol;
        double dq = fabs(q - qx), du = fabs(u - ux);
        double dop = sqrt(q * q + u * u + vv * vv);
        printf("brewster, %s: Q/I = %.15f (expected %.15f), U/I = %.15f (%.15f), V/I = %g, DoP %.15f\n",
               d->name, q, qx, u, ux, vv, dop);
        CHECK(t.pol > 0, "brewster, %s: the order-1 chain does not reach the detector", d->name);
        CHECK(dq <= 1e-12 && du <= 1e-12 && fabs(vv) <= 1e-12,
              "brewster, %s: Q/I %.15g U/I %.15g V/I %g, expected %.15g %.15g 0", d->name, q, u, vv,
              qx, ux);
        CHECK(fabs(dop - 1) <= 1e-12, "brewster, %s: DoP %.15g, expected 1", d->name, dop);
        worst = fmax(worst, fmax(dq, du));
    }
    /* control: the facing detector at half the distance is off Brewster */
    polmc_detector off = s.det[0];
    off.pos[0] = c0[0] + 0.5 * rho;
    polmc_image_term t = polmc_image_chain_one(&s, c0, Np, &off, 0, 0, -1);
    double dop_off = sqrt(t.q * t.q + t.u * t.u) / t.pol;
    CHECK(t.pol > 0 && dop_off < 0.9, "off Brewster: DoP %.6f, expected < 0.9", dop_off);
    printf("brewster: worst |Q/I, U/I − closed form| %.1e; off the angle DoP %.4f\n", worst, dop_off);
    polmc_scene_free(&s);
}

/* ---- 3 ---------------------------------------------------------------------- */

static void run_ref(const polmc_scene *s, uint64_t n, uint64_t seed, polmc_results *r, polmc_tally *t)
{
    polmc_engine e = polmc_engine_reference();
    polmc_run_config c;
    memset(&c, 0, sizeof c);
    c.photons = n, c.seed = seed;
    char err[256];
    CHECK(polmc_run(s, &e, &c, r, err, sizeof err) == 0, "run: %s", err);
    if (t) {
        polmc_tally_init(t, s->ndet);
        polmc_reference_run(s, seed, 0, n, t);
    }
}

static void delta_zero(void)
{
    polmc_scene s = one_specular(0);
    polmc_scene_resolve_tail_ratio(&s);
    CHECK(polmc_scene_delta_zero(&s), "one specular face: delta_zero is false");
    polmc_results r;
    polmc_tally t;
    run_ref(&s, 20000, 21, &r, &t);
    int exact = 1;
    for (int d = 0; d < s.ndet; d++) {
        int p = polmc_chan_det(d, POLMC_D_TOT_POL), q = polmc_chan_det(d, POLMC_D_TOT_SCA);
        exact &= t.sum[p] == t.sum[q] && t.sumsq[p] == t.sumsq[q] && t.cross[d] == 0;
        exact &= r.det[d].rel_diff.mean == 0 && r.det[d].rel_diff.se == 0;
    }
    CHECK(exact, "one specular face: delta is not exactly 0");
    for (int d = 0; d < 3; d++) {
        const polmc_det_result *o = &r.det[d];
        printf("one specular face, %s: delta %g ± %g, DoP %.5f%% ± %.5f%% (%.0f SE), AoP %.2f ± %.2f deg\n",
               s.det[d].name, o->rel_diff.mean, o->rel_diff.se, 100 * o->dop.mean, 100 * o->dop.se,
               o->dop.mean / o->dop.se, o->aop_deg.mean, o->aop_deg.se);
        CHECK(o->dop.mean > 10 * o->dop.se, "one specular face, %s: DoP %.3g ± %.3g not > 10 SE",
              s.det[d].name, o->dop.mean, o->dop.se);
    }
    polmc_results_free(&r);
    polmc_tally_free(&t);
    polmc_scene_free(&s);

    /* control: two specular faces polarize and then reflect polarized light */
    s = one_specular(1);
    polmc_scene_resolve_tail_ratio(&s);
    CHECK(!polmc_scene_delta_zero(&s), "two specular faces: delta_zero is true");
    run_ref(&s, 20000, 22, &r, NULL);
    double best = 0;
    for (int d = 0; d < s.ndet; d++)
        if (r.det[d].rel_diff.se > 0) best = fmax(best, fabs(r.det[d].rel_diff.mean) / r.det[d].rel_diff.se);
    printf("two specular faces: the largest |delta| is %.0f SE\n", best);
    CHECK(best > 10, "two specular faces: delta within 10 SE of 0 everywhere (%.1f)", best);
    polmc_results_free(&r);
    polmc_scene_free(&s);
}

/* ---- 4 ---------------------------------------------------------------------- */

static uint64_t lcg = 88172645463325252ULL;
static double urand(void)
{
    lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(lcg >> 11) * 0x1p-53;
}

static polmc_scene random_scene(int k)
{
    polmc_scene s = fixture_paper_room(0.5, 0.5, 1.5, POLMC_FRESNEL, 0);
    for (int i = 0; i < 3; i++) s.size[i] = 0.5 + 2 * urand();
    for (int f = 0; f < POLMC_NFACES; f++) {
        polmc_material *m = &s.face[f];
        snprintf(m->name, sizeof m->name, "m%d", f);
        m->rho_d = 0.9 * urand();
        m->a = urand() < 0.2 ? 0 : urand();
        m->n = 1.1 + 1.5 * urand();
        m->model = urand() < 0.3 ? POLMC_FRESNEL_NORMALIZED : POLMC_FRESNEL;
        m->rho_s = m->model == POLMC_FRESNEL_NORMALIZED ? 0.05 + 0.45 * urand() : 0;
    }
    s.source.radius = 0.05 + 0.1 * urand() * fmin(s.size[0], s.size[1]);
    s.source.center[0] = s.source.radius + urand() * (s.size[0] - 2 * s.source.radius);
    s.source.center[1] = s.source.radius + urand() * (s.size[1] - 2 * s.source.radius);
    s.source.center[2] = s.size[2];
    s.source.absorbing = k % 3 == 2;
    polmc_detector d[5];
    for (int i = 0; i < 5; i++) {
        double nrm[3] = { urand() - 0.5, urand() - 0.5, urand() - 0.5 }, ref[3];
        for (int c = 0; c < 3; c++) ref[c] = urand() - 0.5;
        char name[16];
        snprintf(name, sizeof name, "r%d", i);
        d[i] = detector(name, (0.05 + 0.9 * urand()) * s.size[0], (0.05 + 0.9 * urand()) * s.size[1],
                        (0.05 + 0.9 * urand()) * s.size[2], nrm, i % 2 ? ref : NULL);
    }
    set_dets(&s, d, 5);
    s.image_order = 1 + k % 3;
    s.image_series = k % 2 ? POLMC_SERIES_STOCHASTIC : POLMC_SERIES_DETERMINISTIC;
    polmc_scene_resolve_tail_ratio(&s);
    return s;
}

static void dop_at_most_one(void)
{
    int nbad_hist = 0, npol = 0;
    double worst_hist = 0, worst_run = 0;
    for (int k = 0; k < 6; k++) {
        polmc_scene s = random_scene(k);
        int nc = polmc_nchan(s.ndet);
        double *x = malloc((size_t)nc * sizeof *x);
        for (uint64_t h = 0; h < 500; h++) {
            polmc_reference_history(&s, 40 + (uint64_t)k, h, x);
            for (int d = 0; d < s.ndet; d++) {
                double I = x[polmc_chan_det(d, POLMC_D_TOT_POL)], Q = x[polmc_chan_det(d, POLMC_D_Q)];
                double U = x[polmc_chan_det(d, POLMC_D_U)], V = x[polmc_chan_det(d, POLMC_D_V)];
                double p = sqrt(Q * Q + U * U + V * V);
                if (p > I * (1 + 1e-12)) nbad_hist++;
                if (I > 0) worst_hist = fmax(worst_hist, p / I);
            }
        }
        free(x);
        polmc_results r;
        run_ref(&s, 3000, 50 + (uint64_t)k, &r, NULL);
        for (int d = 0; d < s.ndet; d++) {
            const polmc_det_result *o = &r.det[d];
            if (isnan(o->dop.mean)) continue;
            CHECK(o->dop.mean <= 1 + 1e-12 && !(o->dop.mean > 1 + 4 * o->dop.se),
                  "random scene %d, %s: DoP %.6f ± %.6f > 1", k, s.det[d].name, o->dop.mean, o->dop.se);
            worst_run = fmax(worst_run, o->dop.mean);
            npol += o->dop.mean > 4 * o->dop.se;
        }
        polmc_results_free(&r);
        polmc_scene_free(&s);
    }
    CHECK(nbad_hist == 0, "%d histories with |(Q, U, V)| > I", nbad_hist);
    CHECK(npol >= 5, "only %d random detectors polarized by more than 4 SE: the test is weak", npol);
    printf("DoP <= 1: 6 random scenes x 5 detectors; the largest per-history |(Q,U,V)|/I %.4f, the "
           "largest run DoP %.4f; %d detectors polarized by > 4 SE\n", worst_hist, worst_run, npol);
}

/* ---- 5 ---------------------------------------------------------------------- */

static void frame_rotation(void)
{
    polmc_scene s0 = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    const double up[3] = { 0, 0, 1 }, t1[3] = { 0.5, -0.3, 0.8 }, t2[3] = { -0.7, 0.2, -0.4 },
                 w[3] = { 1, 0.3, -0.2 }, r1[3] = { 0.1, 0.9, 0.3 };
    polmc_detector d[5] = { detector("floor", 0.2, 0.5, 0, up, NULL),
                            detector("tilt1", 0.23, 0.71, 0.37, t1, r1),
                            detector("tilt2", 0.81, 0.17, 0.64, t2, NULL),
                            detector("wall", 0, 0.42, 0.55, w, NULL),
                            detector("corner", 0.1, 0.1, 0, up, NULL) };
    set_dets(&s0, d, 5);
    s0.image_order = 2;
    s0.image_series = POLMC_SERIES_STOCHASTIC;
    polmc_scene_resolve_tail_ratio(&s0);
    polmc_scene s90 = s0, s45 = s0;
    s90.det = malloc(5 * sizeof *d);
    s45.det = malloc(5 * sizeof *d);
    memcpy(s90.det, s0.det, 5 * sizeof *d);
    memcpy(s45.det, s0.det, 5 * sizeof *d);
    for (int i = 0; i < 5; i++) {
        turn(&s90.det[i], PI / 2);
        turn(&s45.det[i], PI / 4);
    }
    int nc = polmc_nchan(5);
    double *x0 = malloc((size_t)nc * sizeof *x0), *x90 = malloc((size_t)nc * sizeof *x0),
           *x45 = malloc((size_t)nc * sizeof *x0);
    double e90 = 0, e45 = 0, qsum = 0;
    int same_i = 1;
    for (uint64_t h = 0; h < 1500; h++) {
        polmc_reference_history(&s0, 60, h, x0);
        polmc_reference_history(&s90, 60, h, x90);
        polmc_reference_history(&s45, 60, h, x45);
        for (int dd = 0; dd < 5; dd++) {
            int cq = polmc_chan_det(dd, POLMC_D_Q), cu = polmc_chan_det(dd, POLMC_D_U);
            int cv = polmc_chan_det(dd, POLMC_D_V), ci = polmc_chan_det(dd, POLMC_D_TOT_POL);
            double sc = fabs(x0[cq]) + fabs(x0[cu]);
            if (sc == 0) continue;
            qsum += sc;
            same_i &= x90[ci] == x0[ci] && x45[ci] == x0[ci];
            e90 = fmax(e90, fmax(fabs(x90[cq] + x0[cq]), fabs(x90[cu] + x0[cu])) / sc);
            e90 = fmax(e90, fabs(x90[cv] - x0[cv]) / sc);
            e45 = fmax(e45, fmax(fabs(x45[cq] + x0[cu]), fabs(x45[cu] - x0[cq])) / sc);
        }
    }
    CHECK(same_i, "turning the reference changed I");
    CHECK(qsum > 0, "no polarized history");
    CHECK(e90 <= 1e-12, "reference turned by 90°: Q, U not flipped (worst %.2e of |Q| + |U|)", e90);
    CHECK(e45 <= 1e-12, "reference turned by 45°: (Q, U) -> (-U, Q) off by %.2e of |Q| + |U|", e45);
    polmc_results r0, r90, r45;
    run_ref(&s0, 1500, 61, &r0, NULL);
    run_ref(&s90, 1500, 61, &r90, NULL);
    run_ref(&s45, 1500, 61, &r45, NULL);
    double edop = 0, eaop = 0;
    for (int dd = 0; dd < 5; dd++) {
        edop = fmax(edop, fabs(r90.det[dd].dop.mean - r0.det[dd].dop.mean) / r0.det[dd].dop.mean);
        double da = r45.det[dd].aop_deg.mean - r0.det[dd].aop_deg.mean - 45;
        da -= 180 * floor((da + 90) / 180);
        eaop = fmax(eaop, fabs(da));
    }
    CHECK(edop <= 1e-12, "90°: DoP changed by %.2e relative", edop);
    CHECK(eaop <= 1e-9, "45°: AoP not shifted by 45° (off by %.2e deg)", eaop);
    printf("frame: reference turned by 90°: Q, U flipped to %.1e of |Q| + |U|, DoP kept to %.1e; "
           "by 45°: (Q, U) -> (-U, Q) to %.1e, AoP + 45° to %.1e deg\n", e90, edop, e45, eaop);
    free(x0), free(x90), free(x45);
    polmc_results_free(&r0), polmc_results_free(&r90), polmc_results_free(&r45);
    polmc_scene_free(&s90), polmc_scene_free(&s45), polmc_scene_free(&s0);
}

/* ---- 6 ---------------------------------------------------------------------- */

static void default_reference(void)
{
    struct { double n[3], r[3]; } c[] = {
        { { 0, 0, 1 }, { 1, 0, 0 } },  { { 0, 0, -1 }, { 1, 0, 0 } }, { { 1, 0, 0 }, { 0, 1, 0 } },
        { { -1, 0, 0 }, { 0, 1, 0 } }, { { 0, 1, 0 }, { 1, 0, 0 } },  { { 0, -1, 0 }, { 1, 0, 0 } },
    };
    for (size_t i = 0; i < sizeof c / sizeof *c; i++) {
        polmc_detector d = detector("d", 0, 0, 0, c[i].n, NULL);
        double r[3];
        polmc_detector_reference(&d, r);
        CHECK(r[0] == c[i].r[0] && r[1] == c[i].r[1] && r[2] == c[i].r[2],
              "default reference for n = (%g, %g, %g): (%g, %g, %g)", c[i].n[0], c[i].n[1], c[i].n[2],
              r[0], r[1], r[2]);
    }
    double worst = 0;
    for (int i = 0; i < 200; i++) {
        double n[3] = { urand() - 0.5, urand() - 0.5, urand() - 0.5 }, r[3], e[3], v[3];
        polmc_detector d = detector("d", 0, 0, 0, n, NULL);
        polmc_detector_reference(&d, r);
        worst = fmax(worst, fmax(fabs(dot3(r, d.normal)), fabs(dot3(r, r) - 1)));
        /* the frame axis is unit, ⊥ v, and r for light arriving along −n */
        for (int k = 0; k < 3; k++) v[k] = urand() - 0.5;
        unit3(v);
        if (dot3(v, d.normal) > -0.01) continue;
        polmc_detector_frame_axis(&d, v, e);
        worst = fmax(worst, fmax(fabs(dot3(e, v)), fabs(dot3(e, e) - 1)));
        double mn[3] = { -d.normal[0], -d.normal[1], -d.normal[2] };
        polmc_detector_frame_axis(&d, mn, e);
        for (int k = 0; k < 3; k++) worst = fmax(worst, fabs(e[k] - r[k]));
    }
    CHECK(worst <= 1e-14, "default reference / frame axis not unit and perpendicular (%.1e)", worst);
    printf("default reference: +x projected (+y for normals within 45° of x); unit and ⊥ to %.1e\n", worst);
}

int main(void)
{
    unpolarized();
    brewster();
    delta_zero();
    dop_at_most_one();
    frame_rotation();
    default_reference();
    return check_finish("test_stokes");
}
