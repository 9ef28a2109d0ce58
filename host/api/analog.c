/* polmc_analog_scene (include/polmc/polmc.h): the analog validation.  Two
 * passes on the reference engine, on disjoint history ranges of one stream
 * (so the two estimates are independent):
 *   local:  histories [0, N), the local estimate at detectors jittered
 *           uniformly over their disks (unbiased for the disk average);
 *   analog: histories [N, N+M), traced without detectors, scoring the
 *           floor hits inside the disks.  Without analog_photons, M is
 *           chosen so that this pass takes as long as the local one.
 * Per floor detector: both estimates ± SE, their difference in units of the
 * combined SE, and the ratio of figures of merit 1/(RSE²·T), local/analog,
 * each with its own pass's time (physics/analog.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "api/api_internal.h"
#include "physics/analog.h"
#include "physics/image_tail.h"
#include "util/clock.h"

/* A difference beyond NSIGMA combined SEs counts as a disagreement: by
 * chance 6.3e-5 per comparison for normal errors. */
#define NSIGMA 4.0   /* the CLI says "4 SE" */

struct polmc_analog_report {
    char *text, *csv;
    int comparisons, beyond;
    uint64_t truncated;
};

void polmc_analog_options_init(polmc_analog_options *o)
{
    memset(o, 0, sizeof *o);
    o->photons = 20000;
    o->seed = 1;
}

