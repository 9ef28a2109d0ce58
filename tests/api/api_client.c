/* A program that uses libpolmc only through its installed public header and
 * library (tests/api/install.sh builds it against `cmake --install`'s tree).
 *
 *   api_client version
 *   api_client set PATH=VALUE          prints the error line of a bad edit; exit = its code
 *   api_client run ENGINE N SEED OUT   the built-in room: OUT gets --json's document
 *   api_client threads ENGINE N        two runs at once (seeds 1, 2) against the same two
 *                                      one after the other: the same numbers, bit for bit
 *   api_client cancel ENGINE           cancelled from the progress callback: a partial result
 *   api_client grid                    a 3 x 2 floor grid: shape, axes, coordinates
 *   api_client check N                 polmc check through the API: the engines agree on the
 *                                      built-in room at a = 0.6, and a planted disagreement of
 *                                      1e-3 in S_Q is reported at the first detector alone;
 *                                      the report's text on stdout; exit 77 without a device
 *   api_client analog                  the analog validation: its table, CSV and counts
 */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <polmc/polmc.h>

static int die(const char *what, const polmc_error *e)
{
    fprintf(stderr, "api_client: %s: %s (code %d)\n", what, e ? e->message : "", e ? e->code : -1);
    return 1;
}

static polmc_result *run(const char *engine, uint64_t n, uint64_t seed, polmc_error *e)
{
    polmc_scene_doc *doc = polmc_scene_doc_builtin(e);
    if (!doc) return NULL;
    polmc_run_options o;
    polmc_run_options_init(&o);
    o.engine = engine;
    o.photons = n;
    o.seed = seed;
    polmc_result *r = polmc_run_scene(doc, &o, e);
    polmc_scene_doc_free(doc);
    return r;
}

/* Every number of the two results, compared as bits (the SEs too). */
static int same(const polmc_result *a, const polmc_result *b)
{
    const polmc_run_summary *sa = polmc_result_summary(a), *sb = polmc_result_summary(b);
    if (sa->photons != sb->photons || sa->detectors != sb->detectors) return 0;
    for (int i = 0; i < sa->detectors; i++) {
        const polmc_detector_values *x = polmc_result_detector(a, i), *y = polmc_result_detector(b, i);
        const polmc_value *vx = &x->E_pol, *vy = &y->E_pol;
        /* E_pol .. aop_deg: consecutive polmc_value fields */
        size_t nval = (size_t)((const char *)(&x->aop_deg + 1) - (const char *)vx) / sizeof *vx;
        if (memcmp(vx, vy, nval * sizeof *vx) != 0) return 0;
    }
    for (int f = 0; f < sa->faces; f++)
        if (memcmp(&polmc_result_face(a, f)->E_avg_pol, &polmc_result_face(b, f)->E_avg_pol,
                   4 * sizeof(polmc_value)) != 0)
            return 0;
    return 1;
}

typedef struct {
    const char *engine;
    uint64_t n, seed;
    polmc_result *r;
    polmc_error e;
} job;

static void *run_job(void *p)
{
    job *j = p;
    j->r = run(j->engine, j->n, j->seed, &j->e);
    return NULL;
}

static volatile sig_atomic_t cancel_flag;
static int progress_calls;

static void cancel_after_first(void *ctx, const polmc_progress *p)
{
    (void)ctx;
    progress_calls++;
    if (!p->final && p->histories > 0) cancel_flag = 1;
}

