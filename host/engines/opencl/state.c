/* The engine's exact state (host/engines/xengine.h), for checkpoints and
 * scale-out.
 *
 * Exported per detector, not per lane slot: detector d's DSLOTS slots, then
 * the face and global slots, each 192-bit sum as six 32-bit digits
 * (host/stats/exact_sum.h), after the history and truncation counts; then the
 * high-score tail's counts (tally.h's layout, 2 digits each).  A slot's
 * unit 2^-E depends on the scene and the precision only
 * (polmc_ocl_choose_scales()), not on the lane width or the path, so engines
 * on devices of different kinds export states that add; the signature hashes
 * the units, the channels computed and the tail's layout and thresholds, so
 * states of different meaning never do. */
#include <string.h>
#include "engines/opencl/cl_internal.h"
#include "stats/exact_sum.h"

#define I192_DIGITS 6
#define STATE_HEAD 4

/* These two mirror polmc_ocl_configure()'s nslot and polmc_ocl_fill_tally()'s
 * layout (chunk, slot, lane): a new slot group must appear in both
 * (test_opencl_state and the scale-out tests fail otherwise: the added
 * states would lack it). */
static size_t canonical_slots(const polmc_cl *e)
{
    return (size_t)e->ndet * DSLOTS + 2 * FG_NCHAN;
}

/* The lane slot of canonical slot i. */
static size_t lane_slot(const polmc_cl *e, size_t i)
{
    size_t per_det = (size_t)e->ndet * DSLOTS;
    if (i >= per_det) return (size_t)e->nchunk * DSLOTS * (size_t)e->vw + (i - per_det);
    size_t d = i / DSLOTS, k = i % DSLOTS, vw = (size_t)e->vw;
    return d / vw * DSLOTS * vw + k * vw + d % vw;
}

size_t polmc_cl_state_words(const polmc_cl *e)
{
    return STATE_HEAD + canonical_slots(e) * I192_DIGITS + 2 * TAIL_COUNTS(e->ndet);
}

uint64_t polmc_cl_state_signature(const polmc_cl *e)
{
    uint64_t h = polmc_fnv1a64(POLMC_FNV1A64_INIT, "opencl/i192", 11);
    int dims[5] = { e->ndet, e->nchan, e->dbl, e->act_sca, e->act_img };
    h = polmc_fnv1a64(h, dims, sizeof dims);
    for (size_t i = 0; i < canonical_slots(e); i++) h = polmc_fnv1a64(h, &e->E[lane_slot(e, i)], sizeof(int));
    int tdims[3] = { POLMC_TAIL_ROWS, POLMC_TAIL_BINS, POLMC_TAIL_SUB };
    h = polmc_fnv1a64(h, "tail", 4);
    h = polmc_fnv1a64(h, tdims, sizeof tdims);
    return polmc_fnv1a64(h, e->ht_exp, (size_t)e->ndet * sizeof *e->ht_exp);
}

int polmc_cl_accumulate(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, char *err,
                        size_t errlen)
{
    e->ct = NULL;   /* polmc_cl_run must not take the state for its own */
    return count ? polmc_ocl_run_launches(e, seed, first, count, err, errlen) : 0;
}

void polmc_cl_state_save(const polmc_cl *e, int64_t *w)
{
    polmc_digits_from_u64(e->hist, w);
    polmc_digits_from_u64(e->trunc, w + 2);
    for (size_t i = 0; i < canonical_slots(e); i++) {
        const i192 *a = &e->sum[lane_slot(e, i)];
        int64_t *d = w + STATE_HEAD + i * I192_DIGITS;
        for (int k = 0; k < 3; k++) {
            d[2 * k] = (int64_t)(a->w[k] & 0xffffffffu);
            d[2 * k + 1] = (int64_t)(a->w[k] >> 32);
        }
        if (d[5] >= 2147483648LL) d[5] -= 4294967296LL;   /* the sign digit */
    }
    int64_t *wt = w + STATE_HEAD + canonical_slots(e) * I192_DIGITS;
    for (size_t i = 0; i < TAIL_COUNTS(e->ndet); i++) polmc_digits_from_u64(e->ht[i], wt + 2 * i);
}

void polmc_cl_state_clear(polmc_cl *e)
{
    memset(e->sum, 0, e->nslot * sizeof *e->sum);
    memset(e->ht, 0, TAIL_COUNTS(e->ndet) * sizeof *e->ht);
    e->hist = e->trunc = 0;
    e->ct = NULL;
}

int polmc_cl_state_add(polmc_cl *e, const int64_t *w, char *err, size_t errlen)
{
    int64_t h[2] = { w[0], w[1] }, tr[2] = { w[2], w[3] };
    polmc_digits_normalize(h, 2);
    polmc_digits_normalize(tr, 2);
    e->hist += polmc_digits_to_u64(h);
    e->trunc += polmc_digits_to_u64(tr);
    for (size_t i = 0; i < canonical_slots(e); i++) {
        int64_t d[I192_DIGITS];
        memcpy(d, w + STATE_HEAD + i * I192_DIGITS, sizeof d);
        /* most slots of a large scene are zero (unused channels, coarse squares) */
        if (!(d[0] | d[1] | d[2] | d[3] | d[4] | d[5])) continue;
        polmc_digits_normalize(d, I192_DIGITS);
        if (d[5] < INT32_MIN || d[5] > INT32_MAX) {
            polmc_ocl_set_err(err, errlen, "OpenCL engine: an added state exceeds 192 bits");
            return -1;
        }
        /* two's complement words; the sign digit's bits fill the top half */
        uint64_t lo = (uint64_t)d[0] | (uint64_t)d[1] << 32, mid = (uint64_t)d[2] | (uint64_t)d[3] << 32;
        uint64_t hi = (uint64_t)d[4] | (uint64_t)d[5] << 32;
        i192 *a = &e->sum[lane_slot(e, i)];
        uint64_t s0 = a->w[0] + lo, c0 = s0 < lo;
        uint64_t s1 = a->w[1] + mid, c1 = s1 < mid;
        uint64_t s1c = s1 + c0;
        c1 += s1c < c0;
        a->w[0] = s0, a->w[1] = s1c, a->w[2] += hi + c1;
    }
    const int64_t *wt = w + STATE_HEAD + canonical_slots(e) * I192_DIGITS;
    for (size_t i = 0; i < TAIL_COUNTS(e->ndet); i++) {
        int64_t c[2] = { wt[2 * i], wt[2 * i + 1] };
        polmc_digits_normalize(c, 2);
        e->ht[i] += polmc_digits_to_u64(c);
    }
    e->ct = NULL;
    return 0;
}

void polmc_cl_state_fill(polmc_cl *e, polmc_tally *t)
{
    size_t nt = 2 * (size_t)e->nchan + (size_t)e->ndet;
    memset(e->base, 0, nt * sizeof *e->base);
    memset(e->ht_base, 0, TAIL_COUNTS(e->ndet) * sizeof *e->ht_base);
    e->base_hist = e->base_trunc = 0;
    polmc_ocl_fill_tally(e, t);
    e->ct = NULL;
}
