/* The human table of a run's results; see report.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "stats/batch.h"
#include "stats/checks.h"
#include "stats/grid.h"
#include "physics/image_tail.h"
#include "output/report.h"
#include "output/report_internal.h"

double polmc_figure_of_merit(const polmc_det_result *d, double seconds)
{
    if (d->E_pol.mean == 0 || d->E_pol.se == 0 || seconds <= 0) return 0;
    double rse = d->E_pol.se / fabs(d->E_pol.mean);
    return 1.0 / (rse * rse * seconds);
}

/* Columns of a UTF-8 string (one per code point: ± and the like are one). */
static int display_width(const char *t)
{
    int w = 0;
    for (; *t; t++) w += ((unsigned char)*t & 0xC0) != 0x80;
    return w;
}

/* "mean ± se" with the SE to two significant digits and the mean to the
 * same decimal place, so that no error is printed as 0.00000: in fixed
 * point where that fits a column of 21, else the shorter of it and the
 * form with one power of ten for both, "(2.962 ± 0.027)e-08", so that a
 * cell does not grow with the magnitude (a room in millimetres, a flux of
 * 10⁻⁷ lm).  An SE of 0 (an exact value) shows the mean to 6 digits. */
static void fmt_est(char *b, size_t n, double mean, double se, double scale)
{
    mean *= scale, se *= scale;
    if (!(se > 0) || !isfinite(se) || !isfinite(mean)) {
        snprintf(b, n, se == 0 ? "%.6g ± 0" : "%.6g ± n/a", mean);
        return;
    }
    int es = (int)floor(log10(se));   /* the SE's first digit is at 10^es */
    int em = mean != 0 ? (int)floor(log10(fabs(mean))) : es;
    char fx[96], ex[96];
    int dec = es < 1 ? 1 - es : 0;
    snprintf(fx, sizeof fx, "%.*f ± %.*f", dec > 20 ? 20 : dec, mean, dec > 20 ? 20 : dec, se);
    int e = em > es ? em : es, de = e - es + 1;
    double k = pow(10.0, -e);
    snprintf(ex, sizeof ex, "(%.*f ± %.*f)e%+03d", de > 15 ? 15 : de, mean * k, de > 15 ? 15 : de, se * k, e);
    int wf = display_width(fx), we = display_width(ex);
    snprintf(b, n, "%s", wf <= 21 || wf <= we ? fx : ex);
}

/* The table's summary of the image series: what was summed, what was
 * sampled, and what a truncation costs E and Δ. */
static void report_series(FILE *out, const polmc_scene *s, const polmc_results *r)
{
    int K = s->image_order;
    if (!polmc_scene_has_specular(s) && !polmc_scene_polarized_sources(s)) return;
    if (s->image_series == POLMC_SERIES_STOCHASTIC) {
        fprintf(out, "image chains: orders 1..%d exact, orders > %d sampled (tail ratio q = %.4g), "
                     "unbiased series;\n  share of the sampled tail in E: %.2e ± %.1e\n",
                K, K, polmc_scene_tail_ratio(s), r->image_truncation_share,
                r->image_truncation_share_se);
        return;
    }
    if (K == 0) {
        fprintf(out, "image chains: none (estimator.image_order 0, deterministic series)\n"
                     "  WARNING: every specular path to a detector is missing\n");
        return;
    }
    fprintf(out, "image chains to order %d (deterministic series, truncated); share of order %d "
                 "in E: %.2e ± %.1e%s\n",
            K, K, r->image_truncation_share, r->image_truncation_share_se,
            r->image_truncation_share > POLMC_E_TRUNCATION_WARN
                ? "\n  WARNING: raise estimator.image_order" : "");
    if (r->ndet > 0) {
        int w = r->delta_truncation_worst;
        fprintf(out, "order %d's part of delta: up to %.3g SE(delta) (%s: %.3e against SE %.1e)%s\n",
                K, r->delta_truncation_over_se, s->det[w].name, r->det[w].delta_truncation,
                r->det[w].rel_diff.se,
                r->delta_truncation_over_se > POLMC_DELTA_TRUNCATION_WARN
                    ? "\n  WARNING: delta is truncated: raise estimator.image_order or set "
                      "estimator.image_series=\"stochastic\""
                    : "");
    }
}
static const char *stop_reason_text(const char *reason)
{
    if (!strcmp(reason, "histories")) return "histories (the requested count was reached)";
    if (!strcmp(reason, "target_rse")) return "target_rse (every detector reached --target-rse)";
    if (!strcmp(reason, "target_delta_se"))
        return "target_delta_se (every detector reached --target-delta-se, and --target-rse "
               "if given)";
    if (!strcmp(reason, "time_limit")) return "time_limit (--time-limit reached)";
    if (!strcmp(reason, "interrupted")) return "interrupted (a signal; results are partial)";
    return reason;
}

