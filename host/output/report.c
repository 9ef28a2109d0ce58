/* Reports; see report.h. */
/* realpath(3) is XSI in glibc's headers */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "stats/batch.h"
#include "stats/checks.h"
#include "stats/grid.h"
#include "physics/image_tail.h"
#include "output/report.h"
#include "util/files.h"

double polmc_figure_of_merit(const polmc_det_result *d, double seconds)
{
    if (d->E_pol.mean == 0 || d->E_pol.se == 0 || seconds <= 0) return 0;
    double rse = d->E_pol.se / fabs(d->E_pol.mean);
    return 1.0 / (rse * rse * seconds);
}

/* Δ is undefined where E scalar is 0 (a detector that sees nothing). */
static int delta_defined(const polmc_det_result *o) { return o->E_sca.mean != 0; }

static const char *model_name(const polmc_material *m)
{
    return m->model == POLMC_FRESNEL_NORMALIZED ? "fresnel-normalized" : "fresnel";
}

/* "mean ± se" with the SE to two significant digits and the mean to the
 * same decimal place, so that no error is printed as 0.00000. */
static void fmt_est(char *b, size_t n, double mean, double se, double scale)
{
    mean *= scale, se *= scale;
    int dec = 6;
    if (se > 0 && isfinite(se)) {
        dec = 1 - (int)floor(log10(se));
        if (dec < 0) dec = 0;
        if (dec > 12) dec = 12;
    }
    snprintf(b, n, "%.*f ± %.*f", dec, mean, dec, se);
}

/* The table's summary of the image series: what was summed, what was
 * sampled, and what a truncation costs E and Δ. */
