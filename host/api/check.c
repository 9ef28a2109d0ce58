/* polmc_check_scene (include/polmc/polmc.h): the cross-check a user runs on
 * their own device.  The reference engine and the OpenCL engine trace the
 * same histories of the same stream (METHOD §7), and every detector's E_pol,
 * E_sca and components (direct, images, diffuse, highest image order), its
 * Stokes Q, U, V (gated on the image chains' scale, see stokes_check), the
 * face and global tallies must agree to the bound (default 1e-4 relative:
 * the float kernel and the double reference differ only by rounding and by
 * an ulp in sin/log/acos; a logic error shows up as a difference of the
 * order of the statistical error, 1e-3 and more).  Δ = E_pol/E_sca − 1 and
 * its SE are gated on their own scale (see delta_diff below).  The report's
 * text is written as the comparison goes, so that `polmc check` prints
 * exactly it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "api/api_internal.h"
#include "engines/opencl/engine_opencl.h"
#include "engines/reference/engine_reference.h"
#include "physics/image_tail.h"
#include "physics/tail.h"
#include "stats/results.h"
#include "util/clock.h"

struct polmc_check_report {
    char *text;
    int agree;
    int ndet;
    polmc_check_detector *det;
    char (*names)[64];
};

void polmc_check_options_init(polmc_check_options *o)
{
    memset(o, 0, sizeof *o);
    o->photons = 10000;
    o->seed = 1;
    o->tolerance = 1e-4;
}

/* |a − b| / max(|a|, |b|); 0 when both are 0. */
static double rel_diff(double a, double b)
{
    double m = fmax(fabs(a), fabs(b));
    if (m == 0) return 0;
    double r = fabs(a - b) / m;
    return isnan(r) ? INFINITY : r;
}

/* Δ = E_pol/E_sca − 1 is a small difference of two channels, and the bound on
 * the channels says little about it: E_pol and E_sca within tol each allow
 * |Δ_cl − Δ_ref| up to 2·tol·(1 + |Δ|) ≈ 2e-4, more than |Δ| itself with
 * physical Fresnel at n = 1.5 (|Δ| ≤ 2e-3 in the paper's room), so an error
 * in the polarization algebra alone (a sign of r_s·r_p, a rotation) could
 * pass them.  So Δ and its SE are compared relative to themselves,
 *     |x_cl − x_ref| / max(|x_ref|, DELTA_FLOOR) ≤ tol,
 * down to a floor where rounding takes over: for |Δ| below DELTA_FLOOR = 1 %
 * the bound is on E_pol − E_sca, tol·1 % of E_sca.  The float kernel's Δ
 * differs from the double reference's by at most 4.1e-8 and Δ's SE by 7.5e-8
 * (measured: paper's room, a = 0.05 … 1, fresnel and fresnel-normalized,
 * 100 to 10^4 histories, 8 seeds; heavy-tailed, a typical run gives 1e-9),
 * 13× below tol·DELTA_FLOOR = 1e-6 at the default tol: a floor of 1e-3
 * would leave a margin of 1.3 only.  That is still 200× tighter than what
 * the channel bound implies.  (Relative to itself Δ's SE agrees only to
 * 6e-2 at a = 1, where it is ~1e-6: the per-history x_pol − x_sca is a
 * float difference of nearly equal numbers.)  Returns ∞ for NaN. */
#define DELTA_FLOOR 1e-2
static double delta_diff(double ref, double cl)
{
    double r = fabs(cl - ref) / fmax(fabs(ref), DELTA_FLOOR);
    return isnan(r) ? INFINITY : r;
}

/* The Stokes components in the detector frames (METHOD §5.1) are sums of
 * signed terms and may lie near 0 (on a mirror plane of the room), so each is
 * compared on the scale of the image chains that carry them (|Q| <= I term
 * by term, and a rounding error of a frame's angle moves Q by that much
 * times I): |x_cl − x_ref| / max(|x_ref|, E_images,ref) <= tol; in a scene
 * with rough or polarizing-diffuse faces their local estimates carry Q, U, V
 * too, and E_diffuse,ref joins the scale.  Measured
 * on the built-in scene at a = 0.6 and 1: ≤ 1e-7.  Writes one line; returns the number of
 * detectors beyond tol, and each detector's worst difference in det_worst. */