/* Columns on a terminal: UTF-8 continuation bytes take none ("±" is one). */

/* t left-aligned in width columns, then at least one space: a cell never
 * touches the next. */
static void cell(FILE *out, const char *t, int width)
{
    fputs(t, out);
    int w = display_width(t);
    do fputc(' ', out);
    while (++w < width + 1);
}

#define COL 21   /* "mean ± se": the least width of such a column */

/* A block of the table: rows of cells, printed with each column as wide as
 * its widest cell (and at least its least width), so that columns line up
 * for values of any magnitude; the last column unpadded. */
#define BLK_COLS 10
#define BLK_CELL 224
typedef struct {
    int ncol, nrow, cap;
    int minw[BLK_COLS];
    char (*c)[BLK_COLS][BLK_CELL];
} block;

static void blk_init(block *k, int ncol, const int *minw)
{
    memset(k, 0, sizeof *k);
    k->ncol = ncol;
    for (int i = 0; i < ncol; i++) k->minw[i] = minw[i];
}

/* A new row (its cells empty); NULL when out of memory (the row is dropped). */
static char (*blk_row(block *k))[BLK_CELL]
{
    if (k->nrow == k->cap) {
        int cap = k->cap ? 2 * k->cap : 16;
        void *p = realloc(k->c, (size_t)cap * sizeof *k->c);
        if (!p) return NULL;
        k->c = p, k->cap = cap;
    }
    memset(k->c[k->nrow], 0, sizeof *k->c);
    return k->c[k->nrow++];
}

static void blk_print(FILE *out, block *k)
{
    int w[BLK_COLS];
    for (int i = 0; i < k->ncol; i++) {
        w[i] = k->minw[i];
        for (int r = 0; r < k->nrow; r++)
            if (display_width(k->c[r][i]) > w[i]) w[i] = display_width(k->c[r][i]);
    }
    for (int r = 0; r < k->nrow; r++) {
        int last = k->ncol - 1;
        while (last > 0 && !k->c[r][last][0]) last--;   /* no trailing blanks */
        for (int i = 0; i < last; i++) cell(out, k->c[r][i], w[i]);
        fprintf(out, "%s\n", k->c[r][last]);
    }
    free(k->c);
    k->c = NULL, k->nrow = k->cap = 0;
}

/* Copies t into a cell. */
static void put(char *c, const char *t) { snprintf(c, BLK_CELL, "%s", t); }

/* ---- grids in the table (docs/USER_GUIDE.md "Work-plane grids", METHOD §8.2) ------------ */

/* The table lists a grid's points only up to this many; the CSV and the JSON
 * always have them all. */
#define TABLE_GRID_POINTS 25

static int table_lists(const polmc_scene *s, int d)
{
    if (s->det[d].source) return 0;   /* a source's contribution: the block "by source" */
    int g = polmc_scene_grid_of(s, d);
    return g < 0 || s->grid[g].nx * s->grid[g].ny <= TABLE_GRID_POINTS;
}

static void table_grids_omitted(FILE *out, const polmc_scene *s)
{
    for (int g = 0; g < s->ngrid; g++) {
        const polmc_grid *gr = &s->grid[g];
        if (!gr->source && gr->nx * gr->ny > TABLE_GRID_POINTS)
            fprintf(out, "%s[i,j]: %d points, not listed (more than %d; summary below); every "
                         "point with --csv or --json\n",
                    gr->name, gr->nx * gr->ny, TABLE_GRID_POINTS);
    }
}

/* "SEs from 40 batch means", or why there are none: "no SEs yet: 3 batches,
 * fewer than the 16 batch means need". */
static const char *batch_phrase(char *b, size_t n, int nbatch)
{
    if (nbatch >= POLMC_BATCH_MIN) snprintf(b, n, "SEs from %d batch means", nbatch);
    else snprintf(b, n, "no SEs yet: %d batch%s, fewer than the %d batch means need", nbatch,
                  nbatch == 1 ? "" : "es", POLMC_BATCH_MIN);
    return b;
}

