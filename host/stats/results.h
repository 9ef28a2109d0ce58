/* A run's results assembled from its tally, batches and Stokes channels;
 * see results.c.  The structs themselves (polmc_results) are in
 * polmc/tally.h. */
#ifndef POLMC_RESULTS_H
#define POLMC_RESULTS_H

#include "polmc/tally.h"
#include "stats/batch.h"

/* Fills r's batch-means SEs (E_pol, E_sca, Δ per detector) from b and the
 * run's tally t, and hands b to r (r->batches; polmc_results_free frees it). */
void polmc_results_take_batches(polmc_results *r, const polmc_tally *t, polmc_batches *b);

/* Fills r->det[d].S_Q, S_U, S_V (means, per-history SEs) and the means of
 * dop and aop_deg from the tally; their SEs NaN (see below). */
void polmc_results_stokes(polmc_results *r, const polmc_tally *t);

/* The batch-means SEs of dop and aop_deg (NaN with too few batches, or
 * where the statistic is undefined on the run or on a batch). */
void polmc_results_stokes_batches(polmc_results *r, const polmc_tally *t, const polmc_batches *b);

#endif
