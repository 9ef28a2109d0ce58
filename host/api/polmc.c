/* The public API (include/polmc/polmc.h) over the library's modules: the
 * scene document is the cJSON tree that scene/scene_json.h edits and
 * validates; a run is what `polmc run` did before the command line became a
 * client of this file: build the scene, set up the engine (scale/
 * engine_setup.h), run the batch loop (scale/runner.h), keep the results and
 * turn them into plain structs and the output formats (output/report.h). */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cjson/cJSON.h>
#include "polmc/polmc.h"
#include "api/api_internal.h"
#include "engines/opencl/engine_opencl.h"
#include "output/plot.h"
#include "output/report.h"
#include "physics/image_tail.h"
#include "scale/checkpoint.h"
#include "scale/engine_setup.h"
#include "scale/mpi_run.h"
#include "scale/runner.h"
#include "scene/scene_json.h"
#include "stats/checks.h"
#include "stats/grid.h"
#include "util/files.h"
#include "util/clock.h"

struct polmc_result {
    polmc_scene s;
    cJSON *tree;                 /* the effective scene, for the JSON's "scene" */
    polmc_results r;
    polmc_run_summary summary;
    polmc_detector_values *det;  /* [s.ndet] */
    polmc_face_values face[POLMC_NFACES];
    polmc_grid_values *grid;     /* [s.ngrid] */
    double *coords;              /* the grids' u and v coordinates */
};

const char *polmc_version(void) { return POLMC_VERSION; }
const char *polmc_commit(void) { return POLMC_COMMIT; }
int polmc_api_version(void) { return POLMC_API_VERSION; }
void polmc_free(void *p) { free(p); }

/* ---- scene documents ------------------------------------------------------------ */

static polmc_scene_doc *doc_of(cJSON *tree, polmc_error *err)
{
    if (!tree) return NULL;
    polmc_scene_doc *d = malloc(sizeof *d);
    if (!d) {
        cJSON_Delete(tree);
        return polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
    }
    polmc_scene_fill_defaults(tree);
    d->tree = tree;
    d->base = NULL;
    return d;
}

/* The folder part of path ("dir/x.json" -> "dir"; "x.json" -> NULL). */
static int set_base(polmc_scene_doc *d, const char *path, polmc_error *err)
{
    const char *slash = path ? strrchr(path, '/') : NULL;
    if (!slash) return 0;
    size_t n = slash == path ? 1 : (size_t)(slash - path);
    d->base = malloc(n + 1);
    if (!d->base) {
        polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
        return -1;
    }
    memcpy(d->base, path, n);
    d->base[n] = '\0';
    return 0;
}

polmc_scene_doc *polmc_scene_doc_builtin(polmc_error *err)
{
    polmc_api_clear(err);
    cJSON *t = polmc_scene_builtin();
    if (!t) return polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
    return doc_of(t, err);
}

polmc_scene_doc *polmc_scene_doc_parse(const char *text, size_t len, const char *name,
                                       polmc_error *err)
{
    polmc_api_clear(err);
    char msg[POLMC_ERROR_MAX];
    if (!text) return polmc_api_error(err, POLMC_ERR_INPUT, "%s: no text", name ? name : "scene");
    cJSON *t = polmc_scene_parse(text, len, name ? name : "scene", msg, sizeof msg);
    if (!t) return polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
    return doc_of(t, err);
}

polmc_scene_doc *polmc_scene_doc_read(const char *path, polmc_error *err)
{
    polmc_api_clear(err);
    char msg[POLMC_ERROR_MAX];
    if (!path) return polmc_api_error(err, POLMC_ERR_INPUT, "scene file: no path");
    cJSON *t = polmc_scene_read_file(path, msg, sizeof msg);
    if (!t) return polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
    polmc_scene_doc *d = doc_of(t, err);
    if (d && set_base(d, path, err) != 0) {
        polmc_scene_doc_free(d);
        return NULL;
    }
    return d;
}

