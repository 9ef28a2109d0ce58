/* Exact sums (host/stats/exact_sum.h) and the reference engine's exact
 * accumulation (host/engines/reference/engine_reference_exact.h).
 *
 * 1. Digits: normalisation keeps the value (x + (−x) normalises to zero
 *    digit by digit) and puts every digit but the top one in [0, 2^32);
 *    counts round-trip.
 * 2. The double accumulator is exact: 1e300 + 1 − 1e300 = 1; the ten
 *    doubles 0.1 sum to 1.0 (the exact sum 1 + 5.6e-17 rounds to it, where
 *    sequential double addition gives 0.9999999999999999); 2^20 random
 *    doubles spread over 600 binary orders of magnitude, with their
 *    negations in another order, sum to exactly 0; the largest and the
 *    smallest doubles; integers against a uint64 sum.
 * 3. Order and grouping do not matter: those doubles summed in two random
 *    orders, split over 7 accumulators added digit by digit, and through a
 *    window (polmc_xwin: the values near the first one in it, the others
 *    beside it, folded once midway) give the same digits and value.
 * 4. The exact reference engine: histories [0, N) in one engine and split
 *    over three (their states saved and added into one) give bitwise the
 *    same tally, and both agree with the double sums of polmc_reference_run
 *    to rounding (1e-12); the state of a cleared engine is zero.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "splitmix.h"
#include "compare.h"
#include "engines/reference/engine_reference.h"
#include "engines/reference/engine_reference_exact.h"
#include "stats/exact_sum.h"
#include "physics/image_tail.h"
#include "scene/scene_json.h"
#include "fixture.h"
#include "physics/tail.h"

#define D POLMC_XSUM_DIGITS

static uint64_t rng = 0x2545F4914F6CDD1DULL;
static uint64_t next_u64(void) { return splitmix_next(&rng); }

static void test_digits(void)
{
    int64_t a[8], b[8];
    for (int i = 0; i < 8; i++) a[i] = (int64_t)(next_u64() >> 2) - (1LL << 61), b[i] = -a[i];
    polmc_digits_normalize(a, 8);
    polmc_digits_normalize(b, 8);
    int range = 1;
    for (int i = 0; i < 7; i++) range &= a[i] >= 0 && a[i] < (1LL << 32) && b[i] >= 0 && b[i] < (1LL << 32);
    CHECK(range, "normalised digits outside [0, 2^32)");
    polmc_digits_add(a, b, 8);
    polmc_digits_normalize(a, 8);
    int zero = 1;
    for (int i = 0; i < 8; i++) zero &= a[i] == 0;
    CHECK(zero, "x + (-x) is not 0 after normalisation");
    int64_t c[2];
    uint64_t v = 0xFEDCBA9876543210ULL;
    polmc_digits_from_u64(v, c);
    CHECK(polmc_digits_to_u64(c) == v, "a count does not round-trip");
}

static double value_of(const double *x, size_t n)
{
    int64_t acc[D] = { 0 };
    for (size_t i = 0; i < n; i++) polmc_xsum_add(acc, x[i]);
    return polmc_xsum_value(acc);
}

/* A random double with a binary exponent in [−300, 300] and either sign. */
static double spread(void)
{
    double m = (double)(next_u64() >> 11) * 0x1p-53 + 0.5;
    int e = (int)(next_u64() % 601) - 300;
    return (next_u64() & 1 ? -1 : 1) * ldexp(m, e);
}

static void shuffle(double *x, size_t n)
{
    for (size_t i = n - 1; i > 0; i--) {
        size_t j = (size_t)(next_u64() % (i + 1));
        double t = x[i];
        x[i] = x[j], x[j] = t;
    }
}

