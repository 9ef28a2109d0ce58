/* Statistical agreement: the OpenCL engine and the reference on independent
 * streams agree within 4 combined standard errors, and the OpenCL engine
 * meets the known answers of METHOD §10 within 4 SE.  With fixed seeds the
 * outcome is fixed; for a random choice of seeds each comparison would fail
 * by chance with probability 6.3e-5, the 48 of them together with at most
 * 3.0e-3 (Bonferroni; less, since the symmetry and face-sum comparisons
 * use conservative errors).  The exact a = 0 checks (Δ = 0) cannot fail by
 * chance.  Exit 77 (skip) without an OpenCL device. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "check.h"
#include "engines/opencl/engine_opencl.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"

static const double PI_ = 3.14159265358979323846;

static int within(const char *what, polmc_estimate a, polmc_estimate b)
{
    double se = sqrt(a.se * a.se + b.se * b.se);
    double z = se > 0 ? (a.mean - b.mean) / se : (a.mean == b.mean ? 0 : INFINITY);
    CHECK(fabs(z) <= 4, "%s: %.8g +- %.2g vs %.8g +- %.2g (%.1f SE)", what, a.mean, a.se, b.mean,
          b.se, z);
    return fabs(z) <= 4;
}

static polmc_estimate exact(double v)
{
    polmc_estimate e = { v, 0 };
    return e;
}

/* The number of polarized/scalar channel pairs (detector parts and totals,
 * sums and sums of squares; face E_avg and absorbed; absorbed total) whose
 * tallies are not bitwise equal, plus the detectors with Σ(x_pol − x_sca)² ≠ 0. */
static int unequal_pairs(const polmc_tally *t)
{
    static const int pol[] = { POLMC_D_IMG_POL, POLMC_D_DIF_POL, POLMC_D_IMGK_POL, POLMC_D_TOT_POL };
    static const int sca[] = { POLMC_D_IMG_SCA, POLMC_D_DIF_SCA, POLMC_D_IMGK_SCA, POLMC_D_TOT_SCA };
    int nbad = 0;
    for (int d = 0; d < t->ndet; d++) {
        for (int i = 0; i < 4; i++) {
            int cp = polmc_chan_det(d, pol[i]), cs = polmc_chan_det(d, sca[i]);
            if (t->sum[cp] != t->sum[cs] || t->sumsq[cp] != t->sumsq[cs]) nbad++;
        }
        if (t->cross[d] != 0) nbad++;
    }
    for (int f = 0; f < POLMC_NFACES; f++)
        for (int c = POLMC_F_INC_POL; c < POLMC_F_NCHAN; c += 2) {
            int cp = polmc_chan_face(t->ndet, f, c), cs = cp + 1;
            if (t->sum[cp] != t->sum[cs] || t->sumsq[cp] != t->sumsq[cs]) nbad++;
        }
    int gp = polmc_chan_global(t->ndet, POLMC_G_ABS_POL), gs = polmc_chan_global(t->ndet, POLMC_G_ABS_SCA);
    if (t->sum[gp] != t->sum[gs] || t->sumsq[gp] != t->sumsq[gs]) nbad++;
    return nbad;
}

