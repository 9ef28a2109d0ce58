/* Summaries of a calculation grid (METHOD §8.2): the average, the extremes
 * and the uniformities U0 = E_min/E_avg, U1 = E_min/E_max of its points'
 * illuminance, for the polarized and the scalar weights, and Δ of E_avg.
 *
 * Their standard errors come from batch means (host/stats/batch.h): each is a
 * function of the points' channel sums, evaluated on every batch.  A
 * per-history channel for the grid average would need each history's sum
 * over all the points, which the OpenCL engine never forms (its detectors
 * are scored in chunks, and only the per-chunk tallies leave the device). */
#ifndef POLMC_GRID_H
#define POLMC_GRID_H

#include "polmc/scene.h"
#include "polmc/tally.h"

/* A grid's points inside an obstacle, or on its face looking into it, read 0
 * by construction and are left out of every figure below. */
typedef struct {
    int points;                /* the points that count */
    polmc_estimate avg;        /* the mean of the points' E; batch-means SE */
    int min_at, max_at;        /* the detectors with the least and the largest E */
    polmc_estimate min, max;   /* E there, with that point's per-history SE */
    polmc_estimate u0, u1;     /* E_min/E_avg and E_min/E_max, the two points held fixed;
                                  batch-means SE; NaN where undefined (E_avg or E_max 0) */
} polmc_grid_stats;

typedef struct {
    polmc_grid_stats pol, sca;
    polmc_estimate delta;      /* E_avg,pol/E_avg,sca − 1, batch-means SE; NaN where E_avg,sca = 0 */
    /* 1 when the run has too few batches for batch means (fewer than
     * POLMC_BATCH_MIN): the SEs of avg, u0, u1 and delta are then upper
     * bounds from the points' own per-history SEs, their correlations taken
     * as the worst (METHOD §8.2): SE(E_avg) <= Σ SE_p / n; a ratio's RSE <=
     * the sum of its two RSEs; SE(Δ_avg) <= Σ w_p SE(Δ_p), w_p = E_sca,p/Σ E_sca
     * (to first order) */
    int se_bound;
} polmc_grid_summary;

/* Grid g of s from the run's results r.  With fewer than POLMC_BATCH_MIN
 * batches the SEs are the bounds above (se_bound); NaN only without a
 * per-history SE either. */
void polmc_grid_summarize(const polmc_scene *s, const polmc_results *r, int g,
                          polmc_grid_summary *out);

#endif