static int stokes_check(FILE *out, const polmc_scene *s, const polmc_results *rr,
                        const polmc_results *rcl, double tol, double *det_worst)
{
    double worst = 0;
    const char *worst_det = "", *worst_what = "";
    int nbad = 0, ext = polmc_scene_has_extended(s);
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *a = &rr->det[d], *b = &rcl->det[d];
        double fl = fabs(a->images_pol.mean) + (ext ? fabs(a->diffuse_pol.mean) : 0);
        struct { const char *name; double ref, cl; } c[] = {
            { "S_Q", a->S_Q.mean, b->S_Q.mean }, { "S_U", a->S_U.mean, b->S_U.mean },
            { "S_V", a->S_V.mean, b->S_V.mean } };
        int bad = 0;
        det_worst[d] = 0;
        for (int i = 0; i < 3; i++) {
            double m = fmax(fabs(c[i].ref), fl);
            double x = m == 0 ? fabs(c[i].cl - c[i].ref) : fabs(c[i].cl - c[i].ref) / m;
            if (isnan(x)) x = INFINITY;
            if (!(x <= tol)) bad = 1;
            if (!(x <= worst)) worst = x, worst_det = s->det[d].name, worst_what = c[i].name;
            det_worst[d] = fmax(det_worst[d], x);
        }
        nbad += bad;
    }
    fprintf(out, "polarization (S_Q, S_U, S_V in the detector frames): worst |cl - ref| / max(|ref|, "
           "%s) %.1e (%s at %s)  %s\n", ext ? "E_images + E_diffuse" : "E_images", worst, worst_what,
            worst_det, nbad ? "DISAGREE" : "ok");
    return nbad;
}

/* The OpenCL engine's options of a check; 0, or POLMC_ERR_INPUT. */
static int engine_options(const polmc_check_options *o, polmc_cl_options *cl, polmc_error *err)
{
    memset(cl, 0, sizeof *cl);
    if (polmc_api_engine_options(cl, o->engine_options, o->n_engine_options, err) != 0)
        return POLMC_ERR_INPUT;
    if (o->precision && strcmp(o->precision, "float") && strcmp(o->precision, "double")) {
        polmc_api_error(err, POLMC_ERR_INPUT, "--precision: one of float, double");
        return POLMC_ERR_INPUT;
    }
    if (o->photons == 0) {
        polmc_api_error(err, POLMC_ERR_INPUT, "--photons: must be at least 1");
        return POLMC_ERR_INPUT;
    }
    if (o->photons > 100000000ULL) {
        polmc_api_error(err, POLMC_ERR_INPUT, "--photons: at most 1e8 (the reference engine is serial)");
        return POLMC_ERR_INPUT;
    }
    if (!(o->tolerance > 0) || !isfinite(o->tolerance)) {
        polmc_api_error(err, POLMC_ERR_INPUT, "--tolerance: expects a positive number");
        return POLMC_ERR_INPUT;
    }
    cl->device = o->device;
    cl->generic = o->generic;
    cl->double_precision = o->precision && !strcmp(o->precision, "double");
    return 0;
}

/* Writes the comparison of the two engines' results to out and fills r's
 * detectors; 1 when they agree. */
