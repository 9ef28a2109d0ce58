/* The OpenCL engine's exact state (polmc_cl_accumulate, polmc_cl_state_*;
 * host/engines/xengine.h), on the paper's room (9 detectors: one chunk, the fused
 * path) and on 20 floor detectors (two chunks, the records path):
 *
 * 1. polmc_cl_accumulate + polmc_cl_state_fill over [0, N) gives bitwise
 *    the tally polmc_cl_run gives: the accumulation is the same.
 * 2. Histories split unevenly over three engines, their states saved and
 *    added into one, give bitwise the tally of one engine running all.
 * 3. The state is per detector, not per lane slot: an engine with 4-wide
 *    detector lanes (vector_width 4: more chunks, other padding) that adds
 *    the state of the default-width engine fills the same tally, and the
 *    two have the same signature and size.
 * 4. A cleared state is zero, and clear + add restores a state.
 * Exit 77 (skip) without an OpenCL device. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "compare.h"
#include "engines/opencl/engine_opencl.h"
#include "polmc/groups.h"
#include "fixture.h"

/* vw: the options' vector_width (0: the engine's choice) */
static polmc_cl *make(const polmc_scene *s, int vw)
{
    char err[1024];
    polmc_cl_options o = { .vector_width = vw };
    polmc_cl *e = polmc_cl_create(s, &o, err, sizeof err);
    CHECK(e != NULL, "%s", err);
    return e;
}

static void run_case(const char *name, const polmc_scene *s, uint64_t N)
{
    char err[1024];
    const uint64_t seed = 5;
    polmc_tally tr, ta, ts, tw;
    polmc_tally_init(&tr, s->ndet), polmc_tally_init(&ta, s->ndet);
    polmc_tally_init(&ts, s->ndet), polmc_tally_init(&tw, s->ndet);
    polmc_cl *a = make(s, 0), *p[3] = { make(s, 0), make(s, 0), make(s, 0) };
    polmc_cl *w4 = make(s, 4);
    if (!a || !p[0] || !p[1] || !p[2] || !w4) goto out;
    size_t words = polmc_cl_state_words(a);
    int64_t *w = malloc(words * sizeof *w), *w2 = malloc(words * sizeof *w2);
    if (!w || !w2) goto out2;

    CHECK(polmc_cl_run(a, seed, 0, N, &tr, err, sizeof err) == 0, "%s", err);
    polmc_cl_state_clear(a);
    CHECK(polmc_cl_accumulate(a, seed, 0, N, err, sizeof err) == 0, "%s", err);
    polmc_cl_state_fill(a, &ta);
    CHECK(same_tally(&tr, &ta), "%s: accumulate + fill differs from polmc_cl_run", name);

    /* cut at multiples of POLMC_GROUP, as the program cuts its shares: a
     * scene of more than 16 detectors sums groups of histories, and only a
     * call's ends may cut a group (include/polmc/groups.h) */
    uint64_t cut[4] = { 0, POLMC_GROUP, (N / 3 / POLMC_GROUP + 1) * POLMC_GROUP, N };
    for (int i = 0; i < 3; i++)
        CHECK(polmc_cl_accumulate(p[i], seed, cut[i], cut[i + 1] - cut[i], err, sizeof err) == 0,
              "%s", err);
    for (int i = 1; i < 3; i++) {
        polmc_cl_state_save(p[i], w);
        CHECK(polmc_cl_state_add(p[0], w, err, sizeof err) == 0, "%s", err);
    }
    polmc_cl_state_fill(p[0], &ts);
    CHECK(same_tally(&ta, &ts), "%s: three engines added differ from one", name);

    CHECK(polmc_cl_state_words(w4) == words &&
          polmc_cl_state_signature(w4) == polmc_cl_state_signature(a),
          "%s: the 4-lane engine's state has another size or signature", name);
    polmc_cl_state_save(a, w);
    CHECK(polmc_cl_state_add(w4, w, err, sizeof err) == 0, "%s", err);
    polmc_cl_state_fill(w4, &tw);
    CHECK(same_tally(&ta, &tw), "%s: the state read into 4-wide lanes fills another tally", name);
    polmc_cl_state_save(w4, w2);
    CHECK(!memcmp(w, w2, words * sizeof *w), "%s: the state does not round-trip through 4 lanes",
          name);

    polmc_cl_state_clear(w4);
    polmc_cl_state_save(w4, w2);
    int zero = 1;
    for (size_t i = 0; i < words; i++) zero &= w2[i] == 0;
    CHECK(zero, "%s: a cleared state is not zero", name);
    printf("%s: %zu state words, N = %llu\n", name, words, (unsigned long long)N);
out2:
    free(w);
    free(w2);
out:
    polmc_cl_free(a), polmc_cl_free(w4);
    for (int i = 0; i < 3; i++) polmc_cl_free(p[i]);
    polmc_tally_free(&tr), polmc_tally_free(&ta), polmc_tally_free(&ts), polmc_tally_free(&tw);
}

int main(void)
{
    if (!polmc_cl_available()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd)\n");
        return 77;
    }
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    run_case("paper room", &s, 6000);
    /* 20 floor detectors: two chunks of 16 lanes, five of 4 */
    free(s.det);
    s.ndet = 20;
    s.det = calloc(20, sizeof *s.det);
    for (int i = 0; i < 20; i++) {
        polmc_detector *d = &s.det[i];
        snprintf(d->name, sizeof d->name, "g%d", i);
        d->pos[0] = 0.1 + 0.2 * (i % 5), d->pos[1] = 0.125 + 0.25 * (i / 5), d->pos[2] = 0;
        d->normal[2] = 1;
    }
    run_case("20 detectors", &s, 3000);
    free(s.det);
    return check_finish("test_opencl_state");
}
