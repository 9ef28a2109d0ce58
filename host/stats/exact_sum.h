/* Exact integer sums that several processes, threads or sessions can add up
 * (METHOD §8.3).
 *
 * An integer is held as "digits": words d[0..n-1] of int64 with value
 * Σ d[k]·2^(32k).  Normalised, every digit but the top one lies in
 * [0, 2^32) and the top one carries the sign.  Two normalised vectors add
 * word by word (plain int64 addition, as MPI_SUM on MPI_INT64_T does) with
 * no carry between words and no rounding, and up to 2^30 of them can be
 * added before a digit could overflow; normalising afterwards gives the
 * exact sum.  That is the whole trick behind the bitwise-identical tallies
 * across MPI ranks, devices and checkpoints: the engines' exact states are
 * exported in this form, added, and converted to double once.
 *
 * polmc_xsum_* is an exact accumulator of doubles (the reference engine's):
 * POLMC_XSUM_DIGITS digits with digit 0 worth 2^-1074, so that every finite
 * double is an integer multiple of the unit and falls on at most three
 * digits (its 53-bit significand shifted by up to 31 bits). */
#ifndef POLMC_EXACT_SUM_H
#define POLMC_EXACT_SUM_H

#include <stddef.h>
#include <stdint.h>

/* 2^-1074 … 2^(32·67 − 1074): the whole double range (2^1024) with 2^40 of
 * headroom for the sum, and the top digit's own 31 bits beyond. */
#define POLMC_XSUM_DIGITS 67

/* Carries propagated: d[k] in [0, 2^32) for k < n−1, the sign in d[n−1]. */
void polmc_digits_normalize(int64_t *d, size_t n);

/* d += w word by word (both normalised, or sums of fewer than 2^30 such). */
void polmc_digits_add(int64_t *d, const int64_t *w, size_t n);

/* The digits of an unsigned 64-bit count (2 words) and back (normalised input). */
void polmc_digits_from_u64(uint64_t v, int64_t d[2]);
uint64_t polmc_digits_to_u64(const int64_t d[2]);

/* The value Σ d[k]·2^(32k + unit_exp) of normalised digits, as a double: a
 * deterministic function of the integer (its top 96 bits, rounded; relative
 * error below 2^-52). */
double polmc_digits_value(const int64_t *d, size_t n, int unit_exp);

/* x as (at most) three digit additions: x = sign·Σ_{j<3} c[j]·2^(32(k+j) − 1074),
 * c[0], c[1] < 2^32, c[2] < 2^21; returns k (0 … 63); sign −1 or +1.  x must
 * be finite. */
static inline int polmc_xsum_split(double x, int64_t c[3], int *sign)
{
    union { double d; uint64_t u; } b = { x };
    int ex = (int)((b.u >> 52) & 0x7ff);
    uint64_t m = b.u & ((1ULL << 52) - 1);
    if (ex) m |= 1ULL << 52;
    else ex = 1;   /* subnormal: m·2^-1074 */
    int p = ex - 1;          /* x = ±m·2^(p − 1074) */
    int sh = p & 31;
    uint64_t v = m << sh;    /* the low 64 of the 85 bits */
    c[0] = (int64_t)(v & 0xffffffffu), c[1] = (int64_t)(v >> 32);
    c[2] = sh ? (int64_t)(m >> (64 - sh)) : 0;
    *sign = b.u >> 63 ? -1 : 1;
    return p >> 5;
}

/* acc (POLMC_XSUM_DIGITS words) += x, exactly.  x must be finite.  After
 * 2^30 additions since the last normalisation, normalise before adding more. */
static inline void polmc_xsum_add(int64_t *acc, double x)
{
    int64_t c[3];
    int sign;
    int k = polmc_xsum_split(x, c, &sign);
    acc[k] += sign * c[0], acc[k + 1] += sign * c[1], acc[k + 2] += sign * c[2];
}

/* A window of POLMC_XWIN digits in front of an accumulator, placed at the
 * first value added: the additions that fall inside it (values within 2^-32
 * … 2^96 of that first one) touch its 56 bytes instead of the accumulator's
 * 536, the others go to the accumulator itself.  Window and accumulator
 * together hold the exact sum; polmc_xwin_fold moves the window's digits
 * into the accumulator (before it is normalised or read).  Why: see
 * engine_reference_exact.c. */
#define POLMC_XWIN 6
typedef struct {
    int64_t w[POLMC_XWIN];
    int base;   /* the accumulator digit of w[0]; −1 until the first value */
} polmc_xwin;

static inline void polmc_xwin_init(polmc_xwin *win)
{
    for (int j = 0; j < POLMC_XWIN; j++) win->w[j] = 0;
    win->base = -1;
}

static inline void polmc_xwin_add(polmc_xwin *win, int64_t *acc, double x)
{
    int64_t c[3];
    int sign;
    int k = polmc_xsum_split(x, c, &sign);
    if (win->base < 0)
        win->base = k < 1 ? 0 : (k - 1 > POLMC_XSUM_DIGITS - POLMC_XWIN ? POLMC_XSUM_DIGITS - POLMC_XWIN : k - 1);
    int j = k - win->base;
    int64_t *d = j >= 0 && j + 2 < POLMC_XWIN ? win->w + j : acc + k;
    d[0] += sign * c[0], d[1] += sign * c[1], d[2] += sign * c[2];
}

void polmc_xwin_fold(polmc_xwin *win, int64_t *acc);

/* The accumulator's value (normalised first). */
double polmc_xsum_value(int64_t *acc);

/* FNV-1a 64 (checksums and signatures). */
uint64_t polmc_fnv1a64(uint64_t h, const void *data, size_t n);
#define POLMC_FNV1A64_INIT 0xcbf29ce484222325ULL

#endif
