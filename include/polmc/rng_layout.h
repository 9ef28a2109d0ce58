/* The random number layout of METHOD §7, identical by definition in both engines.
 *
 * Philox4x32-10, key (seed_lo, seed_hi), counter (history_lo, history_hi,
 * block, 0).  Block 0 is the emission, block b >= 1 the b-th collision.
 * Every 32-bit word x becomes u = ((x >> 8) + 0.5)·2^-24: exact in double (in
 * float only below 0.5, see polmc_u01), and strictly inside (0,1) so that log(u),
 * sqrt(1-u) and friends never see 0 or 1.
 *
 * Usable unchanged from C11 and OpenCL C (the kernel build embeds Random123's
 * philox.h ahead of this file).
 */
#ifndef POLMC_RNG_LAYOUT_H
#define POLMC_RNG_LAYOUT_H

#include <Random123/philox.h>

#ifdef __OPENCL_VERSION__
typedef ulong polmc_u64;
typedef uint polmc_u32;
#else
#include <stdint.h>
typedef uint64_t polmc_u64;
typedef uint32_t polmc_u32;
#endif

/* Random block component indices (METHOD §7). */
#define POLMC_EMIT_RADIUS 0
#define POLMC_EMIT_ANGLE 1
#define POLMC_EMIT_COS 2
#define POLMC_EMIT_AZIMUTH 3
#define POLMC_HIT_SPECULAR 0
#define POLMC_HIT_COS 1
#define POLMC_HIT_AZIMUTH 2
#define POLMC_HIT_ROULETTE 3

/* Blocks beyond the history's own (which are 0 … max_events <= 1e9 < 2^30):
 * POLMC_TAIL_BLOCK + e holds the draws of the stochastic image tail at
 * scoring event e (0 the emission, e >= 1 the e-th collision; word 0 the
 * order, word 1 the image, include/polmc/image_tail.h); the analog
 * estimator's detector jitter uses 0xC0000000 + i (host/physics/analog.h).  The
 * ranges [2^31, 2^31 + 1e9] and [0xC0000000, …) never meet. */
#define POLMC_TAIL_BLOCK 0x80000000u
#define POLMC_TAIL_WORD_ORDER 0
#define POLMC_TAIL_WORD_IMAGE 1

static inline philox4x32_ctr_t polmc_rng_block(polmc_u64 seed, polmc_u64 history, polmc_u32 block)
{
    philox4x32_ctr_t c;
    philox4x32_key_t k;
    c.v[0] = (polmc_u32)(history & 0xffffffffu);
    c.v[1] = (polmc_u32)(history >> 32);
    c.v[2] = block;
    c.v[3] = 0;
    k.v[0] = (polmc_u32)(seed & 0xffffffffu);
    k.v[1] = (polmc_u32)(seed >> 32);
    return philox4x32(c, k);
}

/* u = ((x >> 8) + 0.5)·2^-24 = (2m+1)·2^-25 with m = x >> 8.
 * In double this is exact, so 2^-25 <= u <= 1 - 2^-25.  In float it is exact
 * only for m < 2^23 (the float caveat of METHOD §7): above it
 * the value needs 25 significant bits, float rounds it (by at most 2^-25), and
 * m = 2^24-1 would round to exactly 1.0f.  The float version therefore clamps
 * to the largest float below 1; the two engines differ by <= 2^-25 in u, far
 * inside the 1e-4 history-by-history bound. */
#ifdef __OPENCL_VERSION__
static inline float polmc_u01(polmc_u32 x)
{
    float u = (float)(x >> 8) * (1.0f / 16777216.0f) + (0.5f / 16777216.0f);
    return fmin(u, 0x1.fffffep-1f);
}
#else
static inline double polmc_u01(polmc_u32 x)
{
    return ((double)(x >> 8) + 0.5) * (1.0 / 16777216.0);
}
#endif

#endif