int main(void)
{
    if (!polmc_cl_available()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd)\n");
        return 77;
    }
    char err[1024], what[160];
    polmc_cl_options o;
    memset(&o, 0, sizeof o);

    /* 1. The paper's room at a = 0.6: opencl 2e5 histories of stream 11,
     *    reference 2e4 of stream 12. */
    {
        polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
        polmc_tally tr, tc;
        polmc_tally_init(&tr, s.ndet);
        polmc_tally_init(&tc, s.ndet);
        polmc_cl *cl = polmc_cl_create(&s, &o, err, sizeof err);
        CHECK(cl != NULL, "%s", err);
        if (!cl) return check_finish("test_opencl_stats");
        CHECK(polmc_cl_run(cl, 11, 0, 200000, &tc, err, sizeof err) == 0, "%s", err);
        polmc_reference_run(&s, 12, 0, 20000, &tr);
        polmc_results rr, rc;
        polmc_results_from_tally(&s, &tr, &rr);
        polmc_results_from_tally(&s, &tc, &rc);
        for (int d = 0; d < s.ndet; d++) {
            snprintf(what, sizeof what, "%s E_pol", s.det[d].name);
            within(what, rc.det[d].E_pol, rr.det[d].E_pol);
            snprintf(what, sizeof what, "%s E_sca", s.det[d].name);
            within(what, rc.det[d].E_sca, rr.det[d].E_sca);
            snprintf(what, sizeof what, "%s delta", s.det[d].name);
            within(what, rc.det[d].rel_diff, rr.det[d].rel_diff);
            printf("%s: E_pol %.6f +- %.1e (ref %.6f +- %.1e), delta %.3e +- %.1e (ref %.3e +- %.1e)\n",
                   s.det[d].name, rc.det[d].E_pol.mean, rc.det[d].E_pol.se, rr.det[d].E_pol.mean,
                   rr.det[d].E_pol.se, rc.det[d].rel_diff.mean, rc.det[d].rel_diff.se,
                   rr.det[d].rel_diff.mean, rr.det[d].rel_diff.se);
        }
        for (int f = 0; f < POLMC_NFACES; f++) {
            snprintf(what, sizeof what, "%s E_avg", polmc_face_names[f]);
            within(what, rc.face[f].E_avg_pol, rr.face[f].E_avg_pol);
            snprintf(what, sizeof what, "%s absorbed", polmc_face_names[f]);
            within(what, rc.face[f].absorbed_pol, rr.face[f].absorbed_pol);
        }
        within("events per history", rc.events_per_history, rr.events_per_history);
        within("absorbed total", rc.absorbed_total, rr.absorbed_total);
        /* METHOD §10: energy, and the direct illuminance under the centre */
        within("absorbed total = flux", rc.absorbed_total, exact(1.0));
        double R = 0.05;
        within("direct at x0.5 (exact)", rc.det[4].direct, exact(1 / (PI_ * (1 + R * R))));
        polmc_results_free(&rr);
        polmc_results_free(&rc);
        polmc_cl_free(cl);
        polmc_tally_free(&tr);
        polmc_tally_free(&tc);
        polmc_scene_free(&s);
    }
    /* 2. All faces Lambertian with one rho_d (a = 0): sum_f A_f E_avg,f =
     *    flux/(1 - rho_d) = 2 exactly (METHOD §10); detectors at x and 1 - x
     *    agree within error. */
    {
        polmc_scene s = fixture_paper_room(0.5, 0, 1.5, POLMC_FRESNEL, 0);
        polmc_tally tc;
        polmc_tally_init(&tc, s.ndet);
        polmc_cl *cl = polmc_cl_create(&s, &o, err, sizeof err);
        CHECK(cl != NULL, "%s", err);
        if (!cl) return check_finish("test_opencl_stats");
        CHECK(polmc_cl_run(cl, 21, 0, 200000, &tc, err, sizeof err) == 0, "%s", err);
        polmc_results rc;
        polmc_results_from_tally(&s, &tc, &rc);
        /* the sum over faces: a per-history sum, so its SE comes from the
         * per-history totals; bound it by the sum of the face SEs (faces
         * are positively correlated through the shared weight) */
        polmc_estimate tot = { 0, 0 };
        for (int f = 0; f < POLMC_NFACES; f++) {
            double A = polmc_face_area(&s, f);
            tot.mean += A * rc.face[f].E_avg_pol.mean;
            tot.se += A * rc.face[f].E_avg_pol.se;
        }
        printf("a = 0: sum A E_avg = %.6f +- %.1e (exact 2)\n", tot.mean, tot.se);
        within("sum A_f E_avg,f = flux/(1 - rho_d)", tot, exact(2.0));
        for (int d = 0; d < 4; d++) {
            snprintf(what, sizeof what, "symmetry %s / %s", s.det[d].name, s.det[8 - d].name);
            within(what, rc.det[d].E_pol, rc.det[8 - d].E_pol);
        }
        polmc_results_free(&rc);
        polmc_cl_free(cl);
        polmc_tally_free(&tc);
        polmc_scene_free(&s);
    }
    /* 3. a = 0 gives Δ = 0 exactly (METHOD §6).  The specialised kernel cannot
     *    show it: with no specular face it computes no scalar channel, and the
     *    host copies the polarized one into it (exact_sums.c, polmc_ocl_fill_tally,
     *    act_sca = 0).  The generic kernel computes both weights (act_sca = 1)
     *    by the same operations in the same order, so every polarized channel
     *    must equal its scalar twin bitwise, and Σ(x_pol − x_sca)² must be 0. */
    {
        polmc_scene s = fixture_paper_room(0.5, 0, 1.5, POLMC_FRESNEL, 0);
        polmc_cl_options og = o;
        og.generic = 1;
        polmc_tally t;
        polmc_tally_init(&t, s.ndet);
        polmc_cl *cl = polmc_cl_create(&s, &og, err, sizeof err);
        CHECK(cl != NULL, "%s", err);
        if (!cl) return check_finish("test_opencl_stats");
        CHECK(polmc_cl_run(cl, 22, 0, 20000, &t, err, sizeof err) == 0, "%s", err);
        int nbad = unequal_pairs(&t);
        CHECK(nbad == 0, "generic kernel, a = 0: %d polarized/scalar channel pairs differ", nbad);
        /* not vacuous: the channels carry light */
        CHECK(t.sum[polmc_chan_det(4, POLMC_D_DIF_SCA)] > 0, "generic kernel, a = 0: no diffuse light");
        polmc_results rc;
        polmc_results_from_tally(&s, &t, &rc);
        for (int d = 0; d < s.ndet; d++)
            CHECK(rc.det[d].rel_diff.mean == 0 && rc.det[d].rel_diff.se == 0,
                  "generic kernel, a = 0 must give delta = 0 exactly (%s: %.3e +- %.1e)",
                  s.det[d].name, rc.det[d].rel_diff.mean, rc.det[d].rel_diff.se);
        printf("generic kernel, a = 0: E_pol == E_sca bitwise in every channel pair (%s)\n",
               nbad ? "NO" : "yes");
        polmc_results_free(&rc);
        polmc_cl_free(cl);
        polmc_tally_free(&t);
        polmc_scene_free(&s);
        /* the control: the same comparison sees the pairs part at a = 0.6 */
        s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
        polmc_tally_init(&t, s.ndet);
        cl = polmc_cl_create(&s, &og, err, sizeof err);
        CHECK(cl != NULL, "%s", err);
        if (!cl) return check_finish("test_opencl_stats");
        CHECK(polmc_cl_run(cl, 22, 0, 2000, &t, err, sizeof err) == 0, "%s", err);
        nbad = unequal_pairs(&t);
        CHECK(nbad > 9 * 5, "generic kernel, a = 0.6: only %d channel pairs differ", nbad);
        printf("generic kernel, a = 0.6 (control): %d channel pairs differ\n", nbad);
        polmc_cl_free(cl);
        polmc_tally_free(&t);
        polmc_scene_free(&s);
    }
    return check_finish("test_opencl_stats");
}
