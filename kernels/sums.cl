/* A work-item's exact sums of its histories' scores: the detector lanes'
 * accumulators (per history, or per group of histories), the face and
 * global channels, and their flush into the global tallies. */

/* Which per-detector sums the kernel tallies (the host derives the rest). */
#define DACT(c) ((c) == POLMC_D_DIRECT || (c) == POLMC_D_DIF_POL || (c) == POLMC_D_TOT_POL || \
                 (ACT_IMG && ((c) == POLMC_D_IMG_POL || (c) == POLMC_D_IMGK_POL)) || \
                 (ACT_POL && ((c) == POLMC_D_Q || (c) == POLMC_D_U || (ACT_V && (c) == POLMC_D_V))) || \
                 (ACT_SCA && ((c) == POLMC_D_DIF_SCA || (c) == POLMC_D_TOT_SCA)) || \
                 (ACT_IMG && ACT_SCA && ((c) == POLMC_D_IMG_SCA || (c) == POLMC_D_IMGK_SCA)))
#define FACT(c) ((c) < POLMC_FG_GLOBAL(0) ? (ACT_SCA || ((c) % 2) == 0) \
                                       : (c) == FG_ABS_POL || (c) == FG_ABS_OBST_POL || ACT_SCA)

/* The private 128-bit accumulators of one detector chunk, and their flush
 * into the global tallies (layout: see polmc_score). */
typedef struct {
    ulongv lo[POLMC_DSLOTS];
    longv hi[POLMC_DSLOTS];
#if POLMC_PIECES
    intv p[PSLOTS][NPIECE];   /* piece sums not yet folded into (lo, hi) */
    int unfolded;             /* histories added to them */
#endif
#if POLMC_GROUPED
    realv gs[POLMC_D_NCHAN], gsl[POLMC_D_NCHAN];       /* the open group's Σx as gs + gsl (grp_add) */
    realv gq[POLMC_D_NCHAN + 1], gl[POLMC_D_NCHAN + 1]; /* and its Σx² as gq + gl */
#endif
} dacc;

static inline int slot_active(int s);

#if POLMC_PIECES
static inline void dacc_fold(dacc *A)
{
    for (int s = 0; s < PSLOTS; s++)
        if (slot_active(s)) piece_fold(&A->lo[s], &A->hi[s], A->p[s]);
    A->unfolded = 0;
}
#endif

/* The sums s[c] (x) and squares q[c] (x², and q[POLMC_D_NCHAN] = (x_pol − x_sca)²)
 * of one history, or of one group of them, into the exact sums. */
static inline void dacc_add_sq(dacc *A, const realv *s, const realv *q2, const realv *sc, uint *bad)
{
    for (int c = 0; c < POLMC_D_NCHAN; c++) {
        if (!DACT(c)) continue;
        const int q = POLMC_SLOT_SQ(c), qc = POLMC_SQ_COARSE + q;
#if POLMC_PIECES
        pacc_v(A->p[c], s[c] * sc[c], bad);
        pacc_sq(A->p[q], &A->lo[qc], &A->hi[qc], q2[c], sc[q], sc[qc], bad);
#else
        acc_v(&A->lo[c], &A->hi[c], s[c] * sc[c], bad);
        acc_sq(&A->lo[q], &A->hi[q], &A->lo[qc], &A->hi[qc], q2[c], sc[q], sc[qc], bad);
#endif
    }
    if (ACT_SCA) {
        const int q = POLMC_SLOT_CROSS, qc = POLMC_SQ_COARSE + q;
#if POLMC_PIECES
        pacc_sq(A->p[q], &A->lo[qc], &A->hi[qc], q2[POLMC_D_NCHAN], sc[q], sc[qc], bad);
#else
        acc_sq(&A->lo[q], &A->hi[q], &A->lo[qc], &A->hi[qc], q2[POLMC_D_NCHAN], sc[q], sc[qc], bad);
#endif
    }
#if POLMC_PIECES
    if (++A->unfolded == PIECE_FOLD) dacc_fold(A);
#endif
}

/* A history's squares, in the one way every path forms them. */
static inline void det_squares(const dscores *x, realv *q2)
{
    for (int c = 0; c < POLMC_D_NCHAN; c++)
        if (DACT(c)) q2[c] = x->det[c] * x->det[c];
    if (ACT_SCA) {
        realv dx = x->det[POLMC_D_TOT_POL] - x->det[POLMC_D_TOT_SCA];
        q2[POLMC_D_NCHAN] = dx * dx;
    }
}

