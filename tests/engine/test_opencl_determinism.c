/* Determinism: the same seed and histories give bitwise identical tallies
 * whatever the local work size, the histories per work-item, the launch
 * size, and the way the histories are divided among polmc_cl_run calls
 * (the engine accumulates exact integers and converts them once).  Also:
 * an engine resumes correctly after the tally was touched by someone else.
 * Exit 77 (skip) without an OpenCL device. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "compare.h"
#include "engines/opencl/engine_opencl.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"

/* Runs [0, n) in the calls given by cuts (ascending, ending with n);
 * sq_fine: the options' test_sq_fine. */
static int run_split(const polmc_scene *s, size_t local, uint64_t launch, uint32_t hpw, int sq_fine,
                     const uint64_t *cuts, int ncuts, polmc_tally *t)
{
    char err[1024];
    polmc_cl_options o = { .local_size = local, .launch_size = launch, .histories_per_item = hpw,
                           .test_sq_fine = sq_fine };
    polmc_cl *e = polmc_cl_create(s, &o, err, sizeof err);
    CHECK(e != NULL, "%s", err);
    if (!e) return -1;
    uint64_t at = 0;
    for (int i = 0; i < ncuts; i++) {
        int rc = polmc_cl_run(e, 42, at, cuts[i] - at, t, err, sizeof err);
        CHECK(rc == 0, "%s", err);
        at = cuts[i];
    }
    polmc_cl_free(e);
    return 0;
}

int main(void)
{
    if (!polmc_cl_available()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd)\n");
        return 77;
    }
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    const uint64_t N = 30000;
    polmc_tally t[4];
    for (int i = 0; i < 4; i++) polmc_tally_init(&t[i], s.ndet);
    uint64_t one[] = { N };
    uint64_t three[] = { 7777, 20000, N };
    uint64_t many[] = { 1, 2, 1000, 1001, 12345, 29999, N };
    run_split(&s, 0, 0, 0, 0, one, 1, &t[0]);          /* the engine's choices */
    run_split(&s, 1, 4096, 1, 0, one, 1, &t[1]);       /* 1 history per work-item, groups of 1 */
    run_split(&s, 7, 1000, 3, 0, three, 3, &t[2]);     /* odd sizes, three calls */
    run_split(&s, 64, 0, 64, 0, many, 7, &t[3]);       /* big groups, seven calls */
    for (int i = 1; i < 4; i++)
        CHECK(same_tally(&t[0], &t[i]), "variant %d differs from the default run (E_pol det 0: %.17g vs %.17g)",
              i, t[0].sum[polmc_chan_det(0, POLMC_D_TOT_POL)], t[i].sum[polmc_chan_det(0, POLMC_D_TOT_POL)]);
    printf("4 ways (local 8/1/7/64, histories per work-item 16/1/3/64, launch auto/4096/1000/auto, "
           "1/1/3/7 calls): %s; sum of E_pol(det 0) = %.17g\n",
           same_tally(&t[0], &t[1]) && same_tally(&t[0], &t[2]) && same_tally(&t[0], &t[3])
               ? "bitwise identical" : "DIFFERENT",
           t[0].sum[polmc_chan_det(0, POLMC_D_TOT_POL)]);

    /* The squares' coarse range (exact_sums.c, polmc_ocl_choose_scales): with the
     * fine range lowered to 2^48 fine units most squares go through the
     * coarse one (still >= 2^24 coarse units here: E_f − E_c <= 23 for these
     * detectors, so a float square is exact there too); the tallies are
     * still bitwise independent of the split, and the squares agree with the
     * default run's (all fine) to the rounding of adding the two ranges. */
    {
        polmc_tally c[2];
        for (int i = 0; i < 2; i++) polmc_tally_init(&c[i], s.ndet);
        run_split(&s, 0, 0, 0, 48, one, 1, &c[0]);
        run_split(&s, 7, 1000, 3, 48, three, 3, &c[1]);
        CHECK(same_tally(&c[0], &c[1]), "coarse squares: the split changes the tally");
        double worst = 0;
        for (int i = 0; i < c[0].nchan; i++) {
            CHECK(c[0].sum[i] == t[0].sum[i], "coarse squares: sum %d changed: %.17g vs %.17g", i,
                  c[0].sum[i], t[0].sum[i]);
            double e = fabs(c[0].sumsq[i] - t[0].sumsq[i]) / fmax(fabs(t[0].sumsq[i]), 1e-300);
            if (t[0].sumsq[i] != 0 || c[0].sumsq[i] != 0) worst = fmax(worst, e);
        }
        for (int d = 0; d < s.ndet; d++) {
            double e = fabs(c[0].cross[d] - t[0].cross[d]) / fmax(fabs(t[0].cross[d]), 1e-300);
            if (t[0].cross[d] != 0 || c[0].cross[d] != 0) worst = fmax(worst, e);
        }
        CHECK(worst <= 1e-12, "coarse squares: squares differ from the fine ones by %.3e", worst);
        printf("squares through the coarse range: bitwise independent of the split, within %.1e "
               "of the fine range's\n", worst);
        for (int i = 0; i < 2; i++) polmc_tally_free(&c[i]);
    }

    /* A tally touched between calls: the engine must add on top of it, not
     * overwrite it.  Reference histories [0, 100) + opencl [100, 200) must
     * equal reference [0,100) added to a fresh opencl [100, 200). */
    {
        char err[1024];
        polmc_cl_options o;
        memset(&o, 0, sizeof o);
        polmc_cl *e = polmc_cl_create(&s, &o, err, sizeof err);
        CHECK(e != NULL, "%s", err);
        polmc_tally a, b, r;
        polmc_tally_init(&a, s.ndet);
        polmc_tally_init(&b, s.ndet);
        polmc_tally_init(&r, s.ndet);
        CHECK(polmc_cl_run(e, 42, 0, 100, &a, err, sizeof err) == 0, "%s", err);
        polmc_reference_run(&s, 42, 100, 100, &a);   /* someone else adds to a */
        CHECK(polmc_cl_run(e, 42, 200, 100, &a, err, sizeof err) == 0, "%s", err);
        CHECK(a.histories == 300, "histories %llu", (unsigned long long)a.histories);
        CHECK(polmc_cl_run(e, 42, 0, 100, &b, err, sizeof err) == 0, "%s", err);
        CHECK(polmc_cl_run(e, 42, 200, 100, &r, err, sizeof err) == 0, "%s", err);
        polmc_reference_run(&s, 42, 100, 100, &b);
        polmc_tally_add(&b, &r);
        int c = polmc_chan_det(3, POLMC_D_TOT_POL);
        CHECK(fabs(a.sum[c] - b.sum[c]) <= 1e-12 * fabs(b.sum[c]), "resumed tally %.17g vs %.17g",
              a.sum[c], b.sum[c]);
        polmc_tally_free(&a);
        polmc_tally_free(&b);
        polmc_tally_free(&r);
        polmc_cl_free(e);
    }
    for (int i = 0; i < 4; i++) polmc_tally_free(&t[i]);
    polmc_scene_free(&s);
    return check_finish("test_opencl_determinism");
}
