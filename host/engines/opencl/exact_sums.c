/* The engine's exact sums: the units of their slots (the fixed-point
 * scales), the 192-bit accumulators, and the tally they convert into.
 *
 * Accumulation: exact 128-bit fixed point (why: see the kernel's header).
 * The unit of slot s is 2^-E_s with E_s = S − e_s, where 2^e_s is a power of
 * two at or above the largest single contribution to that score and S is 64
 * for sums and 61 for squares and cross moments (polmc_ocl_choose_scales()).
 * The bound behind e_s, in units of Φ (weights never exceed Φ: reflection
 * only lowers them, and roulette raises them to w_min = threshold·Φ <= Φ):
 *   detector scores: one contribution (direct, local estimate, one image) is
 *     at most w·cos_p·cos_d/(π D²) <= 1/(π h²), h the smallest positive
 *     distance of the detector (or of its images) from a face plane: cos_p
 *     is the height of the detector above the emitting face over D, so
 *     cos_p/D² <= 1/height² (points on the detector's own plane score 0);
 *   face averages: I/A_f per hit; absorbed flux: at most I per hit.
 * A history makes at most R = (1 + #images)·(1 + max_events) contributions
 * (R = 6.3e6 < 2^23 for the defaults), so |x| < 2^(e_s + log2 R) and, with
 * S reduced where needed, every scaled score stays below 2^XLIM = 2^108: the
 * sum of a launch of at most 2^18 histories fits in 127 bits.  The kernel
 * still checks every score against 2^XLIM (and for NaN) and counts
 * violations, which fail the run: nothing saturates silently.
 *
 * That single worst-case unit is too coarse for the squares of detectors
 * close to a face: (R/(πh²))² is 2^124 at h = 9.5e-7, so the unit 2^17
 * exceeded the squares themselves and Σx² rounded to 0 (SE 0).  So every
 * detector square and cross slot has a second, fine range: unit 2^-E_f,
 * E_f = E_c + G, E_c the worst-case exponent above, G = 72 − 2·e_ref − E_c
 * capped to [0, XLIM − 24] (2^e_ref >= 1/(π Lmax²), a typical score of the
 * room).  The kernel adds a square below 2^XLIM fine units to the fine
 * range and a larger one (rare: a score 2^18 times a typical one at least,
 * or beyond the cap) to the coarse range, where it is >= 2^(XLIM − G) >=
 * 2^24 units: both conversions are exact for float squares >= 2^24 fine
 * units, i.e. squares >= 2^-48 of a typical one keep >= 24 bits, for h
 * down to ~3e-6·Lmax, where G reaches the cap; closer, the fine unit is
 * 2^-191 of the worst-case square (h = 9.5e-7, Lmax = 1: 2^-67, 2^-65 of a
 * typical square).  The host adds the two ranges' values in double
 * (square_value()).
 *
 * The host adds each launch's 128-bit sums into 192-bit accumulators and
 * converts them to double only when it fills the tally: the tally is a
 * function of the exact integer sums, hence bitwise independent of the local
 * size, the histories per work-item and the launch split, and (when
 * polmc_cl_run continues the previous call on the same tally) of how the
 * histories were divided among the calls — at multiples of POLMC_GROUP
 * where the detector sums are converted per group (more than 16 detectors:
 * include/polmc/groups.h; the engine cuts its launches and work-items so).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "engines/opencl/cl_internal.h"
#include "photometry/photometry.h"

void polmc_ocl_i192_add128(i192 *a, uint64_t lo, int64_t hi)
{
    uint64_t uh = (uint64_t)hi, ext = hi < 0 ? UINT64_MAX : 0;
    uint64_t s0 = a->w[0] + lo;
    uint64_t c0 = s0 < lo;
    uint64_t s1 = a->w[1] + uh;
    uint64_t c1 = s1 < uh;
    uint64_t s1c = s1 + c0;
    c1 += s1c < c0;
    a->w[0] = s0;
    a->w[1] = s1c;
    a->w[2] += ext + c1;
}

/* A deterministic conversion (a pure function of the integer), relative
 * error ~2^-52. */
static double i192_to_double(const i192 *a)
{
    uint64_t w0 = a->w[0], w1 = a->w[1], w2 = a->w[2];
    int neg = (int64_t)w2 < 0;
    if (neg) {   /* negate: ~x + 1 */
        w0 = ~w0, w1 = ~w1, w2 = ~w2;
        if (++w0 == 0 && ++w1 == 0) ++w2;
    }
    long double v = ldexpl((long double)w2, 128) + ldexpl((long double)w1, 64) + (long double)w0;
    return neg ? -(double)v : (double)v;
}

