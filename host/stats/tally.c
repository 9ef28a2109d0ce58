/* Tallies and their statistics (METHOD §8). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "polmc/tally.h"
#include "physics/tail.h"

int polmc_tally_init(polmc_tally *t, int ndet)
{
    memset(t, 0, sizeof *t);
    t->ndet = ndet;
    t->nchan = polmc_nchan(ndet);
    t->sum = calloc((size_t)t->nchan, sizeof *t->sum);
    t->sumsq = calloc((size_t)t->nchan, sizeof *t->sumsq);
    t->cross = calloc((size_t)(ndet > 0 ? ndet : 1), sizeof *t->cross);
    size_t nd = (size_t)(ndet > 0 ? ndet : 1);
    t->tail = calloc(nd * POLMC_TAIL_ROWS * POLMC_TAIL_BINS, sizeof *t->tail);
    t->tail_exp = malloc(nd * sizeof *t->tail_exp);
    if (!t->sum || !t->sumsq || !t->cross || !t->tail || !t->tail_exp) {
        polmc_tally_free(t);
        return -1;
    }
    for (int d = 0; d < ndet; d++) t->tail_exp[d] = POLMC_TAIL_OFF;
    return 0;
}

void polmc_tally_zero(polmc_tally *t)
{
    t->histories = t->truncated = 0;
    memset(t->sum, 0, (size_t)t->nchan * sizeof *t->sum);
    memset(t->sumsq, 0, (size_t)t->nchan * sizeof *t->sumsq);
    memset(t->cross, 0, (size_t)t->ndet * sizeof *t->cross);
    memset(t->tail, 0, (size_t)t->ndet * POLMC_TAIL_ROWS * POLMC_TAIL_BINS * sizeof *t->tail);
}

void polmc_tally_free(polmc_tally *t)
{
    free(t->sum);
    free(t->sumsq);
    free(t->cross);
    free(t->tail);
    free(t->tail_exp);
    t->sum = t->sumsq = t->cross = NULL;
    t->tail = NULL;
    t->tail_exp = NULL;
}

void polmc_tally_add(polmc_tally *t, const polmc_tally *o)
{
    t->histories += o->histories;
    t->truncated += o->truncated;
    for (int c = 0; c < t->nchan; c++) {
        t->sum[c] += o->sum[c];
        t->sumsq[c] += o->sumsq[c];
    }
    for (int d = 0; d < t->ndet; d++) t->cross[d] += o->cross[d];
    for (size_t i = 0; i < (size_t)t->ndet * POLMC_TAIL_ROWS * POLMC_TAIL_BINS; i++) t->tail[i] += o->tail[i];
}

void polmc_tally_add_history(polmc_tally *t, const double *x, double flux)
{
    t->histories++;
    for (int c = 0; c < t->nchan; c++) {
        t->sum[c] += x[c];
        t->sumsq[c] += x[c] * x[c];
    }
    for (int d = 0; d < t->ndet; d++)
    {
        double dd = x[polmc_chan_det(d, POLMC_D_TOT_POL)] - x[polmc_chan_det(d, POLMC_D_TOT_SCA)];
        t->cross[d] += dd * dd;
    }
    /* the high-score tail (METHOD §8.4) of the totals per unit source flux */
    for (int d = 0; d < t->ndet; d++)
        for (int row = 0; row < POLMC_TAIL_ROWS; row++) {
            int c = polmc_chan_det(d, row == 0 ? POLMC_D_TOT_POL : POLMC_D_TOT_SCA);
            int j = polmc_tail_bin(x[c] / flux, t->tail_exp[d]);
            if (j >= 0) t->tail[((size_t)d * POLMC_TAIL_ROWS + (size_t)row) * POLMC_TAIL_BINS + (size_t)j]++;
        }
}

/* The sample variance of the mean, (<x²> - <x>²)/N, clamped at 0 against
 * rounding (it is exactly 0 for a constant score). */
static double var_of_mean(double sum, double sumsq, double n)
{
    double m = sum / n;
    double v = (sumsq / n - m * m) / n;
    return v > 0 ? v : 0;
}

polmc_estimate polmc_tally_estimate(const polmc_tally *t, int chan)
{
    polmc_estimate e = { 0, 0 };
    if (t->histories == 0) return e;
    double n = (double)t->histories;
    e.mean = t->sum[chan] / n;
    e.se = sqrt(var_of_mean(t->sum[chan], t->sumsq[chan], n));
    return e;
}

/* Δ = P/S − 1 by the delta method on the per-history pairs (x_pol, x_sca):
 * Var(Δ) ≈ Var(x_pol − q·x_sca)/(N S²), q = P/S.  Written with the moments
 * of d = x_pol − x_sca, which the tallies keep (cross = Σ d²), as
 *   Var(x_pol − q·x_sca) = q·Var d + (1 − q)·(Var x_pol − q·Var x_sca),
 * because the textbook form Var P + q² Var S − 2q Cov(P,S) cancels
 * catastrophically when x_pol and x_sca differ by 1e-3 per history (a = 1,
 * physical Fresnel: it returned 0 where the true SE is 1e-9). */
polmc_estimate polmc_tally_rel_diff(const polmc_tally *t, int d)
{
    polmc_estimate r = { 0, 0 };
    if (t->histories == 0) return r;
    double n = (double)t->histories;
    int cp = polmc_chan_det(d, POLMC_D_TOT_POL), cs = polmc_chan_det(d, POLMC_D_TOT_SCA);
    double P = t->sum[cp] / n, S = t->sum[cs] / n;
    if (S == 0) return r;   /* P = 0 < S: Δ = −1 (a polarized source at Brewster's angle) */
    double vp = var_of_mean(t->sum[cp], t->sumsq[cp], n);
    double vs = var_of_mean(t->sum[cs], t->sumsq[cs], n);
    double vd = var_of_mean(t->sum[cp] - t->sum[cs], t->cross[d], n);
    double q = P / S;
    double v = (q * vd + (1 - q) * (vp - q * vs)) / (S * S);
    r.mean = q - 1;
    r.se = sqrt(v > 0 ? v : 0);
    return r;
}

