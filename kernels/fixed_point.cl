/* Exact, deterministic accumulation: every per-history score becomes an
 * integer, added exactly in 128 bits.
 *
 * Every per-history score x of slot s becomes the integer X = rint(x·2^E_s)
 * (E_s chosen by the host, see exact_sums.c), held as a
 * 128-bit two's complement (lo, hi) pair; work-items add their histories'
 * integers privately and then atomically (atom_add on ulong, carry into the
 * high word) into the global buffer.  Integer addition is associative, so the
 * result does not depend on the local size, on how many histories a
 * work-item takes, on the launch split or on the order the atomics land in:
 * bitwise identical tallies.  Sums: the unit 2^-E_s is 2^-64 of the bound
 * 2^e on one contribution, finer than the ulp of any float score above
 * 2^-40·2^e; smaller scores are rounded to the unit (error <= 2^(e−65) per
 * history).  Squares and the cross slot have two ranges each (acc_sq): a
 * fine unit 2^-72 of a typical square of the room for every square below
 * 2^XLIM fine units, and the worst-case unit for the rare larger ones, which
 * are then >= 2^24 coarse units.  So every float square of >= 2^24 fine
 * units is converted exactly, smaller ones are rounded to half a fine unit,
 * and no square can overflow its range unseen.  The accumulated integers
 * are the exact sums of the converted per-history scores, at any N.  A
 * history whose scaled score is not finite or exceeds the range the host
 * guaranteed (|X| >= 2^POLMC_XLIM, in the coarse range for squares) is
 * counted in cnt[0] and not added; the host turns that into an error, so
 * nothing saturates silently.
 */

#if POLMC_DOUBLE
#define CONVERT_REAL_TO convert_double
#else
#define CONVERT_REAL_TO convert_float
#endif

/* The exact fixed-point additions for N-lane vectors (RT reals, MT their
 * comparison masks, LT/ULT 64-bit lanes), defined once and instantiated for
 * the detector lanes (VW: acc_v, acc_pos, acc_sq) and for the history lanes
 * of the lanes walk (HW: acc_h, acc_pos_h, acc_sq_h), so that both add
 * exactly the same integers.
 *
 * ACC(lo, hi, X, bad): X is x·2^E (already scaled); adds rint(X) as a
 * 128-bit integer to (lo, hi); counts (and drops) a lane that is not finite
 * or has |X| >= 2^POLMC_XLIM.  For |X| >= 2^63, X is an integer and
 * X = h·2^64 + l with l in [0, 2^64), both parts exact (see the header
 * comment of exact_sums.c).
 *
 * POS(lo, hi, Y): adds rint(Y·2^64) for Y >= 0 (and < 2^63) without a
 * branch: h = floor(Y), taken by truncation to an integer (one conversion
 * where a vector floor is emulated) and back — the integer part of a float
 * is a float, so h is exact — and l = (Y − h)·2^64 < 2^64 − 2^11 (a float's
 * fractional part scaled by a power of two), so rint(l) does not wrap.
 *
 * SQ(flo, fhi, clo, chi, x2, sf, sc, bad): a squared score x2 >= 0 (x²,
 * (x_pol − x_sca)²) in two exact ranges (see exact_sums.c).
 * sf = 2^(E_f − 64), sc = 2^(E_c − 64): the fine range takes
 * X_f = rint(x2·2^E_f) while x2·2^E_f < 2^XLIM (so a launch's fine sum stays
 * below 2^126), the coarse range takes the rare larger ones as
 * rint(x2·2^E_c).  E_f − E_c <= XLIM − 24, so a square routed to the coarse
 * range is >= 2^24 coarse units: a float square is an integer there, exact
 * like every fine one >= 2^24 fine units.  A coarse value that is not
 * finite or >= 2^POLMC_XLIM units is counted in bad and dropped.  SQ_fine
 * (the name SQ with _fine) does that routing: it adds the coarse range and
 * returns Y with the coarse lanes zeroed, for SQ (or PSQ) to add. */
