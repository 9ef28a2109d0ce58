/* Specialised and generic kernels (METHOD §9) on the same seed give bitwise
 * identical tallies: they share every line that computes a score; the
 * specialisation only removes code whose result is known (a·x with a = 0,
 * chains through a = 0 faces, the polarized weight when no face is
 * specular).  Checked on the paper's room at a = 0 (no Fresnel, no image
 * code), 0.6 and on a scene with per-face materials and a black disk (no
 * constant-material shortcut); with metals (METHOD §3.2), whose complex
 * Fresnel code the generic kernel always carries, on one metal everywhere
 * and on metals beside dielectrics.  Exit 77 (skip) without an OpenCL device. */
#include <stdio.h>
#include <string.h>
#include "check.h"
#include "engines/opencl/engine_opencl.h"
#include "fixture.h"

static void same(const char *label, const polmc_scene *s, uint64_t n)
{
    char err[1024];
    polmc_cl_options os, og;
    memset(&os, 0, sizeof os);
    memset(&og, 0, sizeof og);
    og.generic = 1;
    polmc_cl *a = polmc_cl_create(s, &os, err, sizeof err);
    CHECK(a != NULL, "%s specialised: %s", label, err);
    polmc_cl *b = polmc_cl_create(s, &og, err, sizeof err);
    CHECK(b != NULL, "%s generic: %s", label, err);
    if (!a || !b) return;
    polmc_tally ta, tb;
    polmc_tally_init(&ta, s->ndet);
    polmc_tally_init(&tb, s->ndet);
    CHECK(polmc_cl_run(a, 9, 0, n, &ta, err, sizeof err) == 0, "%s", err);
    CHECK(polmc_cl_run(b, 9, 0, n, &tb, err, sizeof err) == 0, "%s", err);
    size_t bytes = (size_t)ta.nchan * sizeof(double);
    int eq = !memcmp(ta.sum, tb.sum, bytes) && !memcmp(ta.sumsq, tb.sumsq, bytes) &&
             !memcmp(ta.cross, tb.cross, (size_t)s->ndet * sizeof(double)) &&
             ta.histories == tb.histories && ta.truncated == tb.truncated && fixture_same_tail(&ta, &tb);
    int first = -1;
    for (int c = 0; c < ta.nchan && first < 0; c++)
        if (ta.sum[c] != tb.sum[c] || ta.sumsq[c] != tb.sumsq[c]) first = c;
    CHECK(eq, "%s: specialised and generic tallies differ (first channel %d: %.17g vs %.17g)", label,
          first, first >= 0 ? ta.sum[first] : 0.0, first >= 0 ? tb.sum[first] : 0.0);
    printf("%s: %llu histories, specialised and generic %s; E_pol(det 0) = %.17g\n", label,
           (unsigned long long)n, eq ? "bitwise identical" : "DIFFER",
           ta.sum[polmc_chan_det(0, POLMC_D_TOT_POL)] / (double)n);
    polmc_tally_free(&ta);
    polmc_tally_free(&tb);
    polmc_cl_free(a);
    polmc_cl_free(b);
}

int main(void)
{
    if (!polmc_cl_available()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd)\n");
        return 77;
    }
    polmc_scene s0 = fixture_paper_room(0.5, 0, 1.5, POLMC_FRESNEL, 0);
    same("paper room a = 0", &s0, 50000);
    polmc_scene s6 = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    same("paper room a = 0.6", &s6, 20000);
    polmc_scene sv = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    sv.face[POLMC_WALL_X0].a = 0;
    sv.face[POLMC_FLOOR].model = POLMC_FRESNEL_NORMALIZED, sv.face[POLMC_FLOOR].rho_s = 0.5;
    sv.face[POLMC_CEILING].n = 1.8;
    sv.source.absorbing = 1;
    sv.source.radius = 0.15;
    same("per-face materials, black disk", &sv, 10000);
    /* the stochastic image tail, with a = 0 on wall_x0: the specialised
     * kernel leaves the chains through it out, the generic one computes them */
    sv.image_series = POLMC_SERIES_STOCHASTIC;
    sv.image_order = 1;
    same("per-face materials, black disk, stochastic tail", &sv, 10000);
    /* metals: aluminium everywhere, and beside dielectrics (silver normalized) */
    for (int f = 0; f < POLMC_NFACES; f++) s6.face[f].n = 0.96, s6.face[f].k = 6.69;
    same("aluminium a = 0.6", &s6, 10000);
    sv.face[POLMC_FLOOR].n = 0.12, sv.face[POLMC_FLOOR].k = 3.3;
    sv.face[POLMC_WALL_Y0].n = 0.96, sv.face[POLMC_WALL_Y0].k = 6.69, sv.face[POLMC_WALL_Y0].a = 1;
    same("metals and dielectrics, black disk, stochastic tail", &sv, 10000);
    polmc_scene_free(&s0);
    polmc_scene_free(&s6);
    polmc_scene_free(&sv);
    return check_finish("test_opencl_generic");
}
