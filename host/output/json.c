/* The results as JSON (--json); see report.h and docs/OUTPUTS.md. */
#include <math.h>
#include <stdio.h>
#include "stats/checks.h"
#include "stats/grid.h"
#include "physics/image_tail.h"
#include "output/report.h"
#include "output/report_internal.h"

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
        if (gr->source) cJSON_AddStringToObject(x, "source", s->sources[gr->source - 1].name);
        if (gr->obstacle) cJSON_AddStringToObject(x, "obstacle", s->obstacles[gr->obstacle - 1].name);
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
        if (s->nobstacles > 0)   /* read 0 and left out of the summary */
            cJSON_AddNumberToObject(x, "points_in_obstacles", gr->nx * gr->ny - m.pol.points);
        add_grid_stats(x, s, &m.pol, "");
        add_grid_stats(x, s, &m.sca, "_sca");
        add_grid_est(x, "rel_diff", "", m.delta);
        /* how the SEs of E_avg, U0, U1 and rel_diff were found (METHOD §8.2) */
        cJSON_AddStringToObject(x, "se_method", m.se_bound ? "bound_from_points" : "batch_means");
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
    add_if_finite(o, "rse_slope_tolerance", q->rse_slope_tol);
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
    add_if_finite(o, "tail_p_value", q->tail_p);
    add_if_finite(o, "tail_alpha", q->tail_alpha);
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
    cJSON_AddStringToObject(j, "precision", r->precision);
    cJSON_AddStringToObject(j, "kernel", r->kernel);
    cJSON_AddStringToObject(j, "scene_hash", r->scene_hash);
    cJSON_AddNumberToObject(j, "photons", (double)r->photons);
    /* A cJSON number is a double, which would round seeds above 2^53 to
     * another stream: the seed is written as its exact integer token. */
    char seed[24];
    snprintf(seed, sizeof seed, "%llu", (unsigned long long)r->seed);
    cJSON_AddRawToObject(j, "seed", seed);
    cJSON_AddBoolToObject(j, "partial", r->partial);
    cJSON_AddStringToObject(j, "stop_reason", r->stop_reason);
    cJSON_AddNumberToObject(j, "seconds", r->seconds);
    cJSON_AddNumberToObject(j, "setup_seconds", r->setup_seconds);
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
        cJSON_AddStringToObject(cr, "rse_trend", "|d ln RSE / d ln N + 0.5| <= rse_slope_tolerance over the last half");
        cJSON_AddStringToObject(cr, "vov", "VOV <= 0.1 (batch estimate)");
        cJSON_AddStringToObject(cr, "vov_trend", "not (VOV(N) > 2 VOV(N/2) and VOV(N) > 0.01)");
        cJSON_AddStringToObject(cr, "fom", "|F_k/F - 1| <= fom_tolerance over the last half, F = 1/(RSE^2 N)");
        cJSON_AddStringToObject(cr, "batch_se", "|SE_batch/SE - 1| <= batch_se_tolerance");
        cJSON_AddStringToObject(cr, "tail", "the Pareto slope of the largest scores' pdf not significantly below 3: tail_p_value >= tail_alpha");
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
    if (s->nsources > 0) {
        /* the sources' fluxes; with per_source, the detectors and grids
         * named SOURCE:NAME (and "source": SOURCE) are their contributions */
        cJSON *srcs = cJSON_AddArrayToObject(j, "sources");
        for (int k = 0; k < s->nsources; k++) {
            const polmc_source *src = &s->sources[k];
            cJSON *x = cJSON_CreateObject();
            cJSON_AddStringToObject(x, "name", src->name);
            cJSON_AddStringToObject(x, "type", src->type == POLMC_SOURCE_DISK ? "disk" : "photometric");
            if (src->type == POLMC_SOURCE_PHOTOMETRIC) cJSON_AddStringToObject(x, "file", src->file);
            cJSON_AddNumberToObject(x, "flux", src->flux);
            cJSON_AddItemToArray(srcs, x);
        }
        cJSON_AddBoolToObject(j, "per_source", s->per_source != 0);
    }
    add_est(j, "absorbed_total", r->absorbed_total);
    add_est(j, "absorbed_total_sca", r->absorbed_total_sca);
    if (s->nobstacles > 0) {   /* the part of the total that the obstacles absorb */
        add_est(j, "absorbed_obstacles", r->absorbed_obstacles);
        add_est(j, "absorbed_obstacles_sca", r->absorbed_obstacles_sca);
    }
    cJSON *dets = cJSON_AddArrayToObject(j, "detectors");
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *o = &r->det[d];
        cJSON *x = cJSON_CreateObject();
        cJSON_AddStringToObject(x, "name", s->det[d].name);
        if (s->det[d].source) cJSON_AddStringToObject(x, "source", s->sources[s->det[d].source - 1].name);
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