void polmc_analog_report_free(polmc_analog_report *r)
{
    if (!r) return;
    free(r->text);
    free(r->csv);
    free(r);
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

/* Writes the table and the CSV of the two passes' estimates. */
static void report(FILE *txt, FILE *csv, const polmc_scene *s, const polmc_analog *an,
                   const polmc_analog_options *o, uint64_t m, double t_loc, double t_ana,
                   polmc_analog_report *r)
{
    fprintf(csv, "detector,x,y,r_v,analog_pol,analog_pol_se,local_pol,local_pol_se,z_pol,"
                 "analog_sca,analog_sca_se,local_sca,local_sca_se,z_sca,local_histories,local_seconds,"
                 "analog_histories,analog_seconds,fom_ratio_pol,fom_ratio_sca\n");
    fprintf(txt, "polmc: analog validation on the reference engine, seed %llu, floor disks of radius %g m\n",
            (unsigned long long)o->seed, o->radius);
    fprintf(txt, "local estimate at a point jittered over the disk: %llu histories, %.3f s; "
                 "analog: %llu histories, %.3f s\n",
            (unsigned long long)o->photons, t_loc, (unsigned long long)m, t_ana);
    fprintf(txt, "%-10s %-22s %-22s %7s  %-22s %-22s %7s  %s\n", "detector", "analog E_pol",
            "disk-avg local E_pol", "diff/SE", "analog E_sca", "disk-avg local E_sca", "diff/SE",
            "FOM local/analog (pol, sca)");
    for (int i = 0; i < an->n; i++) {
        const polmc_detector *d = &s->det[an->idx[i]];
        polmc_estimate ap = polmc_acc_estimate(&an->analog_pol[i]),
                       as = polmc_acc_estimate(&an->analog_sca[i]),
                       lp = polmc_acc_estimate(&an->local_pol[i]),
                       ls = polmc_acc_estimate(&an->local_sca[i]);
        double zp = pull(ap, lp), zs = pull(as, ls);
        double fp = fom_ratio(lp, t_loc, ap, t_ana), fs = fom_ratio(ls, t_loc, as, t_ana);
        r->beyond += !(fabs(zp) <= NSIGMA) + !(fabs(zs) <= NSIGMA);
        r->comparisons += 2;
        fprintf(txt, "%-10s %9.6f ± %-10.2g %9.6f ± %-10.2g %7.2f  %9.6f ± %-10.2g %9.6f ± %-10.2g %7.2f  "
                     "%.3g, %.3g\n",
                d->name, ap.mean, ap.se, lp.mean, lp.se, zp, as.mean, as.se, ls.mean, ls.se, zs, fp, fs);
        fprintf(csv, "%s,%.9g,%.9g,%.9g,%.10g,%.4g,%.10g,%.4g,%.4f,%.10g,%.4g,%.10g,%.4g,%.4f,%llu,%.6f,"
                     "%llu,%.6f,%.6g,%.6g\n",
                d->name, d->pos[0], d->pos[1], o->radius, ap.mean, ap.se, lp.mean, lp.se, zp,
                as.mean, as.se, ls.mean, ls.se, zs, (unsigned long long)o->photons, t_loc,
                (unsigned long long)m, t_ana, fp, fs);
    }
}

polmc_analog_report *polmc_analog_scene(const polmc_scene_doc *doc, const polmc_analog_options *o,
                                        polmc_error *err)
{
    polmc_api_clear(err);
    polmc_analog_options defaults;
    if (!o) polmc_analog_options_init(&defaults), o = &defaults;
    if (!(o->radius > 0) || !isfinite(o->radius))
        return polmc_api_error(err, POLMC_ERR_INPUT,
                               "--validate-analog: expects the disk radius in metres (> 0)");
    if (o->photons == 0)
        return polmc_api_error(err, POLMC_ERR_INPUT, "--photons: expects a positive integer");
    polmc_scene s;
    if (polmc_api_build(doc, &s, NULL, err) != 0) return NULL;
    polmc_scene_resolve_tail_ratio(&s);   /* once, not at every history */
    char msg[POLMC_ERROR_MAX];
    polmc_analog an;
    if (polmc_analog_init(&an, &s, o->radius, msg, sizeof msg) != 0) {
        polmc_scene_free(&s);
        return polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
    }
    polmc_analog_report *r = calloc(1, sizeof *r);
    polmc_api_capture txt = { NULL, 0, NULL }, csv = { NULL, 0, NULL };
    int ok = 0;
    if (!r) goto nomem;
    double t0 = polmc_now();
    if (polmc_analog_run_local(&an, &s, o->seed, 0, o->photons) != 0) goto nomem;
    double t_loc = polmc_now() - t0;
    uint64_t m = 0;
    t0 = polmc_now();
    if (o->analog_photons) {
        if (polmc_analog_run_analog(&an, &s, o->seed, o->photons, o->analog_photons) != 0) goto nomem;
        m = o->analog_photons;
    } else {   /* equal time: batches until the analog pass has run as long as the local one */
        do {
            uint64_t b = 20000;
            if (polmc_analog_run_analog(&an, &s, o->seed, o->photons + m, b) != 0) goto nomem;
            m += b;
        } while (polmc_now() - t0 < t_loc);
    }
    double t_ana = polmc_now() - t0;
    if (!polmc_api_capture_open(&txt) || !polmc_api_capture_open(&csv)) goto nomem;
    report(txt.f, csv.f, &s, &an, o, m, t_loc, t_ana, r);
    r->truncated = an.analog_truncated + an.local_truncated;
    r->text = polmc_api_capture_close(&txt);
    r->csv = polmc_api_capture_close(&csv);
    txt.f = csv.f = NULL;
    if (!r->text || !r->csv) goto nomem;
    ok = 1;
nomem:
    if (txt.f) free(polmc_api_capture_close(&txt));
    if (csv.f) free(polmc_api_capture_close(&csv));
    polmc_analog_free(&an);
    polmc_scene_free(&s);
    if (!ok) {
        polmc_analog_report_free(r);
        return polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
    }
    return r;
}

const char *polmc_analog_text(const polmc_analog_report *r) { return r ? r->text : NULL; }
const char *polmc_analog_csv(const polmc_analog_report *r) { return r ? r->csv : NULL; }
int polmc_analog_comparisons(const polmc_analog_report *r) { return r ? r->comparisons : 0; }
int polmc_analog_beyond(const polmc_analog_report *r) { return r ? r->beyond : 0; }
uint64_t polmc_analog_truncated(const polmc_analog_report *r) { return r ? r->truncated : 0; }