#define POLMC_FIXED_POINT_ADDS(ACC, POS, SQ, N, RT, MT, LT, ULT)                           \
    static inline void ACC(ULT *lo, LT *hi, RT X, uint *bad)                               \
    {                                                                                      \
        RT ax = fabs(X);                                                                   \
        MT range_ok = ax < (real)POLMC_XLIM_VALUE; /* false for NaN */                     \
        if (!all(range_ok)) {                                                              \
            *bad += 1;                                                                     \
            X = select((RT)(0), X, range_ok);                                              \
            ax = fabs(X);                                                                  \
        }                                                                                  \
        MT big = ax >= (real)0x1p63;                                                       \
        RT Xs = select(X, (RT)(0), big);                                                   \
        LT q = CAT(CAT(convert_long, N), _rte)(Xs);                                        \
        LT qh = q >> 63;                                                                   \
        if (any(big)) {                                                                    \
            RT h = floor(X * (real)0x1p-64);                                               \
            RT l = X - h * (real)0x1p64;                                                   \
            h = select((RT)(0), h, big);                                                   \
            l = select((RT)(0), l, big);                                                   \
            LT bigm = CAT(convert_long, N)(big);                                           \
            q = select(q, CAT(as_long, N)(CAT(convert_ulong, N)(l)), bigm);                \
            qh = select(qh, CAT(convert_long, N)(h), bigm);                                \
        }                                                                                  \
        ULT nl = *lo + CAT(as_ulong, N)(q);                                                \
        LT carry = CAT(as_long, N)(nl < *lo); /* -1 where the low word wrapped */          \
        *hi = *hi + qh - carry;                                                            \
        *lo = nl;                                                                          \
    }                                                                                      \
    static inline void POS(ULT *lo, LT *hi, RT Y)                                          \
    {                                                                                      \
        ULT hq = CAT(convert_ulong, N)(Y);                                                 \
        RT h = CAT(CONVERT_REAL_TO, N)(hq);                                                \
        ULT l = CAT(CAT(convert_ulong, N), _rte)((Y - h) * (real)0x1p64);                  \
        ULT nl = *lo + l;                                                                  \
        LT carry = CAT(as_long, N)(nl < *lo);                                              \
        *hi = *hi + CAT(as_long, N)(hq) - carry;                                           \
        *lo = nl;                                                                          \
    }                                                                                      \
    static inline RT CAT(SQ, _fine)(ULT *clo, LT *chi, RT x2, RT sf, RT sc, uint *bad)    \
    {                                                                                      \
        RT Y = x2 * sf;                                                                    \
        MT fine = Y < (real)POLMC_SQ_FINE_LIM; /* 2^(XLIM − 64); false for NaN */          \
        if (!all(fine)) {                                                                  \
            RT Yc = select(x2 * sc, (RT)(0), fine);                                        \
            MT ok = Yc < (real)POLMC_SQ_XLIM_VALUE; /* 2^(POLMC_XLIM − 64) */              \
            if (!all(ok)) {                                                                \
                *bad += 1;                                                                 \
                Yc = select((RT)(0), Yc, ok);                                              \
            }                                                                              \
            POS(clo, chi, Yc);                                                             \
            Y = select((RT)(0), Y, fine);                                                  \
        }                                                                                  \
        return Y;                                                                          \
    }                                                                                      \
    static inline void SQ(ULT *flo, LT *fhi, ULT *clo, LT *chi, RT x2, RT sf, RT sc, uint *bad) \
    {                                                                                      \
        POS(flo, fhi, CAT(SQ, _fine)(clo, chi, x2, sf, sc, bad));                          \
    }

POLMC_FIXED_POINT_ADDS(acc_v, acc_pos, acc_sq, VW, realv, maskv, longv, ulongv)

