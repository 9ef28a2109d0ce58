/* Batch means (host/stats/batch.h).
 *
 * 1. The schedule, exactly: batches end at history indices fixed by the
 *    count alone (multiples of the current size), hold the exact sums of
 *    their histories, merge in pairs at POLMC_BATCH_CAP, and do not depend
 *    on how the run is cut into launches (one history a launch against
 *    random launch lengths).
 * 2. The formula, exactly: with equal batches, the SE of a channel's mean
 *    is the textbook sd(batch means)/sqrt(B), computed here by two passes.
 * 3. Calibration, statistically: 400 replicates of 16384 iid exponential
 *    scores (mean 1, variance 1) in 32 batches.  The mean over replicates of
 *    the batch variance of the mean must be 1/N within 4 of its own standard
 *    errors; so must that of the ratio θ = Σy/Σx with y = x + u (u uniform
 *    on [0,1), independent), whose true variance of the estimator to first
 *    order is Var(y − θ0·x)/(N·E[x]²) with θ0 = 1.5: Var = (0.25·1 + 1/12)/N.
 *    (512 histories a batch: the ratio's second-order bias, ~3/512 of the
 *    variance, stays below its 1.3 % standard error.)  Fixed seed; each 4-SE
 *    check fails by chance with probability 6e-5.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "stats/batch.h"
#include "check.h"
#include "splitmix.h"

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double uniform(void) { return splitmix_uniform(&rng_state); }

/* Runs histories 0..n-1 with score x_h = h (channel 0) and 1 (channel 1)
 * in launches of random length (≤ maxlaunch, cut at the batch boundary),
 * the way host/scale/runner.c does. */
static void run_schedule(polmc_batches *b, polmc_tally *t, uint64_t n, uint64_t maxlaunch)
{
    polmc_tally_zero(t);
    double *x = calloc((size_t)t->nchan, sizeof *x);
    while (t->histories < n) {
        uint64_t len = maxlaunch > 1 ? 1 + (uint64_t)(uniform() * (double)maxlaunch) : 1;
        uint64_t room = polmc_batches_room(b, t->histories);
        if (len > room) len = room;
        if (len > n - t->histories) len = n - t->histories;
        for (uint64_t k = 0; k < len; k++) {
            x[0] = (double)t->histories;
            x[1] = 1;
            polmc_tally_add_history(t, x, 1.0);
        }
        polmc_batches_update(b, t);
    }
    polmc_batches_finish(b, t);
    free(x);
}

static void test_schedule(void)
{
    polmc_tally t;
    polmc_tally_init(&t, 1);
    polmc_batches a, b;
    uint64_t n = 10000;
    polmc_batches_init(&a, t.ndet, 7);
    polmc_batches_init(&b, t.ndet, 7);
    run_schedule(&a, &t, n, 1);
    run_schedule(&b, &t, n, 500);
    CHECK(a.nbatch == b.nbatch && a.size == b.size, "batches %d/%d sizes %llu/%llu", a.nbatch,
          b.nbatch, (unsigned long long)a.size, (unsigned long long)b.size);
    CHECK(a.nbatch >= POLMC_BATCH_CAP / 2 && a.nbatch <= POLMC_BATCH_CAP, "nbatch %d", a.nbatch);
    uint64_t first = 0, total = 0;
    int exact = 1, same = 1;
    for (int k = 0; k < a.nbatch; k++) {
        uint64_t m = a.n[k];
        if (k < a.nbatch - 1 && m != a.size) exact = 0;      /* only the last is partial */
        double want = 0.5 * (double)m * (double)(2 * first + m - 1);   /* Σ h over the batch */
        if (a.sum[(size_t)k * (size_t)a.nchan] != want ||
            a.sum[(size_t)k * (size_t)a.nchan + 1] != (double)m)
            exact = 0;
        if (a.n[k] != b.n[k] ||
            memcmp(a.sum + (size_t)k * (size_t)a.nchan, b.sum + (size_t)k * (size_t)b.nchan,
                   (size_t)a.nchan * sizeof(double)) != 0)
            same = 0;
        first += m;
        total += m;
    }
    CHECK(total == n, "batches hold %llu of %llu histories", (unsigned long long)total,
          (unsigned long long)n);
    CHECK(exact, "batch sizes or sums wrong (size %llu)", (unsigned long long)a.size);
    CHECK(same, "batches depend on the launch lengths");
    /* 7·2^k ≥ n/64 first time at k = 5: 224 per batch, 44 full + 1 partial. */
    CHECK(a.size == 224 && a.nbatch == 45, "size %llu nbatch %d", (unsigned long long)a.size,
          a.nbatch);
    polmc_batches_free(&a);
    polmc_batches_free(&b);
    polmc_tally_free(&t);
}