/* Number of images (i,j,k) with 1 <= |i|+|j|+|k| <= K. */
static double image_count(int K)
{
    double n = 0;
    for (int i = -K; i <= K; i++)
        for (int j = -K + abs(i); j <= K - abs(i); j++) n += 2 * (K - abs(i) - abs(j)) + 1;
    return n - 1;
}

/* Smallest positive distance of a detector, or of one of its images, from a
 * face plane (polmc_ocl_choose_scales). */
static double detector_height(const polmc_scene *s, const polmc_detector *d)
{
    double h = INFINITY;
    for (int k = 0; k < 3; k++) {
        double L = s->size[k], r = d->pos[k];
        double c[2] = { fabs(r), fabs(L - r) };
        int any = 0;
        for (int i = 0; i < 2; i++)
            if (c[i] > 0) {
                any = 1;
                if (c[i] < h) h = c[i];
            }
        if (!any && L < h) h = L;
    }
    return h;
}

/* The bound of one contribution at detector d in a room of sources[] or
 * obstacles[] (polmc_ocl_choose_scales): 1/(π h²) with h also the distance
 * from the obstacles' face planes (a collision there scores
 * kd·I·cos_p·cos_d/r² <= 1/(π h²)), and, for a luminaire, Î_max/r² with r
 * the least distance from d to its opening (the direct term is
 * w·Î(u)·cos_d/r²; the images lie farther away on every axis). */
static double room_bound(const polmc_scene *s, const polmc_detector *d, double h)
{
    for (int o = 0; o < s->nobstacles; o++)
        for (int k = 0; k < 3; k++) {
            double c[2] = { fabs(d->pos[k] - s->obstacles[o].lo[k]), fabs(d->pos[k] - s->obstacles[o].hi[k]) };
            for (int i = 0; i < 2; i++)
                if (c[i] > 0 && c[i] < h) h = c[i];
        }
    double b = 1 / (PI * h * h);
    double Lmax = fmax(s->size[0], fmax(s->size[1], s->size[2]));
    for (int i = 0; i < s->nsources; i++) {
        const polmc_source *src = &s->sources[i];
        if (src->type != POLMC_SOURCE_PHOTOMETRIC) continue;
        const polmc_photometry *p = src->phot;
        double imax = 0;
        for (int c = 0; c < p->nc * p->ng; c++) imax = fmax(imax, p->I[c]);
        double r[3] = { d->pos[0] - src->pos[0], d->pos[1] - src->pos[1], d->pos[2] - src->pos[2] };
        double dist = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) - 0.5 * hypot(p->length, p->width);
        if (dist < 1e-6 * Lmax) dist = 1e-6 * Lmax;
        b = fmax(b, imax / p->flux / (dist * dist));
    }
    return b;
}

static int ceil_log2(double x)
{
    int e;
    double m = frexp(x, &e);   /* x = m·2^e, m in [0.5, 1) */
    return m == 0.5 ? e - 1 : e;
}

/* The exponents E of every slot, and the scales for the kernel: 2^E, and
 * 2^(E − 64) for the detector squares (the kernel's acc_sq).
 *
 * Squares and the cross slot have two ranges each (see the header): the
 * coarse unit 2^-E_c is the old single unit, set by the worst case
 * (R/(πh²))², the fine unit 2^-E_f with E_f = E_c + G targets 2^-S_FINE of
 * q_ref = 2^(2·e_ref), 2^e_ref >= 1/(π Lmax²) the scale of a typical score
 * in the room (the local estimate from a face a room size away), capped at
 * G <= XLIM − 24 so that a square the kernel routes to the coarse range
 * (>= 2^XLIM fine units) is >= 2^24 coarse units. */