static void test_xsum(void)
{
    double a[3] = { 1e300, 1, -1e300 };
    CHECK(value_of(a, 3) == 1, "1e300 + 1 - 1e300 = %.17g", value_of(a, 3));
    double tenth[10];
    double seq = 0;
    for (int i = 0; i < 10; i++) tenth[i] = 0.1, seq += 0.1;
    CHECK(value_of(tenth, 10) == 1.0 && seq != 1.0, "ten times 0.1 = %.17g (sequential %.17g)",
          value_of(tenth, 10), seq);
    double ext[4] = { 0x1.fffffffffffffp+1023, 0x1p-1074, -0x1.fffffffffffffp+1023, 0x1p-1074 };
    CHECK(value_of(ext, 4) == 0x1p-1073, "extremes: %.17g", value_of(ext, 4));
    double ints[1000];
    uint64_t isum = 0;
    for (int i = 0; i < 1000; i++) {
        uint64_t k = next_u64() >> 12;   /* < 2^52: exact in double */
        ints[i] = (double)k, isum += k;
    }
    CHECK(value_of(ints, 1000) == (double)isum, "integers: %.17g against %.17g",
          value_of(ints, 1000), (double)isum);

    size_t n = 1 << 20;
    double *x = malloc(2 * n * sizeof *x), *y = malloc(n * sizeof *y);
    if (!x || !y) {
        CHECK(0, "out of memory");
        free(x), free(y);
        return;
    }
    for (size_t i = 0; i < n; i++) x[i] = spread(), x[n + i] = -x[i];
    shuffle(x + n, n);
    CHECK(value_of(x, 2 * n) == 0, "x and -x sum to %.17g", value_of(x, 2 * n));

    memcpy(y, x, n * sizeof *y);
    int64_t one[D] = { 0 }, other[D] = { 0 }, parts[7][D];
    memset(parts, 0, sizeof parts);
    for (size_t i = 0; i < n; i++) polmc_xsum_add(one, x[i]);
    shuffle(y, n);
    for (size_t i = 0; i < n; i++) polmc_xsum_add(other, y[i]);
    for (size_t i = 0; i < n; i++) polmc_xsum_add(parts[next_u64() % 7], x[i]);
    for (int p = 0; p < 7; p++) polmc_digits_normalize(parts[p], D);
    for (int p = 1; p < 7; p++) polmc_digits_add(parts[0], parts[p], D);
    polmc_digits_normalize(one, D);
    polmc_digits_normalize(other, D);
    polmc_digits_normalize(parts[0], D);
    CHECK(!memcmp(one, other, sizeof one), "two orders: different digits");
    CHECK(!memcmp(one, parts[0], sizeof one), "7 groups added: different digits");
    /* through a window: most values fall outside it (they span 2^±300) */
    int64_t full[D] = { 0 };
    polmc_xwin win;
    polmc_xwin_init(&win);
    size_t inside = 0;
    for (size_t i = 0; i < n; i++) {
        polmc_xwin_add(&win, full, x[i]);
        if (i == 0 || fabs(log2(fabs(x[i]) / fabs(x[0]))) < 30) inside++;
        if (i == n / 2) {   /* a fold in the middle changes nothing */
            polmc_xwin_fold(&win, full);
            polmc_digits_normalize(full, D);
        }
    }
    polmc_xwin_fold(&win, full);
    polmc_digits_normalize(full, D);
    CHECK(!memcmp(one, full, sizeof one), "through a window: different digits");
    CHECK(inside > 1000 && inside < n / 2, "window test: %zu of %zu values near the first", inside, n);
    double v = polmc_xsum_value(one);
    CHECK(v == polmc_xsum_value(other) && v == polmc_xsum_value(parts[0]) && v != 0,
          "values %.17g %.17g %.17g", v, polmc_xsum_value(other), polmc_xsum_value(parts[0]));
    free(x);
    free(y);
}

