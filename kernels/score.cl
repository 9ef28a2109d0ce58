/* The kernels of the per-history paths: polmc_trace, polmc_score and
 * polmc_histories. */

/* Pass 1: histories [first + g·hpw, first + min((g+1)·hpw, count)), one
 * work-item each g; the face and global channels (exact, into acc after the
 * detector slots), the records of the scoring events, NREC[h] their number
 * (> cap: not all fit; the history is listed in OVF for polmc_histories).
 *   acc: 128-bit slots (lo, hi): detector chunk c, slot s < POLMC_DSLOTS, lane l at
 *        (c·POLMC_DSLOTS + s)·VW + l; then the POLMC_FG_NCHAN face/global sums and their
 *        POLMC_FG_NCHAN squares (EVENTS as plain integers);
 *   cnt: [0] scores out of range (dropped: the host fails the run),
 *        [1] histories stopped by max_events, [2] entries of OVF;
 *   SC:  the scale 2^E of every slot except EVENTS, same layout (for the
 *        detector squares, fine and coarse, 2^(E − 64): acc_sq). */
__kernel void polmc_trace(__global ulong *acc, __global uint *cnt, __constant real *P,
                          __constant int *IP, __global const real *SC, __global real *REC,
                          __global uint *TAG, __global uint *NREC, __global uint *OVF, ulong seed,
                          ulong first, ulong count, uint hpw, long maxev, uint cap, ulong nh,
                          uint nchunk, __local ulong *L)
{
    /* no early return: with POLMC_WG_REDUCE every work-item reaches the
     * group's barriers (an idle one adds zeros) */
    const ulong begin = min((ulong)get_global_id(0) * hpw, count);
    const ulong end = min(begin + hpw, count);
    (void)P, (void)IP;   /* the generic kernel's scene; unused in the specialised one */
    const int fgbase = (int)nchunk * POLMC_DSLOTS * VW;
    ulong flo[2 * POLMC_FG_NCHAN];
    long fhi[2 * POLMC_FG_NCHAN];
    for (int c = 0; c < 2 * POLMC_FG_NCHAN; c++) flo[c] = 0, fhi[c] = 0;
    uint bad = 0, capped = 0;
    for (ulong h = begin; h < end; h++) {
        dscores xd;
        fscores x;
        uint nrec;
        history(seed, first + h, MODE_TRACE, (const detv *)0, maxev, &xd, &x, REC, TAG, cap, nh, h, &nrec,
                (__constant uint *)0 SC_PASS);
        NREC[h] = nrec;
        if (nrec > cap) OVF[atomic_inc(&cnt[2])] = (uint)h;
        capped += (uint)x.capped;
        fg_add(flo, fhi, &x, SC, fgbase, &bad);
    }
    fg_flush(acc, fgbase, flo, fhi, L);
    if (bad) atomic_add(&cnt[0], bad);
    if (capped) atomic_add(&cnt[1], capped);
}

/* The scores of launch history hl from its n records, with its totals. */
static inline void score_records(dscores *x, ulong hl, uint n, __global const real *REC,
                                 __global const uint *TAG, uint cap, ulong nh, ulong seed, ulong first,
                                 const detv *d TT_DECL SC_DECL)
{
    (void)nh, (void)cap;   /* REC_AT and TAG_AT use one of them */
    for (int c = 0; c < POLMC_D_NCHAN; c++) x->det[c] = RV(0);
#if PER_SOURCE
    /* the history's source, from its emission record (face −1 − s): the
     * lanes of other sources' copies score their own direct light only, and
     * a chunk of them scores the emission alone */
    const maskv mine = (d->src < 0) | (d->src == (real)(-1 - (int)REC[REC_AT(0, POLMC_REC_FACE)]));
    if (!any(mine)) n = 1;
#endif
    for (uint r = 0; r < n; r++) {
        real p[3] = { REC[REC_AT(r, POLMC_REC_P + 0)], REC[REC_AT(r, POLMC_REC_P + 1)], REC[REC_AT(r, POLMC_REC_P + 2)] };
        int face = (int)REC[REC_AT(r, POLMC_REC_FACE)];
        event_id id = { seed, first + hl, TAG[TAG_AT(r)] };
        score_event(p, face, id, REC[REC_AT(r, POLMC_REC_FP)], REC[REC_AT(r, POLMC_REC_FS)], d, x IN_NONE TT_PASS SC_PASS);
    }
#if PER_SOURCE
    for (int c = 0; c < POLMC_D_NCHAN; c++)
        if (c != POLMC_D_DIRECT) x->det[c] = select(RV(0), x->det[c], mine);
#if POLSRC
    direct_pol_copies(-1 - (int)REC[REC_AT(0, POLMC_REC_FACE)], seed, first + hl, d, x);
#endif
#endif
    totals(x);
}

