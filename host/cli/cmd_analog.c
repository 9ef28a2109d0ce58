/* `polmc run --validate-analog R`: the analog validation (polmc_analog_scene,
 * host/api/analog.c, says what is compared) as a client of the public API:
 * parses the options, prints the table, writes the CSV. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "polmc/polmc.h"
#include "cli/cmd_analog.h"

int polmc_cmd_analog_requested(int argc, char **argv)
{
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--validate-analog")) return 1;
    return 0;
}

static int parse_count(const char *opt, const char *v, uint64_t *out)
{
    char *end;
    double d = v ? strtod(v, &end) : 0;
    if (!v || *v == '-' || *end || d != floor(d) || d < 1 || d > 1e14) {
        fprintf(stderr, "polmc: %s: expects a positive integer\n", opt);
        return -1;
    }
    *out = (uint64_t)d;
    return 0;
}

typedef struct {
    const char *scene_file, *csv;
    const char *sets[256];
    int nsets, quiet;
    double r_v;
    uint64_t photons, analog_photons, seed;
} analog_args;

static int parse_args(int argc, char **argv, analog_args *a)
{
    memset(a, 0, sizeof *a);
    a->photons = 20000;
    a->seed = 1;
    for (int i = 1; i < argc; i++) {
        const char *o = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = 1;
        if (!strcmp(o, "--validate-analog")) {
            char *end;
            a->r_v = v ? strtod(v, &end) : 0;
            if (!v || *end || !(a->r_v > 0) || !isfinite(a->r_v)) {
                fprintf(stderr, "polmc: --validate-analog: expects the disk radius in metres (> 0)\n");
                return -1;
            }
        } else if (!strcmp(o, "--photons")) {
            if (parse_count(o, v, &a->photons)) return -1;
        } else if (!strcmp(o, "--analog-photons")) {
            if (parse_count(o, v, &a->analog_photons)) return -1;
        } else if (!strcmp(o, "--seed")) {
            /* digits only, as an unsigned 64-bit integer (through a double,
             * seeds above 2^53 would run a neighbouring stream) */
            int digits = v && *v;
            for (const char *c = v; digits && *c; c++) digits = *c >= '0' && *c <= '9';
            errno = 0;
            unsigned long long x = digits ? strtoull(v, NULL, 10) : 0;
            if (!digits || errno == ERANGE) {
                fprintf(stderr, "polmc: --seed: '%s' is not a non-negative integer below 2^64\n", v ? v : "");
                return -1;
            }
            a->seed = (uint64_t)x;
        } else if (!strcmp(o, "--set")) {
            if (!v || a->nsets == 256) {
                fprintf(stderr, "polmc: --set: missing value (or more than 256)\n");
                return -1;
            }
            a->sets[a->nsets++] = v;
        } else if (!strcmp(o, "--csv")) {
            if (!v) { fprintf(stderr, "polmc: --csv: missing value\n"); return -1; }
            a->csv = v;
        } else if (!strcmp(o, "--engine")) {
            if (!v || strcmp(v, "reference")) {
                fprintf(stderr, "polmc: --validate-analog runs on the reference engine only\n");
                return -1;
            }
        } else if (!strcmp(o, "--quiet")) {
            a->quiet = 1, takes = 0;
        } else if (o[0] == '-' && o[1] == '-') {
            fprintf(stderr, "polmc: %s: not an option of --validate-analog (it takes --photons, "
                            "--analog-photons, --seed, --set, --csv, --engine reference, --quiet)\n", o);
            return -1;
        } else if (!a->scene_file) {
            a->scene_file = o, takes = 0;
        } else {
            fprintf(stderr, "polmc: %s: unexpected argument (one scene file at most)\n", o);
            return -1;
        }
        if (takes) i++;
    }
    return 0;
}

int polmc_cmd_analog(int argc, char **argv)
{
    analog_args a;
    if (parse_args(argc, argv, &a) != 0) return 2;
    polmc_error e;
    polmc_scene_doc *doc = a.scene_file ? polmc_scene_doc_read(a.scene_file, &e)
                                        : polmc_scene_doc_builtin(&e);
    if (!doc) { fprintf(stderr, "polmc: %s\n", e.message); return 2; }
    for (int i = 0; i < a.nsets; i++)
        if (polmc_scene_doc_set(doc, a.sets[i], &e) != 0) {
            fprintf(stderr, "polmc: %s\n", e.message);
            polmc_scene_doc_free(doc);
            return 2;
        }
    polmc_analog_options o;
    polmc_analog_options_init(&o);
    o.radius = a.r_v;
    o.photons = a.photons;
    o.analog_photons = a.analog_photons;
    o.seed = a.seed;
    polmc_analog_report *r = polmc_analog_scene(doc, &o, &e);
    polmc_scene_doc_free(doc);
    if (!r) {
        fprintf(stderr, "polmc: %s\n", e.message);
        return e.code == POLMC_ERR_INPUT ? 2 : 1;
    }
    if (!a.quiet) fputs(polmc_analog_text(r), stdout);
    if (polmc_analog_truncated(r) > 0)
        fprintf(stderr, "polmc: warning: %llu histories hit estimator.max_events\n",
                (unsigned long long)polmc_analog_truncated(r));
    int rc = 0;
    if (a.csv && polmc_write_text(a.csv, polmc_analog_csv(r), &e) != 0) {
        fprintf(stderr, "polmc: %s\n", e.message);
        rc = 2;
    }
    if (rc == 0 && polmc_analog_beyond(r)) {
        fprintf(stderr, "polmc: analog and local estimates differ by more than 4 SE in %d of %d "
                        "comparisons (by chance: %.1e each)\n",
                polmc_analog_beyond(r), polmc_analog_comparisons(r), 6.3e-5);
        rc = 1;
    }
    polmc_analog_report_free(r);
    return rc;
}
