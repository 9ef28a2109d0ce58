/* The harness of the stiff and extreme scenes: one scene,
 * both engines, the same assertions everywhere.
 *
 *   reference, stream A, histories [0, n_ref): every collision is watched by
 *     a hook (polmc_reference_history_hook) that counts a photon as escaped
 *     when its flight ends outside the box by more than 1e-9·L (before
 *     METHOD §4 step 2 puts it on the face), when it arrives at a face from
 *     outside (N·l ≥ 0), when it left the previous face outwards, when its
 *     flight is not along its direction, or when its direction is not a unit
 *     vector; it also checks that I ≥ 0, w ≥ 0, the Stokes vector is
 *     physical (I ≥ |(Q,U,V)|) and every number is finite.  Escapes must be 0.
 *   OpenCL, stream B, histories [0, n_cl): independent of A.  The kernel
 *     keeps its hits in the box by construction (its fly() clamps them), so
 *     for it "never escapes" is checked by its consequences: the absorbed
 *     flux equals Φ within 4 SE (an escaping photon would take its weight
 *     out unabsorbed), and history by history (below) its events and face
 *     tallies are those of the reference, whose hits the hook has checked.
 *   history by history: the reference and OpenCL on stream B, histories
 *     [0, n_hbh): every tally sum within hbh_tol (relative; a channel below
 *     1% of its detector's total, or of the largest face channel, is
 *     compared on that 1%: a component of 1e-8 of the total that the
 *     kernel's fixed point rounds away is no error, a missing 1% is), and
 *     the sums of squares of the detector totals within 10·hbh_tol.
 *   statistics: every estimate of both (E_pol, E_sca, Δ, the components,
 *     face averages, absorbed flux, events per history) finite with a finite
 *     SE, and OpenCL within 4 combined SE of the reference.
 * For a normal error a 4-SE comparison fails by chance with probability
 * 6.3e-5; each case prints how many it made.  Without an OpenCL device the
 * OpenCL parts are skipped and the test exits 77 if the reference part passed.
 */
#ifndef POLMC_TEST_STIFF_H
#define POLMC_TEST_STIFF_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "compare.h"
#include "engines/opencl/engine_opencl.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"
#include "polmc/tally.h"
#include "scale/runner.h"
#include "util/clock.h"

#define NSIGMA 4.0
static const double PI = 3.14159265358979323846;
static int n_comparisons;

/* ---- the escape watch --------------------------------------------------- */

typedef struct {
    const polmc_scene *s;
    int prev_face;            /* −1: the flight from the emission point */
    uint64_t hits, escapes, unphysical;
    double worst_outside;     /* largest distance of a raw flight end outside the box */
    double min_cos_hit;       /* smallest incidence cosine |N·l| at a hit */
    double min_component;     /* smallest non-zero |l_k| of a flight */
    uint64_t grazing_flights; /* flights with some 0 < |l_k| < 1e-6 */
    char first[256];          /* the first violation, for the message */
} watch;

static void watch_init(watch *w, const polmc_scene *s)
{
    memset(w, 0, sizeof *w);
    w->s = s;
    w->prev_face = -1;
    w->min_cos_hit = w->min_component = INFINITY;
}

static void watch_fail(watch *w, uint64_t *counter, const char *what, const polmc_hit *h)
{
    (*counter)++;
    if (!w->first[0])
        snprintf(w->first, sizeof w->first, "%s at event %ld, face %d, x (%.17g, %.17g, %.17g), "
                 "l (%.3g, %.3g, %.3g)", what, h->event, h->face, h->raw[0], h->raw[1], h->raw[2],
                 h->l[0], h->l[1], h->l[2]);
}

