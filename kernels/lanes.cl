/* ---- histories as vector lanes: the walk of a scene without specular faces ----
 *
 * PoCL runs a work-item's scalar code on one SIMD lane (it does not vectorise
 * across work-items: the history loop stops its loop vectoriser), so the
 * bare random walk of a Lambertian room — no Fresnel, no polarization, no
 * image chains — runs as fast as serial C.  Here a work-item walks HW
 * histories at once, one per lane of a vector, with a mask for the lanes
 * whose history has ended; every lane performs the scalar walk's operations
 * in the scalar walk's order (history(), score_event(), fg_add()), so its
 * scores, and the tallies, are bitwise those of the other paths (tested:
 * test_opencl_paths, test_opencl_generic).  The draws and the physics are
 * the scalar walk's own helpers instantiated for the lane types (Philox and
 * u01, emission(), cosine_direction(), the geometry factor); the flight,
 * the collision's tallies and the roulette are written here with masks in
 * place of the scalar walk's branches.  Only for the specialised kernel
 * of a scene with no specular face, no black disk and no near-wall remedy,
 * and one detector chunk (program.c chooses; on a GPU each lane is a
 * work-item anyway, so HW = 1 there and this path is not built). */
#if !POLMC_GENERIC && !S_HAS_SPEC && !S_ABSORBING && !S_NEAR && defined(HW) && HW > 1
#if POLMC_DOUBLE
typedef CAT(double, HW) realh;
typedef CAT(long, HW) maskh;
#define CONVERT_REALH CAT(convert_double, HW)
#else
typedef CAT(float, HW) realh;
typedef CAT(int, HW) maskh;
#define CONVERT_REALH CAT(convert_float, HW)
#endif
typedef CAT(uint, HW) uinth;
typedef CAT(int, HW) inth;
typedef CAT(long, HW) longh;
typedef CAT(ulong, HW) ulongh;
#define RH(x) ((realh)(x))
#define CONVERT_UINTH CAT(convert_uint, HW)
#define CONVERT_INTH CAT(convert_int, HW)
#define CONVERT_LONGH CAT(convert_long, HW)
#define CONVERT_ULONGH CAT(convert_ulong, HW)
#define AS_LONGH CAT(as_long, HW)
#define VSTOREH CAT(vstore, HW)
/* a comparison of realh as a mask of the integer lanes the walk keeps */
#if POLMC_DOUBLE
#define MASK_I(m) CONVERT_INTH(m)
#else
#define MASK_I(m) (m)
#endif

/* The kernel's Philox (rng_layout.h) in every lane: polmc_rng_block's
 * layout, counter (h_lo, h_hi, block, 0) per lane, key (seed_lo, seed_hi). */
#define MULHILO_H(a, b, hip) (*(hip) = mul_hi(a, b), (a) * (b))
POLMC_PHILOX4X32_10(polmc_philox4x32_h, uinth, MULHILO_H)
POLMC_RNG_WORDS(philox_h, uinth, polmc_philox4x32_h)

/* u01 of every lane, as the scalar u01 (sampling.cl) */
POLMC_U01_REAL(u01_h, uinth, realh, CONVERT_REALH)

/* a per-face constant of the lanes' faces (fl: face index per lane) */
#define FACE_H(MAC, fl)                                                                    \
    select(select(select(select(select(RH(MAC(5)), RH(MAC(4)), MASK_H(fl == 4)), RH(MAC(3)), \
                                MASK_H(fl == 3)), RH(MAC(2)), MASK_H(fl == 2)), RH(MAC(1)),  \
                  MASK_H(fl == 1)), RH(MAC(0)), MASK_H(fl == 0))
#if POLMC_DOUBLE
#define MASK_H(m) CONVERT_LONGH(m)
#else
#define MASK_H(m) (m)
#endif

/* cosine_direction() and emission() in every lane (axis k, sign per lane) */
#define SEL_H(a, b, c) select(a, b, MASK_H(c))
POLMC_COSINE_DIRECTION(cosine_direction_h, realh, inth, SEL_H)
POLMC_EMISSION(emission_h, realh, uinth, inth, u01_h, cosine_direction_h)

/* geometry_v() for lane points p (axis a, sign sgn per lane) and one
 * detector: Np·u = sgn·u_a, as face_heights() has it */
