/* Rooms of the sources[] and obstacles[] form (ROOM, docs/METHOD.md §1, §4,
 * §5): the obstacles' slab tests (the flight and the visibility of every
 * local estimate and image-chain leg), the luminaires' emission and their
 * normalised intensity.  Mirrors the reference engine's fly_obstacles(),
 * polmc_segment_blocked() (host/scene/scene.c), emit_sources() and
 * host/photometry/photometry.c step by step; the choices made on a draw
 * (which source, which table cell) are integer comparisons with thresholds
 * from the host (physics/draw_threshold.h), so both engines choose alike.
 *
 * The prelude's tables (program.c, room_tables()):
 *   S_NOBST, S_OLO/S_OHI[3o + k]  the boxes; S_ORHO/S_OKD[6o + lf] their
 *       faces' ρ_d and ρ_d/π (obstacle faces are diffuse: a = 0);
 *   S_NSRC, S_LUM_T[s]  m < T_s chooses source s (cumulative Φ_s/Φ);
 *   S_LUM_I[8s + ...]  SI_* below;  S_LUM_R[SR_N·s + ...]  SR_* below
 *       (SR_STOKES: q, u, v of the emitted light, about src_frame());
 *   S_PC, S_PG, S_PI  the photometric tables (C, γ in radians, cd) one
 *       after the other, S_PT their cells' cdf as draw thresholds;
 *   S_NABS, S_ABSD[3i + ...]  the black disks (x, y, radius). */

#if ROOM
enum { SI_TYPE, SI_OPENING, SI_NC, SI_NG, SI_OFF_C, SI_OFF_G, SI_OFF_I, SI_OFF_T, SI_TAIL, SI_N };
enum { SR_CX, SR_CY, SR_RADIUS, SR_POS, SR_C0 = SR_POS + 3, SR_C90 = SR_C0 + 3, SR_AIM = SR_C90 + 3,
       SR_LENGTH = SR_AIM + 3, SR_WIDTH, SR_FLUX, SR_STOKES, SR_N = SR_STOKES + 3 };
/* the source types and openings as program.c writes them */
enum { KSRC_DISK = 0, KSRC_PHOT = 1 };
enum { KOPEN_POINT = 0, KOPEN_RECT = 1, KOPEN_DISK = 2 };
#define LUM_I(s, q) (S_LUM_I[SI_N * (s) + (q)])
#define LUM_R(s, q) (S_LUM_R[SR_N * (s) + (q)])

/* ---- obstacles ---------------------------------------------------------- */

/* The first obstacle face the ray x + t·l, 0 <= t <= *t, enters
 * (fly_obstacles; ties go to the obstacle): the surface 6 + 6o + lf, *t
 * lowered, or −1. */
static inline int fly_obstacles(const real *x, const real *l, real *tt)
{
    int hit = -1;
    for (int o = 0; o < S_NOBST; o++) {
        real t0 = -R_HUGE, t1 = R_HUGE;
        int axis = -1, ok = 1;
        for (int k = 0; k < 3 && ok; k++) {
            real lo = S_OLO[3 * o + k], hi = S_OHI[3 * o + k];
            if (l[k] == 0) {
                ok = x[k] >= lo && x[k] <= hi;
                continue;
            }
            real ta = (lo - x[k]) / l[k], tb = (hi - x[k]) / l[k];
            if (l[k] < 0) {
                real q = ta;
                ta = tb, tb = q;
            }
            if (ta > t0) t0 = ta, axis = k;
            if (tb < t1) t1 = tb;
        }
        if (!ok || axis < 0 || !(t0 <= t1) || !(t1 > 0) || !(t0 >= 0) || !(t0 <= *tt)) continue;
        *tt = t0;
        hit = 6 + 6 * o + 2 * axis + (l[axis] < 0);
    }
    return hit;
}

/* Per lane: does an obstacle cross the segment a → b (polmc_segment_blocked:
 * the closed box meets the segment at parameters in (ε, 1 − ε))?  The
 * reciprocals of b − a once per segment, and a box that no lane's segment
 * bounding box meets is passed over. */