static void watch_hit(void *ctx, const polmc_hit *h)
{
    watch *w = ctx;
    const polmc_scene *s = w->s;
    double Lmax = fmax(s->size[0], fmax(s->size[1], s->size[2])), tol = 1e-9 * Lmax;
    w->hits++;
    int k = h->face / 2, side = h->face % 2;
    double Nk = side ? -1.0 : 1.0;
    /* the flight: ends inside the box, runs along l, forwards */
    double out = 0, dv[3], along = 0, n2 = 0;
    for (int a = 0; a < 3; a++) {
        out = fmax(out, fmax(-h->raw[a], h->raw[a] - s->size[a]));
        dv[a] = h->raw[a] - h->from[a];
        along += dv[a] * h->l[a];
        n2 += h->l[a] * h->l[a];
    }
    w->worst_outside = fmax(w->worst_outside, out);
    double perp = 0;
    for (int a = 0; a < 3; a++) perp = fmax(perp, fabs(dv[a] - along * h->l[a]));
    if (out > tol) watch_fail(w, &w->escapes, "flight ends outside the box", h);
    if (along < -tol || perp > tol) watch_fail(w, &w->escapes, "flight not along its direction", h);
    if (fabs(n2 - 1) > 1e-12) watch_fail(w, &w->escapes, "direction not a unit vector", h);
    /* the hit point on the face plane, inside the face */
    if (h->x[k] != (side ? s->size[k] : 0.0)) watch_fail(w, &w->escapes, "hit off its face plane", h);
    for (int a = 0; a < 3; a++)
        if (!(h->x[a] >= 0 && h->x[a] <= s->size[a])) watch_fail(w, &w->escapes, "hit outside the box", h);
    /* arriving from inside; having left the previous face inwards */
    double cin = Nk * h->l[k];
    if (!(cin < 0)) watch_fail(w, &w->escapes, "arrives at a face from outside", h);
    if (w->prev_face < 0) {
        if (!(h->l[2] < 0)) watch_fail(w, &w->escapes, "emitted upwards", h);
    } else {
        int pk = w->prev_face / 2;
        double pN = (w->prev_face % 2) ? -1.0 : 1.0;
        if (!(pN * h->l[pk] > 0)) watch_fail(w, &w->escapes, "left its face outwards", h);
    }
    w->prev_face = h->face;
    w->min_cos_hit = fmin(w->min_cos_hit, -cin);
    int graze = 0;
    for (int a = 0; a < 3; a++)
        if (h->l[a] != 0) {
            w->min_component = fmin(w->min_component, fabs(h->l[a]));
            graze |= fabs(h->l[a]) < 1e-6;
        }
    w->grazing_flights += (uint64_t)graze;
    /* the weights */
    double I = h->S[0], P = sqrt(h->S[1] * h->S[1] + h->S[2] * h->S[2] + h->S[3] * h->S[3]);
    int finite = isfinite(I) && isfinite(P) && isfinite(h->w);
    if (!finite || I < 0 || h->w < 0 || P > I * (1 + 1e-9) + 1e-300)
        watch_fail(w, &w->unphysical, "non-physical or non-finite weight", h);
}

/* ---- runs ---------------------------------------------------------------- */

typedef struct {
    uint64_t n_ref, n_cl, n_hbh;
    uint64_t seed_ref, seed_cl;
    double hbh_tol;
    int double_precision;
    /* detectors (bit d) whose estimate is heavy-tailed: a detector within
     * δ of a face that it sees at grazing gets most of that face's light from
     * collisions within a few δ of it, which a run of N histories meets only
     * ~N·δ² times, so two independent runs differ by far more than their
     * sample SEs say (the near-wall singularity, host/physics/near_wall.h).  They are
     * compared history by history only. */
    uint64_t heavy;
    /* history by history in double precision (the statistics stay float):
     * where float's rounding changes the roulette's decisions (ρ = 0.999:
     * weights 0.999^k over ~8000 collisions, relative drift ~1e-4), float
     * histories part from the reference's after some collisions */
    int hbh_double;
    /* detectors (bit d) whose Q, U, V are not compared history by history:
     * a chain through an edge of the box (two reflections at one point, in
     * an order the engines may break differently) has a polarization, not
     * an intensity, that depends on that order */
    uint64_t no_stokes_hbh;
} stiff_opts;

