/* An engine whose tallies are exact integer sums (METHOD §8.3), seen from
 * outside: histories go into its exact state; the state can be exported as
 * normalised digits (host/stats/exact_sum.h), cleared, added to, and converted into
 * a polmc_tally.  Because integer addition is associative, the tally made
 * from the sum of several engines' states is bitwise the tally one engine
 * would have made from all their histories.  The MPI layer (mpi_run.h), the
 * several-device layer (multi_device.h) and checkpoints (checkpoint.h) are
 * written against this and nothing else. */
#ifndef POLMC_XENGINE_H
#define POLMC_XENGINE_H

#include <stddef.h>
#include <stdint.h>
#include "polmc/tally.h"

typedef struct polmc_xengine {
    void *ctx;
    size_t words;          /* int64 words of the exported state */
    uint64_t signature;    /* what those words mean (engine, layout, units):
                              states add only when their signatures are equal */
    /* histories [first, first+count) of stream seed added to the state */
    int (*accumulate)(void *ctx, uint64_t seed, uint64_t first, uint64_t count, char *err,
                      size_t errlen);
    /* the state as normalised digits, w[words] */
    void (*save)(void *ctx, int64_t *w);
    void (*clear)(void *ctx);
    /* state += w (normalised digits of a state with the same signature) */
    int (*add)(void *ctx, const int64_t *w, char *err, size_t errlen);
    /* t (its layout: the scene's) := the tally of the state, overwritten */
    int (*fill)(void *ctx, polmc_tally *t, char *err, size_t errlen);
} polmc_xengine;

#endif