static inline maskv blocked_v(realv a0, realv a1, realv a2, realv b0, realv b1, realv b2)
{
    maskv bl = MV(0);
    const realv A[3] = { a0, a1, a2 }, B[3] = { b0, b1, b2 };
    realv inv[3], mn[3], mx[3];
    maskv flat[3];
    for (int k = 0; k < 3; k++) {
        realv d = B[k] - A[k];
        flat[k] = d == 0;
        inv[k] = (real)1 / select(d, RV(1), flat[k]);
        mn[k] = fmin(A[k], B[k]), mx[k] = fmax(A[k], B[k]);
    }
    for (int o = 0; o < S_NOBST; o++) {
        maskv near = MV(-1);
        for (int k = 0; k < 3; k++) near &= (mx[k] >= S_OLO[3 * o + k]) & (mn[k] <= S_OHI[3 * o + k]);
        if (!any(near)) continue;
        realv u = RV(0), v = RV(1);
        maskv in = near;
        for (int k = 0; k < 3; k++) {
            real lo = S_OLO[3 * o + k], hi = S_OHI[3 * o + k];
            in &= ~(flat[k] & ((A[k] < lo) | (A[k] > hi)));
            realv ta = (lo - A[k]) * inv[k], tb = (hi - A[k]) * inv[k];
            realv tl = select(fmin(ta, tb), RV(-R_HUGE), flat[k]);
            realv th = select(fmax(ta, tb), RV(R_HUGE), flat[k]);
            u = fmax(u, tl);
            v = fmin(v, th);
        }
        in &= u <= v;
        bl |= in & (v > (real)S_VIS_EPS) & (u < (real)(1 - S_VIS_EPS));
    }
    return bl;
}

/* The lanes that see the scalar point p. */
static inline maskv visible_v(const real *p, const detv *d)
{
    return ~blocked_v(RV(p[0]), RV(p[1]), RV(p[2]), d->px, d->py, d->pz);
}

/* Per lane: inside a black disk of the ceiling (polmc_in_absorbing_disk). */
static inline maskv in_black_disk_v(realv x0, realv x1)
{
    maskv in = MV(0);
    for (int i = 0; i < S_NABS; i++) {
        realv dx = x0 - S_ABSD[3 * i], dy = x1 - S_ABSD[3 * i + 1];
        in |= dx * dx + dy * dy <= S_ABSD[3 * i + 2] * S_ABSD[3 * i + 2];
    }
    return in;
}

static inline int in_black_disk(real x0, real x1)
{
    for (int i = 0; i < S_NABS; i++) {
        real dx = x0 - S_ABSD[3 * i], dy = x1 - S_ABSD[3 * i + 1];
        if (dx * dx + dy * dy <= S_ABSD[3 * i + 2] * S_ABSD[3 * i + 2]) return 1;
    }
    return 0;
}

/* ---- luminaires --------------------------------------------------------- */

#if PHOT
/* k in [0, n−2] with x[k] <= v <= x[k+1] (photometry.c, interval()) */
static inline int phot_interval(__constant real *x, int n, real v)
{
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = lo + (hi - lo) / 2;
        if (x[mid] <= v) lo = mid;
        else hi = mid;
    }
    return lo;
}

/* π·I(u)/Φ_table of source s toward the world unit vector u
 * (polmc_source_pi_intensity): the luminaire-frame angles
 * γ = atan2(√(v_x² + v_y²), v_z), C = atan2(v_y, v_x) in [0, 2π), and the
 * table's bilinear interpolation, 0 outside its γ range. */
