/* The groups of histories whose detector scores the OpenCL engine converts
 * to its exact fixed-point sums once per group (METHOD §8.3), compiled by
 * the host and the kernel.
 *
 * Group g holds the absolute history indices [g·POLMC_GROUP,
 * (g + 1)·POLMC_GROUP).  A group that lies wholly inside one call of the
 * engine (one batch, or one rank's or device's share of it) is summed in
 * float in index order and converted once; the histories of a group that a
 * call's first or last index cuts are converted one by one.  So every
 * split of a run that the program makes inside a batch — launches, work
 * items, MPI ranks, devices — is cut at multiples of POLMC_GROUP, and the
 * tallies stay bitwise those of one uninterrupted process. */
#ifndef POLMC_GROUPS_H
#define POLMC_GROUPS_H

#define POLMC_GROUP 16

#ifndef __OPENCL_VERSION__
#include <stdint.h>
/* A cut c inside the batch [first, first + count) moved down to a multiple
 * of POLMC_GROUP, kept inside the batch (monotone in c: shares stay in
 * order, some perhaps empty). */
static inline uint64_t polmc_group_cut(uint64_t first, uint64_t count, uint64_t c)
{
    uint64_t a = c - c % POLMC_GROUP;
    if (a < first) a = first;
    if (a > first + count) a = first + count;
    return c >= first + count ? first + count : a;
}
#endif

#endif