POLMC_GEOMETRY(geometry_uh, realh, real)
static inline realh geometry_h(const realh *p, inth a, realh sgn, real dx, real dy, real dz, real nx,
                               real ny, real nz)
{
    realh ux = dx - p[0], uy = dy - p[1], uz = dz - p[2];
    realh ua = select(select(uz, uy, MASK_H(a == 1)), ux, MASK_H(a == 0));
    return geometry_uh(ux, uy, uz, nx, ny, nz, sgn * ua);
}

POLMC_FIXED_POINT_ADDS(acc_h, acc_pos_h, acc_sq_h, HW, realh, maskh, longh, ulongh)
#if POLMC_PIECES
POLMC_PIECE_ADDS(rne_h, piece_step_h, piece_add_h, piece_fold_h, pacc_h, pacc_sq_h, acc_sq_h, HW, realh, maskh,
                 inth, longh, ulongh)
/* the face and global channels' pieces, an argument of lanes_fg_add */
#define FGP_DECL , inth (*fp)[NPIECE]
#define FGP_PASS , fp
#else
#define FGP_DECL
#define FGP_PASS
#endif

/* Adds the lanes' 128-bit values and the result atomically to slot p. */
static inline void flush_h(__global ulong *p, ulongh lo, longh hi)
{
    ulong l[HW];
    long h[HW];
    VSTOREH(lo, 0, l);
    VSTOREH(hi, 0, h);
    ulong slo = 0;
    long shi = 0;
    for (int i = 0; i < HW; i++) {
        ulong nl = slo + l[i];
        shi += h[i] + (nl < slo ? 1 : 0);
        slo = nl;
    }
    atomic_add128(p, slo, shi);
}

#define LANE_CH 3   /* the channels a walk without specular faces tallies */

/* Writes the scoring event of the lanes in want as records (the scalar
 * walk's SCORING_EVENT in MODE_TRACE): position p, factors fp (= fs: the
 * scalar weight is I without specular faces), face, event; nr counts. */
static inline void put_records_h(__global real *REC, __global uint *TAG, uint cap, ulong nh, ulong h0,
                                 inth want, inth *nr, const realh *p, realh fp, inth face, inth ev)
{
    int wv[HW], nv[HW], fv[HW], ev_[HW];
    real px[HW], py[HW], pz[HW], f[HW];
    CAT(vstore, HW)(want, 0, wv);
    CAT(vstore, HW)(*nr, 0, nv);
    CAT(vstore, HW)(face, 0, fv);
    CAT(vstore, HW)(ev, 0, ev_);
    CAT(vstore, HW)(p[0], 0, px);
    CAT(vstore, HW)(p[1], 0, py);
    CAT(vstore, HW)(p[2], 0, pz);
    CAT(vstore, HW)(fp, 0, f);
    for (int i = 0; i < HW; i++) {
        if (!wv[i]) continue;
        uint r = (uint)nv[i];
        if (r < cap) {
            const ulong hl = h0 + (ulong)i;
            REC[REC_AT(r, POLMC_REC_P + 0)] = px[i], REC[REC_AT(r, POLMC_REC_P + 1)] = py[i], REC[REC_AT(r, POLMC_REC_P + 2)] = pz[i];
            REC[REC_AT(r, POLMC_REC_FP)] = f[i], REC[REC_AT(r, POLMC_REC_FS)] = f[i], REC[REC_AT(r, POLMC_REC_FACE)] = (real)fv[i];
            TAG[TAG_AT(r)] = (uint)ev_[i];
        }
    }
    *nr += want & 1;
}

/* One group of HW launch histories h0 + i (global index first + h0 + i),
 * those with h0 + i < end: the walk of history() for every lane.  With
 * trace = 0 the detector scores go to dir, dif (lanes path: chunk 0's
 * detectors); with trace = 1 the scoring events are written as records and
 * NREC/OVF set (polmc_trace's work).  fg gets the face and global channels,
 * events and capd the events and the capped mask per lane. */