static inline real phot_pi_intensity(int s, real u0, real u1, real u2)
{
    real v0 = u0 * LUM_R(s, SR_C0) + u1 * LUM_R(s, SR_C0 + 1) + u2 * LUM_R(s, SR_C0 + 2);
    real v1 = u0 * LUM_R(s, SR_C90) + u1 * LUM_R(s, SR_C90 + 1) + u2 * LUM_R(s, SR_C90 + 2);
    real v2 = u0 * LUM_R(s, SR_AIM) + u1 * LUM_R(s, SR_AIM + 1) + u2 * LUM_R(s, SR_AIM + 2);
    real g = atan2(hypot(v0, v1), v2);
    real C = atan2(v1, v0);
    if (C < 0) C += 2 * R_PI;
    if (C >= 2 * R_PI) C = 0;
    const int nc = LUM_I(s, SI_NC), ng = LUM_I(s, SI_NG);
    __constant real *cc = S_PC + LUM_I(s, SI_OFF_C), *gg = S_PG + LUM_I(s, SI_OFF_G);
    if (!(g >= gg[0] && g <= gg[ng - 1])) return 0;
    int ic = phot_interval(cc, nc, C), ig = phot_interval(gg, ng, g);
    real t = (C - cc[ic]) / (cc[ic + 1] - cc[ic]);
    real sg = (g - gg[ig]) / (gg[ig + 1] - gg[ig]);
    __constant real *a = S_PI + LUM_I(s, SI_OFF_I) + ic * ng + ig, *b = a + ng;
    real I = (1 - t) * (1 - sg) * a[0] + t * (1 - sg) * b[0] + (1 - t) * sg * a[1] + t * sg * b[1];
    return R_PI * I / LUM_R(s, SR_FLUX);
}

typedef union {
    realv v;
    real a[VW];
} lanes_u;

/* phot_pi_intensity in every lane. */
static inline realv phot_pi_intensity_v(int s, realv u0, realv u1, realv u2)
{
    lanes_u x = { u0 }, y = { u1 }, z = { u2 }, r;
    for (int l = 0; l < VW; l++) r.a[l] = phot_pi_intensity(s, x.a[l], y.a[l], z.a[l]);
    return r.v;
}

/* H − sin H, 1 − cos H and the linear-times-sine integral of photometry.c
 * (lin_sin_integral), in the kernel's precision. */
static inline real phot_h_minus_sin(real h)
{
    if (fabs(h) >= 1) return h - sin(h);
    real h2 = h * h, term = h * h2 / 6, sum = 0;
    for (int k = 2; k < 30 && term != 0; k++) {
        sum += term;
        term *= -h2 / ((2 * k) * (2 * k + 1));
        if (fabs(term) < (real)1e-18 * fabs(sum)) break;
    }
    return sum;
}

static inline real phot_lin_sin(real ga, real h, real ma, real mb)
{
    if (!(h > 0)) return 0;
    real gb = ga + h, sh = sin((real)0.5 * h), b = 2 * sh * sh, dd = phot_h_minus_sin(h);
    real w0 = (sin(ga) * b + cos(ga) * dd) / h;
    real w1 = (sin(gb) * b - cos(gb) * dd) / h;
    return ma * w0 + mb * w1;
}

/* γ in the cell [g0, g1] for the draw u (polmc_photometry_sample_gamma):
 * safeguarded Newton on the partial integral; the kernel stops at its own
 * precision's resolution of the step. */
static inline real phot_sample_gamma(real g0, real g1, real m0, real m1, real u)
{
    real h = g1 - g0;
    real total = phot_lin_sin(g0, h, m0, m1);
    if (!(total > 0) || !(h > 0)) return g0 + (real)0.5 * h;
    real target = u * total, slope = (m1 - m0) / h;
    real lo = 0, hi = h, x = u * h;
#if POLMC_DOUBLE
    const real tol = 1e-14;
#else
    const real tol = 1e-7f;
#endif
    for (int it = 0; it < S_PHOT_NEWTON_MAX; it++) {
        real mx = m0 + slope * x;
        real r = phot_lin_sin(g0, x, m0, mx) - target;
        if (r > 0) hi = x;
        else lo = x;
        real dens = mx * sin(g0 + x), xn;
        if (dens > 0) {
            xn = x - r / dens;
            if (!(xn > lo && xn < hi)) xn = (real)0.5 * (lo + hi);
        } else {
            xn = (real)0.5 * (lo + hi);
        }
        real step = fabs(xn - x);
        x = xn;
        if (step <= tol * h || hi - lo <= tol * h) break;
    }
    x = clamp(x, (real)0, h);
    return fmin(g0 + x, g1);   /* g0 + (g1 − g0) may round above g1 (phot_sample_gamma's twin) */
}

