/* The stochastic tail of the image series (docs/USER_GUIDE.md "The image series"),
 * the integer part that both engines share by definition.
 *
 * Beyond the deterministic orders 1..K, every scoring event e that calls the
 * image chains (e = 0 the emission, e >= 1 the e-th collision) samples ONE
 * image of order n = K + 1 + M and adds its chain times the importance weight
 * W = 1/(P(M)·P(t | n)), for every detector.  Its random numbers are the
 * words v[0] (the order) and v[1] (the image) of Philox block
 * POLMC_TAIL_BLOCK + e (include/polmc/rng_layout.h), taken as the 24-bit
 * integers m = v >> 8 — integers, not floats, so that the float kernel and the
 * double reference draw exactly the same image.
 *
 *   order: M = the largest m with m0 < T[m], where T[m] =
 *          #{v in [0, 2^24): (v + 0.5)·2^-24 < q^m} is tabulated by the host
 *          (host/physics/image_tail.h, polmc_tail_table; T[0] = 2^24, the table ends
 *          with its first 0), so P(M = m) = (T[m] − T[m+1])/2^24 exactly:
 *          geometric with ratio q, up to the rounding of q^m to 2^-24.
 *   image: of the C_n = 2n² + 2n + 1 images of order n that are not behind
 *          the emitting face (σ·idx[a] >= 0, below), t = (m1·C_n) >> 24,
 *          chosen by k_t = polmc_tail_kt(t, C_n) of the 2^24 values of m1,
 *          so P(t) = k_t/2^24 exactly; t -> (i, j, k) by polmc_tail_image.
 *
 * Integer arithmetic only, usable unchanged from C11 and OpenCL C (like
 * rng_layout.h, whose polmc_u32/polmc_u64 it uses).  The table pointer is in
 * the address space POLMC_TAIL_TABLE_SPACE: empty in C; in OpenCL C
 * __constant unless the including kernel defines it first (e.g. __global for
 * a table in a buffer).
 */
#ifndef POLMC_IMAGE_TAIL_H
#define POLMC_IMAGE_TAIL_H

#include "polmc/rng_layout.h"

#ifndef POLMC_TAIL_TABLE_SPACE
#ifdef __OPENCL_VERSION__
#define POLMC_TAIL_TABLE_SPACE __constant
#else
#define POLMC_TAIL_TABLE_SPACE
#endif
#endif

/* 2^24: the number of values of a 24-bit draw m = v >> 8. */
#define POLMC_TAIL_ONE 16777216u

/* The most entries a threshold table may have (T[0] … its terminating 0).
 * q <= POLMC_TAIL_Q_MAX = 0.99 needs at most 1726 (q^m <= 2^-25 from
 * m = 1725 on), so that the highest order that can be sampled,
 * 64 + 1 + 1724 = 1789, has C_n = 6.4e6 < 2^24 images: every image then has
 * k_t >= 2 values of m1, none is unreachable. */
#define POLMC_TAIL_TABLE_MAX 2048
#define POLMC_TAIL_Q_MAX 0.99

/* The 24-bit integer of a Philox word (the u of METHOD §7 is (m + 0.5)·2^-24). */
static inline polmc_u32 polmc_tail_m(polmc_u32 v)
{
    return v >> 8;
}

/* M, the number of orders beyond K + 1: the largest m with m0 < T[m].
 * T is non-increasing with T[0] = 2^24 > m0 and ends with a 0, so the walk
 * stops at the latest on the entry before that 0; it takes M + 1 steps
 * (expected q/(1 − q) + 1). */
static inline int polmc_tail_order(polmc_u32 m0, POLMC_TAIL_TABLE_SPACE const polmc_u32 *T)
{
    int M = 0;
    while (m0 < T[M + 1]) M++;
    return M;
}

/* C_n = 2n² + 2n + 1: the images (i, j, k) with |i| + |j| + |k| = n on the
 * emitter's side, σ·idx[a] >= 0 (the others have cos_p <= 0 for every
 * emission point on face a).  n >= 1. */
static inline polmc_u32 polmc_tail_count(polmc_u32 n)
{
    return 2u * n * n + 2u * n + 1u;
}

/* The image index t in [0, C) chosen by the 24-bit draw m1: floor(m1·C/2^24). */
static inline polmc_u32 polmc_tail_pick(polmc_u32 m1, polmc_u32 C)
{
    return (polmc_u32)(((polmc_u64)m1 * (polmc_u64)C) >> 24);
}

/* k_t: how many of the 2^24 values of m1 pick t, i.e. the m1 with
 * t·2^24/C <= m1 < (t + 1)·2^24/C:
 * ceil((t + 1)·2^24/C) − ceil(t·2^24/C).  Each is ceil(2^24/C) or one less. */
static inline polmc_u32 polmc_tail_kt(polmc_u32 t, polmc_u32 C)
{
    polmc_u64 c = C;
    polmc_u64 hi = (((polmc_u64)t + 1u) * POLMC_TAIL_ONE + c - 1u) / c;
    polmc_u64 lo = ((polmc_u64)t * POLMC_TAIL_ONE + c - 1u) / c;
    return (polmc_u32)(hi - lo);
}

/* The t-th image (t < C_n) of order n >= 1 on the side σ = +1 (the emitting
 * face is side 0, normal +e_a) or −1 (side 1, normal −e_a) of axis a.
 * With b = (a+1)%3, c = (a+2)%3, the images come in blocks h = |idx[a]| =
 * 0, 1, …, n, idx[a] = σ·h; in block h the (idx[b], idx[c]) run over the L1
 * circle of radius r = n − h: the single point (0, 0) if r = 0, else the 4r
 * points s = 0 … 4r−1, with quad = s / r, o = s % r:
 *   quad 0: ( r−o,    o  )   quad 1: ( −o,     r−o )
 *   quad 2: (−(r−o), −o  )   quad 3: (  o,   −(r−o))
 * (each quad a half-open side of the square, so every point once).
 * idx[0..2] get (i, j, k). */
static inline void polmc_tail_image(polmc_u32 n, polmc_u32 t, int a, int sigma, int *idx)
{
    int b = (a + 1) % 3, c = (a + 2) % 3;
    polmc_u32 h = 0, rem = t;
    while (h < n && rem >= 4u * (n - h)) {
        rem -= 4u * (n - h);
        h++;
    }
    idx[a] = sigma * (int)h;
    int r = (int)(n - h);
    if (r == 0) {
        idx[b] = 0;
        idx[c] = 0;
        return;
    }
    int s = (int)rem, quad = s / r, o = s % r;
    int x = quad == 0 ? r - o : quad == 1 ? -o : quad == 2 ? -(r - o) : o;
    int y = quad == 0 ? o : quad == 1 ? r - o : quad == 2 ? -o : -(r - o);
    idx[b] = x;
    idx[c] = y;
}

#endif