polmc_scene_doc *polmc_scene_doc_copy(const polmc_scene_doc *doc, polmc_error *err)
{
    polmc_api_clear(err);
    if (!doc) return polmc_api_error(err, POLMC_ERR_INPUT, "scene: none given");
    cJSON *t = cJSON_Duplicate(doc->tree, 1);
    if (!t) return polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
    polmc_scene_doc *d = doc_of(t, err);
    if (d && doc->base) {
        d->base = strdup(doc->base);
        if (!d->base) {
            polmc_scene_doc_free(d);
            return polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
        }
    }
    return d;
}

void polmc_scene_doc_free(polmc_scene_doc *doc)
{
    if (!doc) return;
    cJSON_Delete(doc->tree);
    free(doc->base);
    free(doc);
}

int polmc_scene_doc_set(polmc_scene_doc *doc, const char *assignment, polmc_error *err)
{
    polmc_api_clear(err);
    char msg[POLMC_ERROR_MAX];
    if (!doc || !assignment) {
        polmc_api_error(err, POLMC_ERR_INPUT, "--set: expects PATH=VALUE");
        return POLMC_ERR_INPUT;
    }
    if (polmc_scene_set(doc->tree, assignment, msg, sizeof msg) != 0) {
        polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
        return POLMC_ERR_INPUT;
    }
    return 0;
}

int polmc_scene_doc_check(const polmc_scene_doc *doc, polmc_error *err)
{
    polmc_api_clear(err);
    polmc_scene s;
    if (polmc_api_build(doc, &s, NULL, err) != 0) return err ? err->code : POLMC_ERR_INPUT;
    polmc_scene_free(&s);
    return 0;
}

char *polmc_scene_doc_json(const polmc_scene_doc *doc, int pretty, polmc_error *err)
{
    polmc_api_clear(err);
    polmc_scene s;
    cJSON *tree;
    if (polmc_api_build(doc, &s, &tree, err) != 0) return NULL;
    char *text = pretty ? cJSON_Print(tree) : cJSON_PrintUnformatted(tree);
    cJSON_Delete(tree);
    polmc_scene_free(&s);
    if (!text) return polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
    return text;
}

int polmc_scene_doc_warnings(const polmc_scene_doc *doc, polmc_message_fn fn, void *ctx)
{
    polmc_scene s;
    if (polmc_api_build(doc, &s, NULL, NULL) != 0) return 0;
    polmc_api_capture c;
    int n = 0;
    if (polmc_api_capture_open(&c)) {
        polmc_scene_warn(c.f, &s);
        char *text = polmc_api_capture_close(&c);
        n = polmc_api_forward(text, fn, ctx);
        free(text);
    }
    polmc_scene_free(&s);
    return n;
}

static int count_of(const polmc_scene_doc *doc, int grids)
{
    polmc_scene s;
    if (polmc_api_build(doc, &s, NULL, NULL) != 0) return -1;
    int n = grids ? s.ngrid : s.ndet;
    polmc_scene_free(&s);
    return n;
}

int polmc_scene_doc_detector_count(const polmc_scene_doc *doc) { return count_of(doc, 0); }
int polmc_scene_doc_grid_count(const polmc_scene_doc *doc) { return count_of(doc, 1); }

int polmc_scene_doc_check_plot(const polmc_scene_doc *doc, const char *dir, polmc_error *err)
{
    polmc_api_clear(err);
    polmc_scene s;
    char msg[POLMC_ERROR_MAX];
    if (polmc_api_build(doc, &s, NULL, err) != 0) return err ? err->code : POLMC_ERR_INPUT;
    int rc = polmc_plot_prepare(dir, &s, msg, sizeof msg);
    polmc_scene_free(&s);
    if (rc != 0) {
        polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
        return POLMC_ERR_INPUT;
    }
    return 0;
}