/* A direction (C, γ) of source s's table for the block's words r
 * (polmc_photometry_sample): the cell by the integer thresholds of its cdf,
 * γ within it, then C by the closed-form inverse of the linear density. */
static inline void phot_sample(int s, const uint *r, real *C, real *gam)
{
    const int nc = LUM_I(s, SI_NC), ng = LUM_I(s, SI_NG);
    const int ncell = (nc - 1) * (ng - 1);
    __constant real *cc = S_PC + LUM_I(s, SI_OFF_C), *gg = S_PG + LUM_I(s, SI_OFF_G);
    __constant uint *T = S_PT + LUM_I(s, SI_OFF_T);
    uint m = r[POLMC_DIR_CELL] >> 8;
    int lo = 0, hi = ncell;
    while (hi - lo > 1) {
        int mid = lo + (hi - lo) / 2;
        if (T[mid] <= m) lo = mid;
        else hi = mid;
    }
    int k = lo;
    while (k > 0 && !(T[k + 1] > T[k])) k--;
    int ic = k / (ng - 1), ig = k % (ng - 1);
    __constant real *a = S_PI + LUM_I(s, SI_OFF_I) + ic * ng + ig, *b = a + ng;
    real g0 = gg[ig], g1 = gg[ig + 1];
    real m0 = (real)0.5 * (a[0] + b[0]), m1 = (real)0.5 * (a[1] + b[1]);
    real g = phot_sample_gamma(g0, g1, m0, m1, u01(r[POLMC_DIR_GAMMA]));
    real sg = (g - g0) / (g1 - g0);
    real ia = (1 - sg) * a[0] + sg * a[1], ib = (1 - sg) * b[0] + sg * b[1];
    real uc = u01(r[POLMC_DIR_C]), t;
    if (ia + ib > 0) t = uc * (ia + ib) / (ia + sqrt(ia * ia * (1 - uc) + uc * ib * ib));
    else t = uc;
    t = clamp(t, (real)0, (real)1);
    *C = cc[ic] + t * (cc[ic + 1] - cc[ic]);
    *gam = g;
}
#endif

#if POLSRC
/* Whether source s emits polarized light. */
static inline int src_polarized(int s)
{
    return LUM_R(s, SR_STOKES) != 0 || LUM_R(s, SR_STOKES + 1) != 0 || LUM_R(s, SR_STOKES + 2) != 0;
}

/* The first axis of source s's polarization frame for light leaving along
 * the unit direction u (polmc_source_frame_axis): c0 carried by the
 * smallest rotation that takes aim to u, c0 − (c0·u)(u + aim)/(1 + aim·u),
 * normalised; c0 where 1 + aim·u <= 1e-12. */
static inline void src_frame(int s, const real *u, real *e)
{
    real c[3] = { LUM_R(s, SR_C0), LUM_R(s, SR_C0 + 1), LUM_R(s, SR_C0 + 2) };
    real a[3] = { LUM_R(s, SR_AIM), LUM_R(s, SR_AIM + 1), LUM_R(s, SR_AIM + 2) };
    real cu = dot3(c, u), k = 1 + dot3(a, u);
    if (!(k > (real)1e-12)) {
        e[0] = c[0], e[1] = c[1], e[2] = c[2];
        return;
    }
    for (int i = 0; i < 3; i++) e[i] = c[i] - cu * (u[i] + a[i]) / k;
    scale3(e, (real)1 / sqrt(dot3(e, e)));
}

/* The same per lane, unnormalised: (1 + aim·u)·c0 − (c0·u)(u + aim) (c0
 * where 1 + aim·u <= 1e-12); the rotations use only its direction. */
