/* Exact integer sums that several processes, threads or sessions can add up
 * (METHOD §8.2).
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

/* acc (POLMC_XSUM_DIGITS words) += x, exactly.  x must be finite.  After
 * 2^30 additions since the last normalisation, normalise before adding more. */
static inline void polmc_xsum_add(int64_t *acc, double x)
{
    union { double d; uint64_t u; } b = { x };
    int ex = (int)((b.u >> 52) & 0x7ff);
    uint64_t m = b.u & ((1ULL << 52) - 1);
    if (ex) m |= 1ULL << 52;
    else ex = 1;   /* subnormal: m·2^-1074 */
    int p = ex - 1;          /* x = ±m·2^(p − 1074) */
    int k = p >> 5, sh = p & 31;
    uint64_t v = m << sh;    /* the low 64 of the 85 bits */
    int64_t c0 = (int64_t)(v & 0xffffffffu), c1 = (int64_t)(v >> 32);
    int64_t c2 = sh ? (int64_t)(m >> (64 - sh)) : 0;
    if (b.u >> 63) {
        acc[k] -= c0, acc[k + 1] -= c1, acc[k + 2] -= c2;
    } else {
        acc[k] += c0, acc[k + 1] += c1, acc[k + 2] += c2;
    }
}

/* The accumulator's value (normalised first). */
double polmc_xsum_value(int64_t *acc);

/* FNV-1a 64 (checksums and signatures). */
uint64_t polmc_fnv1a64(uint64_t h, const void *data, size_t n);
#define POLMC_FNV1A64_INIT 0xcbf29ce484222325ULL

#endif