/* "mean ± se"; "mean ± n/a" without an SE (too few batches); "n/a" undefined. */
static void fmt_opt(char *b, size_t n, polmc_estimate e, double scale)
{
    if (!isfinite(e.mean)) snprintf(b, n, "n/a");
    else if (!isfinite(e.se)) snprintf(b, n, "%.6g ± n/a", e.mean * scale);
    else fmt_est(b, n, e.mean, e.se, scale);
}

static void point_at(char *b, size_t n, const polmc_scene *s, int d)
{
    const double *p = s->det[d].pos;
    snprintf(b, n, "%s (%.4g, %.4g, %.4g)", s->det[d].name, p[0], p[1], p[2]);
}

static void table_grid_row(block *k, const char *label, polmc_estimate pol, polmc_estimate sca,
                           double scale, const char *at)
{
    char(*row)[BLK_CELL] = blk_row(k);
    if (!row) return;
    put(row[0], label);
    fmt_opt(row[1], BLK_CELL, pol, scale);
    fmt_opt(row[2], BLK_CELL, sca, scale);
    put(row[3], at ? at : "");
}

static void table_grids(FILE *out, const polmc_scene *s, const polmc_results *r)
{
    static const char axis[] = "xyz";
    for (int g = 0; g < s->ngrid; g++) {
        const polmc_grid *gr = &s->grid[g];
        if (gr->source) continue;   /* in the block "by source" */
        polmc_grid_summary m;
        polmc_grid_summarize(s, r, g, &m);
        char where[80];
        if (gr->face >= 0)
            snprintf(where, sizeof where, "the %s (%c = %.4g m)", polmc_face_names[gr->face],
                     axis[gr->axis], gr->offset);
        else
            snprintf(where, sizeof where, "the plane %c = %.4g m", axis[gr->axis], gr->offset);
        fprintf(out, "\ngrid %s: %d x %d points on %s, normal (%.3g, %.3g, %.3g)\n"
                     "  %c %.4g..%.4g m, %c %.4g..%.4g m, cells %.3g x %.3g m, points at their "
                     "centres\n",
                gr->name, gr->nx, gr->ny, where, gr->normal[0], gr->normal[1], gr->normal[2],
                axis[gr->u], gr->lo[0], gr->hi[0], axis[gr->v], gr->lo[1], gr->hi[1],
                (gr->hi[0] - gr->lo[0]) / gr->nx, (gr->hi[1] - gr->lo[1]) / gr->ny);
        if (m.pol.points < gr->nx * gr->ny)
            fprintf(out, "  %d points inside obstacles (they read 0) left out of the figures below\n",
                    gr->nx * gr->ny - m.pol.points);
        block k;
        blk_init(&k, 4, (const int[]){ 18, COL, COL, 0 });
        char(*head)[BLK_CELL] = blk_row(&k);
        if (head) put(head[1], "polarized"), put(head[2], "scalar"), put(head[3], "at (polarized)");
        char at[2][200];
        point_at(at[0], sizeof at[0], s, m.pol.min_at);
        point_at(at[1], sizeof at[1], s, m.pol.max_at);
        if (m.sca.min_at != m.pol.min_at)
            snprintf(at[0] + strlen(at[0]), sizeof at[0] - strlen(at[0]), "; scalar: %s",
                     s->det[m.sca.min_at].name);
        if (m.sca.max_at != m.pol.max_at)
            snprintf(at[1] + strlen(at[1]), sizeof at[1] - strlen(at[1]), "; scalar: %s",
                     s->det[m.sca.max_at].name);
        table_grid_row(&k, "E_avg", m.pol.avg, m.sca.avg, 1, NULL);
        table_grid_row(&k, "E_min", m.pol.min, m.sca.min, 1, at[0]);
        table_grid_row(&k, "E_max", m.pol.max, m.sca.max, 1, at[1]);
        table_grid_row(&k, "U0 = E_min/E_avg", m.pol.u0, m.sca.u0, 1, NULL);
        table_grid_row(&k, "U1 = E_min/E_max", m.pol.u1, m.sca.u1, 1, NULL);
        char(*row)[BLK_CELL] = blk_row(&k);
        if (row) {
            put(row[0], "delta of E_avg [%]");
            if (isfinite(m.delta.mean)) fmt_opt(row[1], BLK_CELL, m.delta, 100);
            else put(row[1], "n/a (E_avg scalar = 0)");
        }
        blk_print(out, &k);
    }
    char bp[160];
    if (r->nbatch >= POLMC_BATCH_MIN) batch_phrase(bp, sizeof bp, r->nbatch);
    else snprintf(bp, sizeof bp, "upper bounds from the points' own SEs (%d batch%s, fewer than the %d\n"
                                 "  batch means need)", r->nbatch, r->nbatch == 1 ? "" : "es", POLMC_BATCH_MIN);
    fprintf(out, "E_min, E_max: the least and the largest of the points' noisy values, biased (E_min "
                 "low, E_max\n  high, by up to ~1-2 SE); their SE is that point's.  E_avg, U0, U1, delta: "
                 "%s\n  (METHOD §8.2), U0 and U1 with the two points held fixed\n", bp);
}