static void report_series(FILE *out, const polmc_scene *s, const polmc_results *r)
{
    int K = s->image_order;
    if (!polmc_scene_has_specular(s)) return;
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

/* What failed at detector d, one phrase per failed check (the polarized
 * total's value, or the scalar's where only that one fails), and the cause
 * where it is known. */
static void checks_failures(char *b, size_t n, const polmc_scene *s, const polmc_det_checks *c)
{
    size_t at = 0;
    b[0] = 0;
#define PUT(...) do { if (at < n) at += (size_t)snprintf(b + at, n - at, __VA_ARGS__); } while (0)
    for (int k = 0; k < POLMC_CK_N; k++) {
        int row = c->q[0].status[k] == POLMC_CK_FAIL ? 0 : (c->q[1].status[k] == POLMC_CK_FAIL ? 1 : -1);
        if (row < 0) continue;
        const polmc_check_row *q = &c->q[row];
        PUT("%s", at ? ", " : "");
        switch (k) {
        case POLMC_CK_RSE: PUT("RSE %.3g > %.3g", q->rse, POLMC_CK_RSE_MAX); break;
        case POLMC_CK_RSE_TREND: PUT("RSE falls as N^%.2f, not N^-0.5", q->rse_slope); break;
        case POLMC_CK_VOV: PUT("VOV %.3g > %.3g", q->vov, POLMC_CK_VOV_MAX); break;
        case POLMC_CK_VOV_TREND: PUT("VOV rose %.3g -> %.3g over the last half", q->vov_half, q->vov); break;
        case POLMC_CK_FOM: PUT("FOM varies by %.0f %% (> %.0f %%)", 100 * q->fom_spread, 100 * q->fom_tol); break;
        case POLMC_CK_BATCH_SE: PUT("batch SE / SE = %.3g", q->batch_ratio); break;
        case POLMC_CK_TAIL: PUT("tail slope %.2f < %.0f", q->tail.slope, POLMC_CK_TAIL_MIN); break;
        }
        if (row == 1) PUT(" (scalar)");
    }
    if (c->causes & POLMC_CAUSE_NEAR_WALL)
        PUT("; likely cause: %.3g m from the %s face without estimator.near_wall_radius "
            "(docs/USER_GUIDE.md, \"Near walls\")", c->wall_distance, polmc_face_names[c->wall_face]);
    if (c->causes & POLMC_CAUSE_FEW)
        PUT("; likely cause: only ~%.0f effective histories ((sum x)^2/sum x^2): run longer",
            fmin(c->q[0].n_eff, c->q[1].n_eff));
#undef PUT
    (void)s;
}

/* The statistical checks (host/stats/checks.h): one line per failing detector, at
 * most a few, then a count. */
static void report_check_warnings(FILE *err, const polmc_scene *s, const polmc_results *r)
{
    if (r->target_met_checks_failed)
        fprintf(err, "polmc: warning: the SE target was met, but the statistical checks did not pass; "
                     "stopped by the %s with the SE target met alone\n",
                strcmp(r->stop_reason, "time_limit") == 0 ? "time limit"
                : strcmp(r->stop_reason, "interrupted") == 0 ? "interruption" : "history count");
    if (!r->checks) return;
    int nf = polmc_checks_failed(r->checks, s->ndet);
    if (nf == 0) return;
    fprintf(err, "polmc: warning: the statistical checks fail at %d of %d detector%s: their error "
                 "bars may be too small (METHOD §8.5; the JSON's \"checks\" hold every value)\n",
            nf, s->ndet, s->ndet == 1 ? "" : "s");
    enum { SHOWN = 8 };
    int shown = 0;
    for (int d = 0; d < s->ndet && shown < SHOWN; d++) {
        if (r->checks[d].passed) continue;
        char b[1024];
        checks_failures(b, sizeof b, s, &r->checks[d]);
        fprintf(err, "polmc: warning:   %s: %s\n", s->det[d].name, b);
        shown++;
    }
    if (nf > shown) fprintf(err, "polmc: warning:   ... and %d more\n", nf - shown);
}

void polmc_report_warnings(FILE *err, const polmc_scene *s, const polmc_results *r)
{
    report_check_warnings(err, s, r);
    if (!polmc_scene_has_specular(s) || s->image_series != POLMC_SERIES_DETERMINISTIC ||
        r->ndet == 0)
        return;
    int K = s->image_order, w = r->delta_truncation_worst;
    if (r->image_truncation_share > POLMC_E_TRUNCATION_WARN)
        fprintf(err, "polmc: warning: E is truncated: order %d is %.2e of E; raise "
                     "estimator.image_order or set estimator.image_series=stochastic\n",
                K, r->image_truncation_share);
    if (r->delta_truncation_over_se > POLMC_DELTA_TRUNCATION_WARN)
        fprintf(err, "polmc: warning: delta is truncated: order %d's part of it is %.3g SE(delta) "
                     "at %s; raise estimator.image_order or set estimator.image_series=stochastic\n",
                K, r->delta_truncation_over_se, s->det[w].name);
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
static int display_width(const char *t)
{
    int w = 0;
    for (; *t; t++) w += ((unsigned char)*t & 0xC0) != 0x80;
    return w;
}

/* t left-aligned in width columns, then one space. */
static void cell(FILE *out, const char *t, int width)
{
    fputs(t, out);
    for (int w = display_width(t); w < width + 1; w++) fputc(' ', out);
}

#define COL 21   /* "mean ± se" */

/* ---- grids in the table (docs/USER_GUIDE.md "Work-plane grids", METHOD §8.2) ------------ */

/* The table lists a grid's points only up to this many; the CSV and the JSON
 * always have them all. */
#define TABLE_GRID_POINTS 25

static int table_lists(const polmc_scene *s, int d)
{
    int g = polmc_scene_grid_of(s, d);
    return g < 0 || s->grid[g].nx * s->grid[g].ny <= TABLE_GRID_POINTS;
}

static void table_grids_omitted(FILE *out, const polmc_scene *s)
{
    for (int g = 0; g < s->ngrid; g++) {
        const polmc_grid *gr = &s->grid[g];
        if (gr->nx * gr->ny > TABLE_GRID_POINTS)
            fprintf(out, "%s[i,j]: %d points, not listed (more than %d; summary below); every "
                         "point with --csv or --json\n",
                    gr->name, gr->nx * gr->ny, TABLE_GRID_POINTS);
    }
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

static void table_grid_row(FILE *out, const char *label, polmc_estimate pol, polmc_estimate sca,
                           double scale, const char *at)
{
    char b[2][80];
    fmt_opt(b[0], sizeof b[0], pol, scale);
    fmt_opt(b[1], sizeof b[1], sca, scale);
    cell(out, label, 18);
    cell(out, b[0], COL);
    if (at) cell(out, b[1], COL);
    else fputs(b[1], out);
    fprintf(out, "%s\n", at ? at : "");   /* no trailing blanks without a point */
}

static void table_grids(FILE *out, const polmc_scene *s, const polmc_results *r)
{
    static const char axis[] = "xyz";
    for (int g = 0; g < s->ngrid; g++) {
        const polmc_grid *gr = &s->grid[g];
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
        cell(out, "", 18);
        cell(out, "polarized", COL);
        cell(out, "scalar", COL);
        fprintf(out, "at (polarized)\n");
        char at[2][200];
        point_at(at[0], sizeof at[0], s, m.pol.min_at);
        point_at(at[1], sizeof at[1], s, m.pol.max_at);
        if (m.sca.min_at != m.pol.min_at)
            snprintf(at[0] + strlen(at[0]), sizeof at[0] - strlen(at[0]), "; scalar: %s",
                     s->det[m.sca.min_at].name);
        if (m.sca.max_at != m.pol.max_at)
            snprintf(at[1] + strlen(at[1]), sizeof at[1] - strlen(at[1]), "; scalar: %s",
                     s->det[m.sca.max_at].name);
        table_grid_row(out, "E_avg", m.pol.avg, m.sca.avg, 1, NULL);
        table_grid_row(out, "E_min", m.pol.min, m.sca.min, 1, at[0]);
        table_grid_row(out, "E_max", m.pol.max, m.sca.max, 1, at[1]);
        table_grid_row(out, "U0 = E_min/E_avg", m.pol.u0, m.sca.u0, 1, NULL);
        table_grid_row(out, "U1 = E_min/E_max", m.pol.u1, m.sca.u1, 1, NULL);
        char b[80];
        if (isfinite(m.delta.mean)) fmt_opt(b, sizeof b, m.delta, 100);
        else snprintf(b, sizeof b, "n/a (E_avg scalar = 0)");
        cell(out, "delta of E_avg [%]", 18);
        fprintf(out, "%s\n", b);
    }
    fprintf(out, "E_min, E_max: the least and the largest of the points' noisy values, biased (E_min "
                 "low, E_max\n  high, by up to ~1-2 SE); their SE is that point's.  E_avg, U0, U1, delta: SEs "
                 "from %d batch means\n  (METHOD §8.2), U0 and U1 with the two points held fixed%s\n",
            r->nbatch, r->nbatch < POLMC_BATCH_MIN ? " (n/a: fewer than 16 batches)" : "");
}

/* An estimate whose SE may be missing (batch means: NaN with too few
 * batches) or whose mean may be undefined (NaN: `undef` is printed). */
static void fmt_est_batch(char *b, size_t n, polmc_estimate e, double scale, const char *undef)
{
    if (!isfinite(e.mean)) snprintf(b, n, "%s", undef);
    else if (!isfinite(e.se)) snprintf(b, n, "%.4g ± n/a", e.mean * scale);
    else fmt_est(b, n, e.mean, e.se, scale);
}

/* The polarization at the detectors (METHOD §5.1), for scenes with a
 * specular face (else the light is unpolarized everywhere): DoP and AoP in
 * each detector's frame, their SEs from batch means. */
static void report_polarization(FILE *out, const polmc_scene *s, const polmc_results *r, int nw)
{
    if (!polmc_scene_has_specular(s)) return;
    fprintf(out, "\npolarization of E in each detector's frame (METHOD §5.1), SEs from %d batch means;\n"
                 "AoP from the detector's reference axis r towards r x n (counter-clockwise for an\n"
                 "observer looking out along n); DoP is biased upward where it is not many SEs above 0\n",
            r->nbatch);
    cell(out, "detector", nw);
    cell(out, "DoP [%]", COL);
    fprintf(out, "AoP [deg]\n");
    for (int d = 0; d < s->ndet; d++) {
        if (!table_lists(s, d)) continue;   /* a large grid's points: in the CSV and JSON */
        const polmc_det_result *o = &r->det[d];
        char b[2][80];
        fmt_est_batch(b[0], sizeof b[0], o->dop, 100, "n/a (E = 0)");
        fmt_est_batch(b[1], sizeof b[1], o->aop_deg, 1, "n/a (Q = U = 0)");
        cell(out, s->det[d].name, nw);
        cell(out, b[0], COL);
        fprintf(out, "%s\n", b[1]);
    }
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
    fprintf(out, "polmc: %s engine on %s, %llu histories, seed %llu%s\n", r->engine, r->device,
            (unsigned long long)r->photons, (unsigned long long)r->seed,
            r->partial ? "  [PARTIAL: interrupted]" : "");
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
    if (listed) {   /* a scene of large grids alone has no rows */
        cell(out, "detector", nw);
        cell(out, "E polarized", COL);
        cell(out, "E scalar", COL);
        cell(out, "delta [%]", COL);
        if (components) {
            cell(out, "direct", COL);
            cell(out, "image chains (pol)", COL);
            cell(out, "diffuse coll. (pol)", COL);
        }
        cell(out, "FOM 1/(RSE^2 T)", 17);
        fprintf(out, "checks\n");
    }
    for (int d = 0; d < s->ndet; d++) {
        if (!table_lists(s, d)) continue;
        const polmc_det_result *o = &r->det[d];
        char b[6][80];
        fmt_est(b[0], sizeof b[0], o->E_pol.mean, o->E_pol.se, 1);
        fmt_est(b[1], sizeof b[1], o->E_sca.mean, o->E_sca.se, 1);
        if (delta_defined(o)) fmt_est(b[2], sizeof b[2], o->rel_diff.mean, o->rel_diff.se, 100);
        else snprintf(b[2], sizeof b[2], "n/a (E scalar = 0)");
        fmt_est(b[3], sizeof b[3], o->direct.mean, o->direct.se, 1);
        fmt_est(b[4], sizeof b[4], o->images_pol.mean, o->images_pol.se, 1);
        fmt_est(b[5], sizeof b[5], o->diffuse_pol.mean, o->diffuse_pol.se, 1);
        cell(out, s->det[d].name, nw);
        for (int k = 0; k < (components ? 6 : 3); k++) cell(out, b[k], COL);
        char fom[32], ck[160];
        snprintf(fom, sizeof fom, "%.3g", polmc_figure_of_merit(o, r->seconds));
        cell(out, fom, 17);
        checks_cell(ck, sizeof ck, r->checks ? &r->checks[d] : NULL);
        fprintf(out, "%s\n", ck);
    }
    table_grids_omitted(out, s);
    if (s->ngrid) table_grids(out, s, r);
    report_polarization(out, s, r, nw);
    fprintf(out, "\n");
    cell(out, "face", nw);
    cell(out, "E_avg polarized", COL);
    cell(out, "E_avg scalar", COL);
    fprintf(out, "absorbed flux\n");
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_face_result *o = &r->face[f];
        char b[3][80];
        fmt_est(b[0], sizeof b[0], o->E_avg_pol.mean, o->E_avg_pol.se, 1);
        fmt_est(b[1], sizeof b[1], o->E_avg_sca.mean, o->E_avg_sca.se, 1);
        fmt_est(b[2], sizeof b[2], o->absorbed_pol.mean, o->absorbed_pol.se, 1);
        cell(out, polmc_face_names[f], nw);
        cell(out, b[0], COL);
        cell(out, b[1], COL);
        fprintf(out, "%s\n", b[2]);
    }
    {
        char b[80];
        fmt_est(b, sizeof b, r->absorbed_total.mean, r->absorbed_total.se, 1);
        fprintf(out, "\nabsorbed total %s lm (source flux %.6g lm)\n", b, s->source.flux);
    }
    report_series(out, s, r);
    fprintf(out, "histories %llu, events/history %.4f ± %.4f, truncated histories %llu\n",
            (unsigned long long)r->photons, r->events_per_history.mean, r->events_per_history.se,
            (unsigned long long)r->truncated_histories);
    fprintf(out, "time %.3f s, %.4g histories/s\n", r->seconds,
            r->seconds > 0 ? (double)r->photons / r->seconds : 0.0);
    fprintf(out, "stopped by: %s\n", stop_reason_text(r->stop_reason));
}

/* A number that may be undefined (NaN: too few batches) is left out, as an
 * infinite ratio is: JSON has no NaN, and null means "undefined Δ" here. */
static void add_if_finite(cJSON *o, const char *key, double v)
{
    if (isfinite(v)) cJSON_AddNumberToObject(o, key, v);
}

static void add_est(cJSON *o, const char *key, polmc_estimate e)
{
    char k[64];
    cJSON_AddNumberToObject(o, key, e.mean);
    snprintf(k, sizeof k, "%s_se", key);
    cJSON_AddNumberToObject(o, k, e.se);
}

/* Which series, and what its IMGK channels say: the share of order K in E
 * and order K's part of Δ (deterministic), or the sampled tail's share
 * (stochastic).  A ratio that is infinite (SE(Δ) = 0) is left out: JSON has
 * no infinity. */
static void add_series(cJSON *j, const polmc_scene *s, const polmc_results *r)
{
    if (s->image_series == POLMC_SERIES_STOCHASTIC) {
        cJSON_AddStringToObject(j, "image_series", "stochastic");
        cJSON_AddNumberToObject(j, "image_tail_ratio", polmc_scene_tail_ratio(s));
        cJSON_AddNumberToObject(j, "image_tail_share", r->image_truncation_share);
        cJSON_AddNumberToObject(j, "image_tail_share_se", r->image_truncation_share_se);
        return;
    }
    cJSON_AddStringToObject(j, "image_series", "deterministic");
    cJSON_AddNumberToObject(j, "image_truncation_share", r->image_truncation_share);
    cJSON_AddNumberToObject(j, "image_truncation_share_se", r->image_truncation_share_se);
    if (isfinite(r->delta_truncation_over_se))
        cJSON_AddNumberToObject(j, "delta_truncation_over_se", r->delta_truncation_over_se);
}

static void add_det_series(cJSON *x, const polmc_scene *s, const polmc_det_result *o)
{
    if (s->image_series == POLMC_SERIES_STOCHASTIC) {
        cJSON_AddNumberToObject(x, "image_tail_share", o->truncation_share);
        cJSON_AddNumberToObject(x, "image_tail_share_se", o->truncation_share_se);
        return;
    }
    cJSON_AddNumberToObject(x, "image_truncation_share", o->truncation_share);
    cJSON_AddNumberToObject(x, "image_truncation_share_se", o->truncation_share_se);
    cJSON_AddNumberToObject(x, "delta_truncation", o->delta_truncation);
    if (isfinite(o->delta_truncation_over_se))
        cJSON_AddNumberToObject(x, "delta_truncation_over_se", o->delta_truncation_over_se);
}

static cJSON *vec3_json(const double v[3])
{
    return cJSON_CreateDoubleArray(v, 3);
}

/* ---- grids in the JSON ------------------------------------------------------- */

static void add_grid_est(cJSON *x, const char *key, const char *sfx, polmc_estimate e)
{
    char k[64];
    snprintf(k, sizeof k, "%s%s", key, sfx);
    if (isfinite(e.mean)) cJSON_AddNumberToObject(x, k, e.mean);
    else cJSON_AddNullToObject(x, k);
    snprintf(k, sizeof k, "%s%s_se", key, sfx);
    if (isfinite(e.se)) cJSON_AddNumberToObject(x, k, e.se);
    else if (!isfinite(e.mean)) cJSON_AddNullToObject(x, k);
}

static void add_grid_point(cJSON *x, const char *key, const char *sfx, const polmc_scene *s, int d)
{
    char k[64];
    snprintf(k, sizeof k, "%s%s_at", key, sfx);
    cJSON_AddStringToObject(x, k, s->det[d].name);
    snprintf(k, sizeof k, "%s%s_position", key, sfx);
    cJSON_AddItemToObject(x, k, cJSON_CreateDoubleArray(s->det[d].pos, 3));
}

/* Polarized keys bare, scalar ones with "_sca", as the faces' E_avg / E_avg_sca. */
static void add_grid_stats(cJSON *x, const polmc_scene *s, const polmc_grid_stats *o,
                           const char *sfx)
{
    add_grid_est(x, "E_avg", sfx, o->avg);
    add_grid_est(x, "E_min", sfx, o->min);
    add_grid_point(x, "E_min", sfx, s, o->min_at);
    add_grid_est(x, "E_max", sfx, o->max);
    add_grid_point(x, "E_max", sfx, s, o->max_at);
    add_grid_est(x, "U0", sfx, o->u0);
    add_grid_est(x, "U1", sfx, o->u1);
}

static void add_grids(cJSON *j, const polmc_scene *s, const polmc_results *r)
{
    static const char *const axis[] = { "x", "y", "z" };
    cJSON *arr = cJSON_AddArrayToObject(j, "grids");
    for (int g = 0; g < s->ngrid; g++) {
        const polmc_grid *gr = &s->grid[g];
        polmc_grid_summary m;
        polmc_grid_summarize(s, r, g, &m);
        cJSON *x = cJSON_CreateObject();
        cJSON_AddStringToObject(x, "name", gr->name);
        cJSON *pl = cJSON_AddObjectToObject(x, "plane");
        cJSON_AddStringToObject(pl, "axis", axis[gr->axis]);
        cJSON_AddNumberToObject(pl, "offset", gr->offset);
        if (gr->face >= 0) cJSON_AddStringToObject(x, "face", polmc_face_names[gr->face]);
        cJSON_AddItemToObject(x, "normal", vec3_json(gr->normal));
        const char *axes[2] = { axis[gr->u], axis[gr->v] };
        cJSON_AddItemToObject(x, "axes", cJSON_CreateStringArray(axes, 2));
        int count[2] = { gr->nx, gr->ny };
        cJSON_AddItemToObject(x, "count", cJSON_CreateIntArray(count, 2));
        double ru[2] = { gr->lo[0], gr->hi[0] }, rv[2] = { gr->lo[1], gr->hi[1] };
        cJSON *ext = cJSON_AddArrayToObject(x, "extent");
        cJSON_AddItemToArray(ext, cJSON_CreateDoubleArray(ru, 2));
        cJSON_AddItemToArray(ext, cJSON_CreateDoubleArray(rv, 2));
        cJSON_AddNumberToObject(x, "margin", gr->margin);
        cJSON_AddNumberToObject(x, "first_detector", gr->first);
        cJSON_AddNumberToObject(x, "points", gr->nx * gr->ny);
        add_grid_stats(x, s, &m.pol, "");
        add_grid_stats(x, s, &m.sca, "_sca");
        add_grid_est(x, "rel_diff", "", m.delta);
        cJSON_AddItemToArray(arr, x);
    }
}

/* A mean that may be undefined and its batch-means SE, each left out when
 * NaN (as the *_se_batch keys are): an undefined AoP is the rule in a room
 * without specular faces, not an accident for `null` to flag. */
static void add_batch_est(cJSON *o, const char *key, polmc_estimate e)
{
    char k[64];
    add_if_finite(o, key, e.mean);
    snprintf(k, sizeof k, "%s_se", key);
    add_if_finite(o, k, isfinite(e.mean) ? e.se : NAN);
}

/* The detector's polarization (METHOD §5.1): its frame's reference axis,
 * the Stokes components in that frame, DoP and AoP. */
/* Every check's value and verdict (true or false; the checks that could not
 * be made are listed apart: null means "undefined Δ" in this JSON). */
static cJSON *check_row_json(const polmc_check_row *q)
{
    cJSON *o = cJSON_CreateObject();
    add_if_finite(o, "rse", q->rse);
    add_if_finite(o, "rse_slope", q->rse_slope);
    add_if_finite(o, "vov", q->vov);
    add_if_finite(o, "vov_half", q->vov_half);
    add_if_finite(o, "fom_per_history", q->fom_per_history);
    add_if_finite(o, "fom_spread", q->fom_spread);
    add_if_finite(o, "fom_tolerance", q->fom_tol);
    add_if_finite(o, "batch_se_ratio", q->batch_ratio);
    add_if_finite(o, "batch_se_tolerance", q->batch_tol);
    add_if_finite(o, "tail_slope", q->tail.slope);
    add_if_finite(o, "tail_slope_se", q->tail.se);
    if (q->tail.n) cJSON_AddNumberToObject(o, "tail_histories", (double)q->tail.n);
    add_if_finite(o, "tail_floor", q->tail_floor);
    add_if_finite(o, "effective_histories", q->n_eff);
    cJSON *p = cJSON_AddObjectToObject(o, "pass");
    cJSON *na = cJSON_AddArrayToObject(o, "not_applicable");
    for (int k = 0; k < POLMC_CK_N; k++) {
        if (q->status[k] == POLMC_CK_NA) cJSON_AddItemToArray(na, cJSON_CreateString(polmc_check_names[k]));
        else cJSON_AddBoolToObject(p, polmc_check_names[k], q->status[k] == POLMC_CK_PASS);
    }
    return o;
}

static void add_det_checks(cJSON *x, const polmc_det_checks *c)
{
    cJSON *o = cJSON_AddObjectToObject(x, "checks");
    cJSON_AddBoolToObject(o, "passed", c->passed);
    cJSON_AddItemToObject(o, "E_pol", check_row_json(&c->q[0]));
    cJSON_AddItemToObject(o, "E_sca", check_row_json(&c->q[1]));
    cJSON *causes = cJSON_AddArrayToObject(o, "causes");
    if (c->causes & POLMC_CAUSE_NEAR_WALL) cJSON_AddItemToArray(causes, cJSON_CreateString("near_wall"));
    if (c->causes & POLMC_CAUSE_FEW) cJSON_AddItemToArray(causes, cJSON_CreateString("few_histories"));
    if (isfinite(c->wall_distance)) cJSON_AddNumberToObject(o, "wall_distance", c->wall_distance);
}

static void add_det_stokes(cJSON *x, const polmc_detector *det, const polmc_det_result *o)
{
    double ref[3];
    polmc_detector_reference(det, ref);
    cJSON_AddItemToObject(x, "reference", vec3_json(ref));
    add_est(x, "S_Q", o->S_Q);
    add_est(x, "S_U", o->S_U);
    add_est(x, "S_V", o->S_V);
    add_batch_est(x, "dop", o->dop);
    add_batch_est(x, "aop_deg", o->aop_deg);
}

/* The high-score tail's counts (METHOD §8.4): "tail": {"exp": e, "pol": [...],
 * "sca": [...]}, all POLMC_TAIL_BINS bins of TOT_POL and TOT_SCA above 2^e
 * (exp null and zeros where the detector has no threshold), as exact
 * integer tokens. */
static void add_det_tail(cJSON *x, const polmc_det_result *o)
{
    cJSON *t = cJSON_AddObjectToObject(x, "tail");
    if (o->tail_exp == POLMC_TAIL_OFF) cJSON_AddNullToObject(t, "exp");
    else cJSON_AddNumberToObject(t, "exp", o->tail_exp);
    const char *rows[POLMC_TAIL_ROWS] = { "pol", "sca" };
    for (int row = 0; row < POLMC_TAIL_ROWS; row++) {
        cJSON *a = cJSON_AddArrayToObject(t, rows[row]);
        for (int j = 0; j < POLMC_TAIL_BINS; j++) {
            char n[24];
            snprintf(n, sizeof n, "%llu", (unsigned long long)o->tail[row * POLMC_TAIL_BINS + j]);
            cJSON_AddItemToArray(a, cJSON_CreateRaw(n));
        }
    }
}

cJSON *polmc_report_json(const polmc_scene *s, const polmc_results *r, const cJSON *scene_tree)
{
    cJSON *j = cJSON_CreateObject();
    cJSON_AddStringToObject(j, "version", POLMC_VERSION);
    cJSON_AddStringToObject(j, "commit", POLMC_COMMIT);
    cJSON_AddStringToObject(j, "engine", r->engine);
    cJSON_AddStringToObject(j, "device", r->device);
    cJSON_AddNumberToObject(j, "photons", (double)r->photons);
    /* A cJSON number is a double, which would round seeds above 2^53 to
     * another stream: the seed is written as its exact integer token. */
    char seed[24];
    snprintf(seed, sizeof seed, "%llu", (unsigned long long)r->seed);
    cJSON_AddRawToObject(j, "seed", seed);
    cJSON_AddBoolToObject(j, "partial", r->partial);
    cJSON_AddStringToObject(j, "stop_reason", r->stop_reason);
    cJSON_AddNumberToObject(j, "seconds", r->seconds);
    cJSON_AddNumberToObject(j, "histories_per_second",
                            r->seconds > 0 ? (double)r->photons / r->seconds : 0);
    add_est(j, "events_per_history", r->events_per_history);
    cJSON_AddNumberToObject(j, "truncated_histories", (double)r->truncated_histories);
    cJSON_AddNumberToObject(j, "image_order", s->image_order);
    cJSON_AddNumberToObject(j, "batches", r->nbatch);
    if (r->checks) {
        cJSON *ck = cJSON_AddObjectToObject(j, "checks");
        cJSON_AddNumberToObject(ck, "detectors_failed", polmc_checks_failed(r->checks, s->ndet));
        cJSON_AddBoolToObject(ck, "target_met_with_checks_failing", r->target_met_checks_failed);
        cJSON *cr = cJSON_AddObjectToObject(ck, "criteria");
        cJSON_AddStringToObject(cr, "rse", "RSE <= 0.05");
        cJSON_AddStringToObject(cr, "rse_trend", "d ln RSE / d ln N in [-0.75, -0.25] over the last half");
        cJSON_AddStringToObject(cr, "vov", "VOV <= 0.1 (batch estimate)");
        cJSON_AddStringToObject(cr, "vov_trend", "not (VOV(N) > 2 VOV(N/2) and VOV(N) > 0.01)");
        cJSON_AddStringToObject(cr, "fom", "|F_k/F - 1| <= fom_tolerance over the last half, F = 1/(RSE^2 N)");
        cJSON_AddStringToObject(cr, "batch_se", "|SE_batch/SE - 1| <= batch_se_tolerance");
        cJSON_AddStringToObject(cr, "tail", "Pareto slope of the largest scores' pdf >= 3");
        cJSON_AddStringToObject(cr, "source", "docs/METHOD.md section 8.5");
    }
    add_series(j, s, r);
    cJSON_AddBoolToObject(j, "delta_zero_by_construction", polmc_scene_delta_zero(s));
    cJSON *units = cJSON_AddObjectToObject(j, "units");
    cJSON_AddStringToObject(units, "E", "lx");
    cJSON_AddStringToObject(units, "rel_diff", "fraction");
    cJSON_AddStringToObject(units, "flux", "lm");
    cJSON_AddStringToObject(units, "absorbed", "lm");
    cJSON_AddStringToObject(units, "length", "m");
    cJSON_AddStringToObject(units, "seconds", "s");
    cJSON_AddStringToObject(units, "S_Q", "lx");
    cJSON_AddStringToObject(units, "dop", "fraction");
    cJSON_AddStringToObject(units, "aop_deg", "deg");
    cJSON_AddStringToObject(units, "note", "E in lx and fluxes in lm when source.flux is in lm; "
                                           "with the default flux 1, per unit of source flux");
    cJSON_AddNumberToObject(j, "flux", s->source.flux);
    add_est(j, "absorbed_total", r->absorbed_total);
    add_est(j, "absorbed_total_sca", r->absorbed_total_sca);
    cJSON *dets = cJSON_AddArrayToObject(j, "detectors");
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *o = &r->det[d];
        cJSON *x = cJSON_CreateObject();
        cJSON_AddStringToObject(x, "name", s->det[d].name);
        cJSON_AddItemToObject(x, "position", vec3_json(s->det[d].pos));
        cJSON_AddItemToObject(x, "normal", vec3_json(s->det[d].normal));
        add_est(x, "E_pol", o->E_pol);
        add_est(x, "E_sca", o->E_sca);
        if (delta_defined(o)) {
            add_est(x, "rel_diff", o->rel_diff);
        } else {   /* undefined: E_sca = 0 */
            cJSON_AddNullToObject(x, "rel_diff");
            cJSON_AddNullToObject(x, "rel_diff_se");
        }
        add_est(x, "E_direct", o->direct);
        add_est(x, "E_images", o->images_pol);
        add_est(x, "E_images_sca", o->images_sca);
        add_est(x, "E_diffuse", o->diffuse_pol);
        add_est(x, "E_diffuse_sca", o->diffuse_sca);
        add_det_series(x, s, o);
        add_if_finite(x, "E_pol_se_batch", o->E_pol_batch_se);
        add_if_finite(x, "E_sca_se_batch", o->E_sca_batch_se);
        add_if_finite(x, "rel_diff_se_batch", delta_defined(o) ? o->rel_diff_batch_se : NAN);
        add_det_stokes(x, &s->det[d], o);
        add_det_tail(x, o);
        cJSON_AddNumberToObject(x, "figure_of_merit", polmc_figure_of_merit(o, r->seconds));
        if (r->checks) add_det_checks(x, &r->checks[d]);
        cJSON_AddItemToArray(dets, x);
    }
    cJSON *faces = cJSON_AddArrayToObject(j, "faces");
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_face_result *o = &r->face[f];
        cJSON *x = cJSON_CreateObject();
        cJSON_AddStringToObject(x, "name", polmc_face_names[f]);
        cJSON_AddStringToObject(x, "material", s->face[f].name);
        cJSON_AddStringToObject(x, "specular_model", model_name(&s->face[f]));
        add_est(x, "E_avg", o->E_avg_pol);
        add_est(x, "E_avg_sca", o->E_avg_sca);
        add_est(x, "absorbed", o->absorbed_pol);
        add_est(x, "absorbed_sca", o->absorbed_sca);
        cJSON_AddItemToArray(faces, x);
    }
    if (s->ngrid) add_grids(j, s, r);
    if (scene_tree) cJSON_AddItemToObject(j, "scene", cJSON_Duplicate(scene_tree, 1));
    return j;
}

