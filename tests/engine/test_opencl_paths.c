/* The OpenCL engine's two scoring paths (kernels/polmc_history.cl):
 * records (polmc_trace writes the scoring events, polmc_score scores them
 * per detector chunk, polmc_histories takes the histories whose records did
 * not fit) and fused (polmc_histories traces and scores in one pass).  They
 * call the same score_event() on the same events in the same order, so the
 * tallies must be bitwise identical: whatever the path, the record capacity
 * (1 record: every history but the shortest takes the fused fallback), and
 * with the zero image chains (chains through a face with a = 0) left out or
 * computed, and with the exact sums reduced per work group in local memory
 * (the GPU default) or flushed per work-item.  Then the records path against
 * the reference, history by history (every channel to 1e-4 relative, as
 * test_opencl_history), at 1, 9, 1024
 * and 4096 detectors.  And, for scenes without specular faces, the walk with
 * histories as vector lanes (polmc_lanes) against the scalar walk and the
 * records, float and double.  Deterministic: no chance failures.  Exit 77 (skip)
 * without an OpenCL device. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "compare.h"
#include "engines/opencl/engine_opencl.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"

/* Runs n histories of an engine with the options o. */
static int run_with(const polmc_scene *s, const polmc_cl_options *o, uint64_t n, polmc_tally *t)
{
    char err[1024];
    polmc_cl *e = polmc_cl_create(s, o, err, sizeof err);
    CHECK(e != NULL, "%s", err);
    if (!e) return -1;
    int rc = polmc_cl_run(e, 17, 0, n, t, err, sizeof err);
    CHECK(rc == 0, "%s", err);
    polmc_cl_free(e);
    return rc;
}

/* n floor detectors on a grid, plus one on a wall and one tilted in the air */
static polmc_scene grid_scene(int n, double a, int K)
{
    polmc_scene s = fixture_paper_room(0.5, a, 1.5, POLMC_FRESNEL, 0);
    double(*pos)[3] = calloc((size_t)n, sizeof *pos), (*nrm)[3] = calloc((size_t)n, sizeof *nrm);
    int side = (int)ceil(sqrt((double)n));
    for (int i = 0; i < n; i++) {
        pos[i][0] = (i % side + 0.5) / side, pos[i][1] = (i / side + 0.5) / side, pos[i][2] = 0;
        nrm[i][2] = 1;
    }
    if (n >= 3) {
        pos[n - 1][0] = 0, pos[n - 1][1] = 0.3, pos[n - 1][2] = 0.4, nrm[n - 1][0] = 1, nrm[n - 1][2] = 0;
        pos[n - 2][0] = 0.4, pos[n - 2][1] = 0.6, pos[n - 2][2] = 0.5;
        nrm[n - 2][0] = 0.6, nrm[n - 2][1] = 0, nrm[n - 2][2] = -0.8;
    }
    fixture_set_detectors(&s, n, (const double(*)[3])pos, (const double(*)[3])nrm);
    free(pos);
    free(nrm);
    s.image_order = K;
    return s;
}

/* The walk with histories as vector lanes (scenes without specular faces)
 * against the scalar walk, float and double, an odd history count. */
static void lanes_agree(const char *label, const polmc_scene *s, uint64_t n)
{
    for (int dbl = 0; dbl < 2; dbl++) {
        /* one chunk: the lanes walk against the records with the lanes trace;
         * more chunks: the lanes trace (some histories overflowing 3 records
         * into the scalar fused fallback) against the scalar trace */
        const polmc_cl_options vs[3] = {
            { .double_precision = dbl },
            { .double_precision = dbl, .no_lanes = 1 },
            { .double_precision = dbl, .path = POLMC_CL_PATH_RECORDS, .record_cap = s->ndet > 16 ? 3 : 32 },
        };
        polmc_tally t[3];
        for (int i = 0; i < 3; i++) {
            polmc_tally_init(&t[i], s->ndet);
            run_with(s, &vs[i], n, &t[i]);
        }
        CHECK(same_tally(&t[0], &t[1]), "%s (%s): lanes and scalar walk differ (E_pol det 0: %.17g vs %.17g)",
              label, dbl ? "double" : "float", t[0].sum[polmc_chan_det(0, POLMC_D_TOT_POL)],
              t[1].sum[polmc_chan_det(0, POLMC_D_TOT_POL)]);
        CHECK(same_tally(&t[0], &t[2]), "%s (%s): lanes and records differ", label, dbl ? "double" : "float");
        printf("%s (%s): %llu histories, %llu capped: lanes, scalar walk and records (with the lanes "
               "trace) compared bitwise\n",
               label, dbl ? "double" : "float", (unsigned long long)n, (unsigned long long)t[0].truncated);
        for (int i = 0; i < 3; i++) polmc_tally_free(&t[i]);
    }
}

