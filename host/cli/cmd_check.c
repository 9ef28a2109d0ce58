/* `polmc check [SCENE.json] [--photons N] [--seed S] [--set P=V]... [--device D]
 *               [--generic] [--precision float|double] [--tolerance T]`
 *
 * The cross-check a user runs on their own device, as a client of the
 * public API (polmc_check_scene, host/api/check.c: what is compared and
 * the bounds): parses the options, prints the report.
 *
 * Exit status: 0 the engines agree, 1 they do not (or a run failed), 2 bad
 * input, 3 no usable OpenCL device or kernel build failure.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "polmc/polmc.h"
#include "cli/args.h"
#include "cli/cmd_check.h"

enum { CHECK_OK = 0, CHECK_DISAGREE = 1, CHECK_INPUT = 2, CHECK_DEVICE = 3 };

static int input_error(const char *msg)
{
    fprintf(stderr, "polmc check: %s\n", msg);
    return CHECK_INPUT;
}

static int parse_count(const char *opt, const char *v, uint64_t *out, char *err, size_t n)
{
    char *end;
    if (!v || !*v || *v == '-') {
        snprintf(err, n, "%s: expects a non-negative integer", opt);
        return -1;
    }
    errno = 0;
    double d = strtod(v, &end);
    if (errno || *end || d != floor(d) || d < 0 || d > 1.8e19) {
        snprintf(err, n, "%s: '%s' is not a non-negative integer", opt, v);
        return -1;
    }
    *out = (uint64_t)d;
    return 0;
}

static void print_line(void *ctx, const char *line) { fprintf((FILE *)ctx, "%s\n", line); }

int polmc_cmd_check(int argc, char **argv)
{
    char err[1024];
    const char *file = NULL;
    const char *sets[256];
    int nsets = 0;
    const char *engine_options[64];
    polmc_check_options o;
    polmc_check_options_init(&o);
    o.engine_options = engine_options;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = 1;
        if (!strcmp(a, "--photons")) {
            if (parse_count(a, v, &o.photons, err, sizeof err)) return input_error(err);
        } else if (!strcmp(a, "--seed")) {
            if (polmc_parse_seed(a, v, &o.seed, err, sizeof err)) return input_error(err);
        } else if (!strcmp(a, "--set")) {
            if (nsets == 256) return input_error("--set: at most 256");
            sets[nsets++] = v;
        } else if (!strcmp(a, "--device")) {
            o.device = v;
        } else if (!strcmp(a, "--engine-option")) {   /* for developers: docs/ENVIRONMENT.md */
            if (o.n_engine_options == 64) return input_error("--engine-option: at most 64");
            if (v) engine_options[o.n_engine_options++] = v;
        } else if (!strcmp(a, "--tolerance")) {
            char *end;
            o.tolerance = v ? strtod(v, &end) : 0;
            if (!v || *end || !(o.tolerance > 0) || !isfinite(o.tolerance))
                return input_error("--tolerance: expects a positive number");
        } else if (!strcmp(a, "--precision")) {
            if (!v || (strcmp(v, "double") && strcmp(v, "float")))
                return input_error("--precision: one of float, double");
            o.precision = v;
        } else if (!strcmp(a, "--generic")) {
            o.generic = 1;
            takes = 0;
        } else if (a[0] == '-' && a[1] == '-') {
            snprintf(err, sizeof err, "%s: unknown option (polmc check [SCENE.json] [--photons N] "
                                      "[--seed S] [--set P=V]... [--device D] [--generic] "
                                      "[--precision float|double] [--tolerance T])", a);
            return input_error(err);
        } else if (!file) {
            file = a;
            takes = 0;
        } else {
            snprintf(err, sizeof err, "%s: unexpected argument (one scene file at most)", a);
            return input_error(err);
        }
        if (takes) {
            if (!v) {
                snprintf(err, sizeof err, "%s: missing value", a);
                return input_error(err);
            }
            i++;
        }
    }
    if (o.photons == 0) return input_error("--photons: must be at least 1");
    if (o.photons > 100000000ULL)
        return input_error("--photons: at most 1e8 (the reference engine is serial)");
    /* a test's planted disagreement (docs/ENVIRONMENT.md) */
    const char *plant = getenv("POLMC_TEST_CHECK_PLANT_SQ");
    if (plant && *plant) o.test_plant_sq = strtod(plant, NULL);
    o.message = print_line;
    o.message_ctx = stderr;

    polmc_error e;
    polmc_scene_doc *doc = file ? polmc_scene_doc_read(file, &e) : polmc_scene_doc_builtin(&e);
    if (!doc) return input_error(e.message);
    for (int i = 0; i < nsets; i++)
        if (polmc_scene_doc_set(doc, sets[i], &e) != 0) {
            polmc_scene_doc_free(doc);
            return input_error(e.message);
        }
    polmc_check_report *r = polmc_check_scene(doc, &o, &e);
    polmc_scene_doc_free(doc);
    if (!r) {
        fprintf(stderr, "polmc check: %s\n", e.message);
        return e.code == POLMC_ERR_INPUT ? CHECK_INPUT
             : e.code == POLMC_ERR_DEVICE ? CHECK_DEVICE : CHECK_DISAGREE;
    }
    fputs(polmc_check_text(r), stdout);
    int rc = polmc_check_agree(r) ? CHECK_OK : CHECK_DISAGREE;
    polmc_check_report_free(r);
    return rc;
}