/* "per_source": each source's contribution at every listed detector and to
 * every grid's E_avg and E_min (METHOD §4: the copies of a detector add up
 * to it). */
static void table_sources(FILE *out, const polmc_scene *s, const polmc_results *r, int nw)
{
    int n = s->ndet / (1 + s->nsources), ng = s->ngrid / (1 + s->nsources);
    if (nw < 12) nw = 12;
    char bp[96];
    fprintf(out, "\ncontributions by source (per_source): E polarized; a grid's E_avg and E_min "
                 "(%s)\n", batch_phrase(bp, sizeof bp, r->nbatch));
    block k;
    blk_init(&k, 5, (const int[]){ 10, 12, nw, COL, 0 });
    char(*head)[BLK_CELL] = blk_row(&k);
    if (head)
        put(head[0], "source"), put(head[1], "flux [lm]"), put(head[2], "detector"),
            put(head[3], "E polarized"), put(head[4], "E_min of a grid");
    for (int q = 0; q < s->nsources; q++) {
        char flux[32];
        snprintf(flux, sizeof flux, "%.6g", s->sources[q].flux);
        int first = 1;
        for (int d = 0; d < n; d++) {
            if (!table_lists(s, d)) continue;
            const polmc_det_result *o = &r->det[(q + 1) * n + d];
            char(*row)[BLK_CELL] = blk_row(&k);
            if (!row) continue;
            put(row[0], first ? s->sources[q].name : "");
            put(row[1], first ? flux : "");
            put(row[2], s->det[d].name);
            fmt_est(row[3], BLK_CELL, o->E_pol.mean, o->E_pol.se, 1);
            first = 0;
        }
        for (int g = 0; g < ng; g++) {
            polmc_grid_summary m;
            polmc_grid_summarize(s, r, (q + 1) * ng + g, &m);
            char(*row)[BLK_CELL] = blk_row(&k);
            if (!row) continue;
            put(row[0], first ? s->sources[q].name : "");
            put(row[1], first ? flux : "");
            snprintf(row[2], BLK_CELL, "grid %s", s->grid[g].name);
            fmt_opt(row[3], BLK_CELL, m.pol.avg, 1);
            fmt_opt(row[4], BLK_CELL, m.pol.min, 1);
            first = 0;
        }
    }
    blk_print(out, &k);
}

/* An estimate whose SE may be missing (batch means: NaN with too few
 * batches) or whose mean may be undefined (NaN: `undef` is printed). */
static void fmt_est_batch(char *b, size_t n, polmc_estimate e, double scale, const char *undef)
{
    if (!isfinite(e.mean)) snprintf(b, n, "%s", undef);
    else if (!isfinite(e.se)) snprintf(b, n, "%.4g ± n/a", e.mean * scale);
    else fmt_est(b, n, e.mean, e.se, scale);
}

/* AoP is in (−90°, 90°]; a value just above −90° must not print as
 * "-90.000": that is the same angle as 90°, printed so. */
static void aop_in_range(char *b, size_t n, polmc_estimate a)
{
    if (!isfinite(a.mean) || strncmp(b, "-90", 3) != 0) return;
    double printed = strtod(b, NULL);
    if (printed > -90) return;
    polmc_estimate t = a;
    t.mean += 180;
    fmt_est_batch(b, n, t, 1, "n/a");
}

/* The polarization at the detectors (METHOD §5.1), for scenes with a
 * specular face (else the light is unpolarized everywhere): DoP and AoP in
 * each detector's frame, their SEs from batch means. */
