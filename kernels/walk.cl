/* One history (polmc_reference_history): the photon's life from its
 * emission to its end, with its scoring events, which the record path
 * writes down and the fused path scores at once. */

typedef struct {
    real x[3], l[3], e[3];
    real4 S;     /* Stokes vector (I, Q, U, V) relative to e (METHOD §2) */
    real w;      /* the scalar companion weight (METHOD §6) */
} photon;

/* A collision on a rough or polarizing-diffuse face is scored with the
 * incoming photon (EXT): score_event takes it along. */
#if EXT
#define IN_DECL , const photon *in
#define IN_NONE , (const photon *)0   /* the records' path, which EXT scenes never take */

/* A collision on rough or polarizing-diffuse room face f at p, g its local
 * estimate's kernel per lane: the collision's whole pBRDF toward the lanes
 * and along the chains' first legs (score_extended of the reference). */
static inline void score_extended(const real *p, int f, realv g, event_id id, const photon *in,
                                  const detv *d, dscores *x TT_DECL SC_DECL)
{
    ext_event ev;
    ext_event_init(&ev, f, in->l, in->e, in->S, in->w SC_PASS);
    ext_local_v(&ev, p, g, d, x SC_PASS);
    add_images(p, f / 2, f % 2, (f % 2) ? (real)-1 : (real)1, -1, 0, -1, 1, 1, d, x, id, &ev TT_PASS SC_PASS);
}
#else
#define IN_DECL
#define IN_NONE
#endif

typedef struct {
    real fg[POLMC_FG_NCHAN];    /* the face/global block (polmc/channels.h; EVENTS unused) */
    long events;
    int capped;
} fscores;

#if POLMC_GENERIC
#define MAX_EVENTS maxev
#else
#define MAX_EVENTS ((long)S_MAX_EVENTS)
#endif

#if !ROOM
/* One scoring event for all lanes: the emission point (event 0: the direct
 * estimate, emitter factor 1/π) or a collision on `face` (the local
 * estimate through the diffuse part, factors kd·I and kd·w), then the image
 * chains from it.  The one function both the record path and the fused path
 * call, so that they give bitwise the same scores. */
static inline void score_event(const real *p, int face, event_id id, real fp, real fs,
                               const detv *d, dscores *x IN_DECL TT_DECL SC_DECL)
{
    const int emission = id.event == 0;
    int k = face / 2, side = face % 2;
    real sgn = side ? -1 : 1;
    realv g = geometry_v(p, face, d);
    if (emission) {
        x->det[POLMC_D_DIRECT] += fp * g;
    } else {
#if EXT
        if (MAT_EXT(face)) {
            score_extended(p, face, g, id, in, d, x TT_PASS SC_PASS);
            return;
        }
#endif
#if NEAR
        g = near_v(g, p, face, d SC_PASS);
#endif
        x->det[POLMC_D_DIF_POL] += fp * g;
        x->det[POLMC_D_DIF_SCA] += fs * g;
    }
    add_images(p, k, side, sgn, -1, 0, -1, fp, fs, d, x, id EV_NONE TT_PASS SC_PASS);
}

#else
/* π × source j's direct light from x at every lane per unit of its flux
 * (source_direct): G(x→d) for a disk, π·Î(u)·cos_d/r² for a luminaire, 0
 * where an obstacle hides the lane. */
