/* The reference engine with exact sums; see engine_reference_exact.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "engines/reference/engine_reference.h"
#include "engines/reference/engine_reference_exact.h"
#include "stats/exact_sum.h"
#include "physics/tail.h"

#define D POLMC_XSUM_DIGITS
#define HEAD 4   /* state words before the accumulators: histories, truncated (2 digits each) */
/* After the accumulators: the tail counts (METHOD §8.4), tally.h's layout,
 * 2 digits each (polmc_digits_from_u64), so that they add like the rest. */
#define TAIL_COUNTS(ndet) ((size_t)(ndet) * POLMC_TAIL_ROWS * POLMC_TAIL_BINS)

/* The 67 digits of an accumulator span 536 bytes, and a history adds to
 * thousands of them when there are many detectors: that walk through
 * memory, not the arithmetic, is the cost without a window (docs/PERFORMANCE.md,
 * "The cost of features").  So every accumulator has a window (polmc_xwin) that
 * takes nearly all of its additions, since the scores of one channel span
 * far fewer than the window's 2^128 binary orders. */
struct polmc_xref {
    const polmc_scene *s;
    int ndet, nchan;
    size_t nacc;          /* sums [nchan], squares [nchan], cross moments [ndet] */
    int64_t *acc;         /* [nacc][D] */
    polmc_xwin *win;      /* [nacc] */
    uint64_t histories, truncated;
    int *tail_exp;        /* [ndet] the thresholds' exponents (polmc_tail_thresholds) */
    double *tail_below;   /* [ndet] Φ·2^(e − 1): a score below it is below the threshold
                             2^e per unit flux, whatever the rounding of x/Φ (+inf: off) */
    uint64_t *tail;       /* [TAIL_COUNTS] */
    uint64_t since_norm;  /* additions to any one accumulator since it was normalised */
    uint64_t bad_index;   /* the history whose score was not finite */
};

static int64_t *acc_at(polmc_xref *r, size_t i) { return r->acc + i * D; }

static void add_value(polmc_xref *r, size_t i, double x)
{
    polmc_xwin_add(&r->win[i], acc_at(r, i), x);
}

static void normalize_all(polmc_xref *r)
{
    for (size_t i = 0; i < r->nacc; i++) {
        polmc_xwin_fold(&r->win[i], acc_at(r, i));
        polmc_digits_normalize(acc_at(r, i), D);
    }
    r->since_norm = 0;
}

polmc_xref *polmc_xref_create(const polmc_scene *s)
{
    polmc_xref *r = calloc(1, sizeof *r);
    if (!r) return NULL;
    r->s = s;
    r->ndet = s->ndet;
    r->nchan = polmc_nchan(s->ndet);
    r->nacc = 2 * (size_t)r->nchan + (size_t)r->ndet;
    r->acc = calloc(r->nacc * D, sizeof *r->acc);
    r->win = calloc(r->nacc, sizeof *r->win);
    r->tail_exp = calloc((size_t)(r->ndet > 0 ? r->ndet : 1), sizeof *r->tail_exp);
    r->tail = calloc(TAIL_COUNTS(r->ndet) + 1, sizeof *r->tail);
    r->tail_below = calloc((size_t)(r->ndet > 0 ? r->ndet : 1), sizeof *r->tail_below);
    if (!r->acc || !r->win || !r->tail_exp || !r->tail || !r->tail_below) {
        polmc_xref_free(r);
        return NULL;
    }
    for (size_t i = 0; i < r->nacc; i++) polmc_xwin_init(&r->win[i]);
    polmc_tail_thresholds(s, r->tail_exp);
    for (int d = 0; d < r->ndet; d++)
        r->tail_below[d] = r->tail_exp[d] == POLMC_TAIL_OFF ? INFINITY
                                                            : ldexp(s->source.flux, r->tail_exp[d] - 1);
    return r;
}

void polmc_xref_free(polmc_xref *r)
{
    if (!r) return;
    free(r->acc);
    free(r->win);
    free(r->tail_exp);
    free(r->tail_below);
    free(r->tail);
    free(r);
}

/* One history's scores into the accumulators: the values
 * polmc_tally_add_history adds (x, x², (x_pol − x_sca)²), added exactly.
 * Zeros add nothing and are skipped (most image channels at a = 0). */
static int add_history(void *ctx, uint64_t index, const double *x, int capped)
{
    polmc_xref *r = ctx;
    if (r->since_norm >= (1u << 30)) normalize_all(r);
    for (int c = 0; c < r->nchan; c++) {
        double v = x[c];
        if (v == 0) continue;
        double q = v * v;
        if (!isfinite(q)) {
            r->bad_index = index;
            return 1;
        }
        add_value(r, (size_t)c, v);
        if (q != 0) add_value(r, (size_t)r->nchan + (size_t)c, q);
    }
    for (int d = 0; d < r->ndet; d++) {
        double dd = x[polmc_chan_det(d, POLMC_D_TOT_POL)] - x[polmc_chan_det(d, POLMC_D_TOT_SCA)];
        double q = dd * dd;
        if (q != 0) add_value(r, 2 * (size_t)r->nchan + (size_t)d, q);
    }
    /* the tail of the totals per unit source flux (the history ran with w0 = Φ);
     * most scores are far below the threshold and skip the division */
    for (int d = 0; d < r->ndet; d++)
        for (int row = 0; row < POLMC_TAIL_ROWS; row++) {
            int c = polmc_chan_det(d, row == 0 ? POLMC_D_TOT_POL : POLMC_D_TOT_SCA);
            if (!(x[c] >= r->tail_below[d])) continue;
            int j = polmc_tail_bin(x[c] / r->s->source.flux, r->tail_exp[d]);
            if (j >= 0) r->tail[((size_t)d * POLMC_TAIL_ROWS + (size_t)row) * POLMC_TAIL_BINS + (size_t)j]++;
        }
    r->histories++;
    r->truncated += (uint64_t)capped;
    r->since_norm++;
    return 0;
}

