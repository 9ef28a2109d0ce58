/* A double comparison with a draw of METHOD §7, as an integer comparison.
 *
 * The reference engine compares a uniform u = (m + 0.5)·2^-24 (m the 24 bits
 * of a Philox word, include/polmc/rng_layout.h) with a probability x in
 * double; the kernel compares the integer m with a threshold T instead, and
 * for the two engines to make the same choice on every draw, m < T must hold
 * exactly when u < x does.  That T is the count below; the specular choice
 * (u < a, a per face) and the stochastic image tail's order (u < q^m,
 * polmc_tail_table) both rest on it.
 */
#ifndef POLMC_DRAW_THRESHOLD_H
#define POLMC_DRAW_THRESHOLD_H

#include <math.h>
#include <stdint.h>

/* T = #{m in [0, 2^24): (m + 0.5)·2^-24 < x}. */
static inline uint32_t polmc_draw_threshold(double x)
{
    double y = x * 16777216.0 - 0.5;   /* a first guess; the loops settle it */
    if (!(y > 0)) return 0;
    double c = ceil(y);
    if (c > 16777216.0) c = 16777216.0;
    uint32_t T = (uint32_t)c;
    while (T > 0 && !(((double)(T - 1) + 0.5) * (1.0 / 16777216.0) < x)) T--;
    while (T < 16777216u && ((double)T + 0.5) * (1.0 / 16777216.0) < x) T++;
    return T;
}

#endif