static stiff_opts stiff_defaults(void)
{
    stiff_opts o = { 4000, 100000, 2000, 101, 202, 1e-4, 0, 0, 0, 0 };
    return o;
}

typedef struct {
    polmc_results ref, cl;
    int have_cl;
    watch w;
    double t_ref, t_cl;
} stiff_out;

static int all_finite(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

/* Reference histories [0, n) of seed into t, every one watched. */
static void reference_watched(const polmc_scene *s, uint64_t seed, uint64_t n, polmc_tally *t, watch *w,
                              const char *label)
{
    int nchan = polmc_nchan(s->ndet);
    double *x = malloc((size_t)nchan * sizeof *x);
    uint64_t nonfinite = 0;
    for (uint64_t h = 0; h < n; h++) {
        w->prev_face = -1;
        t->truncated += (uint64_t)polmc_reference_history_hook(s, seed, h, x, watch_hit, w);
        nonfinite += !all_finite(x, nchan);
        polmc_tally_add_history(t, x, s->source.flux);
    }
    CHECK(nonfinite == 0, "%s: %llu reference histories with non-finite scores", label,
          (unsigned long long)nonfinite);
    free(x);
}

static int est_ok(polmc_estimate e) { return isfinite(e.mean) && isfinite(e.se) && e.se >= 0; }

/* Every estimate of r finite with a finite SE. */
static void check_results_finite(const char *label, const char *engine, const polmc_scene *s,
                                 const polmc_results *r)
{
    int bad = 0;
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *o = &r->det[d];
        polmc_estimate e[] = { o->E_pol, o->E_sca, o->direct, o->images_pol, o->images_sca,
                               o->diffuse_pol, o->diffuse_sca, o->imgK_pol, o->imgK_sca };
        for (size_t i = 0; i < sizeof e / sizeof e[0]; i++) bad += !est_ok(e[i]);
        /* Δ is undefined only where E_sca = 0 (a detector no light reaches) */
        if (o->E_sca.mean != 0) bad += !est_ok(o->rel_diff);
    }
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_face_result *o = &r->face[f];
        bad += !est_ok(o->E_avg_pol) + !est_ok(o->E_avg_sca) + !est_ok(o->absorbed_pol) +
               !est_ok(o->absorbed_sca);
    }
    bad += !est_ok(r->events_per_history) + !est_ok(r->absorbed_total) + !est_ok(r->absorbed_total_sca);
    CHECK(bad == 0, "%s: %s: %d estimates are NaN/Inf or have no finite SE", label, engine, bad);
    CHECK(r->truncated_histories == 0, "%s: %s: %llu histories capped", label, engine,
          (unsigned long long)r->truncated_histories);
}

/* |a − b| ≤ 4·sqrt(se_a² + se_b²) (+ slack·scale for rounding where both SEs vanish). */
static double pull_of(polmc_estimate a, polmc_estimate b, double slack)
{
    double se = sqrt(a.se * a.se + b.se * b.se), diff = fabs(a.mean - b.mean);
    double extra = slack * fmax(fabs(a.mean), fabs(b.mean));
    if (diff <= extra) return 0;
    return se > 0 ? (diff - extra) / se : INFINITY;
}

static double within(const char *what, polmc_estimate a, polmc_estimate b, double slack)
{
    double z = pull_of(a, b, slack);
    n_comparisons++;
    CHECK(z <= NSIGMA, "%s: %.9g ± %.2g vs %.9g ± %.2g (%.1f SE)", what, a.mean, a.se, b.mean, b.se, z);
    return z;
}

/* An estimate against an exact value: within 4 SE, plus reltol·|exact| for
 * what the exact formula leaves out (stated where it is used) and rounding. */