static void test_xref(void)
{
    char err[512];
    cJSON *tree = polmc_scene_builtin();
    polmc_scene_fill_defaults(tree);
    polmc_scene s;
    if (polmc_scene_build(tree, &s, err, sizeof err) != 0) {
        CHECK(0, "built-in scene: %s", err);
        cJSON_Delete(tree);
        return;
    }
    polmc_scene_resolve_tail_ratio(&s);
    const uint64_t seed = 11, N = 1500;
    polmc_xref *whole = polmc_xref_create(&s), *part[3] = { polmc_xref_create(&s),
                                                            polmc_xref_create(&s),
                                                            polmc_xref_create(&s) };
    polmc_tally tw, tp, td;
    int ok = whole && part[0] && part[1] && part[2] && polmc_tally_init(&tw, s.ndet) == 0 &&
             polmc_tally_init(&tp, s.ndet) == 0 && polmc_tally_init(&td, s.ndet) == 0;
    CHECK(ok, "out of memory");
    if (!ok) return;
    polmc_xengine xw = polmc_xref_engine(whole), xp[3];
    for (int i = 0; i < 3; i++) xp[i] = polmc_xref_engine(part[i]);
    CHECK(xw.accumulate(xw.ctx, seed, 0, N, err, sizeof err) == 0, "%s", err);
    /* uneven, out of order */
    uint64_t cut[4] = { 0, 7, 1001, N };
    for (int i = 2; i >= 0; i--)
        CHECK(xp[i].accumulate(xp[i].ctx, seed, cut[i], cut[i + 1] - cut[i], err, sizeof err) == 0,
              "%s", err);
    int64_t *w = malloc(xw.words * sizeof *w);
    CHECK(w != NULL, "out of memory");
    if (w) {
        for (int i = 1; i < 3; i++) {
            xp[i].save(xp[i].ctx, w);
            xp[0].add(xp[0].ctx, w, err, sizeof err);
        }
        xw.fill(xw.ctx, &tw, err, sizeof err);
        xp[0].fill(xp[0].ctx, &tp, err, sizeof err);
        CHECK(same_tally(&tw, &tp), "one engine and three added: different tallies");
        CHECK(tw.histories == N, "histories %llu", (unsigned long long)tw.histories);
        /* the double sums of the same scores: equal to rounding */
        polmc_tail_thresholds(&s, td.tail_exp);
        polmc_reference_run(&s, seed, 0, N, &td);
        /* and the tail counts of the same scores: equal, and not all zero */
        uint64_t counted = 0;
        for (int d = 0; d < s.ndet; d++) counted += fixture_tail_total(&tw, d, 0) + fixture_tail_total(&tw, d, 1);
        CHECK(fixture_same_tail(&tw, &td), "exact and plain reference paths: different tail counts");
        CHECK(counted > 0, "no history in any detector's tail");
        printf("tail counts: %llu, the exact engine's equal the plain path's\n", (unsigned long long)counted);
        double worst = 0;
        for (int c = 0; c < tw.nchan; c++) {
            double a = tw.sum[c], b = td.sum[c], m = fmax(fabs(a), fabs(b));
            if (m > 0 && fabs(a - b) / m > worst) worst = fabs(a - b) / m;
            a = tw.sumsq[c], b = td.sumsq[c], m = fmax(fabs(a), fabs(b));
            if (m > 0 && fabs(a - b) / m > worst) worst = fabs(a - b) / m;
        }
        CHECK(worst < 1e-12, "exact and double sums differ by %.3g", worst);
        printf("exact against double sums: worst relative difference %.3g\n", worst);
        xw.clear(xw.ctx);
        xw.save(xw.ctx, w);
        int zero = 1;
        for (size_t i = 0; i < xw.words; i++) zero &= w[i] == 0;
        CHECK(zero, "a cleared state is not zero");
    }
    free(w);
    polmc_tally_free(&tw), polmc_tally_free(&tp), polmc_tally_free(&td);
    polmc_xref_free(whole);
    for (int i = 0; i < 3; i++) polmc_xref_free(part[i]);
    polmc_scene_free(&s);
    cJSON_Delete(tree);
}

int main(void)
{
    test_digits();
    test_xsum();
    test_xref();
    return check_finish("test_exact_sum");
}