static inline void lanes_walk(ulong seed, ulong first, ulong h0, ulong end, const int trace,
                              DET_SPACE const real *DET, realh *dir, realh *dif, realh *fg,
                              inth *events_out, inth *capd_out, __global real *REC, __global uint *TAG,
                              __global uint *NREC, __global uint *OVF, __global uint *cnt, uint cap,
                              ulong nh)
{
    /* lanes beyond end are dead from the start and tally nothing */
    ulongh hidx;
    inth live;
    {
        ulong ix[HW];
        int lv[HW];
        for (int i = 0; i < HW; i++) {
            ix[i] = first + h0 + (ulong)i;
            lv[i] = h0 + (ulong)i < end ? -1 : 0;
        }
        hidx = CAT(vload, HW)(0, ix);
        live = CAT(vload, HW)(0, lv);
    }
    const inth valid_i = live;
    const maskh valid = MASK_H(live);
    uinth c0 = CONVERT_UINTH(hidx & 0xffffffffu), c1 = CONVERT_UINTH(hidx >> 32);
    for (int c = 0; c < POLMC_FG_NCHAN; c++) fg[c] = RH(0);
    inth capd = (inth)(0), nr = (inth)(0);
    const real w_min = W_MIN;

    /* emission (block 0) and the direct score */
    realh x[3], l[3], I;
    {
        uinth r[4];
        philox_h(c0, c1, (uinth)(0), seed, r);
        emission_h(r, x, l);
        I = RH(1);
        if (trace) {
            put_records_h(REC, TAG, cap, nh, h0, valid_i, &nr, x, RH((real)1 / R_PI), (inth)(POLMC_CEILING), (inth)(0));
        } else {
            for (int d = 0; d < S_NDET; d++) {
                realh g = geometry_h(x, (inth)(2), RH(-1), DET[(POLMC_DET_POS + 0) * VW + d], DET[(POLMC_DET_POS + 1) * VW + d],
                                     DET[(POLMC_DET_POS + 2) * VW + d], DET[(POLMC_DET_NORMAL + 0) * VW + d], DET[(POLMC_DET_NORMAL + 1) * VW + d], DET[(POLMC_DET_NORMAL + 2) * VW + d]);
                dir[d] = select(RH(0), ((real)1 / R_PI) * g, valid);
                dif[d] = RH(0);
            }
        }
    }
    inth events = (inth)(0);
    while (any(live)) {
        inth cap_now = live & (events >= (int)S_MAX_EVENTS);
        capd |= cap_now;
        live &= ~cap_now;
        if (!any(live)) break;
        /* fly() */
        realh tmin = RH(R_HUGE);
        inth face = (inth)(-1);
        for (int k = 0; k < 3; k++) {
            maskh nz = l[k] != 0;
            maskh side = l[k] > 0;
            realh t = (select(RH(0), RH(LSIZE(k)), side) - x[k]) / l[k];
            maskh upd = nz & (t < tmin);
            tmin = select(tmin, t, upd);
            face = select(face, 2 * k + (MASK_I(side) & 1), MASK_I(upd));
        }
        tmin = select(tmin, RH(0), tmin < 0);
        for (int k = 0; k < 3; k++) {
            realh xn = x[k] + tmin * l[k];
            xn = select(xn, RH(0), xn < 0);
            xn = select(xn, RH(LSIZE(k)), xn > LSIZE(k));
            maskh on = MASK_H((face >> 1) == k);
            realh hit = select(RH(0), RH(LSIZE(k)), MASK_H((face & 1) == 1));
            x[k] = select(x[k], select(xn, hit, on), MASK_H(live));
        }
        events += live & 1;
        uinth r[4];
        philox_h(c0, c1, CONVERT_UINTH(events), seed, r);
        inth k = face >> 1, sd = face & 1;
        realh A = FACE_H(AREA, face);
        realh Il = select(RH(0), I, MASK_H(live));
        /* score_collision(): face and global channels (a = 0: the
         * specular terms a·x are 0·0) */
        realh a = FACE_H(MAT_A, face), dr = FACE_H(MAT_DR, face);
        realh inc = Il / A;
        realh absd = Il - (a * RH(0) + dr * Il);
        for (int f = 0; f < 6; f++) {
            maskh on = MASK_H(face == f) & MASK_H(live);
            fg[POLMC_FG_FACE(f, POLMC_F_INC_POL)] += select(RH(0), inc, on);
            fg[POLMC_FG_FACE(f, POLMC_F_ABS_POL)] += select(RH(0), absd, on);
        }
        fg[FG_ABS_POL] += select(RH(0), absd, MASK_H(live));
        realh sgn = select(RH(1), RH(-1), MASK_H(sd == 1));
        realh fp = FACE_H(MAT_KD, face) * Il;
        if (trace) {
            inth want = live & MASK_I(fp != 0);
            if (any(want)) put_records_h(REC, TAG, cap, nh, h0, want, &nr, x, fp, face, events);
        } else if (any(fp != 0)) {
            for (int d = 0; d < S_NDET; d++) {
                realh g = geometry_h(x, k, sgn, DET[(POLMC_DET_POS + 0) * VW + d], DET[(POLMC_DET_POS + 1) * VW + d], DET[(POLMC_DET_POS + 2) * VW + d],
                                     DET[(POLMC_DET_NORMAL + 0) * VW + d], DET[(POLMC_DET_NORMAL + 1) * VW + d], DET[(POLMC_DET_NORMAL + 2) * VW + d]);
                dif[d] += fp * g;
            }
        }
        /* reflect_diffuse() and the roulette */
        realh ln[3];
        cosine_direction_h(k, sgn, u01_h(r[POLMC_HIT_COS]), u01_h(r[POLMC_HIT_AZIMUTH]), ln);
        for (int q = 0; q < 3; q++) l[q] = select(l[q], ln[q], MASK_H(live));
        I = select(I, I * FACE_H(MAT_RHO_D, face), MASK_H(live));
        maskh low = !(I >= w_min);
        realh pr = I / w_min;
        maskh dies = MASK_H(live) & low & !(u01_h(r[POLMC_HIT_ROULETTE]) < pr);
        live &= ~MASK_I(dies);
        I = select(I, I / pr, MASK_H(live) & low);
    }
    if (trace) {
        int nv[HW], vv[HW];
        CAT(vstore, HW)(nr, 0, nv);
        CAT(vstore, HW)(valid_i, 0, vv);
        for (int i = 0; i < HW; i++) {
            if (!vv[i]) continue;
            ulong hl = h0 + (ulong)i;
            NREC[hl] = (uint)nv[i];
            if ((uint)nv[i] > cap) OVF[atomic_inc(&cnt[2])] = (uint)hl;
        }
    }
    *events_out = events;
    *capd_out = capd;
}