/* One history's scores, converted on their own. */
static inline void dacc_add(dacc *A, const dscores *x, const realv *sc, uint *bad)
{
    realv q2[POLMC_D_NCHAN + 1];
    det_squares(x, q2);
    dacc_add_sq(A, x->det, q2, sc, bad);
}

/* Whether the group of launch history h (include/polmc/groups.h) lies
 * wholly inside the call of count histories from first. */
static inline int grp_whole(ulong first, ulong count, ulong h)
{
    const ulong a = first + h, g0 = a - a % POLMC_GROUP;
    return g0 >= first && g0 + POLMC_GROUP <= first + count;
}

#if POLMC_GROUPED
/* ---- groups of histories (include/polmc/groups.h) ----------------------------
 *
 * The histories of a group that lies wholly inside a launch are summed
 * member by member in index order (grp_add) and the group is converted
 * once (grp_close).  Every path (records, fused walk, overflow fallback;
 * every shape) computes a history's scores bitwise alike and forms the
 * same sums, so the integers are the same.  The engine cuts launches and
 * work-item ranges at multiples of POLMC_GROUP (range_start), so only a
 * call's first and last group can be cut; their histories are converted
 * one by one.
 *
 * Not in plain float: the host forms a variance as Σx²/N − (Σx/N)², which
 * loses the digits that a float group sum of x or x² would lose (a direct
 * term nearly constant over the source disk has a variance 10⁻⁵ of its
 * mean squared and below; plain float group sums moved its SE by 1e-4).
 * So the group's Σx and Σx² are unevaluated sums hi + lo, added with
 * Knuth's two-sum (no multiplication: nothing to contract), error ~2^-48
 * of the sum; x² enters split exactly, x² = h + l with h = fl(x²) (sq_err:
 * l by a fused multiply-add, or Dekker's product where the device has no
 * fast one: the same l).  The hi and lo parts are converted separately,
 * the squares' lo parts signed into the fine range.  A group sum is at
 * most POLMC_GROUP times the bound on one score (exact_sums.c): the
 * range check still applies, and fails the run rather than saturate. */
/* 1 where the device has a fast fused multiply-add */
#if (POLMC_DOUBLE ? defined(FP_FAST_FMA) : defined(FP_FAST_FMAF)) || defined(__FMA__) || \
    defined(__aarch64__) || defined(__NVPTX__) || defined(__AMDGCN__)
#define POLMC_FAST_FMA 1
#else
#define POLMC_FAST_FMA 0
#endif

/* x·x − fl(x·x): exact unless x² underflows, and then far below the fine
 * unit of the squares; an x² that overflows gives NaN, which the range
 * check counts (the run fails, as a per-history square would make it) */
static inline realv sq_err(realv x, realv h)
{
    if (POLMC_FAST_FMA) return fma(x, x, -h);
    const real split = POLMC_DOUBLE ? (real)134217729.0 : (real)4097.0;   /* 2^27 + 1, 2^12 + 1 */
    realv c = split * x;
    realv t = c - x;
    realv xh = c - t;
    realv xl = x - xh;
    realv e = xh * xh - h;
    e = e + (real)2 * xh * xl;
    return e + xl * xl;
}

/* (hi, lo) += v + vl: two-sum of hi and v, the rounding error and vl to lo */
static inline void two_add(realv *hi, realv *lo, realv v, realv vl, int member)
{
    if (!member) {
        *hi = v, *lo = vl;
        return;
    }
    realv s = *hi + v;
    realv bb = s - *hi;
    realv e = (*hi - (s - bb)) + (v - bb);
    *lo = *lo + (vl + e);
    *hi = s;
}

static inline void grp_sq(realv *gq, realv *gl, realv x, int member)
{
    realv h = x * x;
    two_add(gq, gl, h, sq_err(x, h), member);
}