static void report_polarization(FILE *out, const polmc_scene *s, const polmc_results *r, int nw)
{
    if (!polmc_scene_has_specular(s) && !polmc_scene_polarized_sources(s)) return;
    char bp[96];
    fprintf(out, "\npolarization of E in each detector's frame (METHOD §5.1), %s;\n"
                 "AoP in (-90, 90] deg from the detector's reference axis r towards r x n (counter-\n"
                 "clockwise for an observer looking out along n); DoP is biased upward where it is\n"
                 "not many SEs above 0\n",
            batch_phrase(bp, sizeof bp, r->nbatch));
    block k;
    blk_init(&k, 4, (const int[]){ nw, COL, COL, 0 });
    char(*head)[BLK_CELL] = blk_row(&k);
    if (head)
        put(head[0], "detector"), put(head[1], "DoP [%]"), put(head[2], "AoP [deg]"),
            put(head[3], "V/I [%] (circular)");
    for (int d = 0; d < s->ndet; d++) {
        if (!table_lists(s, d)) continue;   /* a large grid's points: in the CSV and JSON */
        const polmc_det_result *o = &r->det[d];
        char(*row)[BLK_CELL] = blk_row(&k);
        if (!row) continue;
        put(row[0], s->det[d].name);
        fmt_est_batch(row[1], BLK_CELL, o->dop, 100, "n/a (E = 0)");
        fmt_est_batch(row[2], BLK_CELL, o->aop_deg, 1, "n/a (Q = U = 0)");
        aop_in_range(row[2], BLK_CELL, o->aop_deg);
        fmt_est_batch(row[3], BLK_CELL, o->v_over_i, 100, "n/a (E = 0)");
    }
    blk_print(out, &k);
}

/* The table's "checks" cell: "ok", "n/a" (nothing could be checked), or
 * "FAIL n" with the number of checks failed (the warnings name them). */
static void checks_cell(char *b, size_t n, const polmc_det_checks *c)
{
    if (!c) {
        snprintf(b, n, "-");
        return;
    }
    int applied = 0, failed = 0;
    for (int k = 0; k < POLMC_CK_N; k++) {
        int st0 = c->q[0].status[k], st1 = c->q[1].status[k];
        applied += st0 != POLMC_CK_NA || st1 != POLMC_CK_NA;
        failed += st0 == POLMC_CK_FAIL || st1 == POLMC_CK_FAIL;
    }
    if (failed) snprintf(b, n, "FAIL %d", failed);
    else snprintf(b, n, applied ? "ok" : "n/a");
}