static void paths_agree(const char *label, const polmc_scene *s, uint64_t n)
{
    const polmc_cl_options vs[] = {
        { 0 },
        { .path = POLMC_CL_PATH_FUSED },
        { .path = POLMC_CL_PATH_RECORDS },
        { .path = POLMC_CL_PATH_RECORDS, .record_cap = 1 },
        { .path = POLMC_CL_PATH_RECORDS, .record_cap = 3 },
        { .no_chain_skip = 1, .det_global = 1 },
        { .wg_reduce = POLMC_CL_ON, .path = POLMC_CL_PATH_RECORDS, .record_cap = 3 },
        { .wg_reduce = POLMC_CL_ON, .path = POLMC_CL_PATH_FUSED },
    };
    const char *names[] = { "default", "fused", "records", "records, capacity 1", "records, capacity 3",
                            "zero chains computed, detectors in global memory",
                            "records, capacity 3, work-group reduction", "fused, work-group reduction" };
    enum { NV = 8 };
    polmc_tally t[NV];
    for (int i = 0; i < NV; i++) {
        polmc_tally_init(&t[i], s->ndet);
        run_with(s, &vs[i], n, &t[i]);
    }
    for (int i = 1; i < NV; i++) {
        int eq = same_tally(&t[0], &t[i]);
        CHECK(eq, "%s: %s differs from the default run (E_pol det 0: %.17g vs %.17g)", label, names[i],
              t[0].sum[polmc_chan_det(0, POLMC_D_TOT_POL)], t[i].sum[polmc_chan_det(0, POLMC_D_TOT_POL)]);
    }
    double img = 0;
    for (int d = 0; d < s->ndet; d++) img += t[0].sum[polmc_chan_det(d, POLMC_D_IMG_POL)];
    printf("%s: %d detectors, %llu histories: default, fused, records, capacity 1 and 3, zero chains "
           "computed, work-group reduction: compared bitwise (image sum %.6g)\n",
           label, s->ndet, (unsigned long long)n, img);
    for (int i = 0; i < NV; i++) polmc_tally_free(&t[i]);
}

static double rel(double a, double b) { return rel_floor(a, b, 0); }

/* The floor of channel c of tally t for rel_floor(): Q, U, V are sums of
 * signed terms, near 0 on a mirror plane of the room (Q on a diagonal of
 * the floor), and are compared on the scale of the image chains that carry
 * them, |Σ x_img| (Σ x_img² for the squares), as in test_opencl_history. */
static double stokes_floor(const polmc_tally *t, int c, int sq)
{
    if (c >= t->ndet * POLMC_D_NCHAN) return 0;
    int d = c / POLMC_D_NCHAN, k = c % POLMC_D_NCHAN;
    if (k != POLMC_D_Q && k != POLMC_D_U && k != POLMC_D_V) return 0;
    int ci = polmc_chan_det(d, POLMC_D_IMG_POL);
    return sq ? t->sumsq[ci] : fabs(t->sum[ci]);
}

/* The records path against the reference on the same histories, every
 * channel to tol (float: 1e-4, double: 1e-9).  In float a single collision
 * mm from a detector moves its score by ~4·(position rounding)/r, so with
 * few histories per detector a grid detector near a wall can differ by 1e-4
 * through one history; grids are therefore checked channel by channel in
 * double (the same code) and in float on the sums over all detectors. */