void polmc_ocl_choose_scales(polmc_cl *e, const polmc_scene *s, double *scale)
{
    double wmax = s->roulette_threshold > 1 ? s->roulette_threshold : 1;
    double R_det = (1 + image_count(s->image_order)) * (1 + (double)s->max_events) * wmax;
    double R_face = (1 + (double)s->max_events) * wmax;
    int lr_det = ceil_log2(R_det), lr_face = ceil_log2(R_face);
    int s1_det = S_SUM, s2_det = S_SQ, s1_face = S_SUM, s2_face = S_SQ;
    /* reduce S where the bound demands it (never below 24: the kernel's
     * range check then guards the rest) */
    if (s1_det > XLIM - 1 - lr_det) s1_det = XLIM - 1 - lr_det;
    if (s2_det > XLIM - 1 - 2 * lr_det) s2_det = XLIM - 1 - 2 * lr_det;
    if (s1_face > XLIM - 1 - lr_face) s1_face = XLIM - 1 - lr_face;
    if (s2_face > XLIM - 1 - 2 * lr_face) s2_face = XLIM - 1 - 2 * lr_face;
    if (s1_det < 24) s1_det = 24;
    if (s2_det < 24) s2_det = 24;
    if (s1_face < 24) s1_face = 24;
    if (s2_face < 24) s2_face = 24;
    double Lmax = fmax(s->size[0], fmax(s->size[1], s->size[2]));
    int eref = ceil_log2(1 / (PI * Lmax * Lmax));
    int emin = e->dbl ? -1000 : -126, emax = e->dbl ? 1000 : 127;
    for (size_t i = 0; i < e->nslot; i++) e->E[i] = 0;
    for (size_t i = 0; i < e->nslot; i++) scale[i] = 0;
    for (int c = 0; c < e->nchunk; c++)
        for (int l = 0; l < e->vw; l++) {
            int d = c * e->vw + l;
            int es = 0;
            if (d < s->ndet) {
                double h = detector_height(s, &s->det[d]);
                es = polmc_scene_is_room(s) ? ceil_log2(room_bound(s, &s->det[d], h))
                                            : ceil_log2(1 / (PI * h * h));
            }
            size_t at = (size_t)c * DSLOTS * (size_t)e->vw + (size_t)l;
            for (int sl = 0; sl < POLMC_D_NCHAN; sl++) {
                int E = s1_det - es;
                if (E < emin) E = emin;
                if (E > emax) E = emax;
                e->E[at + (size_t)sl * (size_t)e->vw] = E;
                scale[at + (size_t)sl * (size_t)e->vw] = ldexp(1.0, E);
            }
            for (int sl = POLMC_SLOT_SQ(0); sl <= POLMC_SLOT_CROSS; sl++) {
                /* the cross slot holds (x_pol − x_sca)² <= 4·max(x_pol², x_sca²);
                 * |Q|, |U|, |V| <= I per contribution share I's bound */
                int Ec = s2_det - 2 * es - (sl == POLMC_SLOT_CROSS ? 2 : 0);
                if (Ec - 64 < emin) Ec = emin + 64;
                if (Ec - 64 > emax) Ec = emax + 64;
                int G = S_FINE - 2 * eref - Ec;
                if (G > XLIM - 24) G = XLIM - 24;
                if (G < 0) G = 0;
                int Ef = Ec + G;
                if (Ef - 64 > emax) Ef = emax + 64;
                size_t fi = at + (size_t)sl * (size_t)e->vw, ci = fi + (size_t)SQ_COARSE * (size_t)e->vw;
                e->E[fi] = Ef, e->E[ci] = Ec;
                scale[fi] = ldexp(1.0, Ef - 64), scale[ci] = ldexp(1.0, Ec - 64);
            }
        }
    size_t fg = (size_t)e->nchunk * DSLOTS * (size_t)e->vw;
    for (int c = 0; c < FG_NCHAN; c++) {
        int es = 0;
        int fc = c % POLMC_F_NCHAN;
        if (c < FG_FACES && (fc == POLMC_F_INC_POL || fc == POLMC_F_INC_SCA))
            es = ceil_log2(1 / polmc_face_area(s, c / POLMC_F_NCHAN));
        e->E[fg + (size_t)c] = c == FG_EVENTS ? 0 : s1_face - es;
        e->E[fg + FG_NCHAN + (size_t)c] = c == FG_EVENTS ? 0 : s2_face - 2 * es;
    }
    for (size_t i = fg; i < e->nslot; i++) {
        if (e->E[i] < emin) e->E[i] = emin;
        if (e->E[i] > emax) e->E[i] = emax;
        scale[i] = ldexp(1.0, e->E[i]);
    }
}

/* The tally value of a slot. */
static double slot_value(const polmc_cl *e, size_t slot, int power)
{
    double v = ldexp(i192_to_double(&e->sum[slot]), -e->E[slot]);
    for (int i = 0; i < power; i++) v *= e->flux;
    return v;
}