char *polmc_scene_doc_kernel_source(const polmc_scene_doc *doc, int generic, int double_precision,
                                    size_t constant_limit, int gpu, polmc_error *err)
{
    polmc_api_clear(err);
    polmc_scene s;
    char msg[POLMC_ERROR_MAX];
    if (polmc_api_build(doc, &s, NULL, err) != 0) return NULL;
    polmc_cl_options o;
    memset(&o, 0, sizeof o);
    o.generic = generic;
    o.double_precision = double_precision;
    char *src = polmc_cl_generate_source(&s, &o, constant_limit ? constant_limit : 65536, gpu, msg,
                                         sizeof msg);
    polmc_scene_free(&s);
    if (!src) return polmc_api_error(err, POLMC_ERR_RUN, "%s", msg);
    return src;
}

/* ---- runs ------------------------------------------------------------------------- */

void polmc_run_options_init(polmc_run_options *o)
{
    memset(o, 0, sizeof *o);
    o->seed = 1;
    o->checkpoint_every = 5;
}

static void say(const polmc_run_options *o, const char *line)
{
    if (o->message) o->message(o->message_ctx, line);
}

/* Enormous image orders or detector counts are allowed, but their cost is
 * said up front: the image chains (METHOD §5) visit every image of order
 * 1..K of every detector at every collision (the reference engine does so
 * even when every face has a = 0 and they add nothing). */
static void warn_cost(const polmc_scene *s, int reference, const polmc_run_options *o)
{
    if (s->image_order == 0) return;
    double K = s->image_order;
    double images = (2 * K + 1) * (2 * K * K + 2 * K + 3) / 3 - 1;
    double paths = images * s->ndet;
    double builtin = 62.0 * 9;   /* 9 detectors, order 3 */
    if (paths <= 50000) return;
    int useless = !polmc_scene_has_mirror(s);
    if (useless && !reference) return;
    char line[POLMC_ERROR_MAX];
    snprintf(line, sizeof line,
             "polmc: warning: estimator.image_order %d with %d detector%s: %.3g image paths at "
             "every collision, ~%.0fx the work per history of the built-in scene; %s",
             s->image_order, s->ndet, s->ndet == 1 ? "" : "s", paths, paths / builtin,
             useless ? "no face is a smooth mirror (a = 0 or rough), so set estimator.image_order=0"
                     : "expect a slow run");
    say(o, line);
}

static int check_options(const polmc_run_options *o, polmc_cl_options *cl, polmc_error *err)
{
    memset(cl, 0, sizeof *cl);
    if (o->engine && strcmp(o->engine, "reference") && strcmp(o->engine, "opencl")) {
        polmc_api_error(err, POLMC_ERR_INPUT, "engine: '%s' is not one of reference, opencl", o->engine);
        return POLMC_ERR_INPUT;
    }
    if (o->precision && strcmp(o->precision, "float") && strcmp(o->precision, "double")) {
        polmc_api_error(err, POLMC_ERR_INPUT, "precision: '%s' is not one of float, double",
                  o->precision);
        return POLMC_ERR_INPUT;
    }
    if (o->photons > POLMC_MAX_PHOTONS) {
        polmc_api_error(err, POLMC_ERR_INPUT,
                  "photons: %llu is absurd (at most 1e14); use target_rse or time_limit",
                  (unsigned long long)o->photons);
        return POLMC_ERR_INPUT;
    }
    const double rules[3] = { o->target_rse, o->target_delta_se, o->time_limit };
    const char *names[3] = { "target_rse", "target_delta_se", "time_limit" };
    for (int i = 0; i < 3; i++)
        if (!(rules[i] >= 0) || !isfinite(rules[i])) {
            polmc_api_error(err, POLMC_ERR_INPUT, "%s: must be a positive number or 0 (off)", names[i]);
            return POLMC_ERR_INPUT;
        }
    if ((o->checkpoint || o->resume) && !(o->checkpoint_every > 0 && isfinite(o->checkpoint_every))) {
        polmc_api_error(err, POLMC_ERR_INPUT, "checkpoint_every: must be a positive number of seconds");
        return POLMC_ERR_INPUT;
    }
    if (polmc_api_engine_options(cl, o->engine_options, o->n_engine_options, err) != 0)
        return POLMC_ERR_INPUT;
    cl->device = o->device;
    cl->generic = o->generic;
    cl->double_precision = o->precision && !strcmp(o->precision, "double");
    return 0;
}