static void within_exact(const char *what, polmc_estimate e, double exact, double reltol)
{
    polmc_estimate x = { exact, 0 };
    n_comparisons++;
    double z = pull_of(e, x, reltol);
    CHECK(z <= NSIGMA, "%s: %.10g ± %.2g, exact %.10g (%.1f SE beyond %.0e relative)", what, e.mean,
          e.se, exact, z, reltol);
}

/* An SE of 0 where the other run's is resolvable (above 1e-7 of the mean:
 * below that sqrt(<x²> − <x>²) is rounding) is wrong.  (The SEs themselves
 * are not compared: where light arrives through rare events — a far end of a
 * long room, a detector next to a wall — two runs' sample SEs differ by
 * orders of magnitude; the squares are compared history by history.) */
static void check_se(const char *label, const char *what, polmc_estimate a, uint64_t n_a,
                     polmc_estimate b, uint64_t n_b)
{
    if (!(b.se > 1e-7 * fabs(b.mean))) return;
    double ra = a.se * sqrt((double)n_a), rb = b.se * sqrt((double)n_b);
    CHECK(ra > 0, "%s: %s: SE·sqrt(N) %.3g (opencl) vs %.3g (reference)", label, what,
                ra, rb);
}

/* OpenCL against the reference on independent streams; returns the worst pull. */
static double compare_stats(const char *label, const polmc_scene *s, const polmc_results *ref,
                            const polmc_results *cl, uint64_t heavy)
{
    char w[200];
    double worst = 0;
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *a = &cl->det[d], *b = &ref->det[d];
        if (d < 64 && (heavy >> d & 1)) {
            CHECK(!(b->E_pol.se > 1e-7 * fabs(b->E_pol.mean)) || a->E_pol.se > 0,
                  "%s: %s: opencl SE %g where the reference's is %g", label, s->det[d].name,
                  a->E_pol.se, b->E_pol.se);
            printf("%s: %s (heavy-tailed): opencl %.6g ± %.2g, reference %.6g ± %.2g (history by history only)\n",
                   label, s->det[d].name, a->E_pol.mean, a->E_pol.se, b->E_pol.mean, b->E_pol.se);
            continue;
        }
        snprintf(w, sizeof w, "%s: %s E_pol", label, s->det[d].name);
        worst = fmax(worst, within(w, a->E_pol, b->E_pol, 1e-5));
        check_se(label, s->det[d].name, a->E_pol, cl->photons, b->E_pol, ref->photons);
        snprintf(w, sizeof w, "%s: %s E_sca", label, s->det[d].name);
        worst = fmax(worst, within(w, a->E_sca, b->E_sca, 1e-5));
        if (b->E_sca.mean != 0) {
            snprintf(w, sizeof w, "%s: %s delta", label, s->det[d].name);
            /* Δ is a ratio near 0: its rounding slack is absolute, 1e-6 */
            polmc_estimate da = a->rel_diff, db = b->rel_diff;
            da.mean += 1, db.mean += 1;
            worst = fmax(worst, within(w, da, db, 1e-6));
        }
        snprintf(w, sizeof w, "%s: %s direct", label, s->det[d].name);
        worst = fmax(worst, within(w, a->direct, b->direct, 1e-5));
    }
    for (int f = 0; f < POLMC_NFACES; f++) {
        snprintf(w, sizeof w, "%s: %s E_avg", label, polmc_face_names[f]);
        worst = fmax(worst, within(w, cl->face[f].E_avg_pol, ref->face[f].E_avg_pol, 1e-5));
        snprintf(w, sizeof w, "%s: %s absorbed", label, polmc_face_names[f]);
        worst = fmax(worst, within(w, cl->face[f].absorbed_pol, ref->face[f].absorbed_pol, 1e-5));
    }
    snprintf(w, sizeof w, "%s: events per history", label);
    worst = fmax(worst, within(w, cl->events_per_history, ref->events_per_history, 1e-5));
    return worst;
}

/* History by history: every sum of the two tallies within tol (but the Q,
 * U, V of the detectors in the mask no_stokes). */