/* The run's metadata as '#' comment lines (CSV readers: skip lines that start with '#'). */
static size_t csv_meta(char *buf, size_t cap, const polmc_scene *s, const polmc_results *r)
{
    return (size_t)snprintf(
        buf, cap,
        "# polmc %s (commit %s); engine %s; device %s\n"
        "# photons %llu; seed %llu; seconds %.6g; stop_reason %s; partial %s; image_series %s, "
        "image_order %d\n"
        "# units: E lx (source.flux %.6g, in lm), absorbed flux lm, position m; rel_diff = "
        "E_pol/E_sca - 1 as a fraction (not %%), empty where E_sca = 0\n",
        POLMC_VERSION, POLMC_COMMIT, r->engine, r->device, (unsigned long long)r->photons,
        (unsigned long long)r->seed, r->seconds, r->stop_reason, r->partial ? "true" : "false",
        s->image_series == POLMC_SERIES_STOCHASTIC ? "stochastic" : "deterministic",
        s->image_order, s->source.flux);
}

void polmc_csv_field(char *out, size_t n, const char *name)
{
    if (!strpbrk(name, ",\"\r\n")) {
        snprintf(out, n, "%s", name);
        return;
    }
    size_t k = 0;
    if (n < 3) {
        if (n) out[0] = '\0';
        return;
    }
    out[k++] = '"';
    for (const char *c = name; *c && k + 3 < n; c++) {
        if (*c == '"') out[k++] = '"';
        out[k++] = *c;
    }
    out[k++] = '"';
    out[k] = '\0';
}