static void result_free(polmc_result *res)
{
    if (!res) return;
    polmc_results_free(&res->r);
    polmc_scene_free(&res->s);
    cJSON_Delete(res->tree);
    free(res->det);
    free(res->grid);
    free(res->coords);
    free(res);
}

void polmc_result_free(polmc_result *r) { result_free(r); }

static polmc_value value_of(polmc_estimate e)
{
    polmc_value v = { e.mean, e.se };
    return v;
}

/* The plain structs of the public header from the internal results. */
static int fill_public(polmc_result *res)
{
    const polmc_scene *s = &res->s;
    const polmc_results *r = &res->r;
    polmc_run_summary *u = &res->summary;
    u->engine = r->engine;
    u->precision = r->precision;
    u->kernel = r->kernel;
    u->scene_hash = r->scene_hash;
    u->device = r->device;
    u->photons = r->photons;
    u->seed = r->seed;
    u->seconds = r->seconds;
    u->setup_seconds = r->setup_seconds;
    u->partial = r->partial;
    u->stop_reason = r->stop_reason;
    u->truncated_histories = r->truncated_histories;
    u->events_per_history = value_of(r->events_per_history);
    u->flux = s->source.flux;
    u->absorbed_total = value_of(r->absorbed_total);
    u->absorbed_total_sca = value_of(r->absorbed_total_sca);
    u->absorbed_obstacles = value_of(r->absorbed_obstacles);
    u->absorbed_obstacles_sca = value_of(r->absorbed_obstacles_sca);
    u->detectors = s->ndet;
    u->grids = s->ngrid;
    u->faces = POLMC_NFACES;
    u->checks_failed = r->checks ? polmc_checks_failed(r->checks, s->ndet) : 0;
    u->batches = r->nbatch;
    res->det = calloc((size_t)(s->ndet > 0 ? s->ndet : 1), sizeof *res->det);
    res->grid = calloc((size_t)(s->ngrid > 0 ? s->ngrid : 1), sizeof *res->grid);
    size_t ncoord = 1;
    for (int g = 0; g < s->ngrid; g++) ncoord += (size_t)s->grid[g].nx + (size_t)s->grid[g].ny;
    res->coords = malloc(ncoord * sizeof *res->coords);
    if (!res->det || !res->grid || !res->coords) return -1;
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *o = &r->det[d];
        polmc_detector_values *v = &res->det[d];
        v->name = s->det[d].name;
        memcpy(v->position, s->det[d].pos, sizeof v->position);
        memcpy(v->normal, s->det[d].normal, sizeof v->normal);
        polmc_detector_reference(&s->det[d], v->reference);
        v->E_pol = value_of(o->E_pol);
        v->E_sca = value_of(o->E_sca);
        v->delta = value_of(o->rel_diff);
        if (o->E_sca.mean == 0) v->delta.value = v->delta.se = NAN;
        v->E_direct = value_of(o->direct);
        v->E_images = value_of(o->images_pol);
        v->E_images_sca = value_of(o->images_sca);
        v->E_diffuse = value_of(o->diffuse_pol);
        v->E_diffuse_sca = value_of(o->diffuse_sca);
        v->S_Q = value_of(o->S_Q);
        v->S_U = value_of(o->S_U);
        v->S_V = value_of(o->S_V);
        v->dop = value_of(o->dop);
        v->aop_deg = value_of(o->aop_deg);
        v->E_pol_batch_se = o->E_pol_batch_se;
        v->E_sca_batch_se = o->E_sca_batch_se;
        v->delta_batch_se = o->rel_diff_batch_se;
        v->checks_passed = r->checks && polmc_checks_applicable(r->batches) ? r->checks[d].passed : -1;
        v->grid = polmc_scene_grid_of(s, d);
    }
    for (int f = 0; f < POLMC_NFACES; f++) {
        polmc_face_values *v = &res->face[f];
        v->name = polmc_face_names[f];
        v->E_avg_pol = value_of(r->face[f].E_avg_pol);
        v->E_avg_sca = value_of(r->face[f].E_avg_sca);
        v->absorbed_pol = value_of(r->face[f].absorbed_pol);
        v->absorbed_sca = value_of(r->face[f].absorbed_sca);
    }
    double *c = res->coords;
    for (int g = 0; g < s->ngrid; g++) {
        const polmc_grid *G = &s->grid[g];
        polmc_grid_values *v = &res->grid[g];
        v->name = G->name;
        v->axis = G->axis;
        v->u_axis = G->u;
        v->v_axis = G->v;
        v->offset = G->offset;
        v->nu = G->nx;
        v->nv = G->ny;
        v->first_detector = G->first;
        for (int i = 0; i < G->nx; i++) c[i] = s->det[G->first + i].pos[G->u];
        v->u = c, c += G->nx;
        for (int j = 0; j < G->ny; j++) c[j] = s->det[G->first + j * G->nx].pos[G->v];
        v->v = c, c += G->ny;
        polmc_grid_summary sm;
        polmc_grid_summarize(s, r, g, &sm);
        v->E_avg_pol = value_of(sm.pol.avg);
        v->E_avg_sca = value_of(sm.sca.avg);
        v->delta_avg = value_of(sm.delta);
        v->u0_pol = value_of(sm.pol.u0);
        v->u1_pol = value_of(sm.pol.u1);
        v->E_min_pol = value_of(sm.pol.min);
        v->E_max_pol = value_of(sm.pol.max);
    }
    return 0;
}