static inline void src_frame_v(int s, realv u0, realv u1, realv u2, realv *e0, realv *e1, realv *e2)
{
    const real c0 = LUM_R(s, SR_C0), c1 = LUM_R(s, SR_C0 + 1), c2 = LUM_R(s, SR_C0 + 2);
    const real a0 = LUM_R(s, SR_AIM), a1 = LUM_R(s, SR_AIM + 1), a2 = LUM_R(s, SR_AIM + 2);
    realv cu = c0 * u0 + c1 * u1 + c2 * u2, k = 1 + (a0 * u0 + a1 * u1 + a2 * u2);
    maskv deg = !(k > (real)1e-12);
    *e0 = select(k * c0 - cu * (u0 + a0), RV(c0), deg);
    *e1 = select(k * c1 - cu * (u1 + a1), RV(c1), deg);
    *e2 = select(k * c2 - cu * (u2 + a2), RV(c2), deg);
}

#endif

/* The source of a history: the first s with m < T_s (choose_source). */
static inline int choose_source(uint word)
{
    uint m = word >> 8;
    for (int s = 0; s + 1 < S_NSRC; s++)
        if (m < S_LUM_T[s]) return s;
    return S_NSRC - 1;
}

/* The point x of source s's disk or opening for the draws up, vp
 * (source_point), kept in the room. */
static inline void lum_point(int s, real up, real vp, real *x)
{
    if (LUM_I(s, SI_TYPE) == KSRC_DISK) {
        real rr = LUM_R(s, SR_RADIUS) * sqrt(up);
        x[0] = LUM_R(s, SR_CX) + rr * cospi(2 * vp);
        x[1] = LUM_R(s, SR_CY) + rr * sinpi(2 * vp);
        x[2] = LSIZE(2);
        return;
    }
    real a = 0, b = 0;   /* along c0 and c90 */
    int op = LUM_I(s, SI_OPENING);
    if (op == KOPEN_RECT) {
        a = (up - (real)0.5) * LUM_R(s, SR_LENGTH);
        b = (vp - (real)0.5) * LUM_R(s, SR_WIDTH);
    } else if (op == KOPEN_DISK) {
        real rr = (real)0.5 * LUM_R(s, SR_WIDTH) * sqrt(up);
        a = rr * cospi(2 * vp);
        b = rr * sinpi(2 * vp);
    }
    for (int k = 0; k < 3; k++) {
        real y = LUM_R(s, SR_POS + k) + a * LUM_R(s, SR_C0 + k) + b * LUM_R(s, SR_C90 + k);
        x[k] = clamp(y, (real)0, LSIZE(k));
    }
}

/* The emission of a history (emit_sources): source s, the point x on its
 * disk or opening, the direction l.  Returns s. */
static inline int emission_room(ulong seed, ulong index, real *x, real *l)
{
    philox4x32_ctr_t r = polmc_rng_block(seed, index, 0);
    philox4x32_ctr_t v = polmc_rng_block(seed, index, POLMC_EMIT_DIR_BLOCK);
    int s = choose_source(r.v[POLMC_SRC_CHOICE]);
    lum_point(s, u01(r.v[POLMC_SRC_POINT_U]), u01(r.v[POLMC_SRC_POINT_V]), x);
    if (LUM_I(s, SI_TYPE) == KSRC_DISK) {
        cosine_direction(2, (real)-1, u01(v.v[POLMC_DIR_COS]), u01(v.v[POLMC_DIR_AZIMUTH]), l);
        return s;
    }
#if PHOT
    real C, g;
    phot_sample(s, v.v, &C, &g);
    real sgm = sin(g), cgm = cos(g), sc = sin(C), cs = cos(C);
    real w0 = sgm * cs, w1 = sgm * sc;
    for (int k = 0; k < 3; k++)
        l[k] = w0 * LUM_R(s, SR_C0 + k) + w1 * LUM_R(s, SR_C90 + k) + cgm * LUM_R(s, SR_AIM + k);
#endif
    return s;
}
#endif
