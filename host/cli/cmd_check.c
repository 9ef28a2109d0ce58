/* `polmc check [SCENE.json] [--photons N] [--seed S] [--set P=V]... [--device D]
 *               [--generic] [--precision float|double] [--tolerance T]`
 *
 * The cross-check a user runs on their own device: the reference engine and
 * the OpenCL engine trace the same histories of the same stream (METHOD §7),
 * and every detector's E_pol, E_sca and components (direct, images, diffuse,
 * highest image order), its Stokes Q, U, V (gated on the image chains' scale,
 * see stokes_check), the face and global tallies must agree to the bound
 * (default 1e-4 relative: the float kernel and the double reference differ
 * only by rounding, ~1e-7, and by an ulp in sin/log/acos; a logic error shows
 * up as a difference of the order of the statistical error, 1e-3 and more).
 * Δ = E_pol/E_sca − 1 and its SE are gated on their own scale (see
 * delta_diff below).
 *
 * Exit status: 0 the engines agree, 1 they do not (or a run failed), 2 bad
 * input, 3 no usable OpenCL device or kernel build failure.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cli/cmd_check.h"
#include "engines/opencl/engine_opencl.h"
#include "engines/reference/engine_reference.h"
#include "physics/image_tail.h"
#include "scale/runner.h"
#include "scene/scene_json.h"
#include "physics/tail.h"
#include "util/clock.h"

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

int polmc_parse_seed(const char *opt, const char *v, uint64_t *out, char *err, size_t n)
{
    if (!v || !*v) {
        snprintf(err, n, "%s: expects a non-negative integer", opt);
        return -1;
    }
    /* strtoull alone would take "-1" (as 2^64 − 1), " 7" and "+7" */
    for (const char *c = v; *c; c++)
        if (*c < '0' || *c > '9') {
            snprintf(err, n, "%s: '%s' is not a non-negative integer (decimal digits only, at most "
                             "18446744073709551615)", opt, v);
            return -1;
        }
    errno = 0;
    char *end;
    unsigned long long x = strtoull(v, &end, 10);
    if (errno == ERANGE || *end) {
        snprintf(err, n, "%s: '%s' is out of range (at most 18446744073709551615)", opt, v);
        return -1;
    }
    *out = (uint64_t)x;
    return 0;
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
 * times I): |x_cl − x_ref| / max(|x_ref|, E_images,ref) <= tol.  Measured
 * on the built-in scene at a = 0.6 and 1: ≤ 1e-7.  Prints one line; returns the number of
 * detectors beyond tol. */
static int stokes_check(const polmc_scene *s, const polmc_results *rr, const polmc_results *rcl,
                        double tol)
{
    double worst = 0;
    const char *worst_det = "", *worst_what = "";
    int nbad = 0;
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *a = &rr->det[d], *b = &rcl->det[d];
        double fl = fabs(a->images_pol.mean);
        struct { const char *name; double ref, cl; } c[] = {
            { "S_Q", a->S_Q.mean, b->S_Q.mean }, { "S_U", a->S_U.mean, b->S_U.mean },
            { "S_V", a->S_V.mean, b->S_V.mean } };
        int bad = 0;
        for (int i = 0; i < 3; i++) {
            double m = fmax(fabs(c[i].ref), fl);
            double x = m == 0 ? fabs(c[i].cl - c[i].ref) : fabs(c[i].cl - c[i].ref) / m;
            if (isnan(x)) x = INFINITY;
            if (!(x <= tol)) bad = 1;
            if (!(x <= worst)) worst = x, worst_det = s->det[d].name, worst_what = c[i].name;
        }
        nbad += bad;
    }
    printf("polarization (S_Q, S_U, S_V in the detector frames): worst |cl - ref| / max(|ref|, "
           "E_images) %.1e (%s at %s)  %s\n", worst, worst_what, worst_det, nbad ? "DISAGREE" : "ok");
    return nbad;
}

/* Test only (tests/engine/engine.cmake, opencl_check_detects_disagreement):
 * POLMC_TEST_CHECK_PLANT_SQ=B adds B·max(|S_Q|, E_images) of the reference
 * to the OpenCL engine's S_Q at the first detector, a disagreement of B on
 * the polarization gate's own scale that a correct build does not have.
 * Unset (as for every user), nothing changes. */
static void test_plant(const polmc_scene *s, const polmc_results *rr, polmc_results *rcl)
{
    const char *v = getenv("POLMC_TEST_CHECK_PLANT_SQ");
    if (!v || !*v || s->ndet == 0) return;
    double b = strtod(v, NULL);
    const polmc_det_result *a = &rr->det[0];
    rcl->det[0].S_Q.mean += b * fmax(fabs(a->S_Q.mean), fabs(a->images_pol.mean));
    fprintf(stderr, "polmc check: POLMC_TEST_CHECK_PLANT_SQ=%g: the OpenCL engine's S_Q at %s shifted "
                    "(a test's planted disagreement)\n", b, s->det[0].name);
}