polmc_result *polmc_run_scene(const polmc_scene_doc *doc, const polmc_run_options *o,
                              polmc_error *err)
{
    polmc_api_clear(err);
    const double t_start = polmc_now();   /* a time limit counts from here: the setup too */
    polmc_run_options defaults;
    if (!o) polmc_run_options_init(&defaults), o = &defaults;
    polmc_cl_options cl;
    if (check_options(o, &cl, err) != 0) return NULL;
    polmc_result *res = calloc(1, sizeof *res);
    if (!res) return polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
    if (polmc_api_build(doc, &res->s, &res->tree, err) != 0) {
        free(res);
        return NULL;
    }
    polmc_scene *s = &res->s;
    polmc_scene_resolve_tail_ratio(s);   /* "auto": chosen once, read by both engines */
    int ruled = o->target_rse > 0 || o->target_delta_se > 0 || o->time_limit > 0;
    uint64_t photons = o->photons ? o->photons : (ruled ? POLMC_MAX_PHOTONS : 100000);
    int root = !o->mpi || polmc_mpi_rank() == 0;
    int reference = o->engine && !strcmp(o->engine, "reference");
    if (root) {
        warn_cost(s, reference, o);
        polmc_api_capture c;
        if (o->message && polmc_api_capture_open(&c)) {
            polmc_scene_warn(c.f, s);
            char *text = polmc_api_capture_close(&c);
            polmc_api_forward(text, o->message, o->message_ctx);
            free(text);
        }
    }
    char msg[POLMC_ERROR_MAX];
    char *canon = cJSON_PrintUnformatted(res->tree);
    /* what ran, for every output: the precision, the kernel, the scene's hash */
    char hash[32] = "";
    if (canon) {
        uint64_t h = 0xcbf29ce484222325ULL;   /* FNV-1a, 64 bits */
        for (const unsigned char *q = (const unsigned char *)canon; *q; q++) h = (h ^ *q) * 0x100000001b3ULL;
        snprintf(hash, sizeof hash, "fnv1a64:%016llx", (unsigned long long)h);
    }
    polmc_setup *setup = NULL;
    polmc_setup_args sa = { o->engine, cl, o->checkpoint, o->resume, o->checkpoint_every,
                            o->seed, photons, canon ? canon : "", o->message, o->message_ctx };
    int code = polmc_setup_create(s, &sa, &setup, msg, sizeof msg);
    free(canon);
    /* Under MPI every rank agrees on the outcome of the setup; rank 0 has
     * then said the failure once (the error's message is left empty). */
    int agreed = o->mpi && polmc_mpi_active();
    if (code) {
        if (agreed) code = polmc_mpi_startup(code, msg, 0), msg[0] = '\0';
        polmc_api_error(err, code, "%s", msg);
        goto fail;
    }
    if (agreed) {
        code = polmc_mpi_startup(0, NULL, polmc_setup_fingerprint(setup));
        if (code) {
            polmc_api_error(err, code, "%s", "");
            goto fail;
        }
        if (!root) {   /* a worker serves rank 0's batches; rank 0 holds the result */
            code = polmc_mpi_serve(polmc_setup_local(setup));
            polmc_api_error(err, code, "%s", "");
            goto fail;
        }
    }
    polmc_engine e = *polmc_setup_engine(setup);
    /* time_limit is wall time from the call, the scene's build and the
     * kernel's compilation included: the tracing gets what is left (at
     * least its first batch) */
    const double setup_seconds = polmc_now() - t_start;
    polmc_run_config c = { photons, o->seed, o->time_limit, o->target_rse, o->convergence,
                           o->cancel, o->progress, o->target_delta_se, o->progress_ctx,
                           o->message, o->message_ctx, setup_seconds };
    int rc = polmc_run_checkpointed(s, &e, &c, polmc_setup_checkpoint(setup), &res->r, msg,
                                    sizeof msg);
    if (agreed) polmc_mpi_end();
    if (rc != 0) {
        polmc_api_error(err, POLMC_ERR_RUN, "%s", msg);
        goto fail;
    }
    polmc_setup_free(setup);
    setup = NULL;
    res->r.setup_seconds = setup_seconds;
    snprintf(res->r.precision, sizeof res->r.precision, "%s", reference || cl.double_precision ? "double" : "float");
    snprintf(res->r.kernel, sizeof res->r.kernel, "%s", reference ? "none" : cl.generic ? "generic" : "specialised");
    snprintf(res->r.scene_hash, sizeof res->r.scene_hash, "%s", hash);
    if (fill_public(res) != 0) {
        polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
        goto fail;
    }
    return res;
fail:
    polmc_setup_free(setup);
    result_free(res);
    return NULL;
}

