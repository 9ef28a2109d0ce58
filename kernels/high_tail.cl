/* ---- the high-score tail (include/polmc/tail_bins.h, METHOD §8.4) ----------
 *
 * A history's total x of detector d counts once in bin j of row TOT_POL (0)
 * or TOT_SCA (1) when x >= τ_d = 2^e_d, into the counters
 * TC[(d·TAIL_RA + row)·POLMC_TAIL_BINS + j], TAIL_RA the rows the kernel
 * computes (TOT_SCA only with ACT_SCA).  32-bit counters: the host folds
 * them into its 64-bit counts and zeroes them before 2^32 histories have
 * run (launch.c, fold_tail), and 32-bit atomics are core OpenCL.
 * Integers again: the counts are the same whatever the order of the
 * increments, the launch split, the path or the shape. */
#define TAIL_RA (ACT_SCA ? 2 : 1)

/* The bin of x >= tau, both normal (tau = 2^e, e in [−126, 127]): twice the
 * difference of their exponent fields plus x's first significand bit
 * (x/2^floor(log2 x) >= 1.5), clamped to the open top bin. */
static inline int tail_bin(real x, real tau)
{
    const real_bits bx = AS_REAL_BITS(x), bt = AS_REAL_BITS(tau);
    const int o = (int)((bx >> R_MANT_BITS) & R_EXP_MASK) - (int)((bt >> R_MANT_BITS) & R_EXP_MASK);
    const int sb = (int)((bx >> (R_MANT_BITS - 1)) & 1);
    return min(POLMC_TAIL_SUB * o + sb, POLMC_TAIL_BINS - 1);
}

static inline void tail_inc(__global uint *TC, int det, int row, real x, real tau)
{
    atomic_inc(TC + (det * TAIL_RA + row) * POLMC_TAIL_BINS + tail_bin(x, tau));
}

/* The totals of a chunk's detector lanes against their thresholds (NaN for
 * padding lanes and detectors without one: never reached): a vector compare
 * per row for every history, the bins and atomics only for the few % of
 * histories above a threshold.  TOT_SCA only where the kernel computes it
 * (the host copies row 0 otherwise: the scalar weight is then I). */
static inline void tail_count(__global uint *TC, const dscores *x, realv tau, int chunk SC_DECL)
{
    for (int row = 0; row < TAIL_RA; row++) {
        const realv v = row ? x->det[POLMC_D_TOT_SCA] : x->det[POLMC_D_TOT_POL];
        if (!any(v >= tau)) continue;
        real xs[VW], ts[VW];
        VSTORE(v, 0, xs);
        VSTORE(tau, 0, ts);
        for (int l = 0; l < VW; l++)
            if (xs[l] >= ts[l] && chunk * VW + l < NDET) tail_inc(TC, chunk * VW + l, row, xs[l], ts[l]);
    }
}