int main(int argc, char **argv)
{
    polmc_error e;
    const char *mode = argc > 1 ? argv[1] : "";
    if (!strcmp(mode, "version")) {
        if (polmc_api_version() != POLMC_API_VERSION) return die("API version mismatch", NULL);
        printf("%s %s\n", polmc_version(), polmc_commit());
        return 0;
    }
    if (!strcmp(mode, "set") && argc == 3) {
        polmc_scene_doc *doc = polmc_scene_doc_builtin(&e);
        if (!doc) return die("builtin", &e);
        int rc = polmc_scene_doc_set(doc, argv[2], &e);
        if (rc == 0) rc = polmc_scene_doc_check(doc, &e);
        if (rc != 0) printf("%s\n", e.message);
        polmc_scene_doc_free(doc);
        return rc;
    }
    if (!strcmp(mode, "run") && argc == 6) {
        polmc_result *r = run(argv[2], strtoull(argv[3], NULL, 10), strtoull(argv[4], NULL, 10), &e);
        if (!r) return e.code == POLMC_ERR_DEVICE ? 77 : die("run", &e);
        char *json = polmc_result_json(r);
        int rc = json && polmc_write_text(argv[5], json, &e) == 0 ? 0 : die("write", &e);
        polmc_free(json);
        polmc_result_free(r);
        return rc;
    }
    if (!strcmp(mode, "threads") && argc == 4) {
        uint64_t n = strtoull(argv[3], NULL, 10);
        job seq[2] = { { argv[2], n, 1, NULL, { 0, "" } }, { argv[2], n, 2, NULL, { 0, "" } } };
        job par[2] = { seq[0], seq[1] };
        for (int i = 0; i < 2; i++) run_job(&seq[i]);
        if (!seq[0].r) return seq[0].e.code == POLMC_ERR_DEVICE ? 77 : die("run", &seq[0].e);
        pthread_t th[2];
        for (int i = 0; i < 2; i++)
            if (pthread_create(&th[i], NULL, run_job, &par[i]) != 0) return die("pthread_create", NULL);
        for (int i = 0; i < 2; i++) pthread_join(th[i], NULL);
        int rc = 0;
        for (int i = 0; i < 2; i++) {
            if (!seq[i].r || !par[i].r) rc = die("run", par[i].r ? &seq[i].e : &par[i].e);
            else if (!same(seq[i].r, par[i].r)) {
                fprintf(stderr, "api_client: seed %d: the concurrent run differs\n", i + 1);
                rc = 1;
            }
        }
        if (rc == 0 && same(seq[0].r, seq[1].r)) {
            fprintf(stderr, "api_client: seeds 1 and 2 gave the same numbers\n");
            rc = 1;
        }
        for (int i = 0; i < 2; i++) polmc_result_free(seq[i].r), polmc_result_free(par[i].r);
        if (rc == 0) printf("threads: two concurrent runs equal the sequential ones bitwise\n");
        return rc;
    }
    if (!strcmp(mode, "cancel") && argc == 3) {
        polmc_scene_doc *doc = polmc_scene_doc_builtin(&e);
        if (!doc) return die("builtin", &e);
        polmc_run_options o;
        polmc_run_options_init(&o);
        o.engine = argv[2];
        o.photons = 100000000;
        o.cancel = &cancel_flag;
        o.progress = cancel_after_first;
        polmc_result *r = polmc_run_scene(doc, &o, &e);
        polmc_scene_doc_free(doc);
        if (!r) return e.code == POLMC_ERR_DEVICE ? 77 : die("run", &e);
        const polmc_run_summary *s = polmc_result_summary(r);
        int ok = s->partial && !strcmp(s->stop_reason, "interrupted") && s->photons > 0 &&
                 s->photons < o.photons && progress_calls >= 2 &&
                 isfinite(polmc_result_detector(r, 0)->E_pol.value);
        printf("cancel: partial %d after %llu histories (%s), %d progress calls\n", s->partial,
               (unsigned long long)s->photons, s->stop_reason, progress_calls);
        polmc_result_free(r);
        return ok ? 0 : 1;
    }
    if (!strcmp(mode, "grid")) {
        static const char scene[] =
            "{\"room\": {\"size\": [2, 1, 1]},"
            " \"materials\": {\"m\": {\"diffuse_reflectance\": 0.5}},"
            " \"faces\": {\"wall_x0\": \"m\", \"wall_x1\": \"m\", \"wall_y0\": \"m\","
            "            \"wall_y1\": \"m\", \"floor\": \"m\", \"ceiling\": \"m\"},"
            " \"source\": {\"center\": [0.5, 0.5, 1], \"radius\": 0.05},"
            " \"detectors\": [],"
            " \"grids\": [{\"name\": \"wp\", \"face\": \"floor\", \"count\": [3, 2], \"margin\": 0}]}";
        polmc_scene_doc *doc = polmc_scene_doc_parse(scene, sizeof scene - 1, "grid", &e);
        if (!doc) return die("parse", &e);
        polmc_run_options o;
        polmc_run_options_init(&o);
        o.engine = "reference";
        o.photons = 2000;
        polmc_result *r = polmc_run_scene(doc, &o, &e);
        polmc_scene_doc_free(doc);
        if (!r) return die("run", &e);
        const polmc_grid_values *g = polmc_result_grid(r, 0);
        int ok = g && g->nu == 3 && g->nv == 2 && g->axis == 2 && g->u_axis == 0 && g->v_axis == 1;
        /* the cells' centres: x = (i + 1/2)·2/3 along the 2 m side, y = (j + 1/2)/2 */
        for (int i = 0; ok && i < g->nu; i++) ok = fabs(g->u[i] - (i + 0.5) * 2.0 / 3) < 1e-12;
        for (int j = 0; ok && j < g->nv; j++) ok = fabs(g->v[j] - (j + 0.5) / 2) < 1e-12;
        for (int j = 0; ok && j < g->nv; j++)
            for (int i = 0; ok && i < g->nu; i++) {
                const polmc_detector_values *d = polmc_result_detector(r, g->first_detector + j * g->nu + i);
                ok = d && d->grid == 0 && d->position[0] == g->u[i] && d->position[1] == g->v[j];
            }
        printf("grid: %s %d x %d\n", ok ? "ok" : "WRONG", g ? g->nu : 0, g ? g->nv : 0);
        polmc_result_free(r);
        return ok ? 0 : 1;
    }
    if (!strcmp(mode, "check") && argc == 3) {
        polmc_scene_doc *doc = polmc_scene_doc_builtin(&e);
        if (!doc || polmc_scene_doc_set(doc, "materials.paper.specular_fraction=0.6", &e))
            return die("scene", &e);
        polmc_check_options o;
        polmc_check_options_init(&o);
        o.photons = strtoull(argv[2], NULL, 10);
        polmc_check_report *r = polmc_check_scene(doc, &o, &e);
        if (!r) {
            polmc_scene_doc_free(doc);
            return e.code == POLMC_ERR_DEVICE ? 77 : die("check", &e);
        }
        int n = polmc_check_detector_count(r), ok = polmc_check_agree(r) && n == 9;
        for (int i = 0; ok && i < n; i++) ok = polmc_check_detector_at(r, i)->agree;
        fputs(polmc_check_text(r), stdout);
        polmc_check_report_free(r);
        o.test_plant_sq = 1e-3;
        r = polmc_check_scene(doc, &o, &e);
        polmc_scene_doc_free(doc);
        if (!r) return die("check (planted)", &e);
        const polmc_check_detector *d0 = polmc_check_detector_at(r, 0);
        int planted = !polmc_check_agree(r) && d0 && !d0->agree && d0->stokes > 5e-4 &&
                      polmc_check_detector_at(r, 1)->agree && polmc_check_detector_at(r, n) == NULL;
        polmc_check_report_free(r);
        fprintf(stderr, "check: %s; the planted disagreement %s\n", ok ? "agree" : "DISAGREE",
                planted ? "reported" : "MISSED");
        return ok && planted ? 0 : 1;
    }
    if (!strcmp(mode, "analog")) {
        polmc_scene_doc *doc = polmc_scene_doc_builtin(&e);
        if (!doc) return die("scene", &e);
        polmc_analog_options o;
        polmc_analog_options_init(&o);
        o.photons = 2000;
        o.analog_photons = 20000;
        o.radius = 0;   /* refused */
        polmc_analog_report *r = polmc_analog_scene(doc, &o, &e);
        int ok = !r && e.code == POLMC_ERR_INPUT;
        o.radius = 0.05;
        r = polmc_analog_scene(doc, &o, &e);
        polmc_scene_doc_free(doc);
        if (!r) return die("analog", &e);
        /* the built-in room's floor detectors: two comparisons each, one CSV line each */
        int lines = 0;
        for (const char *c = polmc_analog_csv(r); *c; c++) lines += *c == '\n';
        ok = ok && polmc_analog_comparisons(r) > 0 && lines == 1 + polmc_analog_comparisons(r) / 2 &&
             strstr(polmc_analog_text(r), "analog validation") != NULL;
        printf("analog: %d comparisons, %d beyond 4 SE: %s\n", polmc_analog_comparisons(r),
               polmc_analog_beyond(r), ok ? "ok" : "WRONG");
        polmc_analog_report_free(r);
        return ok ? 0 : 1;
    }
    fprintf(stderr, "usage: api_client version|set P=V|run ENGINE N SEED OUT|threads ENGINE N|"
                    "cancel ENGINE|grid|check N|analog\n");
    return 2;
}