/* Pass 2: work-item (g, chunk) scores the records of the launch histories
 * [range_start(g), range_start(g + 1)) for the VW detectors of chunk
 * get_global_id(1); histories whose records did not fit (NREC > cap), and
 * with groups the whole groups that hold one, are left to polmc_histories. */
__kernel void polmc_score(__global ulong *acc, __global uint *cnt, __global uint *TC, __constant real *P,
                          __constant int *IP, DET_SPACE const real *DET, __global const real *SC,
                          __global const real *REC, __global const uint *TAG,
                          __global const uint *NREC, __constant uint *TT, ulong seed, ulong first,
                          ulong count, uint hps, uint cap, ulong nh, __local ulong *L)
{
    const int chunk = (int)get_global_id(1);
    const ulong gid = get_global_id(0);   /* no early return: see polmc_trace */
    const ulong begin = range_start(gid, hps, first, count), end = range_start(gid + 1, hps, first, count);
    (void)P, (void)IP;   /* the generic kernel's scene; unused in the specialised one */
    detv d = load_lanes(DET, chunk SC_PASS);
    const realv tau = DETP(POLMC_DET_TAU, chunk);
    realv sc[POLMC_DSLOTS];
    dacc A;
    dacc_init(&A, sc, SC, chunk);
    uint bad = 0;
    for (ulong hl = begin; hl < end; hl++) {
        int whole = 0;
        if (POLMC_GROUPED) {
            /* a whole group: at its first member (the ranges are cut at group
             * boundaries); with a member whose records did not fit, the whole
             * group is left to polmc_histories */
            whole = grp_whole(first, count, hl);
            if (whole) {
                int all_fit = 1;
                for (int k = 0; k < POLMC_GROUP; k++) all_fit &= NREC[hl + k] <= cap;
                if (!all_fit) {
                    hl += POLMC_GROUP - 1;
                    continue;
                }
            }
        }
        const ulong hend = whole ? hl + POLMC_GROUP : hl + 1;
        for (ulong hm = hl; hm < hend; hm++) {
            uint n = NREC[hm];
            if (n > cap) continue;
            dscores x;
            score_records(&x, hm, n, REC, TAG, cap, nh, seed, first, &d TT_PASS SC_PASS);
            add_scores(&A, &x, whole, (int)(hm - hl), sc, &bad);
            tail_count(TC, &x, tau, chunk SC_PASS);
        }
#if POLMC_GROUPED
        if (whole) {
            grp_close(&A, sc, &bad);
            hl = hend - 1;
        }
#endif
    }
    dacc_flush(acc, &A, chunk, L SC_PASS);
    if (bad) atomic_add(&cnt[0], bad);
}

/* The fused path: histories traced and scored on the way for the lanes of
 * chunk get_global_id(1).  With OVF (from_list 1): the launch histories
 * OVF[i] whose records did not fit, i in [g·hpw, min((g+1)·hpw, n)) (with
 * groups, a whole group of the launch's count histories in place of its
 * first such member), detector slots only (polmc_trace tallied their face
 * and global channels).  Without (from_list 0): the launch histories
 * [range_start(g), range_start(g + 1)) of n and, in
 * chunk 0, their face and global channels too (the engine takes this path
 * for scenes of one detector chunk, where records would only add memory
 * traffic). */