/* The face and global channels of a group into the private sums (fg_add
 * for every lane), and the capped count. */
static inline void lanes_fg_add(ulongh *flo, longh *fhi FGP_DECL, const realh *fg, inth events, inth capd,
                                __global const real *SC, int fgbase, uint *bad, uint *capped)
{
    for (int c = 0; c < FG_EVENTS; c++) {
        if (!FACT(c)) continue;
#if POLMC_PIECES
        pacc_h(fp[c], fg[c] * SC[fgbase + c], bad);
        pacc_h(fp[POLMC_FG_NCHAN + c], (fg[c] * fg[c]) * SC[fgbase + POLMC_FG_NCHAN + c], bad);
#else
        acc_h(&flo[c], &fhi[c], fg[c] * SC[fgbase + c], bad);
        acc_h(&flo[POLMC_FG_NCHAN + c], &fhi[POLMC_FG_NCHAN + c], (fg[c] * fg[c]) * SC[fgbase + POLMC_FG_NCHAN + c], bad);
#endif
    }
    ulongh ev = CONVERT_ULONGH(CONVERT_LONGH(events));
    ulongh nl = flo[FG_EVENTS] + ev;
    fhi[FG_EVENTS] -= AS_LONGH(nl < flo[FG_EVENTS]);
    flo[FG_EVENTS] = nl;
    nl = flo[POLMC_FG_NCHAN + FG_EVENTS] + ev * ev;
    fhi[POLMC_FG_NCHAN + FG_EVENTS] -= AS_LONGH(nl < flo[POLMC_FG_NCHAN + FG_EVENTS]);
    flo[POLMC_FG_NCHAN + FG_EVENTS] = nl;
    int cv[HW];
    CAT(vstore, HW)(capd, 0, cv);
    for (int j = 0; j < HW; j++) *capped += cv[j] ? 1u : 0u;
}