void polmc_report_table(FILE *out, const polmc_scene *s, const polmc_results *r, int components)
{
    char what[48] = "";   /* the reference's device says it: "host CPU (serial, double)" */
    if (strcmp(r->kernel, "none") != 0) snprintf(what, sizeof what, " (%s, kernel %s)", r->precision, r->kernel);
    fprintf(out, "polmc: %s engine on %s%s, %llu histories, seed %llu%s\n", r->engine, r->device, what,
            (unsigned long long)r->photons, (unsigned long long)r->seed,
            r->partial ? "  [PARTIAL: interrupted]" : "");
    fprintf(out, "scene %s (the effective scene's hash, --set edits included)\n",
            r->scene_hash);
    int mw = 8;
    for (int f = 0; f < POLMC_NFACES; f++)
        if ((int)strlen(s->face[f].name) > mw) mw = (int)strlen(s->face[f].name);
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_material *m = &s->face[f];
        int first = 1;
        for (int g = 0; g < f; g++)
            if (strcmp(s->face[g].name, m->name) == 0) first = 0;
        if (!first) continue;
        fprintf(out, "material %-*s rho_d %.4g  a %.4g  n %.4g  ", mw, m->name, m->rho_d, m->a, m->n);
        if (m->k > 0) fprintf(out, "k %.4g  ", m->k);
        fprintf(out, "%s", model_name(m));
        if (m->model == POLMC_FRESNEL_NORMALIZED) fprintf(out, " rho_s %.4g", m->rho_s);
        fprintf(out, "\n");
    }
    /* The unit that applies: lx for a flux in lm; with Φ = 1, a normalisation. */
    if (s->source.flux == 1)
        fprintf(out, "\nE in lx per lm of source flux (source.flux = 1: a normalisation); "
                     "absorbed flux in lm per lm; ± one standard error\n");
    else
        fprintf(out, "\nE in lx (source flux %.6g lm); absorbed flux in lm; ± one standard error\n",
                s->source.flux);
    if (polmc_scene_delta_zero(s))
        fprintf(out, "delta = 0 exactly by construction: fewer than two faces are specular (METHOD §6)\n");
    int nw = 8;   /* the longest detector name */
    for (int d = 0; d < s->ndet; d++)
        if (table_lists(s, d) && display_width(s->det[d].name) > nw)
            nw = display_width(s->det[d].name);
    int listed = 0;
    for (int d = 0; d < s->ndet; d++) listed += table_lists(s, d);
    const int ne = components ? 6 : 3;
    int minw[BLK_COLS] = { nw };
    for (int q = 1; q <= ne; q++) minw[q] = COL;
    minw[ne + 1] = 17;
    block k;
    blk_init(&k, ne + 3, minw);
    char(*head)[BLK_CELL] = listed ? blk_row(&k) : NULL;   /* a scene of large grids alone has no rows */
    if (head) {
        static const char *const names[] = { "E polarized", "E scalar", "delta [%]", "direct",
                                             "image chains (pol)", "diffuse coll. (pol)" };
        put(head[0], "detector");
        for (int q = 0; q < ne; q++) put(head[1 + q], names[q]);
        put(head[ne + 1], "FOM 1/(RSE^2 T)");
        put(head[ne + 2], "checks");
    }
    for (int d = 0; d < s->ndet; d++) {
        if (!table_lists(s, d)) continue;
        const polmc_det_result *o = &r->det[d];
        char(*row)[BLK_CELL] = blk_row(&k);
        if (!row) continue;
        put(row[0], s->det[d].name);
        fmt_est(row[1], BLK_CELL, o->E_pol.mean, o->E_pol.se, 1);
        fmt_est(row[2], BLK_CELL, o->E_sca.mean, o->E_sca.se, 1);
        if (delta_defined(o)) fmt_est(row[3], BLK_CELL, o->rel_diff.mean, o->rel_diff.se, 100);
        else put(row[3], "n/a (E scalar = 0)");
        if (components) {
            fmt_est(row[4], BLK_CELL, o->direct.mean, o->direct.se, 1);
            fmt_est(row[5], BLK_CELL, o->images_pol.mean, o->images_pol.se, 1);
            fmt_est(row[6], BLK_CELL, o->diffuse_pol.mean, o->diffuse_pol.se, 1);
        }
        snprintf(row[ne + 1], BLK_CELL, "%.3g", polmc_figure_of_merit(o, r->seconds));
        checks_cell(row[ne + 2], BLK_CELL, r->checks ? &r->checks[d] : NULL);
    }
    blk_print(out, &k);
    table_grids_omitted(out, s);
    if (s->ngrid) table_grids(out, s, r);
    if (s->per_source) table_sources(out, s, r, nw);
    report_polarization(out, s, r, nw);
    fprintf(out, "\n");
    blk_init(&k, 4, (const int[]){ nw, COL, COL, 0 });
    head = blk_row(&k);
    if (head)
        put(head[0], "face"), put(head[1], "E_avg polarized"), put(head[2], "E_avg scalar"),
            put(head[3], "absorbed flux");
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_face_result *o = &r->face[f];
        char(*row)[BLK_CELL] = blk_row(&k);
        if (!row) continue;
        put(row[0], polmc_face_names[f]);
        fmt_est(row[1], BLK_CELL, o->E_avg_pol.mean, o->E_avg_pol.se, 1);
        fmt_est(row[2], BLK_CELL, o->E_avg_sca.mean, o->E_avg_sca.se, 1);
        fmt_est(row[3], BLK_CELL, o->absorbed_pol.mean, o->absorbed_pol.se, 1);
    }
    if (s->nobstacles > 0) {
        char(*row)[BLK_CELL] = blk_row(&k);
        if (row) {
            put(row[0], "obstacles");
            fmt_est(row[3], BLK_CELL, r->absorbed_obstacles.mean, r->absorbed_obstacles.se, 1);
        }
    }
    blk_print(out, &k);
    {
        char b[80];
        fmt_est(b, sizeof b, r->absorbed_total.mean, r->absorbed_total.se, 1);
        fprintf(out, "\nabsorbed total %s lm (source flux %.6g lm)\n", b, s->source.flux);
    }
    report_series(out, s, r);
    fprintf(out, "histories %llu, events/history %.4f ± %.4f, truncated histories %llu\n",
            (unsigned long long)r->photons, r->events_per_history.mean, r->events_per_history.se,
            (unsigned long long)r->truncated_histories);
    fprintf(out, "time %.3f s, %.4g histories/s; setup %.3f s (the scene, the kernel's build)\n",
            r->seconds, r->seconds > 0 ? (double)r->photons / r->seconds : 0.0, r->setup_seconds);
    fprintf(out, "stopped by: %s\n", stop_reason_text(r->stop_reason));
}