static inline void grp_add(dacc *A, const dscores *x, int member)
{
    for (int c = 0; c < POLMC_D_NCHAN; c++) {
        if (!DACT(c)) continue;
        two_add(&A->gs[c], &A->gsl[c], x->det[c], RV(0), member);
        grp_sq(&A->gq[c], &A->gl[c], x->det[c], member);
    }
    if (ACT_SCA) grp_sq(&A->gq[POLMC_D_NCHAN], &A->gl[POLMC_D_NCHAN], x->det[POLMC_D_TOT_POL] - x->det[POLMC_D_TOT_SCA], member);
}

static inline void grp_close(dacc *A, const realv *sc, uint *bad)
{
    dacc_add_sq(A, A->gs, A->gq, sc, bad);
    /* the low parts: the sums' in their unit, the squares' signed in the
     * fine unit (sc = 2^(E_f − 64)) */
    for (int c = 0; c < POLMC_D_NCHAN; c++) {
        if (!DACT(c)) continue;
#if POLMC_PIECES
        pacc_v(A->p[c], A->gsl[c] * sc[c], bad);
#else
        acc_v(&A->lo[c], &A->hi[c], A->gsl[c] * sc[c], bad);
#endif
    }
    for (int c = 0; c <= POLMC_D_NCHAN; c++) {
        if (c < POLMC_D_NCHAN ? !DACT(c) : !ACT_SCA) continue;
        const int q = POLMC_SLOT_SQ(c);   /* c = POLMC_D_NCHAN: the cross slot */
        realv X = A->gl[c] * sc[q] * (real)0x1p64;
#if POLMC_PIECES
        pacc_v(A->p[q], X, bad);
#else
        acc_v(&A->lo[q], &A->hi[q], X, bad);
#endif
    }
}
#endif

/* A history's scores: into its group's sums (member: its place in the
 * group) or, outside a whole group, converted on their own. */
static inline void add_scores(dacc *A, const dscores *x, int whole, int member, const realv *sc, uint *bad)
{
#if POLMC_GROUPED
    if (whole) {
        grp_add(A, x, member);
        return;
    }
#else
    (void)whole, (void)member;
#endif
    dacc_add(A, x, sc, bad);
}

/* The first launch history of work-item g when each takes `per` histories
 * (count in all): with groups, work-item 0 takes those before the first
 * multiple of POLMC_GROUP of the absolute index, and per is a multiple of
 * it (the host's), so no work-item cuts a group. */
static inline ulong range_start(ulong g, ulong per, ulong first, ulong count)
{
    if (POLMC_GROUPED) {
        const ulong o = min((ulong)((POLMC_GROUP - first % POLMC_GROUP) % POLMC_GROUP), count);
        return g == 0 ? 0 : min(o + (g - 1) * per, count);
    }
    return min(g * per, count);
}

#define WG_SLOTS 16   /* slots per reduction: L holds 2·WG_SLOTS words per work-item */

/* Work-group reduction (POLMC_WG_REDUCE, on GPUs): the 128-bit values of
 * nv <= WG_SLOTS slots (one per lane) of every work-item of the group are
 * added in local memory L (2·nv·local_size words) and flushed with one atomic add per slot
 * and group — instead of one per slot and work-item.  Integer addition, so
 * the tallies are bitwise those of the per-work-item flush (tested).  Every
 * work-item of the group must call it (it has barriers). */
static inline void wg_flush(__global ulong *const *dst, const ulong *lo, const long *hi, int nv,
                            __local ulong *L)
{
    const int lid = (int)get_local_id(0), n = (int)get_local_size(0);
    for (int k = 0; k < nv; k++) {
        L[2 * (lid * nv + k)] = lo[k];
        L[2 * (lid * nv + k) + 1] = (ulong)hi[k];
    }
    barrier(CLK_LOCAL_MEM_FENCE);
    for (int k = lid; k < nv; k += n) {
        ulong slo = 0;
        long shi = 0;
        for (int i = 0; i < n; i++) {
            ulong nl = slo + L[2 * (i * nv + k)];
            shi += (long)L[2 * (i * nv + k) + 1] + (nl < slo ? 1 : 0);
            slo = nl;
        }
        if (dst[k]) atomic_add128(dst[k], slo, shi);
    }
    barrier(CLK_LOCAL_MEM_FENCE);
}

/* Whether the kernel tallies detector slot s: the slots of channels it does
 * not compute stay 0, and are neither initialised nor flushed (a scoring
 * work-item of a Lambertian room with many detectors takes few and cheap
 * histories, for which the Stokes slots would be dead weight). */