static double compare_hbh_mask(const char *label, const polmc_scene *s, const polmc_tally *r,
                               const polmc_tally *c, double tol, uint64_t no_stokes)
{
    double worst = 0;
    int worst_ch = -1;
    CHECK(r->histories == c->histories && r->truncated == c->truncated, "%s: histories %llu/%llu capped %llu/%llu",
          label, (unsigned long long)r->histories, (unsigned long long)c->histories,
          (unsigned long long)r->truncated, (unsigned long long)c->truncated);
    for (int d = 0; d < s->ndet; d++) {
        double scale = fmax(fabs(r->sum[polmc_chan_det(d, POLMC_D_TOT_POL)]),
                            fabs(r->sum[polmc_chan_det(d, POLMC_D_TOT_SCA)]));
        /* Q, U, V on the scale of the image chains that carry them (they
         * cross 0; a float rounding of a frame's angle moves Q by that much
         * times I), as in test_opencl_history */
        double iscale = fabs(r->sum[polmc_chan_det(d, POLMC_D_IMG_POL)]);
        for (int ch = 0; ch < POLMC_D_NCHAN; ch++) {
            int i = polmc_chan_det(d, ch);
            int stokes = ch == POLMC_D_Q || ch == POLMC_D_U || ch == POLMC_D_V;
            if (stokes && d < 64 && (no_stokes >> d & 1)) continue;
            double e = rel_floor(r->sum[i], c->sum[i], stokes ? iscale : 1e-2 * scale);
            if (e > worst) worst = e, worst_ch = i;
        }
    }
    for (int d = 0; d < s->ndet; d++)
        for (int ch = POLMC_D_TOT_POL; ch <= POLMC_D_TOT_SCA; ch++) {
            int i = polmc_chan_det(d, ch);
            double e = rel_floor(r->sumsq[i], c->sumsq[i], 0);
            CHECK(e <= 10 * tol,
                  "%s: history by history, %s: sum of squares of channel %d differs by "
                  "%.3e (bound %.0e): %.12g vs %.12g", label, s->det[d].name, ch, e, 10 * tol,
                  r->sumsq[i], c->sumsq[i]);
        }
    double fscale = 0;
    for (int f = 0; f < POLMC_NFACES; f++)
        for (int ch = 0; ch < POLMC_F_NCHAN; ch++)
            fscale = fmax(fscale, fabs(r->sum[polmc_chan_face(s->ndet, f, ch)]));
    for (int f = 0; f < POLMC_NFACES; f++)
        for (int ch = 0; ch < POLMC_F_NCHAN; ch++) {
            int i = polmc_chan_face(s->ndet, f, ch);
            double e = rel_floor(r->sum[i], c->sum[i], 1e-2 * fscale);
            if (e > worst) worst = e, worst_ch = i;
        }
    for (int ch = 0; ch < POLMC_G_NCHAN; ch++) {
        int i = polmc_chan_global(s->ndet, ch);
        double e = rel_floor(r->sum[i], c->sum[i], 0);
        if (e > worst) worst = e, worst_ch = i;
    }
    static const char *dn[POLMC_D_NCHAN] = { "direct", "img_pol", "img_sca", "dif_pol", "dif_sca",
                                             "imgK_pol", "imgK_sca", "tot_pol", "tot_sca",
                                             "S_Q", "S_U", "S_V" };
    char where[128] = "-";
    if (worst_ch >= 0 && worst_ch < s->ndet * POLMC_D_NCHAN)
        snprintf(where, sizeof where, "%s %s", s->det[worst_ch / POLMC_D_NCHAN].name,
                 dn[worst_ch % POLMC_D_NCHAN]);
    else if (worst_ch >= 0)
        snprintf(where, sizeof where, "face/global channel %d", worst_ch - s->ndet * POLMC_D_NCHAN);
    CHECK(worst <= tol, "%s: history by history, %s differs by %.3e (bound %.0e): %.12g vs %.12g",
          label, where, worst, tol, worst_ch >= 0 ? r->sum[worst_ch] : 0,
          worst_ch >= 0 ? c->sum[worst_ch] : 0);
    printf("%s: history by history, the largest difference %.2e is in %s\n", label, worst, where);
    return worst;
}