static int compare(FILE *out, const polmc_scene *s, const polmc_results *rr,
                   const polmc_results *rcl, double tol, polmc_check_report *r)
{
    fprintf(out, "%-16s %12s %12s %9s %9s %9s %9s %9s %9s %9s %9s %9s %9s  %s\n", "detector",
            "E_pol(ref)", "E_pol(cl)", "E_pol", "E_sca", "direct", "img_pol", "img_sca", "dif_pol",
            "dif_sca", "imgK", "delta", "delta_se", "");
    double worst = 0;
    const char *worst_what = "", *worst_det = "";
    int nbad = 0, dbad = 0;
    double dworst[2] = { 0, 0 };   /* Δ, its SE */
    const char *dworst_det[2] = { "", "" };
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *a = &rr->det[d], *b = &rcl->det[d];
        struct { const char *name; double x; } c[] = {
            { "E_pol", rel_diff(a->E_pol.mean, b->E_pol.mean) },
            { "E_sca", rel_diff(a->E_sca.mean, b->E_sca.mean) },
            { "direct", rel_diff(a->direct.mean, b->direct.mean) },
            { "images_pol", rel_diff(a->images_pol.mean, b->images_pol.mean) },
            { "images_sca", rel_diff(a->images_sca.mean, b->images_sca.mean) },
            { "diffuse_pol", rel_diff(a->diffuse_pol.mean, b->diffuse_pol.mean) },
            { "diffuse_sca", rel_diff(a->diffuse_sca.mean, b->diffuse_sca.mean) },
            { "imgK", fmax(rel_diff(a->imgK_pol.mean, b->imgK_pol.mean),
                           rel_diff(a->imgK_sca.mean, b->imgK_sca.mean)) },
            { "delta", delta_diff(a->rel_diff.mean, b->rel_diff.mean) },
            { "delta_se", delta_diff(a->rel_diff.se, b->rel_diff.se) },
        };
        int bad = 0;
        for (size_t i = 0; i < sizeof c / sizeof *c; i++) {
            if (!(c[i].x <= tol)) bad = 1;
            if (!(c[i].x <= worst)) {
                worst = c[i].x;
                worst_what = c[i].name;
                worst_det = s->det[d].name;
            }
        }
        nbad += bad;
        for (int i = 0; i < 2; i++)
            if (!(c[8 + i].x <= dworst[i])) dworst[i] = c[8 + i].x, dworst_det[i] = s->det[d].name;
        dbad += !(c[8].x <= tol) || !(c[9].x <= tol);
        fprintf(out, "%-16.16s %12.8g %12.8g %9.1e %9.1e %9.1e %9.1e %9.1e %9.1e %9.1e %9.1e %9.1e "
                     "%9.1e  %s\n",
                s->det[d].name, a->E_pol.mean, b->E_pol.mean, c[0].x, c[1].x, c[2].x, c[3].x,
                c[4].x, c[5].x, c[6].x, c[7].x, c[8].x, c[9].x, bad ? "DISAGREE" : "ok");
        polmc_check_detector *cd = &r->det[d];
        snprintf(r->names[d], sizeof r->names[d], "%s", s->det[d].name);
        cd->name = r->names[d];
        cd->E_pol_reference = a->E_pol.mean;
        cd->E_pol_opencl = b->E_pol.mean;
        cd->E_pol = c[0].x, cd->E_sca = c[1].x, cd->direct = c[2].x;
        cd->images_pol = c[3].x, cd->images_sca = c[4].x;
        cd->diffuse_pol = c[5].x, cd->diffuse_sca = c[6].x, cd->image_order_K = c[7].x;
        cd->delta = c[8].x, cd->delta_se = c[9].x;
        cd->agree = !bad;
    }
    /* faces and totals */
    double fworst = 0;
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_face_result *a = &rr->face[f], *b = &rcl->face[f];
        double x[4] = { rel_diff(a->E_avg_pol.mean, b->E_avg_pol.mean),
                        rel_diff(a->E_avg_sca.mean, b->E_avg_sca.mean),
                        rel_diff(a->absorbed_pol.mean, b->absorbed_pol.mean),
                        rel_diff(a->absorbed_sca.mean, b->absorbed_sca.mean) };
        for (int i = 0; i < 4; i++) fworst = fmax(fworst, isnan(x[i]) ? INFINITY : x[i]);
    }
    double ab = fmax(rel_diff(rr->absorbed_total.mean, rcl->absorbed_total.mean),
                     rel_diff(rr->absorbed_total_sca.mean, rcl->absorbed_total_sca.mean));
    double ev = rel_diff(rr->events_per_history.mean, rcl->events_per_history.mean);
    int tot_bad = !(fworst <= tol) || !(ab <= tol) || !(ev <= tol) ||
                  rr->truncated_histories != rcl->truncated_histories;
    fprintf(out, "\nfaces (E_avg, absorbed): %.1e   absorbed total: %.1e   events/history: %.1e   "
                 "capped histories: %llu vs %llu  %s\n", fworst, ab, ev,
            (unsigned long long)rr->truncated_histories, (unsigned long long)rcl->truncated_histories,
            tot_bad ? "DISAGREE" : "ok");
    fprintf(out, "delta (E_pol/E_sca - 1): worst |cl - ref| / max(|ref|, %.0e) %.1e at %s, of its SE "
                 "%.1e at %s  %s\n", DELTA_FLOOR, dworst[0], dworst_det[0], dworst[1],
            dworst_det[1], dbad ? "DISAGREE" : "ok");
    double *sworst = calloc((size_t)(s->ndet > 0 ? s->ndet : 1), sizeof *sworst);
    if (!sworst) return -1;
    int sbad = stokes_check(out, s, rr, rcl, tol, sworst);
    for (int d = 0; d < s->ndet; d++) {
        r->det[d].stokes = sworst[d];
        if (!(sworst[d] <= tol)) r->det[d].agree = 0;
    }
    free(sworst);
    if (s->ndet > 0) {
        const polmc_det_result *a = &rr->det[0];
        fprintf(out, "for scale: the statistical error of E_pol at %s is %.1e relative; "
                     "Δ = %.6g (reference) vs %.6g (opencl)\n", s->det[0].name,
                a->E_pol.mean != 0 ? a->E_pol.se / fabs(a->E_pol.mean) : 0, a->rel_diff.mean,
                rcl->det[0].rel_diff.mean);
    }
    if (sbad)
        fprintf(out, "DISAGREE: the polarization at %d detector%s beyond %.0e\n", sbad,
                sbad == 1 ? "" : "s", tol);
    if (nbad || tot_bad) {
        fprintf(out, "DISAGREE: %d detector%s and %s beyond %.0e (worst %.2e: %s at %s)\n", nbad,
                nbad == 1 ? "" : "s", tot_bad ? "the face/global tallies" : "no face/global tally",
                tol, worst, worst_what, worst_det);
    } else if (!sbad) {
        fprintf(out, "agree: every difference within %.0e (worst %.2e: %s at %s)\n", tol, worst,
                worst_what, worst_det);
    }
    return !sbad && !nbad && !tot_bad;
}