static inline realv direct_v(int j, const real *x, const detv *d)
{
    if (LUM_I(j, SI_TYPE) == KSRC_DISK) {
        realv g = geometry_v(x, POLMC_CEILING, d);
        if (S_NOBST > 0 && any(g != 0)) g = select(RV(0), g, visible_v(x, d));
        return g;
    }
    realv g = RV(0);
#if PHOT
    realv ux = d->px - x[0], uy = d->py - x[1], uz = d->pz - x[2];
    realv r2 = ux * ux + uy * uy + uz * uz;
    realv inv = (real)1 / sqrt(r2);
    ux *= inv, uy *= inv, uz *= inv;
    realv cos_d = -(d->nx * ux + d->ny * uy + d->nz * uz);
    maskv ok = (r2 > 0) & (cos_d > 0);
    if (any(ok)) {
        realv pii = phot_pi_intensity_v(j, ux, uy, uz);
        ok &= pii > 0;
        if (S_NOBST > 0 && any(ok)) ok &= visible_v(x, d);
        g = select(RV(0), pii * cos_d / r2, ok);
    }
#endif
    return g;
}

#if POLSRC
/* The polarization of source j's direct light gw (per lane: its factor
 * times direct_v()) from x, into the Q, U, V of the lanes `to`
 * (direct_polarization): the source's stokes turned from its frame about
 * the direction of flight v into the detector's, the unnormalised
 * (1 + cos_d)·r − (r·v)(v − n) of image_one(). */
static inline void direct_pol_v(int j, const real *x, realv gw, maskv to, const detv *d, dscores *o)
{
    if (!src_polarized(j)) return;
    maskv on = to & (gw != 0);
    if (!any(on)) return;
    realv v0 = d->px - x[0], v1 = d->py - x[1], v2 = d->pz - x[2];
    realv inv = (real)1 / sqrt(select(v0 * v0 + v1 * v1 + v2 * v2, RV(1), ~on));
    v0 *= inv, v1 *= inv, v2 *= inv;
    realv s0, s1, s2;
    src_frame_v(j, v0, v1, v2, &s0, &s1, &s2);
    realv kk = (real)1 - (d->nx * v0 + d->ny * v1 + d->nz * v2);
    realv rv = d->rx * v0 + d->ry * v1 + d->rz * v2;
    realv e0 = kk * d->rx - rv * (v0 - d->nx);
    realv e1 = kk * d->ry - rv * (v1 - d->ny);
    realv e2 = kk * d->rz - rv * (v2 - d->nz);
    realv c2, s2n;
    turn_v(s0, s1, s2, e0, e1, e2, v0, v1, v2, &c2, &s2n);
    const real q = LUM_R(j, SR_STOKES), u = LUM_R(j, SR_STOKES + 1);
    o->det[POLMC_D_Q] += select(RV(0), gw * (c2 * q + s2n * u), on);
    o->det[POLMC_D_U] += select(RV(0), gw * (c2 * u - s2n * q), on);
#if POLSRC_V
    o->det[POLMC_D_V] += select(RV(0), gw * LUM_R(j, SR_STOKES + 2), on);
#endif
}
#endif

#if POLSRC && PER_SOURCE
/* The direct light's polarization at the per_source copies of the polarized
 * sources other than the history's own s, after the mask that cleared their
 * Q, U, V (direct_polarization_copies): score_event's terms for the same
 * draws. */
static inline void direct_pol_copies(int s, ulong seed, ulong index, const detv *d, dscores *x)
{
    philox4x32_ctr_t r0 = polmc_rng_block(seed, index, 0);
    const real up = u01(r0.v[POLMC_SRC_POINT_U]), vp = u01(r0.v[POLMC_SRC_POINT_V]);
    for (int j = 0; j < S_NSRC; j++) {
        if (j == s || !src_polarized(j)) continue;
        const maskv to = d->src == (real)j;
        if (!any(to)) continue;
        real xj[3];
        lum_point(j, up, vp, xj);
        realv gj = RV(S_LUM_FRAC[j] * ((real)1 / R_PI)) * direct_v(j, xj, d);
        direct_pol_v(j, xj, gj, to, d, x);
    }
}
#endif

/* The same in a room of sources[] and obstacles[]: the emission of source
 * s = −1 − face (a disk: as above; a luminaire: the direct term
 * fp·π·Î(u)·cos_d/r², Î its normalised intensity toward the lane), or a
 * collision on a room face (face < 6) or an obstacle face (6 + 6o + lf,
 * whose normal is that of room face nf = 2k + 1 − side), every local
 * estimate zero in the lanes an obstacle hides from p. */