static double compare_hbh(const char *label, const polmc_scene *s, const polmc_tally *r,
                          const polmc_tally *c, double tol)
{
    return compare_hbh_mask(label, s, r, c, tol, 0);
}

static int have_device(void)
{
    static int known = -1;
    if (known < 0) known = polmc_cl_available();
    return known;
}

/* Runs both engines on s and makes the common assertions; out->ref (and
 * out->cl when a device exists) stay for case-specific checks. */
static void stiff_run(const char *label, const polmc_scene *s, const stiff_opts *o, stiff_out *out)
{
    memset(out, 0, sizeof *out);
    char err[1024], what[200];
    int f0 = check_failed, n0 = n_comparisons;
    watch_init(&out->w, s);

    polmc_tally tr;
    polmc_tally_init(&tr, s->ndet);
    double t0 = polmc_now();
    reference_watched(s, o->seed_ref, o->n_ref, &tr, &out->w, label);
    out->t_ref = polmc_now() - t0;
    polmc_results_from_tally(s, &tr, &out->ref);
    check_results_finite(label, "reference", s, &out->ref);
    CHECK(out->w.escapes == 0, "%s: %llu escapes in %llu hits; first: %s", label,
          (unsigned long long)out->w.escapes, (unsigned long long)out->w.hits, out->w.first);
    CHECK(out->w.unphysical == 0, "%s: %llu unphysical weights; first: %s", label,
          (unsigned long long)out->w.unphysical, out->w.first);
    snprintf(what, sizeof what, "%s: reference absorbed = flux", label);
    within_exact(what, out->ref.absorbed_total, s->source.flux, 1e-12);
    snprintf(what, sizeof what, "%s: reference absorbed (scalar) = flux", label);
    within_exact(what, out->ref.absorbed_total_sca, s->source.flux, 1e-12);

    double worst_stats = 0, worst_hbh = 0, t_hbh = 0;
    if (have_device()) {
        polmc_cl_options co;
        memset(&co, 0, sizeof co);
        co.double_precision = o->double_precision;
        polmc_cl *cl = polmc_cl_create(s, &co, err, sizeof err);
        CHECK(cl != NULL, "%s: OpenCL engine: %s", label, err);
        if (cl) {
            polmc_tally tc;
            polmc_tally_init(&tc, s->ndet);
            t0 = polmc_now();
            int rc = polmc_cl_run(cl, o->seed_cl, 0, o->n_cl, &tc, err, sizeof err);
            out->t_cl = polmc_now() - t0;
            CHECK(rc == 0, "%s: OpenCL run: %s", label, err);
            CHECK(all_finite(tc.sum, tc.nchan) && all_finite(tc.sumsq, tc.nchan),
                  "%s: OpenCL tallies not finite", label);
            polmc_results_from_tally(s, &tc, &out->cl);
            out->have_cl = 1;
            check_results_finite(label, "opencl", s, &out->cl);
            snprintf(what, sizeof what, "%s: opencl absorbed = flux", label);
            within_exact(what, out->cl.absorbed_total, s->source.flux, 1e-5);
            snprintf(what, sizeof what, "%s: opencl absorbed (scalar) = flux", label);
            within_exact(what, out->cl.absorbed_total_sca, s->source.flux, 1e-5);
            worst_stats = compare_stats(label, s, &out->ref, &out->cl, o->heavy);
            if (o->n_hbh > 0) {
                polmc_tally hr, hc;
                polmc_tally_init(&hr, s->ndet);
                polmc_tally_init(&hc, s->ndet);
                t0 = polmc_now();
                watch w2;
                watch_init(&w2, s);
                reference_watched(s, o->seed_cl, o->n_hbh, &hr, &w2, label);
                CHECK(w2.escapes == 0 && w2.unphysical == 0, "%s: stream B: %llu escapes, %llu unphysical: %s",
                      label, (unsigned long long)w2.escapes, (unsigned long long)w2.unphysical, w2.first);
                polmc_cl *hcl = cl;
                if (o->hbh_double && !o->double_precision) {
                    co.double_precision = 1;
                    hcl = polmc_cl_create(s, &co, err, sizeof err);
                    CHECK(hcl != NULL, "%s: OpenCL engine (double): %s", label, err);
                }
                rc = hcl ? polmc_cl_run(hcl, o->seed_cl, 0, o->n_hbh, &hc, err, sizeof err) : -1;
                CHECK(rc == 0, "%s: OpenCL run: %s", label, err);
                if (hcl && hcl != cl) polmc_cl_free(hcl);
                t_hbh = polmc_now() - t0;
                worst_hbh = compare_hbh_mask(label, s, &hr, &hc, o->hbh_tol, o->no_stokes_hbh);
                polmc_tally_free(&hr);
                polmc_tally_free(&hc);
            }
            polmc_tally_free(&tc);
            polmc_cl_free(cl);
        }
    }
    polmc_tally_free(&tr);
    printf("%s: reference %llu hist %.1f s (%llu hits, escapes %llu, furthest outside %.1e, "
           "smallest incidence cos %.1e, smallest |l_k| %.1e, flights with |l_k| < 1e-6: %llu)\n",
           label, (unsigned long long)o->n_ref, out->t_ref, (unsigned long long)out->w.hits,
           (unsigned long long)out->w.escapes, out->w.worst_outside, out->w.min_cos_hit,
           out->w.min_component, (unsigned long long)out->w.grazing_flights);
    if (out->have_cl)
        printf("%s: opencl %llu hist %.1f s, worst pull vs reference %.2f SE; history by history "
               "(%llu%s) worst %.1e (bound %.0e), %.1f s\n",
               label, (unsigned long long)o->n_cl, out->t_cl, worst_stats,
               (unsigned long long)o->n_hbh, o->hbh_double || o->double_precision ? ", double" : "",
               worst_hbh, o->hbh_tol, t_hbh);
    else
        printf("%s: no OpenCL device: OpenCL part skipped\n", label);
    printf("%s: %d comparisons at 4 SE, %d failed checks\n", label, n_comparisons - n0, check_failed - f0);
}

