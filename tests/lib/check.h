/* A minimal test harness: CHECK(cond, fmt, ...) counts and reports; the
 * final line reads "NAME: P passed, F failed" and the exit status is the
 * number of failures (capped). */
#ifndef POLMC_TEST_CHECK_H
#define POLMC_TEST_CHECK_H

#include <math.h>
#include <stdio.h>

static int check_passed, check_failed;

#define CHECK(cond, ...)                                                   \
    do {                                                                   \
        if (cond) {                                                        \
            check_passed++;                                                \
        } else {                                                           \
            check_failed++;                                                \
            printf("FAIL %s:%d: ", __FILE__, __LINE__);                    \
            printf(__VA_ARGS__);                                           \
            printf("\n");                                                  \
        }                                                                  \
    } while (0)

/* |a − b| ≤ tol·max(|a|,|b|, floor) */
static inline int check_rel(double a, double b, double tol, double floor_)
{
    double m = fmax(fmax(fabs(a), fabs(b)), floor_);
    return fabs(a - b) <= tol * m;
}

static inline int check_finish(const char *name)
{
    printf("%s: %d passed, %d failed\n", name, check_passed, check_failed);
    return check_failed > 100 ? 100 : check_failed;
}

#endif