static int x_accumulate(void *ctx, uint64_t seed, uint64_t first, uint64_t count, char *err,
                        size_t errlen)
{
    polmc_xref *r = ctx;
    int rc = polmc_reference_each(r->s, seed, first, count, add_history, r);
    if (rc == 1) {
        snprintf(err, errlen, "reference engine: a score of history %llu is not finite (or its "
                              "square overflows); results would be wrong, run stopped",
                 (unsigned long long)r->bad_index);
        return -1;
    }
    if (rc != 0) {
        snprintf(err, errlen, "reference engine: out of memory");
        return -1;
    }
    return 0;
}

static void x_save(void *ctx, int64_t *w)
{
    polmc_xref *r = ctx;
    normalize_all(r);
    polmc_digits_from_u64(r->histories, w);
    polmc_digits_from_u64(r->truncated, w + 2);
    memcpy(w + HEAD, r->acc, r->nacc * D * sizeof *w);
    int64_t *wt = w + HEAD + r->nacc * D;
    for (size_t i = 0; i < TAIL_COUNTS(r->ndet); i++) polmc_digits_from_u64(r->tail[i], wt + 2 * i);
}

static void x_clear(void *ctx)
{
    polmc_xref *r = ctx;
    memset(r->acc, 0, r->nacc * D * sizeof *r->acc);
    memset(r->tail, 0, TAIL_COUNTS(r->ndet) * sizeof *r->tail);
    for (size_t i = 0; i < r->nacc; i++) polmc_xwin_init(&r->win[i]);
    r->histories = r->truncated = r->since_norm = 0;
}

static int x_add(void *ctx, const int64_t *w, char *err, size_t errlen)
{
    (void)err, (void)errlen;
    polmc_xref *r = ctx;
    normalize_all(r);
    r->histories += polmc_digits_to_u64(w);
    r->truncated += polmc_digits_to_u64(w + 2);
    polmc_digits_add(r->acc, w + HEAD, r->nacc * D);
    normalize_all(r);
    const int64_t *wt = w + HEAD + r->nacc * D;
    for (size_t i = 0; i < TAIL_COUNTS(r->ndet); i++) {
        int64_t c[2] = { wt[2 * i], wt[2 * i + 1] };   /* a sum of states: normalise first */
        polmc_digits_normalize(c, 2);
        r->tail[i] += polmc_digits_to_u64(c);
    }
    return 0;
}

static int x_fill(void *ctx, polmc_tally *t, char *err, size_t errlen)
{
    polmc_xref *r = ctx;
    if (t->nchan != r->nchan || t->ndet != r->ndet) {
        snprintf(err, errlen, "reference engine: the tally does not match the scene");
        return -1;
    }
    normalize_all(r);
    for (int c = 0; c < r->nchan; c++) {
        t->sum[c] = polmc_digits_value(acc_at(r, (size_t)c), D, -1074);
        t->sumsq[c] = polmc_digits_value(acc_at(r, (size_t)r->nchan + (size_t)c), D, -1074);
    }
    for (int d = 0; d < r->ndet; d++)
        t->cross[d] = polmc_digits_value(acc_at(r, 2 * (size_t)r->nchan + (size_t)d), D, -1074);
    memcpy(t->tail, r->tail, TAIL_COUNTS(r->ndet) * sizeof *t->tail);
    memcpy(t->tail_exp, r->tail_exp, (size_t)r->ndet * sizeof *t->tail_exp);
    t->histories = r->histories;
    t->truncated = r->truncated;
    return 0;
}

polmc_xengine polmc_xref_engine(polmc_xref *r)
{
    polmc_xengine x;
    memset(&x, 0, sizeof x);
    x.ctx = r;
    x.words = HEAD + r->nacc * D + 2 * TAIL_COUNTS(r->ndet);
    uint64_t h = polmc_fnv1a64(POLMC_FNV1A64_INIT, "reference/xsum", 14);
    int dims[3] = { D, r->ndet, r->nchan };
    h = polmc_fnv1a64(h, dims, sizeof dims);
    /* the tail counts: their layout and thresholds (counts above other
     * thresholds must never be added to these) */
    int tdims[3] = { POLMC_TAIL_ROWS, POLMC_TAIL_BINS, POLMC_TAIL_SUB };
    h = polmc_fnv1a64(h, "tail", 4);
    h = polmc_fnv1a64(h, tdims, sizeof tdims);
    x.signature = polmc_fnv1a64(h, r->tail_exp, (size_t)r->ndet * sizeof *r->tail_exp);
    x.accumulate = x_accumulate;
    x.save = x_save;
    x.clear = x_clear;
    x.add = x_add;
    x.fill = x_fill;
    return x;
}
