/* Batch means; see batch.h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "stats/batch.h"

int polmc_batches_init(polmc_batches *b, int ndet, uint64_t size0)
{
    memset(b, 0, sizeof *b);
    b->ndet = ndet;
    b->nsum = polmc_nchan(ndet);
    b->nchan = b->nsum + 2 * ndet;
    int nchan = b->nchan;
    b->size = size0 ? size0 : 1;
    b->n = calloc(POLMC_BATCH_CAP, sizeof *b->n);
    b->sum = calloc((size_t)POLMC_BATCH_CAP * (size_t)nchan, sizeof *b->sum);
    b->last = calloc((size_t)nchan, sizeof *b->last);
    if (!b->n || !b->sum || !b->last) {
        polmc_batches_free(b);
        return -1;
    }
    return 0;
}

void polmc_batches_free(polmc_batches *b)
{
    free(b->n);
    free(b->sum);
    free(b->last);
    b->n = NULL;
    b->sum = b->last = NULL;
}

uint64_t polmc_batches_first_size(uint64_t photons, uint64_t unbounded, uint64_t floor)
{
    uint64_t s = photons >= POLMC_MAX_PHOTONS ? unbounded
                                              : (photons + POLMC_BATCH_CAP - 1) / POLMC_BATCH_CAP;
    if (s < floor) s = floor;
    return s ? s : 1;
}

uint64_t polmc_batches_room(const polmc_batches *b, uint64_t histories)
{
    uint64_t end = b->last_histories + b->size;
    return end > histories ? end - histories : 0;
}

static void close_batch(polmc_batches *b, const polmc_tally *t)
{
    double *row = b->sum + (size_t)b->nbatch * (size_t)b->nchan;
    for (int c = 0; c < b->nsum; c++) {
        row[c] = t->sum[c] - b->last[c];
        b->last[c] = t->sum[c];
    }
    for (int d = 0; d < b->ndet; d++)
        for (int k = 0; k < 2; k++) {
            int c = polmc_batch_sq(b, d, k);
            double v = t->sumsq[polmc_chan_det(d, k ? POLMC_D_TOT_SCA : POLMC_D_TOT_POL)];
            row[c] = v - b->last[c];
            b->last[c] = v;
        }
    b->n[b->nbatch++] = t->histories - b->last_histories;
    b->last_histories = t->histories;
    if (b->nbatch < POLMC_BATCH_CAP) return;
    for (int k = 0; k < POLMC_BATCH_CAP / 2; k++) {
        double *dst = b->sum + (size_t)k * (size_t)b->nchan;
        const double *x = b->sum + (size_t)(2 * k) * (size_t)b->nchan, *y = x + b->nchan;
        for (int c = 0; c < b->nchan; c++) dst[c] = x[c] + y[c];
        b->n[k] = b->n[2 * k] + b->n[2 * k + 1];
    }
    b->nbatch = POLMC_BATCH_CAP / 2;
    b->size *= 2;
}

void polmc_batches_update(polmc_batches *b, const polmc_tally *t)
{
    if (t->histories >= b->last_histories + b->size) close_batch(b, t);
}

void polmc_batches_finish(polmc_batches *b, const polmc_tally *t)
{
    if (t->histories > b->last_histories) close_batch(b, t);
}

polmc_estimate polmc_batches_estimate(const polmc_batches *b, const double *total,
                                      uint64_t n_total, polmc_batch_stat f, void *ctx)
{
    polmc_estimate e = { f(total, (double)n_total, ctx), NAN };
    if (b->nbatch < POLMC_BATCH_MIN || n_total == 0 || !isfinite(e.mean)) return e;
    double acc = 0, N = (double)n_total;
    for (int k = 0; k < b->nbatch; k++) {
        double th = f(b->sum + (size_t)k * (size_t)b->nchan, (double)b->n[k], ctx);
        if (!isfinite(th)) return e;
        double w = (double)b->n[k] / N * (th - e.mean);
        acc += w * w;
    }
    e.se = sqrt(acc * b->nbatch / (b->nbatch - 1));
    return e;
}

static double channel_mean(const double *sum, double n, void *ctx)
{
    return sum[*(const int *)ctx] / n;
}

double polmc_batches_channel_se(const polmc_batches *b, const double *total, uint64_t n_total,
                                int chan)
{
    return polmc_batches_estimate(b, total, n_total, channel_mean, &chan).se;
}