static void test_formula(void)
{
    polmc_tally t;
    polmc_tally_init(&t, 1);
    polmc_batches b;
    const int B = 20, m = 50;
    polmc_batches_init(&b, t.ndet, m);
    double *x = calloc((size_t)t.nchan, sizeof *x);
    double bm[20];
    for (int k = 0; k < B; k++) {
        double s = 0;
        for (int i = 0; i < m; i++) {
            x[0] = -log(1 - uniform());
            s += x[0];
            polmc_tally_add_history(&t, x, 1.0);
        }
        bm[k] = s / m;
        polmc_batches_update(&b, &t);
    }
    double mean = 0, v = 0;
    for (int k = 0; k < B; k++) mean += bm[k] / B;
    for (int k = 0; k < B; k++) v += (bm[k] - mean) * (bm[k] - mean);
    double want = sqrt(v / (B - 1) / B);
    double got = polmc_batches_channel_se(&b, t.sum, t.histories, 0);
    CHECK(b.nbatch == B, "nbatch %d", b.nbatch);
    CHECK(check_rel(got, want, 1e-12, 0), "batch SE %.17g, two-pass %.17g", got, want);
    /* Too few batches: NaN, never a number made of 4 values. */
    polmc_batches few;
    polmc_batches_init(&few, t.ndet, 1000);
    polmc_batches_finish(&few, &t);
    CHECK(isnan(polmc_batches_channel_se(&few, t.sum, t.histories, 0)), "SE from 1 batch");
    polmc_batches_free(&few);
    polmc_batches_free(&b);
    polmc_tally_free(&t);
    free(x);
}

static double ratio(const double *sum, double n, void *ctx)
{
    (void)n, (void)ctx;
    return sum[1] / sum[0];
}

static void test_calibration(void)
{
    const int R = 400;
    const uint64_t N = 16384;
    polmc_tally t;
    polmc_tally_init(&t, 1);
    double *x = calloc((size_t)t.nchan, sizeof *x);
    double vm[2] = { 0, 0 }, vv[2] = { 0, 0 };
    for (int r = 0; r < R; r++) {
        polmc_batches b;
        polmc_batches_init(&b, t.ndet, N / 32);
        polmc_tally_zero(&t);
        for (uint64_t h = 0; h < N; h++) {
            x[0] = -log(1 - uniform());
            x[1] = x[0] + uniform();
            polmc_tally_add_history(&t, x, 1.0);
            polmc_batches_update(&b, &t);
        }
        double se[2] = { polmc_batches_channel_se(&b, t.sum, N, 0),
                         polmc_batches_estimate(&b, t.sum, N, ratio, NULL).se };
        for (int i = 0; i < 2; i++) {
            vm[i] += se[i] * se[i] / R;
            vv[i] += se[i] * se[i] * se[i] * se[i] / R;
        }
        polmc_batches_free(&b);
    }
    double truth[2] = { 1.0 / N, (0.25 + 1.0 / 12) / N };
    for (int i = 0; i < 2; i++) {
        double sd = sqrt((vv[i] - vm[i] * vm[i]) / (R - 1));
        printf("%s: <batch var> %.5g, truth %.5g, (diff)/SE %.2f\n", i ? "ratio" : "mean", vm[i],
               truth[i], (vm[i] - truth[i]) / sd);
        CHECK(fabs(vm[i] - truth[i]) <= 4 * sd, "%s: batch variance %.5g against %.5g (SE %.3g)",
              i ? "ratio" : "mean", vm[i], truth[i], sd);
    }
    polmc_tally_free(&t);
    free(x);
}

int main(void)
{
    test_schedule();
    test_formula();
    test_calibration();
    return check_finish("test_batch");
}