static inline void score_event(const real *p, int face, event_id id, real fp, real fs,
                               const detv *d, dscores *x IN_DECL TT_DECL SC_DECL)
{
    if (face < 0) {
        const int s = -1 - face;
#if S_SOURCES
        /* every source's direct light, source j from its own point for
         * the history's draws (emit_sources); a per_source copy takes its
         * own source's */
        philox4x32_ctr_t r0 = polmc_rng_block(id.seed, id.index, 0);
        const real up = u01(r0.v[POLMC_SRC_POINT_U]), vp = u01(r0.v[POLMC_SRC_POINT_V]);
        for (int j = 0; j < S_NSRC; j++) {
            real xj[3] = { p[0], p[1], p[2] };
            if (j != s) lum_point(j, up, vp, xj);
            realv wj = RV(S_LUM_FRAC[j] * fp);
#if PER_SOURCE
            wj = select(RV(0), wj, (d->src < 0) | (d->src == (real)j));
#endif
            realv gj = wj * direct_v(j, xj, d);
            x->det[POLMC_D_DIRECT] += gj;
#if POLSRC
            /* the copies of another source than the history's: after the
             * per_source mask (direct_pol_copies) */
            maskv to = MV(-1);
#if PER_SOURCE
            to = (d->src < 0) | MV(j == s ? -1 : 0);
#endif
            direct_pol_v(j, xj, gj, to, d, x);
#endif
        }
#else
        x->det[POLMC_D_DIRECT] += fp * direct_v(s, p, d);
#endif
        /* the source's own polarization starts its image chains */
#if POLSRC
        const int ps = src_polarized(s) ? s : -1;
#else
        const int ps = -1;
#endif
        if (LUM_I(s, SI_TYPE) == KSRC_DISK) {
            add_images(p, 2, 1, (real)-1, -1, 0, ps, fp, fs, d, x, id EV_NONE TT_PASS SC_PASS);
            return;
        }
#if PHOT
        const int tf = LUM_I(s, SI_TAIL);
        if (tf >= 0) add_images(p, tf / 2, tf % 2, (tf % 2) ? (real)-1 : (real)1, s, 0, ps, fp, fs, d, x, id EV_NONE TT_PASS SC_PASS);
        else add_images(p, 2, 0, (real)1, s, 1, ps, fp, fs, d, x, id EV_NONE TT_PASS SC_PASS);
#endif
        return;
    }
    realv g;
    int nf;
    if (face < 6) {
        nf = face;
        g = geometry_v(p, face, d);
#if NEAR
        g = near_v(g, p, face, d SC_PASS);
#endif
    } else {
        const int lf = (face - 6) % 6;
        nf = 2 * (lf / 2) + 1 - lf % 2;
        const int a = nf / 2;
        const real sg = (nf % 2) ? (real)-1 : (real)1;
        realv ux = d->px - p[0], uy = d->py - p[1], uz = d->pz - p[2];
        realv ra = a == 0 ? ux : (a == 1 ? uy : uz);
        g = geometry_u(ux, uy, uz, d->nx, d->ny, d->nz, sg * ra);
    }
    if (S_NOBST > 0 && any(g != 0)) g = select(RV(0), g, visible_v(p, d));
#if EXT
    if (face < 6 && MAT_EXT(face)) {
        score_extended(p, face, g, id, in, d, x TT_PASS SC_PASS);
        return;
    }
#endif
    x->det[POLMC_D_DIF_POL] += fp * g;
    x->det[POLMC_D_DIF_SCA] += fs * g;
    add_images(p, nf / 2, nf % 2, (nf % 2) ? (real)-1 : (real)1, -1, 0, -1, fp, fs, d, x, id EV_NONE TT_PASS SC_PASS);
}
#endif

