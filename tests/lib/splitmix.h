/* SplitMix64 (Steele, Lea and Flood 2014): the tests' own small generator
 * for made-up inputs, independent of polmc's Philox streams.  Each test keeps
 * its own state (a static uint64_t with its own seed), so its sequence is
 * fixed. */
#ifndef POLMC_TEST_SPLITMIX_H
#define POLMC_TEST_SPLITMIX_H

#include <stdint.h>

/* the next 64-bit output; advances *state */
static inline uint64_t splitmix_next(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* uniform in [0, 1): the top 53 bits */
static inline double splitmix_uniform(uint64_t *state)
{
    return (double)(splitmix_next(state) >> 11) * 0x1p-53;
}

/* uniform in (0, 1): the top 53 bits and a half, never 0 (for -log u) */
static inline double splitmix_uniform_open(uint64_t *state)
{
    return ((double)(splitmix_next(state) >> 11) + 0.5) * 0x1p-53;
}

#endif