int polmc_cmd_check(int argc, char **argv)
{
    char err[1024];
    const char *file = NULL;
    const char *sets[256];
    int nsets = 0;
    uint64_t photons = 10000, seed = 1;
    double tol = 1e-4;
    polmc_cl_options o;
    memset(&o, 0, sizeof o);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = 1;
        if (!strcmp(a, "--photons")) {
            if (parse_count(a, v, &photons, err, sizeof err)) return input_error(err);
        } else if (!strcmp(a, "--seed")) {
            if (polmc_parse_seed(a, v, &seed, err, sizeof err)) return input_error(err);
        } else if (!strcmp(a, "--set")) {
            if (nsets == 256) return input_error("--set: at most 256");
            sets[nsets++] = v;
        } else if (!strcmp(a, "--device")) {
            o.device = v;
        } else if (!strcmp(a, "--engine-option")) {   /* for developers: docs/ENVIRONMENT.md */
            if (v && polmc_cl_options_set(&o, v, err, sizeof err)) return input_error(err);
        } else if (!strcmp(a, "--tolerance")) {
            char *end;
            tol = v ? strtod(v, &end) : 0;
            if (!v || *end || !(tol > 0) || !isfinite(tol)) return input_error("--tolerance: expects a positive number");
        } else if (!strcmp(a, "--precision")) {
            if (v && !strcmp(v, "double")) o.double_precision = 1;
            else if (!v || strcmp(v, "float")) return input_error("--precision: one of float, double");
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
    if (photons == 0) return input_error("--photons: must be at least 1");
    if (photons > 100000000ULL)
        return input_error("--photons: at most 1e8 (the reference engine is serial)");

    cJSON *tree = file ? polmc_scene_read_file(file, err, sizeof err) : polmc_scene_builtin();
    if (!tree) return input_error(err);
    for (int i = 0; i < nsets; i++)
        if (polmc_scene_set(tree, sets[i], err, sizeof err) != 0) {
            cJSON_Delete(tree);
            return input_error(err);
        }
    polmc_scene s;
    if (polmc_scene_build(tree, &s, err, sizeof err) != 0) {
        cJSON_Delete(tree);
        return input_error(err);
    }
    cJSON_Delete(tree);
    polmc_scene_resolve_tail_ratio(&s);   /* "auto": chosen once, read by both engines */

    int rc = CHECK_OK;
    polmc_cl *cl = NULL;
    polmc_tally tr, tc;
    memset(&tr, 0, sizeof tr);
    memset(&tc, 0, sizeof tc);
    polmc_results rr, rcl;
    memset(&rr, 0, sizeof rr);
    memset(&rcl, 0, sizeof rcl);
    if (!polmc_cl_available()) {
        fprintf(stderr, "polmc check: no OpenCL device found (install an OpenCL driver, e.g. "
                        "pocl-opencl-icd); nothing to check\n");
        rc = CHECK_DEVICE;
        goto done;
    }
    cl = polmc_cl_create(&s, &o, err, sizeof err);
    if (!cl) {
        fprintf(stderr, "polmc check: %s\n", err);
        rc = CHECK_DEVICE;
        goto done;
    }
    if (polmc_tally_init(&tr, s.ndet) || polmc_tally_init(&tc, s.ndet)) {
        fprintf(stderr, "polmc check: out of memory\n");
        rc = CHECK_DISAGREE;
        goto done;
    }
    polmc_tail_thresholds(&s, tr.tail_exp);   /* the tail counts (METHOD §8.4) */
    polmc_tail_thresholds(&s, tc.tail_exp);
    double t0 = polmc_now();
    if (polmc_reference_run(&s, seed, 0, photons, &tr) != 0) {
        fprintf(stderr, "polmc check: reference engine: out of memory\n");
        rc = CHECK_DISAGREE;
        goto done;
    }
    double t_ref = polmc_now() - t0;
    t0 = polmc_now();
    if (polmc_cl_run(cl, seed, 0, photons, &tc, err, sizeof err) != 0) {
        fprintf(stderr, "polmc check: %s\n", err);
        rc = CHECK_DISAGREE;
        goto done;
    }
    double t_cl = polmc_now() - t0;
    if (polmc_results_from_tally(&s, &tr, &rr) || polmc_results_from_tally(&s, &tc, &rcl)) {
        fprintf(stderr, "polmc check: out of memory\n");
        rc = CHECK_DISAGREE;
        goto done;
    }
    test_plant(&s, &rr, &rcl);

    printf("polmc check: %llu histories of stream %llu, the same in both engines (METHOD §7)\n",
           (unsigned long long)photons, (unsigned long long)seed);
    printf("  reference: host CPU, serial, double      %8.3f s\n", t_ref);
    printf("  opencl:    %s, %s, %s kernel   %8.3f s (build %.2f s)\n", polmc_cl_device_name(cl),
           o.double_precision ? "double" : "float", o.generic ? "generic" : "specialised", t_cl,
           polmc_cl_compile_seconds(cl));
    printf("  bound: relative difference <= %.0e for E_pol, E_sca and every component; for\n"
           "         delta = E_pol/E_sca - 1 and its SE, |cl - ref| / max(|ref|, %.0e) <= %.0e\n\n",
           tol, DELTA_FLOOR, tol);
    printf("%-16s %12s %12s %9s %9s %9s %9s %9s %9s %9s %9s %9s %9s  %s\n", "detector", "E_pol(ref)",
           "E_pol(cl)", "E_pol", "E_sca", "direct", "img_pol", "img_sca", "dif_pol", "dif_sca",
           "imgK", "delta", "delta_se", "");
    double worst = 0;
    const char *worst_what = "", *worst_det = "";
    int nbad = 0, dbad = 0;
    double dworst[2] = { 0, 0 };   /* Δ, its SE */
    const char *dworst_det[2] = { "", "" };
    for (int d = 0; d < s.ndet; d++) {
        const polmc_det_result *a = &rr.det[d], *b = &rcl.det[d];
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
                worst_det = s.det[d].name;
            }
        }
        nbad += bad;
        for (int i = 0; i < 2; i++)
            if (!(c[8 + i].x <= dworst[i])) dworst[i] = c[8 + i].x, dworst_det[i] = s.det[d].name;
        dbad += !(c[8].x <= tol) || !(c[9].x <= tol);
        printf("%-16.16s %12.8g %12.8g %9.1e %9.1e %9.1e %9.1e %9.1e %9.1e %9.1e %9.1e %9.1e %9.1e  %s\n",
               s.det[d].name, a->E_pol.mean, b->E_pol.mean, c[0].x, c[1].x, c[2].x, c[3].x, c[4].x,
               c[5].x, c[6].x, c[7].x, c[8].x, c[9].x, bad ? "DISAGREE" : "ok");
    }
    /* faces and totals */
    double fworst = 0;
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_face_result *a = &rr.face[f], *b = &rcl.face[f];
        double x[4] = { rel_diff(a->E_avg_pol.mean, b->E_avg_pol.mean),
                        rel_diff(a->E_avg_sca.mean, b->E_avg_sca.mean),
                        rel_diff(a->absorbed_pol.mean, b->absorbed_pol.mean),
                        rel_diff(a->absorbed_sca.mean, b->absorbed_sca.mean) };
        for (int i = 0; i < 4; i++) fworst = fmax(fworst, isnan(x[i]) ? INFINITY : x[i]);
    }
    double ab = fmax(rel_diff(rr.absorbed_total.mean, rcl.absorbed_total.mean),
                     rel_diff(rr.absorbed_total_sca.mean, rcl.absorbed_total_sca.mean));
    double ev = rel_diff(rr.events_per_history.mean, rcl.events_per_history.mean);
    int tot_bad = !(fworst <= tol) || !(ab <= tol) || !(ev <= tol) ||
                  rr.truncated_histories != rcl.truncated_histories;
    printf("\nfaces (E_avg, absorbed): %.1e   absorbed total: %.1e   events/history: %.1e   "
           "capped histories: %llu vs %llu  %s\n", fworst, ab, ev,
           (unsigned long long)rr.truncated_histories, (unsigned long long)rcl.truncated_histories,
           tot_bad ? "DISAGREE" : "ok");
    printf("delta (E_pol/E_sca - 1): worst |cl - ref| / max(|ref|, %.0e) %.1e at %s, of its SE "
           "%.1e at %s  %s\n", DELTA_FLOOR, dworst[0], dworst_det[0], dworst[1], dworst_det[1],
           dbad ? "DISAGREE" : "ok");
    int sbad = stokes_check(&s, &rr, &rcl, tol);
    if (s.ndet > 0) {
        const polmc_det_result *a = &rr.det[0];
        printf("for scale: the statistical error of E_pol at %s is %.1e relative; "
               "Δ = %.6g (reference) vs %.6g (opencl)\n", s.det[0].name,
               a->E_pol.mean != 0 ? a->E_pol.se / fabs(a->E_pol.mean) : 0, a->rel_diff.mean,
               rcl.det[0].rel_diff.mean);
    }
    if (sbad) {
        printf("DISAGREE: the polarization at %d detector%s beyond %.0e\n", sbad, sbad == 1 ? "" : "s", tol);
        rc = CHECK_DISAGREE;
    }
    if (nbad || tot_bad) {
        printf("DISAGREE: %d detector%s and %s beyond %.0e (worst %.2e: %s at %s)\n", nbad,
               nbad == 1 ? "" : "s", tot_bad ? "the face/global tallies" : "no face/global tally",
               tol, worst, worst_what, worst_det);
        rc = CHECK_DISAGREE;
    } else if (!sbad) {
        printf("agree: every difference within %.0e (worst %.2e: %s at %s)\n", tol, worst,
               worst_what, worst_det);
    }
done:
    polmc_results_free(&rr);
    polmc_results_free(&rcl);
    if (tr.sum) polmc_tally_free(&tr);
    if (tc.sum) polmc_tally_free(&tc);
    polmc_cl_free(cl);
    polmc_scene_free(&s);
    return rc;
}