/* Flight to the first face hit; the hit point is put exactly on the plane. */
static inline int fly(photon *ph SC_DECL)
{
    real tmin = R_HUGE;
    int face = -1;
    for (int k = 0; k < 3; k++) {
        if (ph->l[k] == 0) continue;
        int side = ph->l[k] > 0;
        real t = ((side ? LSIZE(k) : (real)0) - ph->x[k]) / ph->l[k];
        if (t < tmin) tmin = t, face = 2 * k + side;
    }
    if (tmin < 0) tmin = 0;
#if ROOM
    if (S_NOBST > 0) {
        /* an obstacle face first: the point on its plane, inside its box */
        int h = fly_obstacles(ph->x, ph->l, &tmin);
        if (h >= 0) {
            const int o = (h - 6) / 6, lf = (h - 6) % 6, k = lf / 2;
            for (int i = 0; i < 3; i++) {
                ph->x[i] += tmin * ph->l[i];
                ph->x[i] = clamp(ph->x[i], S_OLO[3 * o + i], S_OHI[3 * o + i]);
            }
            real plane = (lf % 2) ? S_OHI[3 * o + k] : S_OLO[3 * o + k];
            ph->x[0] = k == 0 ? plane : ph->x[0];
            ph->x[1] = k == 1 ? plane : ph->x[1];
            ph->x[2] = k == 2 ? plane : ph->x[2];
            return h;
        }
    }
#endif
    for (int k = 0; k < 3; k++) {
        ph->x[k] += tmin * ph->l[k];
        if (ph->x[k] < 0) ph->x[k] = 0;
        if (ph->x[k] > LSIZE(k)) ph->x[k] = LSIZE(k);
    }
    /* the hit coordinate exactly on its plane (selection, not a computed
     * index: ph stays in registers) */
    real hit = (face % 2) ? LSIZE(face / 2) : (real)0;
    ph->x[0] = face / 2 == 0 ? hit : ph->x[0];
    ph->x[1] = face / 2 == 1 ? hit : ph->x[1];
    ph->x[2] = face / 2 == 2 ? hit : ph->x[2];
    return face;
}

/* Russian roulette on max(I, w); both weights share the decision (without
 * specular faces w = I).  Returns 0 when the photon dies. */
static inline int roulette(photon *ph, uint word, real w_min)
{
    real wr = HAS_SPEC ? fmax(ph->S.x, ph->w) : ph->S.x;
    if (!(wr >= w_min)) {
        real pr = wr / w_min;
        if (!(u01(word) < pr)) return 0;
        ph->S /= pr;
        ph->w /= pr;
    }
    return 1;
}

/* A history with more scoring events than the record capacity is marked by
 * polmc_trace and scored by polmc_histories, which traces it again and
 * scores on the way: the same events, in the same order, through the same
 * score_event(), so its scores are bitwise those the records would give
 * (tested with a capacity of 1 record).
 *
 * The records of a launch: on a GPU (POLMC_REC_SOA 1) a structure
 * of arrays with the history fastest, so that neighbouring work-items
 * (histories) touch neighbouring words: field q of record r of launch
 * history h at REC[(r·POLMC_REC_FIELDS + q)·nh + h], its event number at
 * TAG[r·nh + h].  On a CPU each history's records are contiguous (one
 * work-item reads and writes them in sequence, and strides of nh words would
 * cost a cache line, and a TLB entry, per word):
 * REC[(h·cap + r)·POLMC_REC_FIELDS + q], TAG[h·cap + r]. */
#if POLMC_REC_SOA
#define REC_AT(r, q) (((size_t)(r) * POLMC_REC_FIELDS + (q)) * nh + hl)
#define TAG_AT(r) ((size_t)(r) * nh + hl)
#else
#define REC_AT(r, q) (((size_t)hl * cap + (r)) * POLMC_REC_FIELDS + (q))
#define TAG_AT(r) ((size_t)hl * cap + (r))
#endif