/* The tally value of a detector's squared slot: its fine range plus its
 * coarse range (SQ_COARSE slots further on), each a function of its exact
 * integer sum. */
static double square_value(const polmc_cl *e, size_t slot)
{
    double v = ldexp(i192_to_double(&e->sum[slot]), -e->E[slot]);
    size_t cs = slot + (size_t)SQ_COARSE * (size_t)e->vw;
    v += ldexp(i192_to_double(&e->sum[cs]), -e->E[cs]);
    return v * e->flux * e->flux;
}

void polmc_ocl_fill_tally(const polmc_cl *e, polmc_tally *t)
{
    int nd = e->ndet, nc = e->nchan;
    double *sum = t->sum, *sq = t->sumsq, *cross = t->cross;
    const double *bs = e->base, *bq = e->base + nc, *bc = e->base + 2 * nc;
    for (int d = 0; d < nd; d++) {
        int c = d / e->vw, l = d % e->vw;
        size_t base = (size_t)c * DSLOTS * (size_t)e->vw + (size_t)l;
        double vs[POLMC_D_NCHAN], vq[POLMC_D_NCHAN];
        for (int ch = 0; ch < POLMC_D_NCHAN; ch++) {
            vs[ch] = slot_value(e, base + (size_t)ch * (size_t)e->vw, 1);
            vq[ch] = square_value(e, base + (size_t)POLMC_SLOT_SQ(ch) * (size_t)e->vw);
        }
        double vc = square_value(e, base + (size_t)POLMC_SLOT_CROSS * (size_t)e->vw);
        if (!e->act_img) {
            int z[] = { POLMC_D_IMG_POL, POLMC_D_IMG_SCA, POLMC_D_IMGK_POL, POLMC_D_IMGK_SCA };
            for (int i = 0; i < 4; i++) vs[z[i]] = vq[z[i]] = 0;
        }
        if (!e->act_pol) {
            int z[] = { POLMC_D_Q, POLMC_D_U, POLMC_D_V };
            for (int i = 0; i < 3; i++) vs[z[i]] = vq[z[i]] = 0;
        }
        if (!e->act_sca) {
            int from[] = { POLMC_D_IMG_POL, POLMC_D_DIF_POL, POLMC_D_IMGK_POL, POLMC_D_TOT_POL };
            int to[] = { POLMC_D_IMG_SCA, POLMC_D_DIF_SCA, POLMC_D_IMGK_SCA, POLMC_D_TOT_SCA };
            for (int i = 0; i < 4; i++) vs[to[i]] = vs[from[i]], vq[to[i]] = vq[from[i]];
            vc = 0;   /* x_pol − x_sca = 0 */
        }
        for (int ch = 0; ch < POLMC_D_NCHAN; ch++) {
            int tc = polmc_chan_det(d, ch);
            sum[tc] = bs[tc] + vs[ch];
            sq[tc] = bq[tc] + vq[ch];
        }
        cross[d] = bc[d] + vc;
    }
    size_t fg = (size_t)e->nchunk * DSLOTS * (size_t)e->vw;
    double fs[FG_NCHAN], fq[FG_NCHAN];
    for (int c = 0; c < FG_NCHAN; c++) {
        int p = c == FG_EVENTS ? 0 : 1;
        fs[c] = slot_value(e, fg + (size_t)c, p);
        fq[c] = slot_value(e, fg + FG_NCHAN + (size_t)c, 2 * p);
    }
    if (!e->act_sca)
        for (int c = 0; c < FG_EVENTS; c += 2) fs[c + 1] = fs[c], fq[c + 1] = fq[c];
    for (int c = 0; c < FG_NCHAN; c++) {
        int tc = c < FG_FACES ? polmc_chan_face(nd, c / POLMC_F_NCHAN, c % POLMC_F_NCHAN)
                              : polmc_chan_global(nd, c - FG_FACES);
        sum[tc] = bs[tc] + fs[c];
        sq[tc] = bq[tc] + fq[c];
    }
    for (size_t i = 0; i < TAIL_COUNTS(nd); i++) t->tail[i] = e->ht_base[i] + e->ht[i];
    memcpy(t->tail_exp, e->ht_exp, (size_t)nd * sizeof *t->tail_exp);
    t->histories = e->base_hist + e->hist;
    t->truncated = e->base_trunc + e->trunc;
}
