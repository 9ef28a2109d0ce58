/* The random number layout of METHOD §7, identical by definition in both engines.
 *
 * Philox4x32-10, key (seed_lo, seed_hi), counter (history_lo, history_hi,
 * block, 0).  Block 0 is the emission, block b >= 1 the b-th collision.
 * Every 32-bit word x becomes u = ((x >> 8) + 0.5)·2^-24: exact in double (in
 * float only below 0.5, see POLMC_U01_FLOAT), and strictly inside (0,1) so that log(u),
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
/* Block 0 of a scene of the sources[] form (METHOD §7): the source, then
 * the point on its disk or luminous opening; the direction from block
 * POLMC_EMIT_DIR_BLOCK: a disk's cosθ and azimuth, a photometric table's
 * cell, γ and C (host/photometry/photometry.h). */
#define POLMC_SRC_CHOICE 0
#define POLMC_SRC_POINT_U 1
#define POLMC_SRC_POINT_V 2
#define POLMC_EMIT_DIR_BLOCK 0x40000000u
#define POLMC_DIR_COS 0
#define POLMC_DIR_AZIMUTH 1
#define POLMC_DIR_CELL 0
#define POLMC_DIR_GAMMA 1
#define POLMC_DIR_C 2
#define POLMC_HIT_SPECULAR 0
#define POLMC_HIT_COS 1
#define POLMC_HIT_AZIMUTH 2
#define POLMC_HIT_ROULETTE 3

/* Blocks beyond the history's own (which are 0 … max_events <= 1e9 < 2^30):
 * POLMC_TAIL_BLOCK + e holds the draws of the stochastic image tail at
 * scoring event e (0 the emission, e >= 1 the e-th collision; word 0 the
 * order, word 1 the image, include/polmc/image_tail.h); the analog
 * estimator's detector jitter uses 0xC0000000 + i (host/physics/analog.h).  The
 * ranges [2^31, 2^31 + 1e9] and [0xC0000000, …) never meet.  The emission's
 * direction in a scene of sources[] is block 2^30 (POLMC_EMIT_DIR_BLOCK),
 * above the history's own blocks and below the tail's. */
#define POLMC_TAIL_BLOCK 0x80000000u
#define POLMC_TAIL_WORD_ORDER 0
#define POLMC_TAIL_WORD_IMAGE 1
/* an emitter lighting both sides of its axis (a luminaire inside the room):
 * the side σ (host/physics/image_tail.h, POLMC_TAIL_BOTH_SIDES) */
#define POLMC_TAIL_WORD_SIDE 2

/* Philox4x32-10 as Random123 defines it (philox.h: philox4x32_R(10, ctr,
 * key), with its multipliers PHILOX_M4x32_*, its key increments PHILOX_W32_*
 * and its mulhilo32), written once for a counter of any word type UT:
 * polmc_u32 for one stream, or an OpenCL uintN for N streams that share the
 * key (the history lanes of kernels/lanes.cl).  MULHILO(a, b, &hi) returns
 * the low word of a·b and stores the high one (Random123's mulhilo32 for
 * polmc_u32).  The rounds are a loop of constant count: a compiler unrolls
 * it for a scalar counter and may keep it for wide vectors, where ten
 * unrolled rounds would be large.  The kernel draws with this, the host with Random123's own
 * philox4x32, so that the reference engine checks an independent
 * implementation; tests/engine/test_opencl_philox.c runs the kernel's
 * instances on Random123's known answers. */
#define POLMC_PHILOX4X32_10(NAME, UT, MULHILO)                                             \
    static inline void NAME(UT c0, UT c1, UT c2, UT c3, polmc_u32 k0, polmc_u32 k1, UT out[4]) \
    {                                                                                      \
        for (int r = 0; r < 10; r++) {                                                     \
            if (r > 0) k0 += PHILOX_W32_0, k1 += PHILOX_W32_1; /* the key schedule */      \
            UT hi0, hi1;                                                                   \
            const UT lo0 = MULHILO((UT)(PHILOX_M4x32_0), c0, &hi0);                        \
            const UT lo1 = MULHILO((UT)(PHILOX_M4x32_1), c2, &hi1);                        \
            c0 = hi1 ^ c1 ^ k0;                                                            \
            c1 = lo1;                                                                      \
            c2 = hi0 ^ c3 ^ k1;                                                            \
            c3 = lo0;                                                                      \
        }                                                                                  \
        out[0] = c0, out[1] = c1, out[2] = c2, out[3] = c3;                                \
    }

