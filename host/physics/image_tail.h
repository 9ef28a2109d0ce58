/* The stochastic tail of the image series, host side: the threshold table,
 * the importance weight, the choice of the tail ratio q, and the whole draw
 * as the reference engine makes it.  The integer sampling itself is shared
 * with the kernel (include/polmc/image_tail.h, which states the estimator);
 * the OpenCL host must take its table and q from here, so that both engines
 * draw the same image at every scoring event.
 */
#ifndef POLMC_HOST_IMAGE_TAIL_H
#define POLMC_HOST_IMAGE_TAIL_H

#include <stdint.h>
#include "polmc/image_tail.h"
#include "polmc/scene.h"

/* The threshold table of ratio q in (0, POLMC_TAIL_Q_MAX]: T[m] =
 * #{v in [0, 2^24): (v + 0.5)·2^-24 < q^m} with q^m = pow(q, m) in double,
 * for m = 0, 1, … up to and including the first m with T[m] = 0.  Returns
 * the number of entries written (>= 2: T[0] = 2^24 and the final 0), or −1
 * when q is out of range or the table would need more than cap entries. */
int polmc_tail_table(double q, uint32_t *T, int cap);

/* The importance weight of a draw: 1/(P(M)·P(t)) =
 * (2^24/(T[M] − T[M+1]))·(2^24/k_t), in double.  T[M] > T[M+1] for every M
 * that polmc_tail_order() returns (a draw m0 with T[M+1] <= m0 < T[M]
 * exists), and k_t >= 1 for every t that polmc_tail_pick() returns. */
double polmc_tail_weight(const uint32_t *T, int M, uint32_t kt);

/* The tail ratio chosen for a scene when estimator.image_tail_ratio is
 * "auto" (pure).  The rule: the image sums A_n of orders n = 6 and
 * 12 (every image of the order, polarized and scalar) from the source centre
 * (normal −z) to a generic floor point (0.37 Lx, 0.41 Ly, 0) facing +z give
 * the per-order decay r = max over pol/sca of (A_12/A_6)^(1/6), and
 * q = sqrt(r) clamped to [0.5, 0.95].  Why: with terms decaying like r^n the
 * tail's second moment is ∝ 1/((1 − q)(1 − r²/q)), finite only for q > r²
 * and least near q = r; but the measured r underestimates the decay at high
 * orders when polarization builds up (an example: docs/USER_GUIDE.md, "The
 * image series"), and q = sqrt(r) keeps q > r_∞²
 * for any asymptotic ratio r_∞ < r^(1/4), at a modest price when r is exact
 * (second-moment factor 33 instead of 25 at r = 0.8).  The clamp: below 0.5
 * the tail would hardly ever go past order K + 2 (and the cost saved is
 * nil), above 0.95 the mean extra order q/(1 − q) exceeds 19.  0.5 when no
 * face is specular (the tail is then never drawn). */
double polmc_tail_ratio_auto(const polmc_scene *s);

/* The q both engines use: s->image_tail_ratio when > 0, else the auto rule
 * (0 is "auto": what a scene file without the key, or with "auto", builds
 * to, and what a scene built in C has by memset). */
double polmc_scene_tail_ratio(const polmc_scene *s);

/* Stores the auto q in s when the series is stochastic and q is 0, so that
 * every history, batch, engine and report of a run reads the one value
 * without choosing it again (the command line calls it once, after building
 * the scene). */
void polmc_scene_resolve_tail_ratio(polmc_scene *s);

/* What a run needs to draw tails: on = stochastic series and some face
 * specular (else the tail is never drawn), q and its table. */
typedef struct {
    int on;
    double q;
    int len;
    uint32_t T[POLMC_TAIL_TABLE_MAX];
} polmc_tail;

/* Fills t for scene s; 0 on success, −1 when the table does not fit (q out
 * of range: a scene that was not validated). */
int polmc_tail_init(polmc_tail *t, const polmc_scene *s);

/* One draw at scoring event `event` (0 the emission, e >= 1 the e-th
 * collision) of history `history` of stream `seed`, on an emitting face of
 * axis `axis` (0, 1, 2) and side `side` (0: normal +e_axis, 1: −e_axis):
 * the image idx (i, j, k) of order n = K + 1 + M, and its weight W.
 * side = POLMC_TAIL_BOTH_SIDES is an emitter that lights both sides of the
 * axis (a luminaire inside the room, METHOD §5): word 2's 24-bit m2 picks
 * σ = +1 (m2 < 2^23) or −1, and W doubles unless idx[axis] = 0 (an image
 * that both sides contain). */
#define POLMC_TAIL_BOTH_SIDES 2
typedef struct {
    int n, M;
    uint32_t t, kt;
    int idx[3];
    double W;
} polmc_tail_sample;

polmc_tail_sample polmc_tail_draw(const polmc_tail *t, int K, uint64_t seed, uint64_t history,
                                  uint32_t event, int axis, int side);

#endif