static inline int slot_active(int s)
{
    int c;   /* the channel of slot s (-1: the squared difference) */
    if (s < POLMC_D_NCHAN) c = s;
    else if (s < POLMC_SLOT_CROSS) c = s - POLMC_SLOT_SQ(0);
    else if (s == POLMC_SLOT_CROSS || s == POLMC_SQ_COARSE + POLMC_SLOT_CROSS) c = -1;
    else c = s - POLMC_SQ_COARSE - POLMC_SLOT_SQ(0);
    return c >= 0 ? DACT(c) : ACT_SCA;
}

static inline void dacc_flush(__global ulong *acc, dacc *A, int chunk, __local ulong *L SC_DECL)
{
#if POLMC_PIECES
    dacc_fold(A);
#endif
    for (int s = 0; s < POLMC_DSLOTS; s++) {
        if (!slot_active(s)) continue;
        ulong lo[VW];
        long hi[VW];
        VSTORE(A->lo[s], 0, lo);
        VSTORE(A->hi[s], 0, hi);
        if (POLMC_WG_REDUCE) {
            __global ulong *dst[VW];
            for (int l = 0; l < VW; l++)
                dst[l] = chunk * VW + l < NDET ? acc + 2 * ((chunk * POLMC_DSLOTS + s) * VW + l) : (__global ulong *)0;
            wg_flush(dst, lo, hi, VW, L);
        } else {
            for (int l = 0; l < VW; l++)
                if (chunk * VW + l < NDET)
                    atomic_add128(acc + 2 * ((chunk * POLMC_DSLOTS + s) * VW + l), lo[l], hi[l]);
        }
    }
}

/* The face and global slots' flush (per work-item, or per group). */
static inline void fg_flush(__global ulong *acc, int fgbase, const ulong *flo, const long *fhi,
                            __local ulong *L)
{
    if (POLMC_WG_REDUCE) {
        /* in groups of at most WG_SLOTS slots (the size of L) */
        for (int c0 = 0; c0 < 2 * POLMC_FG_NCHAN; c0 += WG_SLOTS) {
            int nv = min(WG_SLOTS, 2 * POLMC_FG_NCHAN - c0);
            __global ulong *dst[WG_SLOTS];
            for (int k = 0; k < nv; k++) dst[k] = acc + 2 * (fgbase + c0 + k);
            wg_flush(dst, flo + c0, fhi + c0, nv, L);
        }
    } else {
        for (int c = 0; c < 2 * POLMC_FG_NCHAN; c++) atomic_add128(acc + 2 * (fgbase + c), flo[c], fhi[c]);
    }
}

static inline void dacc_init(dacc *A, realv *sc, __global const real *SC, int chunk)
{
    for (int s = 0; s < POLMC_DSLOTS; s++) {
        if (!slot_active(s)) continue;
        sc[s] = VLOAD(0, SC + (chunk * POLMC_DSLOTS + s) * VW);
        A->lo[s] = (ulongv)(0);
        A->hi[s] = (longv)(0);
#if POLMC_PIECES
        if (s < PSLOTS)
            for (int k = 0; k < NPIECE; k++) A->p[s][k] = (intv)(0);
#endif
    }
#if POLMC_PIECES
    A->unfolded = 0;
#endif
}

/* Adds one history's face and global channels to the private sums. */
static inline void fg_add(ulong *flo, long *fhi, const fscores *x, __global const real *SC, int fgbase,
                          uint *bad)
{
    for (int c = 0; c < FG_EVENTS; c++) {
        if (!FACT(c) || x->fg[c] == 0) continue;
        acc_s(&flo[c], &fhi[c], x->fg[c] * SC[fgbase + c], bad);
        acc_s(&flo[POLMC_FG_NCHAN + c], &fhi[POLMC_FG_NCHAN + c], (x->fg[c] * x->fg[c]) * SC[fgbase + POLMC_FG_NCHAN + c],
              bad);
    }
    ulong ev = (ulong)x->events;   /* <= 1e9: the square fits in 64 bits */
    add_u128(&flo[FG_EVENTS], &fhi[FG_EVENTS], ev);
    add_u128(&flo[POLMC_FG_NCHAN + FG_EVENTS], &fhi[POLMC_FG_NCHAN + FG_EVENTS], ev * ev);
}
