/* Comparing two tallies or two numbers, for the tests that check one engine
 * or one code path against another. */
#ifndef POLMC_TEST_COMPARE_H
#define POLMC_TEST_COMPARE_H

#include <math.h>
#include <string.h>
#include "polmc/tally.h"
#include "fixture.h"

/* Bitwise the same tally: histories, capped histories, every sum, sum of
 * squares and cross term, and the high-score tail (fixture_same_tail). */
static inline int same_tally(const polmc_tally *a, const polmc_tally *b)
{
    size_t bytes = (size_t)a->nchan * sizeof(double);
    return a->histories == b->histories && a->truncated == b->truncated &&
           !memcmp(a->sum, b->sum, bytes) && !memcmp(a->sumsq, b->sumsq, bytes) &&
           !memcmp(a->cross, b->cross, (size_t)a->ndet * sizeof(double)) && fixture_same_tail(a, b);
}

/* |a − b| / max(|a|, |b|, fl); 0 when all three are 0 */
static inline double rel_floor(double a, double b, double fl)
{
    double m = fmax(fmax(fabs(a), fabs(b)), fl);
    return m == 0 ? 0 : fabs(a - b) / m;
}

#endif
