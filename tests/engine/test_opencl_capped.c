/* Histories stopped by estimator.max_events are counted once per history,
 * however many detector chunks (vector lanes of 4/8/16 detectors, one
 * work-item each) trace it: the OpenCL count equals the reference's on the
 * same histories.  (It once counted every chunk: 18 detectors, two chunks,
 * twice the histories.)  The scenes make roulette kill about half of the
 * histories before the cap (threshold 0.5, ρ_d = 0.6: p = 0.72 at the second
 * collision), so the count is neither 0 nor N and both engines must decide
 * every roulette draw alike; the float kernel could part from the double
 * reference only on a draw within ~1e-7 of p, which these fixed seeds do not
 * meet (the test would then fail by a count of 1, deterministically).
 * Exit 77 (skip) without an OpenCL device. */
#include <stdio.h>
#include <string.h>
#include "check.h"
#include "engines/opencl/engine_opencl.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"

/* ndet floor detectors on a grid, facing +z. */
static polmc_scene capped_scene(int ndet, double a, int K)
{
    polmc_scene s = fixture_paper_room(0.6, a, 1.5, POLMC_FRESNEL, 0);
    double pos[64][3], nrm[64][3];
    for (int i = 0; i < ndet; i++) {
        pos[i][0] = 0.05 + 0.9 * (i % 8) / 7.0, pos[i][1] = 0.1 + 0.1 * (i / 8), pos[i][2] = 0;
        nrm[i][0] = nrm[i][1] = 0, nrm[i][2] = 1;
    }
    fixture_set_detectors(&s, ndet, (const double(*)[3])pos, (const double(*)[3])nrm);
    s.max_events = 2;
    s.roulette_threshold = 0.5;
    s.image_order = K;
    return s;
}

static void compare(const char *label, polmc_scene *s, int generic, uint64_t n, uint64_t seed)
{
    char err[1024];
    polmc_cl_options o;
    memset(&o, 0, sizeof o);
    o.generic = generic;
    polmc_cl *cl = polmc_cl_create(s, &o, err, sizeof err);
    CHECK(cl != NULL, "%s: %s", label, err);
    if (!cl) return;
    polmc_tally tr, tc;
    polmc_tally_init(&tr, s->ndet);
    polmc_tally_init(&tc, s->ndet);
    polmc_reference_run(s, seed, 0, n, &tr);
    CHECK(polmc_cl_run(cl, seed, 0, n, &tc, err, sizeof err) == 0, "%s: %s", label, err);
    printf("%s: %d detectors, %llu histories: capped %llu (reference) vs %llu (opencl)\n", label,
           s->ndet, (unsigned long long)n, (unsigned long long)tr.truncated,
           (unsigned long long)tc.truncated);
    CHECK(tr.truncated > n / 10 && tr.truncated < n - n / 10,
          "%s: test too weak: %llu of %llu capped", label, (unsigned long long)tr.truncated,
          (unsigned long long)n);
    CHECK(tc.truncated == tr.truncated, "%s: opencl counts %llu capped histories, reference %llu",
          label, (unsigned long long)tc.truncated, (unsigned long long)tr.truncated);
    CHECK(tc.histories == n, "%s: %llu histories", label, (unsigned long long)tc.histories);
    polmc_tally_free(&tr);
    polmc_tally_free(&tc);
    polmc_cl_free(cl);
}

int main(void)
{
    if (!polmc_cl_available()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd)\n");
        return 77;
    }
    /* one chunk (the count was right), two chunks of 16, three; the generic
     * kernel shares the counting line */
    polmc_scene s1 = capped_scene(9, 0.6, 1), s2 = capped_scene(18, 0.6, 1);
    polmc_scene s3 = capped_scene(40, 0, 0);
    compare("1 chunk", &s1, 0, 10000, 5);
    compare("2 chunks", &s2, 0, 10000, 5);
    compare("3 chunks, a = 0", &s3, 0, 10000, 6);
    compare("2 chunks, generic", &s2, 1, 4000, 7);
    polmc_scene_free(&s1);
    polmc_scene_free(&s2);
    polmc_scene_free(&s3);
    return check_finish("test_opencl_capped");
}