/* A CSV field: empty where the value is undefined or missing (NaN). */
static int csv_num(char *b, size_t n, const char *fmt, double v)
{
    return isfinite(v) ? snprintf(b, n, fmt, v) : snprintf(b, n, "%s", "");
}

/* The polarization columns near the end of a detector row. */
static size_t csv_stokes(char *b, size_t n, const polmc_det_result *o)
{
    double v[10] = { o->S_Q.mean, o->S_Q.se, o->S_U.mean, o->S_U.se, o->S_V.mean, o->S_V.se,
                     o->dop.mean, o->dop.se, o->aop_deg.mean, o->aop_deg.se };
    size_t len = 0;
    for (int i = 0; i < 10 && len < n; i++) {
        len += (size_t)csv_num(b + len, n - len, i % 2 ? "%.4g" : "%.10g", v[i]);
        if (len < n) len += (size_t)snprintf(b + len, n - len, ",");
    }
    return len;
}

/* The checks column: ok, n/a, or FAIL: and the failed checks' names joined
 * by ';' (no comma, no quoting needed); empty without checks.  Ends the row. */
static size_t csv_checks(char *b, size_t n, const polmc_det_checks *c)
{
    size_t len = 0;
    if (c) {
        int applied = 0, failed = 0;
        for (int k = 0; k < POLMC_CK_N; k++) {
            int st0 = c->q[0].status[k], st1 = c->q[1].status[k];
            applied += st0 != POLMC_CK_NA || st1 != POLMC_CK_NA;
            if ((st0 == POLMC_CK_FAIL || st1 == POLMC_CK_FAIL) && len < n)
                len += (size_t)snprintf(b + len, n - len, "%s%s", failed++ ? ";" : "FAIL:",
                                        polmc_check_names[k]);
        }
        if (!failed && len < n) len += (size_t)snprintf(b + len, n - len, applied ? "ok" : "n/a");
    }
    if (len < n) len += (size_t)snprintf(b + len, n - len, "\n");
    return len;
}