/* ---- results ---------------------------------------------------------------------- */

const polmc_run_summary *polmc_result_summary(const polmc_result *r) { return r ? &r->summary : NULL; }

const polmc_detector_values *polmc_result_detector(const polmc_result *r, int i)
{
    return r && i >= 0 && i < r->s.ndet ? &r->det[i] : NULL;
}

const polmc_face_values *polmc_result_face(const polmc_result *r, int i)
{
    return r && i >= 0 && i < POLMC_NFACES ? &r->face[i] : NULL;
}

const polmc_grid_values *polmc_result_grid(const polmc_result *r, int i)
{
    return r && i >= 0 && i < r->s.ngrid ? &r->grid[i] : NULL;
}

char *polmc_result_json(const polmc_result *r)
{
    if (!r) return NULL;
    cJSON *j = polmc_report_json(&r->s, &r->r, r->tree);
    char *text = j ? cJSON_Print(j) : NULL;
    cJSON_Delete(j);
    return text;
}

char *polmc_result_csv(const polmc_result *r) { return r ? polmc_report_csv(&r->s, &r->r) : NULL; }

char *polmc_result_faces_csv(const polmc_result *r)
{
    return r ? polmc_report_faces_csv(&r->s, &r->r) : NULL;
}

char *polmc_result_table(const polmc_result *r, int components)
{
    polmc_api_capture c;
    if (!r || !polmc_api_capture_open(&c)) return NULL;
    polmc_report_table(c.f, &r->s, &r->r, components);
    return polmc_api_capture_close(&c);
}