#if POLMC_PIECES
static inline void fgp_init(inth (*fp)[NPIECE])
{
    for (int c = 0; c < 2 * POLMC_FG_NCHAN; c++)
        for (int k = 0; k < NPIECE; k++) fp[c][k] = (inth)(0);
}

static inline void fgp_fold(ulongh *flo, longh *fhi, inth (*fp)[NPIECE])
{
    for (int c = 0; c < FG_EVENTS; c++) {
        if (!FACT(c)) continue;
        piece_fold_h(&flo[c], &fhi[c], fp[c]);
        piece_fold_h(&flo[POLMC_FG_NCHAN + c], &fhi[POLMC_FG_NCHAN + c], fp[POLMC_FG_NCHAN + c]);
    }
}
#endif

#if S_NCHUNK == 1
/* The fused walk: launch histories [g·hpw·HW, min((g+1)·hpw·HW, n)) in
 * groups of HW lanes, the detector slots of chunk 0 and the face and global
 * slots (the tallies of polmc_histories with from_list 0). */
__kernel void polmc_lanes(__global ulong *acc, __global uint *cnt, __global uint *TC, DET_SPACE const real *DET,
                          __global const real *SC, ulong seed, ulong first, ulong n, uint hpw)
{
    const ulong begin = (ulong)get_global_id(0) * hpw * HW;
    if (begin >= n) return;
    const ulong end = min(begin + (ulong)hpw * HW, n);
    const int chn[LANE_CH] = { POLMC_D_DIRECT, POLMC_D_DIF_POL, POLMC_D_TOT_POL };
    const int fgbase = NCHUNK * POLMC_DSLOTS * VW;
    /* per detector and channel: the sum, the square's fine and coarse ranges */
    ulongh dlo[S_NDET][LANE_CH][3];
    longh dhi[S_NDET][LANE_CH][3];
    for (int d = 0; d < S_NDET; d++)
        for (int c = 0; c < LANE_CH; c++)
            for (int r = 0; r < 3; r++) dlo[d][c][r] = (ulongh)(0), dhi[d][c][r] = (longh)(0);
    ulongh flo[2 * POLMC_FG_NCHAN];
    longh fhi[2 * POLMC_FG_NCHAN];
    for (int c = 0; c < 2 * POLMC_FG_NCHAN; c++) flo[c] = (ulongh)(0), fhi[c] = (longh)(0);
#if POLMC_PIECES
    /* the pieces of the sums and the fine squares, folded every PIECE_FOLD steps */
    inth dp[S_NDET][LANE_CH][2][NPIECE], fp[2 * POLMC_FG_NCHAN][NPIECE];
    for (int d = 0; d < S_NDET; d++)
        for (int c = 0; c < LANE_CH; c++)
            for (int r = 0; r < 2; r++)
                for (int k = 0; k < NPIECE; k++) dp[d][c][r][k] = (inth)(0);
    fgp_init(fp);
    int unfolded = 0;
#endif
    uint bad = 0, capped = 0;
    for (ulong h0 = begin; h0 < end; h0 += HW) {
        realh dir[S_NDET], dif[S_NDET], fg[POLMC_FG_NCHAN];
        inth events, capd;
        lanes_walk(seed, first, h0, end, 0, DET, dir, dif, fg, &events, &capd, (__global real *)0,
                   (__global uint *)0, (__global uint *)0, (__global uint *)0, cnt, 0, 0);
        /* the totals and the exact sums (totals(), dacc_add()) */
        for (int d = 0; d < S_NDET; d++) {
            realh tot = (dir[d] + RH(0)) + dif[d];
            realh v[LANE_CH] = { dir[d], dif[d], tot };
            /* the tail (tail_count() for history lanes; lanes past the end score 0) */
            const real tau = DET[POLMC_DET_TAU * VW + d];
            if (any(tot >= tau)) {
                real ts[HW];
                VSTOREH(tot, 0, ts);
                for (int i = 0; i < HW; i++)
                    if (ts[i] >= tau) tail_inc(TC, d, 0, ts[i], tau);
            }
            for (int c = 0; c < LANE_CH; c++) {
                const int s = d;   /* chunk 0, lane d */
                const int q = POLMC_SLOT_SQ(chn[c]), qc = POLMC_SQ_COARSE + q;
#if POLMC_PIECES
                pacc_h(dp[d][c][0], v[c] * SC[s + chn[c] * VW], &bad);
                pacc_sq_h(dp[d][c][1], &dlo[d][c][2], &dhi[d][c][2], v[c] * v[c], RH(SC[s + q * VW]),
                          RH(SC[s + qc * VW]), &bad);
#else
                acc_h(&dlo[d][c][0], &dhi[d][c][0], v[c] * SC[s + chn[c] * VW], &bad);
                acc_sq_h(&dlo[d][c][1], &dhi[d][c][1], &dlo[d][c][2], &dhi[d][c][2], v[c] * v[c],
                         RH(SC[s + q * VW]), RH(SC[s + qc * VW]), &bad);
#endif
            }
        }
        lanes_fg_add(flo, fhi FGP_PASS, fg, events, capd, SC, fgbase, &bad, &capped);
#if POLMC_PIECES
        if (++unfolded == PIECE_FOLD || h0 + HW >= end) {
            for (int d = 0; d < S_NDET; d++)
                for (int c = 0; c < LANE_CH; c++)
                    for (int r = 0; r < 2; r++) piece_fold_h(&dlo[d][c][r], &dhi[d][c][r], dp[d][c][r]);
            fgp_fold(flo, fhi, fp);
            unfolded = 0;
        }
#endif
    }
    for (int d = 0; d < S_NDET; d++)
        for (int c = 0; c < LANE_CH; c++) {
            const int q = POLMC_SLOT_SQ(chn[c]), qc = POLMC_SQ_COARSE + q;
            flush_h(acc + 2 * (chn[c] * VW + d), dlo[d][c][0], dhi[d][c][0]);
            flush_h(acc + 2 * (q * VW + d), dlo[d][c][1], dhi[d][c][1]);
            flush_h(acc + 2 * (qc * VW + d), dlo[d][c][2], dhi[d][c][2]);
        }
    for (int c = 0; c < 2 * POLMC_FG_NCHAN; c++) flush_h(acc + 2 * (fgbase + c), flo[c], fhi[c]);
    if (bad) atomic_add(&cnt[0], bad);
    if (capped) atomic_add(&cnt[1], capped);
}
#endif

