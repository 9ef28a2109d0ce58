/* `polmc run --validate-analog R`; see cmd_analog.h and analog.h.
 *
 * Two passes on the reference engine, on disjoint history ranges of one
 * stream (so the two estimates are independent):
 *   local:  histories [0, N), the local estimate at detectors jittered
 *           uniformly over their disks (unbiased for the disk average);
 *   analog: histories [N, N+M), traced without detectors, scoring the
 *           floor hits inside the disks.  Without --analog-photons, M is
 *           chosen so that this pass takes as long as the local one.
 * Per floor detector: both estimates ± SE, their difference in units of the
 * combined SE, and the ratio of figures of merit 1/(RSE²·T), local/analog,
 * each with its own pass's time.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "physics/analog.h"
#include "cli/cmd_analog.h"
#include "physics/image_tail.h"
#include "output/report.h"
#include "scale/runner.h"
#include "scene/scene_json.h"
#include "util/clock.h"
#include "util/files.h"

#define NSIGMA 4.0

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

static double fom_ratio(polmc_estimate loc, double t_loc, polmc_estimate ana, double t_ana)
{
    double rl = loc.se / fabs(loc.mean), ra = ana.se / fabs(ana.mean);
    if (!(rl > 0) || !(t_loc > 0)) return INFINITY;
    return (ra * ra * t_ana) / (rl * rl * t_loc);
}

static double pull(polmc_estimate a, polmc_estimate b)
{
    double se = sqrt(a.se * a.se + b.se * b.se);
    return se > 0 ? (a.mean - b.mean) / se : (a.mean == b.mean ? 0 : INFINITY);
}

int polmc_cmd_analog(int argc, char **argv)
{
    analog_args a;
    char err[1024];
    if (parse_args(argc, argv, &a) != 0) return 2;
    cJSON *tree = a.scene_file ? polmc_scene_read_file(a.scene_file, err, sizeof err)
                               : polmc_scene_builtin();
    if (!tree) { fprintf(stderr, "polmc: %s\n", err); return 2; }
    for (int i = 0; i < a.nsets; i++)
        if (polmc_scene_set(tree, a.sets[i], err, sizeof err) != 0) {
            fprintf(stderr, "polmc: %s\n", err);
            cJSON_Delete(tree);
            return 2;
        }
    polmc_scene s;
    int rc = polmc_scene_build(tree, &s, err, sizeof err);
    cJSON_Delete(tree);
    if (rc != 0) { fprintf(stderr, "polmc: %s\n", err); return 2; }
    polmc_scene_resolve_tail_ratio(&s);   /* once, not at every history */
    polmc_analog an;
    if (polmc_analog_init(&an, &s, a.r_v, err, sizeof err) != 0) {
        fprintf(stderr, "polmc: %s\n", err);
        polmc_scene_free(&s);
        return 2;
    }

    double t0 = polmc_now();
    if (polmc_analog_run_local(&an, &s, a.seed, 0, a.photons) != 0) goto nomem;
    double t_loc = polmc_now() - t0;
    uint64_t m = 0;
    t0 = polmc_now();
    if (a.analog_photons) {
        if (polmc_analog_run_analog(&an, &s, a.seed, a.photons, a.analog_photons) != 0) goto nomem;
        m = a.analog_photons;
    } else {   /* equal time: batches until the analog pass has run as long as the local one */
        do {
            uint64_t b = 20000;
            if (polmc_analog_run_analog(&an, &s, a.seed, a.photons + m, b) != 0) goto nomem;
            m += b;
        } while (polmc_now() - t0 < t_loc);
    }
    double t_ana = polmc_now() - t0;

    size_t cap = 512 + (size_t)an.n * 512;
    char *csv = malloc(cap);
    if (!csv) goto nomem;
    size_t len = (size_t)snprintf(csv, cap,
        "detector,x,y,r_v,analog_pol,analog_pol_se,local_pol,local_pol_se,z_pol,"
        "analog_sca,analog_sca_se,local_sca,local_sca_se,z_sca,local_histories,local_seconds,"
        "analog_histories,analog_seconds,fom_ratio_pol,fom_ratio_sca\n");
    if (!a.quiet) {
        printf("polmc: analog validation on the reference engine, seed %llu, floor disks of radius %g m\n",
               (unsigned long long)a.seed, a.r_v);
        printf("local estimate at a point jittered over the disk: %llu histories, %.3f s; "
               "analog: %llu histories, %.3f s\n",
               (unsigned long long)a.photons, t_loc, (unsigned long long)m, t_ana);
        printf("%-10s %-22s %-22s %7s  %-22s %-22s %7s  %s\n", "detector", "analog E_pol",
               "disk-avg local E_pol", "diff/SE", "analog E_sca", "disk-avg local E_sca", "diff/SE",
               "FOM local/analog (pol, sca)");
    }
    int bad = 0;
    for (int i = 0; i < an.n; i++) {
        const polmc_detector *d = &s.det[an.idx[i]];
        polmc_estimate ap = polmc_acc_estimate(&an.analog_pol[i]),
                       as = polmc_acc_estimate(&an.analog_sca[i]),
                       lp = polmc_acc_estimate(&an.local_pol[i]),
                       ls = polmc_acc_estimate(&an.local_sca[i]);
        double zp = pull(ap, lp), zs = pull(as, ls);
        double fp = fom_ratio(lp, t_loc, ap, t_ana), fs = fom_ratio(ls, t_loc, as, t_ana);
        bad += !(fabs(zp) <= NSIGMA) + !(fabs(zs) <= NSIGMA);
        if (!a.quiet)
            printf("%-10s %9.6f ± %-10.2g %9.6f ± %-10.2g %7.2f  %9.6f ± %-10.2g %9.6f ± %-10.2g %7.2f  "
                   "%.3g, %.3g\n",
                   d->name, ap.mean, ap.se, lp.mean, lp.se, zp, as.mean, as.se, ls.mean, ls.se, zs,
                   fp, fs);
        if (len < cap)
            len += (size_t)snprintf(csv + len, cap - len,
                "%s,%.9g,%.9g,%.9g,%.10g,%.4g,%.10g,%.4g,%.4f,%.10g,%.4g,%.10g,%.4g,%.4f,%llu,%.6f,"
                "%llu,%.6f,%.6g,%.6g\n",
                d->name, d->pos[0], d->pos[1], a.r_v, ap.mean, ap.se, lp.mean, lp.se, zp, as.mean,
                as.se, ls.mean, ls.se, zs, (unsigned long long)a.photons, t_loc,
                (unsigned long long)m, t_ana, fp, fs);
    }
    if (an.analog_truncated + an.local_truncated > 0)
        fprintf(stderr, "polmc: warning: %llu histories hit estimator.max_events\n",
                (unsigned long long)(an.analog_truncated + an.local_truncated));
    rc = 0;
    if (a.csv && polmc_write_file_atomic(a.csv, csv, err, sizeof err) != 0) {
        fprintf(stderr, "polmc: %s\n", err);
        rc = 2;
    }
    free(csv);
    if (rc == 0 && bad) {
        fprintf(stderr, "polmc: analog and local estimates differ by more than %.0f SE in %d of %d "
                        "comparisons (by chance: %.1e each)\n", NSIGMA, bad, 2 * an.n, 6.3e-5);
        rc = 1;
    }
    polmc_analog_free(&an);
    polmc_scene_free(&s);
    return rc;
nomem:
    fprintf(stderr, "polmc: out of memory\n");
    polmc_analog_free(&an);
    polmc_scene_free(&s);
    return 1;
}