static void stiff_free(stiff_out *out)
{
    polmc_results_free(&out->ref);
    if (out->have_cl) polmc_results_free(&out->cl);
}

/* Both engines' estimates of one quantity against an exact value. */
#define EXACT_BOTH(out, label, field, exact, reltol_ref, reltol_cl)                         \
    do {                                                                                     \
        char w_[512];                                                                        \
        snprintf(w_, sizeof w_, "%s: reference %s", label, #field);                          \
        within_exact(w_, (out)->ref.field, exact, reltol_ref);                               \
        if ((out)->have_cl) {                                                                \
            snprintf(w_, sizeof w_, "%s: opencl %s", label, #field);                         \
            within_exact(w_, (out)->cl.field, exact, reltol_cl);                             \
        }                                                                                    \
    } while (0)

/* METHOD §10: direct illuminance of the disk at a point of a parallel plane. */
static double direct_disk(double flux, double R, double h, double s)
{
    double h2 = h * h, s2 = s * s, R2 = R * R;
    return flux / (PI * R2) * 0.5 *
           (1 - (h2 + s2 - R2) / sqrt((h2 + s2 + R2) * (h2 + s2 + R2) - 4 * R2 * s2));
}

static int stiff_finish(const char *name)
{
    int rc = check_finish(name);
    if (rc == 0 && !have_device()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd); "
               "the reference part passed\n");
        return 77;
    }
    return rc;
}

#endif