enum { MODE_TRACE = 0, MODE_FUSED = 1 };

/* History `index` of stream `seed` (polmc_reference_history).  MODE_TRACE
 * tallies the face and global channels in xf and writes the scoring events
 * as records (at most cap; *nrec gets their number, > cap when they did not
 * fit); MODE_FUSED scores them at once for the lanes d into xd. */
static void history(ulong seed, ulong index, int mode, const detv *d, long maxev, dscores *xd,
                    fscores *xf, __global real *REC, __global uint *TAG, uint cap, ulong nh,
                    ulong hl, uint *nrec TT_DECL SC_DECL)
{
    if (mode == MODE_FUSED)
        for (int c = 0; c < POLMC_D_NCHAN; c++) xd->det[c] = RV(0);
    for (int c = 0; c < POLMC_FG_NCHAN; c++) xf->fg[c] = 0;
    xf->capped = 0;
    uint nr = 0;
#if EXT
#define IN_ARG , &ph
#else
#define IN_ARG
#endif
#define SCORING_EVENT(P_, FACE_, FP_, FS_, EV_)                                            \
    do {                                                                                   \
        if (mode == MODE_FUSED) {                                                          \
            event_id id_ = { seed, index, (uint)(EV_) };                                   \
            score_event(P_, FACE_, id_, FP_, FS_, d, xd IN_ARG TT_PASS SC_PASS);           \
        } else {                                                                           \
            if (nr < cap) {                                                                \
                REC[REC_AT(nr, POLMC_REC_P + 0)] = (P_)[0], REC[REC_AT(nr, POLMC_REC_P + 1)] = (P_)[1];                \
                REC[REC_AT(nr, POLMC_REC_P + 2)] = (P_)[2], REC[REC_AT(nr, POLMC_REC_FP)] = FP_;                    \
                REC[REC_AT(nr, POLMC_REC_FS)] = FS_, REC[REC_AT(nr, POLMC_REC_FACE)] = (real)(FACE_);              \
                TAG[TAG_AT(nr)] = (uint)(EV_);                                   \
            }                                                                              \
            nr++;                                                                          \
        }                                                                                  \
    } while (0)

    /* Emission (block 0): the direct score and the images from the emission point. */
    photon ph;
#if ROOM
    int src;   /* the history's source */
    {
        /* the source s, recorded as the event's face −1 − s (the one-source
         * form: its disk, source 0, drawn as without obstacles) */
#if S_SOURCES
        src = emission_room(seed, index, ph.x, ph.l);
#else
        philox4x32_ctr_t r0 = polmc_rng_block(seed, index, 0);
        emission(r0.v, ph.x, ph.l SC_PASS);
        src = 0;
#endif
        const int s = src;
        (void)src;
#if POLSRC
        if (src_polarized(s)) {
            /* the source's own state, about its frame (emit_sources) */
            src_frame(s, ph.l, ph.e);
            ph.S = (real4)(1, LUM_R(s, SR_STOKES), LUM_R(s, SR_STOKES + 1), LUM_R(s, SR_STOKES + 2));
        } else
#endif
        {
            any_perpendicular(ph.l, ph.e);
            ph.S = (real4)(1, 0, 0, 0);
        }
        ph.w = 1;
        SCORING_EVENT(ph.x, -1 - s, (real)1 / R_PI, (real)1 / R_PI, 0);
    }
#else
    {
        philox4x32_ctr_t r = polmc_rng_block(seed, index, 0);
        emission(r.v, ph.x, ph.l SC_PASS);
        any_perpendicular(ph.l, ph.e);
        ph.S = (real4)(1, 0, 0, 0);
        ph.w = 1;
        SCORING_EVENT(ph.x, POLMC_CEILING, (real)1 / R_PI, (real)1 / R_PI, 0);
    }
#endif

    const real w_min = W_MIN;
    long events = 0;
    for (;;) {
        if (events >= MAX_EVENTS) { xf->capped = 1; break; }
        int face = fly(&ph SC_PASS);
        events++;
        philox4x32_ctr_t r = polmc_rng_block(seed, index, (uint)events);
#if ROOM
        if (face >= 6) {
            /* an obstacle face: diffuse (a = 0), no face channels; the
             * reflection about its normal, that of room face 2k + 1 − side */
            const int lf = (face - 6) % 6, ka = lf / 2;
            const real rho = S_ORHO[face - 6];
            real I = ph.S.x;
            real w = HAS_SPEC ? ph.w : I;
            real abs_pol = I - rho * I, abs_sca = w - rho * w;
            xf->fg[FG_ABS_POL] += abs_pol;
            xf->fg[FG_ABS_SCA] += abs_sca;
            xf->fg[FG_ABS_OBST_POL] += abs_pol;
            xf->fg[FG_ABS_OBST_SCA] += abs_sca;
            real kd = S_OKD[face - 6];
            real fp = kd * I, fs = kd * w;
            if (fp != 0 || fs != 0) SCORING_EVENT(ph.x, face, fp, fs, events);
            cosine_direction(ka, (lf % 2) ? (real)1 : (real)-1, u01(r.v[POLMC_HIT_COS]),
                             u01(r.v[POLMC_HIT_AZIMUTH]), ph.l);
            any_perpendicular(ph.l, ph.e);
            ph.S = (real4)(ph.S.x * rho, 0, 0, 0);
            ph.w *= rho;
            if (!roulette(&ph, r.v[POLMC_HIT_ROULETTE], w_min)) break;
            continue;
        }
#endif
        int k = face / 2, side = face % 2;
        real A = AREA(face);
        real I = ph.S.x;
        real w = HAS_SPEC ? ph.w : I;   /* no specular face: the scalar weight is I */
        if (ABSORBING && face == POLMC_CEILING) {
#if ROOM
            if (in_black_disk(ph.x[0], ph.x[1])) {
#else
            real dx = ph.x[0] - SRC_X, dy = ph.x[1] - SRC_Y;
            if (dx * dx + dy * dy <= SRC_R * SRC_R) {
#endif
                /* the black disk: all absorbed; the ceiling counts the irradiance */
                xf->fg[POLMC_FG_FACE(POLMC_CEILING, POLMC_F_INC_POL)] += I / A;
                xf->fg[POLMC_FG_FACE(POLMC_CEILING, POLMC_F_INC_SCA)] += w / A;
                xf->fg[POLMC_FG_FACE(POLMC_CEILING, POLMC_F_ABS_POL)] += I;
                xf->fg[POLMC_FG_FACE(POLMC_CEILING, POLMC_F_ABS_SCA)] += w;
                xf->fg[FG_ABS_POL] += I;
                xf->fg[FG_ABS_SCA] += w;
                break;
            }
        }
        real a = MAT_A(face);
        /* The specular outcome, needed by the absorbed flux even when the
         * diffuse branch is taken; with a = 0 its terms a·x vanish and it is
         * not computed. */
        photon spec = ph;
        real spec_I = 0, spec_w = 0;
#if EXT
        /* a rough face draws its visible normal with the diffuse branch's
         * uniforms (the branches are alternatives); an extended face's
         * diffuse outcome too is drawn before the scoring, for the absorbed
         * flux (score_collision) */
        const int ext = MAT_EXT(face), rough = MAT_ALPHA(face) > 0;
        photon dif = ph;
        if (ext) reflect_diffuse_ext(face, u01(r.v[POLMC_HIT_COS]), u01(r.v[POLMC_HIT_AZIMUTH]), dif.l, dif.e,
                                     &dif.S, &dif.w SC_PASS);
#else
        const int ext = 0, rough = 0;
#endif
        if (HAS_SPEC && a > 0) {
#if EXT
            if (rough)
                rough_reflect(face, u01(r.v[POLMC_HIT_COS]), u01(r.v[POLMC_HIT_AZIMUTH]), spec.l, spec.e,
                              &spec.S, &spec.w SC_PASS);
            else
#endif
                spec.w *= reflect_specular(face, spec.l, spec.e, &spec.S SC_PASS);
            spec_I = spec.S.x;
            spec_w = spec.w;
        }
        /* Scoring with the incoming S (score_collision). */
        xf->fg[POLMC_FG_FACE(face, POLMC_F_INC_POL)] += I / A;
        xf->fg[POLMC_FG_FACE(face, POLMC_F_INC_SCA)] += w / A;
        real abs_pol, abs_sca;
#if EXT
        if (ext) {
            abs_pol = I - (a * spec_I + (1 - a) * dif.S.x);
            abs_sca = w - (a * spec_w + (1 - a) * dif.w);
        } else
#endif
        {
            abs_pol = I - (a * spec_I + MAT_DR(face) * I);
            abs_sca = w - (a * spec_w + MAT_DR(face) * w);
        }
        xf->fg[POLMC_FG_FACE(face, POLMC_F_ABS_POL)] += abs_pol;
        xf->fg[POLMC_FG_FACE(face, POLMC_F_ABS_SCA)] += abs_sca;
        xf->fg[FG_ABS_POL] += abs_pol;
        xf->fg[FG_ABS_SCA] += abs_sca;
        real kd = MAT_KD(face);
        real fp = kd * I, fs = kd * w;
        if (ext || fp != 0 || fs != 0) SCORING_EVENT(ph.x, face, fp, fs, events);

        /* Reflection: specular iff u0 < a, decided on the integer m = x >> 8
         * so that it is exactly the reference's double comparison
         * ((m + 0.5)·2^-24 < a  <=>  m < T, T from the host). */
        real sgn = side ? -1 : 1;
        if (HAS_SPEC && (r.v[POLMC_HIT_SPECULAR] >> 8) < MAT_T(face)) {
            ph = spec;
            if (rough && spec.w == 0 && spec.S.x == 0) break;   /* reflected below the face */
        } else if (ext) {
#if EXT
            ph = dif;
#endif
        } else {
            cosine_direction(k, sgn, u01(r.v[POLMC_HIT_COS]), u01(r.v[POLMC_HIT_AZIMUTH]), ph.l);
            any_perpendicular(ph.l, ph.e);
            ph.S = (real4)(ph.S.x * MAT_RHO_D(face), 0, 0, 0);
            ph.w *= MAT_RHO_D(face);
        }
        if (!roulette(&ph, r.v[POLMC_HIT_ROULETTE], w_min)) break;
    }
#undef SCORING_EVENT
#undef IN_ARG
#if PER_SOURCE
    if (mode == MODE_FUSED) {
        const maskv mine = (d->src < 0) | (d->src == (real)src);
        for (int c = 0; c < POLMC_D_NCHAN; c++)
            if (c != POLMC_D_DIRECT) xd->det[c] = select(RV(0), xd->det[c], mine);
#if POLSRC
        direct_pol_copies(src, seed, index, d, xd);
#endif
    }
#endif
    xf->events = events;
    *nrec = nr;
}

/* The per-history totals, in the reference's order: (direct + images) + diffuse. */
static inline void totals(dscores *x)
{
    x->det[POLMC_D_TOT_POL] = x->det[POLMC_D_DIRECT] + x->det[POLMC_D_IMG_POL] + x->det[POLMC_D_DIF_POL];
    x->det[POLMC_D_TOT_SCA] = x->det[POLMC_D_DIRECT] + x->det[POLMC_D_IMG_SCA] + x->det[POLMC_D_DIF_SCA];
}