/* The test handle of polmc_check_options.test_plant_sq. */
static void plant(const polmc_check_options *o, const polmc_scene *s, const polmc_results *rr,
                  polmc_results *rcl)
{
    if (o->test_plant_sq == 0 || s->ndet == 0) return;
    const polmc_det_result *a = &rr->det[0];
    rcl->det[0].S_Q.mean += o->test_plant_sq * fmax(fabs(a->S_Q.mean), fabs(a->images_pol.mean));
    if (o->message) {
        char line[POLMC_ERROR_MAX];
        snprintf(line, sizeof line, "polmc check: test_plant_sq %g: the OpenCL engine's S_Q at %s "
                                    "shifted (a test's planted disagreement)",
                 o->test_plant_sq, s->det[0].name);
        o->message(o->message_ctx, line);
    }
}

void polmc_check_report_free(polmc_check_report *r)
{
    if (!r) return;
    free(r->text);
    free(r->det);
    free(r->names);
    free(r);
}

polmc_check_report *polmc_check_scene(const polmc_scene_doc *doc, const polmc_check_options *o,
                                      polmc_error *err)
{
    polmc_api_clear(err);
    polmc_check_options defaults;
    if (!o) polmc_check_options_init(&defaults), o = &defaults;
    polmc_cl_options cl_opts;
    if (engine_options(o, &cl_opts, err) != 0) return NULL;
    polmc_scene s;
    if (polmc_api_build(doc, &s, NULL, err) != 0) return NULL;
    polmc_scene_resolve_tail_ratio(&s);   /* "auto": chosen once, read by both engines */

    char msg[POLMC_ERROR_MAX];
    polmc_check_report *r = calloc(1, sizeof *r);
    polmc_cl *cl = NULL;
    polmc_tally tr, tc;
    memset(&tr, 0, sizeof tr);
    memset(&tc, 0, sizeof tc);
    polmc_results rr, rcl;
    memset(&rr, 0, sizeof rr);
    memset(&rcl, 0, sizeof rcl);
    polmc_api_capture cap = { NULL, 0, NULL };
    int ok = 0;
    if (!r || !(r->det = calloc((size_t)(s.ndet > 0 ? s.ndet : 1), sizeof *r->det)) ||
        !(r->names = calloc((size_t)(s.ndet > 0 ? s.ndet : 1), sizeof *r->names))) {
        polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
        goto done;
    }
    r->ndet = s.ndet;
    if (!polmc_cl_available()) {
        polmc_api_error(err, POLMC_ERR_DEVICE, "no OpenCL device found (install an OpenCL driver, "
                                               "e.g. pocl-opencl-icd); nothing to check");
        goto done;
    }
    cl = polmc_cl_create(&s, &cl_opts, msg, sizeof msg);
    if (!cl) {
        polmc_api_error(err, POLMC_ERR_DEVICE, "%s", msg);
        goto done;
    }
    if (polmc_tally_init(&tr, s.ndet) || polmc_tally_init(&tc, s.ndet)) {
        polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
        goto done;
    }
    polmc_tail_thresholds(&s, tr.tail_exp);   /* the tail counts (METHOD §8.4) */
    polmc_tail_thresholds(&s, tc.tail_exp);
    double t0 = polmc_now();
    if (polmc_reference_run(&s, o->seed, 0, o->photons, &tr) != 0) {
        polmc_api_error(err, POLMC_ERR_RUN, "reference engine: out of memory");
        goto done;
    }
    double t_ref = polmc_now() - t0;
    t0 = polmc_now();
    if (polmc_cl_run(cl, o->seed, 0, o->photons, &tc, msg, sizeof msg) != 0) {
        polmc_api_error(err, POLMC_ERR_RUN, "%s", msg);
        goto done;
    }
    double t_cl = polmc_now() - t0;
    if (polmc_results_from_tally(&s, &tr, &rr) || polmc_results_from_tally(&s, &tc, &rcl)) {
        polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
        goto done;
    }
    plant(o, &s, &rr, &rcl);

    FILE *out = polmc_api_capture_open(&cap);
    if (!out) {
        polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
        goto done;
    }
    double tol = o->tolerance;
    fprintf(out, "polmc check: %llu histories of stream %llu, the same in both engines (METHOD §7)\n",
            (unsigned long long)o->photons, (unsigned long long)o->seed);
    fprintf(out, "  reference: host CPU, serial, double      %8.3f s\n", t_ref);
    fprintf(out, "  opencl:    %s, %s, %s kernel   %8.3f s (build %.2f s)\n", polmc_cl_device_name(cl),
            cl_opts.double_precision ? "double" : "float",
            cl_opts.generic ? "generic" : "specialised", t_cl, polmc_cl_compile_seconds(cl));
    fprintf(out, "  bound: relative difference <= %.0e for E_pol, E_sca and every component; for\n"
                 "         delta = E_pol/E_sca - 1 and its SE, |cl - ref| / max(|ref|, %.0e) <= %.0e\n\n",
            tol, DELTA_FLOOR, tol);
    int agree = compare(out, &s, &rr, &rcl, tol, r);
    r->text = polmc_api_capture_close(&cap);
    cap.f = NULL;
    if (agree < 0 || !r->text) {
        polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
        goto done;
    }
    r->agree = agree;
    ok = 1;
done:
    if (cap.f) free(polmc_api_capture_close(&cap));
    polmc_results_free(&rr);
    polmc_results_free(&rcl);
    if (tr.sum) polmc_tally_free(&tr);
    if (tc.sum) polmc_tally_free(&tc);
    polmc_cl_free(cl);
    polmc_scene_free(&s);
    if (!ok) {
        polmc_check_report_free(r);
        return NULL;
    }
    return r;
}

int polmc_check_agree(const polmc_check_report *r) { return r && r->agree; }
int polmc_check_detector_count(const polmc_check_report *r) { return r ? r->ndet : 0; }

const polmc_check_detector *polmc_check_detector_at(const polmc_check_report *r, int i)
{
    return r && i >= 0 && i < r->ndet ? &r->det[i] : NULL;
}

const char *polmc_check_text(const polmc_check_report *r) { return r ? r->text : NULL; }
