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
    if (c >= first + count) return first + count;
    uint64_t a = c - c % POLMC_GROUP;
    return a < first ? first : a;
}

/* The length of a step of about n >= 1 histories from index start that ends
 * at a multiple of POLMC_GROUP: n cut down to one, or up to the first one
 * after start where that would leave nothing (the caller caps it by what is
 * left). */
static inline uint64_t polmc_group_step(uint64_t start, uint64_t n)
{
    uint64_t end = start + n;
    end -= end % POLMC_GROUP;
    if (end <= start) end = start - start % POLMC_GROUP + POLMC_GROUP;
    return end - start;
}
#endif

#endif