__kernel void polmc_histories(__global ulong *acc, __global uint *cnt, __global uint *TC, __constant real *P,
                              __constant int *IP, DET_SPACE const real *DET, __global const real *SC,
                              __global const uint *OVF, __constant uint *TT, ulong seed, ulong first,
                              ulong n, uint hpw, long maxev, uint from_list, __global const uint *NREC,
                              uint cap, ulong count, __local ulong *L)
{
    const int chunk = (int)get_global_id(1);
    const ulong gid = get_global_id(0);   /* no early return: see polmc_trace */
    const ulong begin = from_list ? min(gid * hpw, n) : range_start(gid, hpw, first, n);
    const ulong end = from_list ? min(begin + hpw, n) : range_start(gid + 1, hpw, first, n);
    (void)P, (void)IP;   /* the generic kernel's scene; unused in the specialised one */
    detv d = load_lanes(DET, chunk SC_PASS);
    const realv tau = DETP(POLMC_DET_TAU, chunk);
    realv sc[POLMC_DSLOTS];
    dacc A;
    dacc_init(&A, sc, SC, chunk);
    const int fgbase = NCHUNK * POLMC_DSLOTS * VW;
    const int do_fg = !from_list && chunk == 0;
    ulong flo[2 * POLMC_FG_NCHAN];
    long fhi[2 * POLMC_FG_NCHAN];
    for (int c = 0; c < 2 * POLMC_FG_NCHAN; c++) flo[c] = 0, fhi[c] = 0;
    uint bad = 0, capped = 0;
    for (ulong i = begin; i < end; i++) {
        ulong h = from_list ? (ulong)OVF[i] : i;
        ulong hend = h + 1;
        int whole = 0;
        if (POLMC_GROUPED) {
            /* A whole group (of the launch's count histories): walked whole,
             * from its first member.  From the list of histories whose
             * records did not fit (polmc_score left their whole groups out),
             * by the group's first such member only. */
            whole = grp_whole(first, from_list ? count : n, h);
            if (whole) {
                const ulong g0 = h - (first + h) % POLMC_GROUP;
                if (from_list) {
                    int lead = 1;
                    for (ulong k = g0; k < h; k++) lead &= NREC[k] <= cap;
                    if (!lead) continue;
                }
                h = g0, hend = g0 + POLMC_GROUP;
            }
        }
        for (ulong hm = h; hm < hend; hm++) {
            dscores x;
            fscores xf;
            uint nrec;
            history(seed, first + hm, MODE_FUSED, &d, maxev, &x, &xf, (__global real *)0,
                    (__global uint *)0, 0, 0, 0, &nrec TT_PASS SC_PASS);
            totals(&x);
            add_scores(&A, &x, whole, (int)(hm - h), sc, &bad);
            tail_count(TC, &x, tau, chunk SC_PASS);
            if (do_fg) {
                capped += (uint)xf.capped;
                fg_add(flo, fhi, &xf, SC, fgbase, &bad);
            }
        }
#if POLMC_GROUPED
        if (whole) {
            grp_close(&A, sc, &bad);
            if (!from_list) i = hend - 1;
        }
#endif
    }
    dacc_flush(acc, &A, chunk, L SC_PASS);
    /* chunk 0 of the walk of launch histories tallies the face and global
     * slots (uniform over a work group: a group lies in one chunk) */
    if (!from_list && chunk == 0) fg_flush(acc, fgbase, flo, fhi, L);
    if (bad) atomic_add(&cnt[0], bad);
    if (capped && chunk == 0) atomic_add(&cnt[1], capped);   /* every chunk traces the same histories */
}
