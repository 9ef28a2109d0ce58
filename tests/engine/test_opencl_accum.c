/* Accumulation precision: a black room (rho_d = 0, a = 0) makes every history
 * one emission and one absorbing hit, so every score is a known float:
 * absorbed 1 and events 1 per history, I/A_f = (float)1/(float)A_f on the
 * face hit and its square.  The tallies must be exactly N, exactly n_f
 * (the hits of face f, from its absorbed tally), exactly n_f·x_f and
 * n_f·x_f², over a million histories in many launches and calls: the
 * fixed-point sums are exact.  (A float accumulator would be off by ~1e-2
 * here, a double one by ~1e-12; exact sums have no error at any N, so a
 * relative error below 1e-6 after 1e9 histories holds a fortiori.)
 * Exit 77 (skip) without an OpenCL device. */
#include <stdio.h>
#include <string.h>
#include "check.h"
#include "engines/opencl/engine_opencl.h"
#include "fixture.h"

int main(void)
{
    if (!polmc_cl_available()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd)\n");
        return 77;
    }
    polmc_scene s = fixture_paper_room(0.0, 0.0, 1.5, POLMC_FRESNEL, 0);
    s.size[0] = 1.3, s.size[1] = 0.7, s.size[2] = 0.9;   /* areas whose inverses are not dyadic */
    s.source.center[0] = 0.65, s.source.center[1] = 0.35, s.source.center[2] = 0.9;
    for (int d = 0; d < s.ndet; d++) s.det[d].pos[1] = 0.35, s.det[d].pos[0] *= 1.3;
    char err[1024];
    polmc_cl_options o;
    memset(&o, 0, sizeof o);
    o.launch_size = 100000;
    polmc_cl *e = polmc_cl_create(&s, &o, err, sizeof err);
    CHECK(e != NULL, "%s", err);
    if (!e) return check_finish("test_opencl_accum");
    polmc_tally t;
    polmc_tally_init(&t, s.ndet);
    const uint64_t N = 1000000;
    uint64_t at = 0, cuts[] = { 123457, 500000, 999999, N };
    for (int i = 0; i < 4; i++) {
        CHECK(polmc_cl_run(e, 5, at, cuts[i] - at, &t, err, sizeof err) == 0, "%s", err);
        at = cuts[i];
    }
    double n = (double)N;
    int ga = polmc_chan_global(s.ndet, POLMC_G_ABS_POL), ge = polmc_chan_global(s.ndet, POLMC_G_EVENTS);
    CHECK(t.sum[ga] == n && t.sumsq[ga] == n, "absorbed: %.17g, squares %.17g, want %.0f", t.sum[ga],
          t.sumsq[ga], n);
    CHECK(t.sum[ge] == n && t.sumsq[ge] == n, "events: %.17g, squares %.17g, want %.0f", t.sum[ge],
          t.sumsq[ge], n);
    double hits = 0;
    for (int f = 0; f < POLMC_NFACES; f++) {
        double nf = t.sum[polmc_chan_face(s.ndet, f, POLMC_F_ABS_POL)];
        CHECK(nf == (double)(uint64_t)nf, "face %d: hit count %.17g is not an integer", f, nf);
        hits += nf;
        float x = 1.0f / (float)polmc_face_area(&s, f);
        float x2 = x * x;
        double inc = t.sum[polmc_chan_face(s.ndet, f, POLMC_F_INC_POL)];
        double inc2 = t.sumsq[polmc_chan_face(s.ndet, f, POLMC_F_INC_POL)];
        CHECK(inc == nf * (double)x, "face %d: sum of %.9g over %.0f hits is %.17g, want %.17g (rel %.2e)",
              f, (double)x, nf, inc, nf * (double)x, (inc - nf * (double)x) / (nf * (double)x));
        CHECK(inc2 == nf * (double)x2, "face %d: sum of squares %.17g, want %.17g", f, inc2,
              nf * (double)x2);
        /* what a float accumulator would give, for the record */
        float acc = 0;
        for (uint64_t k = 0; k < (uint64_t)nf; k++) acc += x;
        printf("%-8s %7.0f hits x %.9g: sum %.17g (exact %.17g; float sum %.9g, rel %.1e)\n",
               polmc_face_names[f], nf, (double)x, inc, nf * (double)x, (double)acc,
               nf > 0 ? ((double)acc - nf * (double)x) / (nf * (double)x) : 0.0);
    }
    CHECK(hits == n, "hits %.17g, want %.0f", hits, n);
    polmc_tally_free(&t);
    polmc_cl_free(e);
    polmc_scene_free(&s);
    return check_finish("test_opencl_accum");
}