char *polmc_report_csv(const polmc_scene *s, const polmc_results *r)
{
    size_t cap = 2048 + (size_t)s->ndet * 1536, len = 0; /* a row is < 1000 chars: names ≤ 63 */
    char *buf = malloc(cap);
    if (!buf) return NULL;
    len += csv_meta(buf, cap, s, r);
    len += (size_t)snprintf(buf + len, cap - len,
                            "detector,x,y,z,nx,ny,nz,E_pol,E_pol_se,E_sca,E_sca_se,rel_diff,rel_diff_se,"
                            "E_direct,E_direct_se,E_images,E_images_se,E_diffuse,E_diffuse_se,"
                            "S_Q,S_Q_se,S_U,S_U_se,S_V,S_V_se,dop,dop_se,aop_deg,aop_deg_se,checks\n");
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *o = &r->det[d];
        const double *p = s->det[d].pos, *nv = s->det[d].normal;
        char delta[64] = ",", name[2 * POLMC_NAME_MAX + 3];
        polmc_csv_field(name, sizeof name, s->det[d].name);
        if (delta_defined(o))
            snprintf(delta, sizeof delta, "%.8g,%.4g", o->rel_diff.mean, o->rel_diff.se);
        len += (size_t)snprintf(buf + len, cap - len,
                                "%s,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.10g,%.4g,%.10g,%.4g,%s,%.10g,%.4g,"
                                "%.10g,%.4g,%.10g,%.4g,",
                                name, p[0], p[1], p[2], nv[0], nv[1], nv[2], o->E_pol.mean,
                                o->E_pol.se, o->E_sca.mean, o->E_sca.se, delta, o->direct.mean,
                                o->direct.se, o->images_pol.mean, o->images_pol.se,
                                o->diffuse_pol.mean, o->diffuse_pol.se);
        len += csv_stokes(buf + len, cap - len, o);
        len += csv_checks(buf + len, cap - len, r->checks ? &r->checks[d] : NULL);
    }
    return buf;
}

char *polmc_report_faces_csv(const polmc_scene *s, const polmc_results *r)
{
    size_t cap = 4096, len = 0;
    char *buf = malloc(cap);
    if (!buf) return NULL;
    len += csv_meta(buf, cap, s, r);
    len += (size_t)snprintf(buf + len, cap - len,
                            "face,material,E_avg,E_avg_se,E_avg_sca,E_avg_sca_se,absorbed,"
                            "absorbed_se,absorbed_sca,absorbed_sca_se\n");
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_face_result *o = &r->face[f];
        len += (size_t)snprintf(buf + len, cap - len,
                                "%s,%s,%.10g,%.4g,%.10g,%.4g,%.10g,%.4g,%.10g,%.4g\n",
                                polmc_face_names[f], s->face[f].name, o->E_avg_pol.mean,
                                o->E_avg_pol.se, o->E_avg_sca.mean, o->E_avg_sca.se,
                                o->absorbed_pol.mean, o->absorbed_pol.se, o->absorbed_sca.mean,
                                o->absorbed_sca.se);
    }
    return buf;
}