int polmc_result_warnings(const polmc_result *r, polmc_message_fn fn, void *ctx)
{
    polmc_api_capture c;
    if (!r || !polmc_api_capture_open(&c)) return 0;
    polmc_report_warnings(c.f, &r->s, &r->r);
    char *text = polmc_api_capture_close(&c);
    int n = polmc_api_forward(text, fn, ctx);
    free(text);
    return n;
}

int polmc_result_plot(const polmc_result *r, const char *dir, const char *label, polmc_error *err)
{
    polmc_api_clear(err);
    char msg[POLMC_ERROR_MAX];
    if (!r || !dir) {
        polmc_api_error(err, POLMC_ERR_INPUT, "--plot: no result or folder");
        return POLMC_ERR_INPUT;
    }
    if (polmc_plot_write(dir, label ? label : "", &r->s, &r->r, msg, sizeof msg) != 0) {
        polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
        return POLMC_ERR_INPUT;
    }
    return 0;
}

/* ---- files, devices, MPI ------------------------------------------------------------ */

int polmc_write_text(const char *path, const char *text, polmc_error *err)
{
    polmc_api_clear(err);
    char msg[POLMC_ERROR_MAX];
    if (!path || !text) {
        polmc_api_error(err, POLMC_ERR_INPUT, "%s: nothing to write", path ? path : "output");
        return POLMC_ERR_INPUT;
    }
    if (polmc_write_file_atomic(path, text, msg, sizeof msg) != 0) {
        polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
        return POLMC_ERR_INPUT;
    }
    return 0;
}

int polmc_checkpoint_read_info(const char *path, polmc_checkpoint_info *info, polmc_error *err)
{
    polmc_api_clear(err);
    polmc_checkpoint_about a;
    char msg[POLMC_ERROR_MAX];
    memset(info, 0, sizeof *info);
    if (polmc_checkpoint_peek(path, &a, msg, sizeof msg) != 0) {
        polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
        return POLMC_ERR_INPUT;
    }
    info->scene_json = a.scene_json;
    info->seed = a.seed, info->photons = a.photons;
    snprintf(info->engine, sizeof info->engine, "%s", a.engine);
    snprintf(info->precision, sizeof info->precision, "%s", a.precision);
    info->generic = a.generic;
    return 0;
}

int polmc_same_output(const char *a, const char *b)
{
    return polmc_files_same(a, b);
}

int polmc_check_output(const char *path, polmc_error *err)
{
    polmc_api_clear(err);
    char msg[POLMC_ERROR_MAX];
    if (polmc_check_output_path(path, msg, sizeof msg) != 0) {
        polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
        return POLMC_ERR_INPUT;
    }
    return 0;
}

char *polmc_devices_text(int *count)
{
    polmc_api_capture c;
    if (!polmc_api_capture_open(&c)) return NULL;
    int n = polmc_cl_list_devices(c.f);
    if (count) *count = n;
    return polmc_api_capture_close(&c);
}

int polmc_mpi_start(void)
{
    polmc_mpi_begin(NULL, NULL);
    return polmc_mpi_rank();
}

int polmc_mpi_agree(int code, const char *message)
{
    if (polmc_mpi_startup_pending()) return polmc_mpi_startup(code, message, 0);
    return -1;
}

void polmc_mpi_stop(void) { polmc_mpi_finish(); }