/* The layout (METHOD §7) for any word type: NAME(h_lo, h_hi, block, seed,
 * out) puts the four words of block `block` of history h_hi·2^32 + h_lo of
 * stream seed in out, drawn by PHILOX (the arguments of POLMC_PHILOX4X32_10's
 * instances). */
#define POLMC_RNG_WORDS(NAME, UT, PHILOX)                                                  \
    static inline void NAME(UT h_lo, UT h_hi, UT block, polmc_u64 seed, UT out[4])         \
    {                                                                                      \
        PHILOX(h_lo, h_hi, block, (UT)(0), (polmc_u32)(seed & 0xffffffffu),                \
               (polmc_u32)(seed >> 32), out);                                              \
    }

#ifdef __OPENCL_VERSION__
POLMC_PHILOX4X32_10(polmc_philox4x32_10, polmc_u32, mulhilo32)
#else
/* Random123's own, in POLMC_PHILOX4X32_10's arguments */
static inline void polmc_philox4x32_10(polmc_u32 c0, polmc_u32 c1, polmc_u32 c2, polmc_u32 c3,
                                       polmc_u32 k0, polmc_u32 k1, polmc_u32 out[4])
{
    philox4x32_ctr_t c = { { c0, c1, c2, c3 } };
    philox4x32_key_t k = { { k0, k1 } };
    philox4x32_ctr_t r = philox4x32(c, k);
    out[0] = r.v[0], out[1] = r.v[1], out[2] = r.v[2], out[3] = r.v[3];
}
#endif
POLMC_RNG_WORDS(polmc_rng_words, polmc_u32, polmc_philox4x32_10)

static inline philox4x32_ctr_t polmc_rng_block(polmc_u64 seed, polmc_u64 history, polmc_u32 block)
{
    philox4x32_ctr_t r;
    polmc_rng_words((polmc_u32)(history & 0xffffffffu), (polmc_u32)(history >> 32), block, seed, r.v);
    return r;
}

/* u = ((x >> 8) + 0.5)·2^-24 = (2m+1)·2^-25 with m = x >> 8.
 * In double this is exact, so 2^-25 <= u <= 1 - 2^-25.  In float it is exact
 * only for m < 2^23 (the float caveat of METHOD §7): above it
 * the value needs 25 significant bits, float rounds it (by at most 2^-25), and
 * m = 2^24-1 would round to exactly 1.0f.  The float version therefore clamps
 * to the largest float below 1; the two engines differ by <= 2^-25 in u, far
 * inside the 1e-4 history-by-history bound.
 *
 * Each mapping is defined once for a word or a vector of words: NAME maps
 * UT (polmc_u32, or an OpenCL uintN) to RT (double or float, of as many
 * lanes), CONV converting UT to RT (exact: m < 2^24).  The host's polmc_u01
 * is the double one; the kernel instantiates the one of its precision
 * (kernels/sampling.cl). */
#define POLMC_U01_DOUBLE(NAME, UT, RT, CONV)                                               \
    static inline RT NAME(UT x) { return (CONV(x >> 8) + 0.5) * (1.0 / 16777216.0); }
#define POLMC_U01_FLOAT(NAME, UT, RT, CONV)                                                \
    static inline RT NAME(UT x)                                                            \
    {                                                                                      \
        RT u = CONV(x >> 8) * (1.0f / 16777216.0f) + (0.5f / 16777216.0f);                 \
        return fmin(u, (RT)(0x1.fffffep-1f));                                              \
    }
#ifndef __OPENCL_VERSION__
POLMC_U01_DOUBLE(polmc_u01, polmc_u32, double, (double))
#endif

#endif