#if POLMC_PIECES
/* The same integers, added without 64-bit conversions (the per-history
 * sums of the detector and history lanes on CPU devices, whose vector
 * units convert floats to 32-bit integers natively but to 64-bit ones lane
 * by lane: AVX2 has no such instruction; docs/PERFORMANCE.md).  rint(X),
 * |X| < 2^120, is cut into NPIECE signed pieces,
 * X = Σ_k p_k·2^(24k): t_{k+1} = rint(t_k·2^-24) and p_k = t_k −
 * t_{k+1}·2^24 (|p_k| <= 2^23) are exact, because t_k and t_{k+1}·2^24 are
 * integers that agree in their high bits and an integer of at most 24 bits
 * is a float.  Each piece is added to a 32-bit lane sum (64 histories stay
 * below 2^30), and every PIECE_FOLD histories (and before the flush) the
 * sums are folded into the 128-bit
 * (lo, hi) as Σ_k P_k·2^(24k).  So the 128-bit sums receive exactly
 * Σ rint(X), the integers acc_v and acc_pos add (rint(Y·2^64) for the fine
 * squares: Y·2^64 is exact): bitwise the same tallies (tests/cli/shape.sh:
 * against POLMC_PIECES 0 and the GPU shape, which keeps acc_v and acc_pos). */
#define NPIECE 5
#define PIECE_FOLD 64
#define PSLOTS (POLMC_SLOT_CROSS + 1)   /* sums and fine squares; coarse ones stay on acc_pos */
typedef CAT(int, VW) intv;

/* Instantiated, like POLMC_FIXED_POINT_ADDS, for the detector lanes (VW:
 * rne, piece_add, piece_fold, pacc, pacc_sq) and the history lanes (HW).
 *
 * RNE(v): rint, ties to even.  Clang's __builtin_elementwise_roundeven
 * where the target rounds in one instruction (PoCL on x86: vroundps),
 * else a select of two additions: v ± 2^23 (2^52) lies where the spacing
 * is 1, so the addition rounds v to the nearest integer, ties to even, and
 * the subtraction is exact; from 2^23 (2^52) up v is an integer already.
 * The same integer either way.  (PoCL's rint and trunc are a dozen
 * instructions each.)
 *
 * STEP(p, t): one piece, p += t − u·2^24 with u = RNE(t·2^-24), both parts
 * exact integers (|t − u·2^24| <= 2^23); t becomes u.
 *
 * PADD(p, X): the pieces of rint(X) that can be non-zero: three below 2^72
 * (almost every sum), four below 2^96 (almost every square), five up to
 * 2^120.
 *
 * FOLD(lo, hi, p): Σ_k p_k·2^(24k) into the 128-bit (lo, hi); p zeroed.
 *
 * PACC(p, X, bad): ACC's integer rint(X), range check included, as pieces.
 * PSQ(pf, clo, chi, x2, sf, sc, bad): SQ's integers, the fine range as the
 * pieces of rint(Y·2^64) (exact: a power of two); SQ's own routing
 * (SQ_fine) adds the rare coarse ones and returns the fine Y. */
/* x86 with SSE4.1 and AArch64 round to even in one instruction; elsewhere
 * (NVPTX's LLVM 14 backend, for one, cannot lower llvm.roundeven) the
 * additions.  POLMC_NO_ROUNDEVEN forces those (tests/cli/shape.sh). */
#if defined(__has_builtin) && !defined(POLMC_NO_ROUNDEVEN) && (defined(__SSE4_1__) || defined(__aarch64__))
#if __has_builtin(__builtin_elementwise_roundeven)
#define POLMC_HAS_ROUNDEVEN 1
#endif
#endif
#ifdef POLMC_HAS_ROUNDEVEN
#define RNE_BODY(RT, v) return __builtin_elementwise_roundeven(v);
#else
#define RNE_BODY(RT, v)                                                                    \
    RT m = copysign((RT)(R_INT_EDGE), v);                                                  \
    return select((v + m) - m, v, fabs(v) >= (real)R_INT_EDGE);
