/* Batch means (METHOD §8.1): the run's histories cut into consecutive
 * batches by history index, and the sums of every tally channel over each.
 *
 * They give (i) a second standard error of every mean, independent of the
 * per-history one, as a cross-check; (ii) the standard error of any smooth
 * function of the channel means (a grid's uniformity, a degree of
 * polarization) without per-history cross moments: the function is
 * evaluated on each batch and on the whole run, and
 *
 *     Var θ ≈ B/(B−1) · Σ_b n_b² (θ_b − θ)² / N²
 *
 * (the batch-means variance, weighted for unequal batch sizes; for a linear
 * θ it is the usual Σ(θ_b − θ̄)²/(B(B−1)) when the sizes are equal).
 *
 * The schedule depends only on the history count, never on timing: batches
 * hold `size` histories; when POLMC_BATCH_CAP are closed, neighbours merge
 * in pairs and `size` doubles, so between POLMC_BATCH_CAP/2 and
 * POLMC_BATCH_CAP batches are closed once the run is past the first size. */
#ifndef POLMC_BATCH_H
#define POLMC_BATCH_H

#include <stdint.h>
#include "polmc/tally.h"

#define POLMC_BATCH_CAP 64

/* Fewer batches than this and batch statistics are not reported (too noisy:
 * the SE of an SE from B batches is ≈ 1/sqrt(2(B−1)), 20 % at 16). */
#define POLMC_BATCH_MIN 16

typedef struct polmc_batches {
    int nchan;             /* the width of a row: nsum sums, then the squares */
    int nsum;              /* the tally's channels */
    int ndet;
    int nbatch;            /* closed batches */
    uint64_t size;         /* histories per batch now */
    uint64_t *n;           /* [POLMC_BATCH_CAP] histories of batch b */
    double *sum;           /* [POLMC_BATCH_CAP][nchan] over batch b: Σ x of every channel,
                              then Σ x² of each detector's TOT_POL and TOT_SCA
                              (polmc_batch_sq; the statistical checks, host/stats/checks.h) */
    double *last;          /* [nchan] the tally's sums at the last boundary */
    uint64_t last_histories;
} polmc_batches;

/* The column of Σ x² of detector d's TOT_POL (row 0) or TOT_SCA (row 1). */
static inline int polmc_batch_sq(const polmc_batches *b, int d, int row)
{
    return b->nsum + 2 * d + row;
}

/* For the tally of ndet detectors; size0: histories of the first batches (≥ 1). */
int polmc_batches_init(polmc_batches *b, int ndet, uint64_t size0);
void polmc_batches_free(polmc_batches *b);

/* The first batch size for a run of `photons` histories, so that a bounded
 * run ends with ≥ POLMC_BATCH_CAP/2 batches, but never below `floor` (≥ 1:
 * launches end at batch boundaries, and a launch of a handful of histories
 * wastes a device); an unbounded one (photons ≥ POLMC_MAX_PHOTONS) starts at
 * `unbounded`. */
uint64_t polmc_batches_first_size(uint64_t photons, uint64_t unbounded, uint64_t floor);

/* Histories left before the open batch closes, given the tally's count. */
uint64_t polmc_batches_room(const polmc_batches *b, uint64_t histories);

/* After a launch that ended at or before the open batch's end: closes it when
 * t->histories reached that end. */
void polmc_batches_update(polmc_batches *b, const polmc_tally *t);

/* Closes the open batch, whatever its size (the end of the run). */
void polmc_batches_finish(polmc_batches *b, const polmc_tally *t);

/* A statistic of the channel sums `sum` over n histories (e.g. sum[c]/n). */
typedef double (*polmc_batch_stat)(const double *sum, double n, void *ctx);

/* θ on the whole run (from `total`, the run's sums over `n_total` histories)
 * and its batch-means standard error; se = NaN with fewer than
 * POLMC_BATCH_MIN batches, or when θ is not finite on some batch. */
polmc_estimate polmc_batches_estimate(const polmc_batches *b, const double *total,
                                      uint64_t n_total, polmc_batch_stat f, void *ctx);

/* The batch-means SE of one channel's mean (NaN as above). */
double polmc_batches_channel_se(const polmc_batches *b, const double *total, uint64_t n_total,
                                int chan);

#endif