/* polmc_trace's work with histories as lanes (more than one detector
 * chunk): the records, NREC and OVF, the face and global slots. */
__kernel void polmc_lanes_trace(__global ulong *acc, __global uint *cnt, __global const real *SC,
                                __global real *REC, __global uint *TAG, __global uint *NREC,
                                __global uint *OVF, ulong seed, ulong first, ulong n, uint hpw, uint cap,
                                ulong nh)
{
    const ulong begin = (ulong)get_global_id(0) * hpw * HW;
    if (begin >= n) return;
    const ulong end = min(begin + (ulong)hpw * HW, n);
    const int fgbase = NCHUNK * POLMC_DSLOTS * VW;
    ulongh flo[2 * POLMC_FG_NCHAN];
    longh fhi[2 * POLMC_FG_NCHAN];
    for (int c = 0; c < 2 * POLMC_FG_NCHAN; c++) flo[c] = (ulongh)(0), fhi[c] = (longh)(0);
#if POLMC_PIECES
    inth fp[2 * POLMC_FG_NCHAN][NPIECE];
    fgp_init(fp);
    int unfolded = 0;
#endif
    uint bad = 0, capped = 0;
    for (ulong h0 = begin; h0 < end; h0 += HW) {
        realh fg[POLMC_FG_NCHAN];
        inth events, capd;
        lanes_walk(seed, first, h0, end, 1, (DET_SPACE const real *)0, (realh *)0, (realh *)0, fg, &events,
                   &capd, REC, TAG, NREC, OVF, cnt, cap, nh);
        lanes_fg_add(flo, fhi FGP_PASS, fg, events, capd, SC, fgbase, &bad, &capped);
#if POLMC_PIECES
        if (++unfolded == PIECE_FOLD || h0 + HW >= end) {
            fgp_fold(flo, fhi, fp);
            unfolded = 0;
        }
#endif
    }
    for (int c = 0; c < 2 * POLMC_FG_NCHAN; c++) flush_h(acc + 2 * (fgbase + c), flo[c], fhi[c]);
    if (bad) atomic_add(&cnt[0], bad);
    if (capped) atomic_add(&cnt[1], capped);
}
#endif