#endif
#define POLMC_PIECE_ADDS(RNE, STEP, PADD, FOLD, PACC, PSQ, SQ, N, RT, MT, IT, LT, ULT)           \
    static inline RT RNE(RT v)                                                             \
    {                                                                                      \
        RNE_BODY(RT, v)                                                                    \
    }                                                                                      \
    static inline void STEP(IT *p, RT *t)                                                  \
    {                                                                                      \
        RT u = RNE(*t * (real)0x1p-24);                                                    \
        *p += CAT(convert_int, N)(*t - u * (real)0x1p24);                                  \
        *t = u;                                                                            \
    }                                                                                      \
    static inline __attribute__((always_inline)) void PADD(IT *p, RT X)                    \
    {                                                                                      \
        RT t = RNE(X);                                                                     \
        const RT a = fabs(t);                                                              \
        STEP(&p[0], &t);                                                                   \
        STEP(&p[1], &t);                                                                   \
        if (any(a >= (real)0x1p72)) {                                                      \
            STEP(&p[2], &t);                                                               \
            if (any(a >= (real)0x1p96)) {                                                  \
                STEP(&p[3], &t);                                                           \
                p[4] += CAT(convert_int, N)(t);                                            \
            } else {                                                                       \
                p[3] += CAT(convert_int, N)(t);                                            \
            }                                                                              \
        } else {                                                                           \
            p[2] += CAT(convert_int, N)(t);                                                \
        }                                                                                  \
    }                                                                                      \
    static inline void FOLD(ULT *lo, LT *hi, IT *p)                                        \
    {                                                                                      \
        for (int k = 0; k < NPIECE; k++) {                                                 \
            const int sh = 24 * k;                                                         \
            LT a = CAT(convert_long, N)(p[k]);                                             \
            ULT l;                                                                         \
            LT h;                                                                          \
            if (sh == 0) {                                                                 \
                l = CAT(as_ulong, N)(a);                                                   \
                h = a >> 63;                                                               \
            } else if (sh < 64) {                                                          \
                l = CAT(as_ulong, N)(a) << (ulong)sh;                                      \
                h = a >> (long)(64 - sh);                                                  \
            } else {                                                                       \
                l = (ULT)(0);                                                              \
                h = CAT(as_long, N)(CAT(as_ulong, N)(a) << (ulong)(sh - 64));              \
            }                                                                              \
            ULT nl = *lo + l;                                                              \
            LT carry = CAT(as_long, N)(nl < *lo); /* -1 where the low word wrapped */      \
            *hi = *hi + h - carry;                                                         \
            *lo = nl;                                                                      \
            p[k] = (IT)(0);                                                                \
        }                                                                                  \
    }                                                                                      \
    static inline void PACC(IT *p, RT X, uint *bad)                                        \
    {                                                                                      \
        MT range_ok = fabs(X) < (real)POLMC_XLIM_VALUE; /* false for NaN */                \
        if (!all(range_ok)) {                                                              \
            *bad += 1;                                                                     \
            X = select((RT)(0), X, range_ok);                                              \
        }                                                                                  \
        PADD(p, X);                                                                        \
    }                                                                                      \
    static inline void PSQ(IT *pf, ULT *clo, LT *chi, RT x2, RT sf, RT sc, uint *bad)      \
    {                                                                                      \
        PADD(pf, CAT(SQ, _fine)(clo, chi, x2, sf, sc, bad) * (real)0x1p64);                \
    }

POLMC_PIECE_ADDS(rne, piece_step, piece_add, piece_fold, pacc_v, pacc_sq, acc_sq, VW, realv, maskv, intv,
                 longv, ulongv)
#endif

/* The scalar form of ACC for the face and global channels (zeros skipped). */
static inline void acc_s(ulong *lo, long *hi, real X, uint *bad)
{
    if (X == 0) return;
    if (!(fabs(X) < (real)POLMC_XLIM_VALUE)) {
        *bad += 1;
        return;
    }
    long q, qh;
    if (fabs(X) < (real)0x1p63) {
        q = convert_long_rte(X);
        qh = q >> 63;
    } else {
        real h = floor(X * (real)0x1p-64);
        real l = X - h * (real)0x1p64;
        q = (long)convert_ulong(l);
        qh = convert_long(h);
    }
    ulong nl = *lo + (ulong)q;
    *hi += qh + (nl < *lo ? 1 : 0);
    *lo = nl;
}

static inline void atomic_add128(__global ulong *p, ulong lo, long hi)
{
    if (lo == 0 && hi == 0) return;
    ulong old = atom_add((volatile __global ulong *)p, lo);
    ulong h = (ulong)hi + ((old + lo) < old ? 1 : 0);
    if (h) atom_add((volatile __global ulong *)(p + 1), h);
}

static inline void add_u128(ulong *lo, long *hi, ulong v)
{
    ulong nl = *lo + v;
    *hi += nl < *lo ? 1 : 0;
    *lo = nl;
}
