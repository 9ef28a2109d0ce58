/* Exact sums as digit vectors; see exact_sum.h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "stats/exact_sum.h"

#define RADIX 4294967296.0   /* 2^32 */

void polmc_digits_normalize(int64_t *d, size_t n)
{
    int64_t carry = 0;
    for (size_t k = 0; k + 1 < n; k++) {
        int64_t v = d[k] + carry;
        int64_t low = (int64_t)((uint64_t)v & 0xffffffffu);
        /* v − low is a multiple of 2^32: the division is exact, and
         * needs no right shift of a negative number */
        carry = (v - low) / 4294967296LL;
        d[k] = low;
    }
    d[n - 1] += carry;
}

void polmc_digits_add(int64_t *d, const int64_t *w, size_t n)
{
    for (size_t k = 0; k < n; k++) d[k] += w[k];
}

void polmc_digits_from_u64(uint64_t v, int64_t d[2])
{
    d[0] = (int64_t)(v & 0xffffffffu);
    d[1] = (int64_t)(v >> 32);
}

uint64_t polmc_digits_to_u64(const int64_t d[2])
{
    return (uint64_t)d[0] + ((uint64_t)d[1] << 32);
}

double polmc_digits_value(const int64_t *d, size_t n, int unit_exp)
{
    /* sign and magnitude: with the sign in the top digit, a negative number
     * is negated digit by digit and renormalised */
    int64_t stack[POLMC_XSUM_DIGITS], *mag = stack;
    if (n > POLMC_XSUM_DIGITS && !(mag = malloc(n * sizeof *mag))) return NAN;
    int neg = d[n - 1] < 0;
    for (size_t k = 0; k < n; k++) mag[k] = neg ? -d[k] : d[k];
    if (neg) polmc_digits_normalize(mag, n);
    size_t top = n;
    while (top > 0 && mag[top - 1] == 0) top--;
    double v = 0;
    if (top > 0) {
        size_t i = top - 1;
        long double x = (long double)mag[i];
        int e = (int)(32 * i);
        for (int j = 1; j <= 2 && i >= (size_t)j; j++) {
            x = x * RADIX + (long double)mag[i - (size_t)j];
            e -= 32;
        }
        v = (double)ldexpl(x, e + unit_exp);
    }
    if (mag != stack) free(mag);
    return neg ? -v : v;
}

void polmc_xwin_fold(polmc_xwin *win, int64_t *acc)
{
    if (win->base < 0) return;
    for (int j = 0; j < POLMC_XWIN; j++) acc[win->base + j] += win->w[j], win->w[j] = 0;
}

double polmc_xsum_value(int64_t *acc)
{
    polmc_digits_normalize(acc, POLMC_XSUM_DIGITS);
    return polmc_digits_value(acc, POLMC_XSUM_DIGITS, -1074);
}

uint64_t polmc_fnv1a64(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}