static void against_reference(const char *label, const polmc_scene *s, uint64_t n, int dbl,
                              int aggregate)
{
    polmc_tally tr, tc;
    polmc_tally_init(&tr, s->ndet);
    polmc_tally_init(&tc, s->ndet);
    polmc_reference_run(s, 17, 0, n, &tr);
    polmc_cl_options o = { .double_precision = dbl, .path = POLMC_CL_PATH_RECORDS };
    run_with(s, &o, n, &tc);
    double tol = dbl ? 1e-9 : 1e-4, tolq = dbl ? 1e-7 : 1e-4;
    if (aggregate) {
        /* per kind of detector channel, summed over the detectors */
        for (int c = 0; c < POLMC_D_NCHAN; c++) {
            double a = 0, b = 0;
            for (int d = 0; d < s->ndet; d++)
                a += tr.sum[polmc_chan_det(d, c)], b += tc.sum[polmc_chan_det(d, c)];
            for (int d = 0; d < s->ndet; d++) {
                tr.sum[polmc_chan_det(d, c)] = d == 0 ? a : 0;
                tc.sum[polmc_chan_det(d, c)] = d == 0 ? b : 0;
                tr.sumsq[polmc_chan_det(d, c)] = tc.sumsq[polmc_chan_det(d, c)] = 0;
            }
        }
        for (int d = 0; d < s->ndet; d++) tr.cross[d] = tc.cross[d] = 0;
    }
    CHECK(tr.histories == tc.histories && tr.truncated == tc.truncated, "%s: histories/capped differ",
          label);
    double worst = 0, worstq = 0;
    int wc = -1;
    for (int c = 0; c < tr.nchan; c++) {
        double r = rel_floor(tr.sum[c], tc.sum[c], stokes_floor(&tr, c, 0));
        if (r > worst) worst = r, wc = c;
        worstq = fmax(worstq, rel_floor(tr.sumsq[c], tc.sumsq[c], stokes_floor(&tr, c, 1)));
    }
    for (int d = 0; d < s->ndet; d++) worstq = fmax(worstq, rel(tr.cross[d], tc.cross[d]));
    CHECK(worst <= tol && worstq <= tolq, "%s: max relative difference %.3e (channel %d), squares %.3e",
          label, worst, wc, worstq);
    printf("%s: %d detectors, %llu histories, records path vs reference (%s%s): max relative "
           "difference %.2e (squares %.2e)\n", label, s->ndet, (unsigned long long)n,
           dbl ? "double" : "float", aggregate ? ", detector sums" : ", every channel", worst, worstq);
    polmc_tally_free(&tr);
    polmc_tally_free(&tc);
}

int main(void)
{
    if (!polmc_cl_available()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd)\n");
        return 77;
    }
    /* three detector chunks, every face specular */
    polmc_scene s = grid_scene(40, 0.6, 2);
    paths_agree("paper room a = 0.6, K = 2", &s, 3000);
    /* only the floor glossy: every chain but the one floor reflection is
     * exactly 0 and left out; the near-wall remedy on */
    polmc_scene g = grid_scene(40, 0.6, 3);
    for (int f = 0; f < POLMC_NFACES; f++)
        if (f != POLMC_FLOOR) g.face[f].a = 0;
    g.near_wall_radius = 0.05;
    paths_agree("floor-only glossy, K = 3, near-wall 0.05", &g, 3000);
    g.image_series = POLMC_SERIES_STOCHASTIC;
    g.image_order = 1;
    paths_agree("floor-only glossy, K = 1 + stochastic tail", &g, 3000);
    s.image_series = POLMC_SERIES_STOCHASTIC;
    paths_agree("paper room a = 0.6, K = 2 + stochastic tail", &s, 2000);
    /* long histories (rho_d 0.9: ~60 events) overflow the default capacity */
    polmc_scene l = grid_scene(20, 0.3, 1);
    for (int f = 0; f < POLMC_NFACES; f++) l.face[f].rho_d = 0.9;
    paths_agree("rho_d 0.9, a = 0.3, K = 1", &l, 1000);

    /* no specular face: the walk with histories as vector lanes */
    polmc_scene z = fixture_paper_room(0.5, 0, 1.5, POLMC_FRESNEL, 0);
    lanes_agree("paper room a = 0", &z, 20011);
    z.max_events = 4;   /* some histories capped */
    z.face[POLMC_FLOOR].rho_d = 0.8;
    lanes_agree("paper room a = 0, floor rho_d 0.8, max_events 4", &z, 5003);
    polmc_scene_free(&z);
    polmc_scene zg = grid_scene(40, 0, 3);   /* three chunks: the trace pass with lanes */
    lanes_agree("40 detectors, a = 0", &zg, 6007);
    polmc_scene_free(&zg);

    const int counts[] = { 1, 9, 1024, 4096 };
    const uint64_t hist[] = { 20000, 5000, 100, 30 };
    for (int i = 0; i < 4; i++) {
        polmc_scene r = grid_scene(counts[i], 0.6, 1);
        char label[64];
        snprintf(label, sizeof label, "grid of %d, a = 0.6, K = 1", counts[i]);
        against_reference(label, &r, hist[i], 0, counts[i] > 9);
        if (counts[i] > 9) against_reference(label, &r, hist[i], 1, 0);
        polmc_scene_free(&r);
    }
    polmc_scene_free(&s);
    polmc_scene_free(&g);
    polmc_scene_free(&l);
    return check_finish("test_opencl_paths");
}
