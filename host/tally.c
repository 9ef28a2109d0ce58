/* Tallies and their statistics (METHOD §8). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "polmc/tally.h"
#include "batch.h"
#include "stokes.h"
#include "tail.h"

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
static polmc_estimate rel_diff(const polmc_tally *t, int d)
{
    polmc_estimate r = { 0, 0 };
    if (t->histories == 0) return r;
    double n = (double)t->histories;
    int cp = polmc_chan_det(d, POLMC_D_TOT_POL), cs = polmc_chan_det(d, POLMC_D_TOT_SCA);
    double P = t->sum[cp] / n, S = t->sum[cs] / n;
    if (S == 0 || P == 0) return r;
    double vp = var_of_mean(t->sum[cp], t->sumsq[cp], n);
    double vs = var_of_mean(t->sum[cs], t->sumsq[cs], n);
    double vd = var_of_mean(t->sum[cp] - t->sum[cs], t->cross[d], n);
    double q = P / S;
    double v = (q * vd + (1 - q) * (vp - q * vs)) / (S * S);
    r.mean = q - 1;
    r.se = sqrt(v > 0 ? v : 0);
    return r;
}

/* Order K's part of Δ = P/S − 1: removing the order-K terms P_K, S_K from
 * both totals changes Δ by P/S − (P − P_K)/(S − S_K) ≈ (P_K − (P/S)·S_K)/S
 * to first order in the (small) order-K share.  In a series that decays by
 * r per order the orders beyond K add about r/(1 − r) times this: the
 * truncation bias of Δ, within a factor ~1 for r ≈ 1/2 and far less for
 * physical Fresnel (r ≈ 0.05–0.1). */
static double delta_truncation(const polmc_det_result *o)
{
    double P = o->E_pol.mean, S = o->E_sca.mean;
    if (S == 0) return 0;
    return (o->imgK_pol.mean - (P / S) * o->imgK_sca.mean) / S;
}

int polmc_results_from_tally(const polmc_scene *s, const polmc_tally *t, polmc_results *r)
{
    memset(r, 0, sizeof *r);
    r->ndet = s->ndet;
    r->det = calloc((size_t)(s->ndet > 0 ? s->ndet : 1), sizeof *r->det);
    if (!r->det) return -1;
    for (int d = 0; d < s->ndet; d++) {
        r->det[d].E_pol_batch_se = r->det[d].E_sca_batch_se = NAN;
        r->det[d].rel_diff_batch_se = NAN;
    }
    r->photons = t->histories;
    r->truncated_histories = t->truncated;
    for (int d = 0; d < s->ndet; d++) {
        polmc_det_result *o = &r->det[d];
        o->E_pol = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_TOT_POL));
        o->E_sca = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_TOT_SCA));
        o->rel_diff = rel_diff(t, d);
        o->direct = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_DIRECT));
        o->images_pol = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_IMG_POL));
        o->images_sca = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_IMG_SCA));
        o->diffuse_pol = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_DIF_POL));
        o->diffuse_sca = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_DIF_SCA));
        o->imgK_pol = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_IMGK_POL));
        o->imgK_sca = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_IMGK_SCA));
        o->tail_exp = t->tail_exp[d];
        memcpy(o->tail, t->tail + (size_t)d * POLMC_TAIL_ROWS * POLMC_TAIL_BINS, sizeof o->tail);
        /* Truncation indicator: the share of the highest image order in the
         * whole estimate, the larger of the polarized and scalar ones; its
         * error neglects the (positive) covariance with E, so it is an upper
         * estimate. */
        double sp = o->E_pol.mean > 0 ? fabs(o->imgK_pol.mean) / o->E_pol.mean : 0;
        double ss = o->E_sca.mean > 0 ? fabs(o->imgK_sca.mean) / o->E_sca.mean : 0;
        if (sp >= ss) {
            o->truncation_share = sp;
            o->truncation_share_se = o->E_pol.mean > 0 ? o->imgK_pol.se / o->E_pol.mean : 0;
        } else {
            o->truncation_share = ss;
            o->truncation_share_se = o->imgK_sca.se / o->E_sca.mean;
        }
        if (o->truncation_share >= r->image_truncation_share) {
            r->image_truncation_share = o->truncation_share;
            r->image_truncation_share_se = o->truncation_share_se;
        }
        if (s->image_series == POLMC_SERIES_DETERMINISTIC) {
            o->delta_truncation = delta_truncation(o);
            double se = o->rel_diff.se, dt = fabs(o->delta_truncation);
            o->delta_truncation_over_se = dt == 0 ? 0 : se > 0 ? dt / se : INFINITY;
            if (o->delta_truncation_over_se > r->delta_truncation_over_se) {
                r->delta_truncation_over_se = o->delta_truncation_over_se;
                r->delta_truncation_worst = d;
            }
        }
    }
    polmc_results_stokes(r, t);
    for (int f = 0; f < POLMC_NFACES; f++) {
        polmc_face_result *o = &r->face[f];
        o->E_avg_pol = polmc_tally_estimate(t, polmc_chan_face(s->ndet, f, POLMC_F_INC_POL));
        o->E_avg_sca = polmc_tally_estimate(t, polmc_chan_face(s->ndet, f, POLMC_F_INC_SCA));
        o->absorbed_pol = polmc_tally_estimate(t, polmc_chan_face(s->ndet, f, POLMC_F_ABS_POL));
        o->absorbed_sca = polmc_tally_estimate(t, polmc_chan_face(s->ndet, f, POLMC_F_ABS_SCA));
    }
    r->absorbed_total = polmc_tally_estimate(t, polmc_chan_global(s->ndet, POLMC_G_ABS_POL));
    r->absorbed_total_sca = polmc_tally_estimate(t, polmc_chan_global(s->ndet, POLMC_G_ABS_SCA));
    r->events_per_history = polmc_tally_estimate(t, polmc_chan_global(s->ndet, POLMC_G_EVENTS));
    return 0;
}

void polmc_results_free(polmc_results *r)
{
    free(r->det);
    r->det = NULL;
    free(r->checks);
    r->checks = NULL;
    if (r->batches) polmc_batches_free(r->batches);
    free(r->batches);
    r->batches = NULL;
}
