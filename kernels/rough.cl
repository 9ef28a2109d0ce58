/* Rough (GGX microfacet) and polarizing diffuse faces (METHOD §3.4–3.5;
 * host/physics/microfacet.c is the reference's, written apart): the walk's
 * visible-normal reflection and polarizing diffuse reflection of the
 * photon, and the collision's pBRDF toward every detector lane, which the
 * local estimate and the image chains' first legs evaluate.  Compiled only
 * for a scene with such a face (S_EXT). */

#if EXT
/* Λ(ω) = (√(1 + x) − 1)/2 = x/(2(√(1 + x) + 1)), x = α² tan²θ */
static inline real ggx_lambda(real alpha, real c)
{
    real x = alpha * alpha * ((real)1 - c * c) / (c * c);
    return x / (2 * (sqrt(1 + x) + 1));
}

/* A visible normal seen from the local direction wi (polmc_ggx_sample_visible). */
static inline void ggx_sample_visible(real alpha, const real *wi, real u1, real u2, real *h)
{
    real vh[3] = { alpha * wi[0], alpha * wi[1], wi[2] };
    scale3(vh, (real)1 / sqrt(dot3(vh, vh)));
    real lensq = vh[0] * vh[0] + vh[1] * vh[1], t1v[3], t2v[3];
    if (lensq > 0) {
        real il = (real)1 / sqrt(lensq);
        t1v[0] = -vh[1] * il, t1v[1] = vh[0] * il, t1v[2] = 0;
    } else {
        t1v[0] = 1, t1v[1] = 0, t1v[2] = 0;
    }
    cross3(vh, t1v, t2v);
    real r = sqrt(u1), phi = 2 * R_PI * u2;
    real t1 = r * cos(phi), t2 = r * sin(phi), s = (real)0.5 * (1 + vh[2]);
    t2 = (1 - s) * sqrt(1 - t1 * t1) + s * t2;
    real tz = sqrt(fmax((real)0, 1 - t1 * t1 - t2 * t2)), nh[3];
    for (int k = 0; k < 3; k++) nh[k] = t1 * t1v[k] + t2 * t2v[k] + tz * vh[k];
    h[0] = alpha * nh[0], h[1] = alpha * nh[1], h[2] = fmax((real)0, nh[2]);
    scale3(h, (real)1 / sqrt(dot3(h, h)));
}

/* The walk's rough reflection on face f (polmc_rough_reflect): S, l, e
 * reflected on a visible normal, S times G2/G1 and *w := (A·w)·G2/G1 (I's
 * operations); 0 (S and *w zero) when the ray leaves below the face. */
static inline void rough_reflect(int f, real u1, real u2, real *l, real *e, real4 *S, real *w SC_DECL)
{
    const int k = f / 2;
    const real sg = (f % 2) ? (real)-1 : (real)1, alpha = MAT_ALPHA(f);
    real wl[3] = { -l[(k + 1) % 3], -l[(k + 2) % 3], -sg * l[k] }, hl[3], h[3];
    const real cos_i = wl[2];
    ggx_sample_visible(alpha, wl, u1, u2, hl);
    h[(k + 1) % 3] = hl[0], h[(k + 2) % 3] = hl[1], h[k] = sg * hl[2];
    real A = reflect_on(f, h, l, e, S SC_PASS);
    real cos_o = sg * l[k];
    if (!(cos_o > 0) || !(cos_i > 0)) {
        *S = (real4)(0, 0, 0, 0);
        *w = 0;
        return;
    }
    real li = ggx_lambda(alpha, fmin(cos_i, (real)1)), lo = ggx_lambda(alpha, fmin(cos_o, (real)1));
    real g = (1 + li) / (1 + li + lo);
    *S *= g;
    *w = (A * *w) * g;
}

/* The energy transmittances into face f (a dielectric) at cosine c:
 * Ta = 1 − (R_s + R_p)/2, Tb = (R_s − R_p)/2 (polmc_fresnel_transmission). */
static inline void transmission(int f, real c, real *Ta, real *Tb)
{
    real n = MAT_N(f);
    real cos_t = sqrt((real)1 - ((real)1 - c * c) / (n * n));
    real rs = (c - n * cos_t) / (c + n * cos_t);
    real rp = (n * c - cos_t) / (n * c + cos_t);
    *Ta = 1 - (real)0.5 * (rs * rs + rp * rp);
    *Tb = (real)0.5 * (rs * rs - rp * rp);
}

/* Ta_i·I + Tb_i·Q_p: the light that gets in through face f (polmc_pdiff_inside). */
static inline real pdiff_inside(int f, const real *l, const real *e, real4 S, real *ta_i)
{
    const int k = f / 2;
    const real sg = (f % 2) ? (real)-1 : (real)1;
    real c = -sg * l[k], Ta, Tb;
    if (!(c > 0)) return *ta_i = 0;
    transmission(f, fmin(c, (real)1), &Ta, &Tb);
    *ta_i = Ta;
    real p[3] = { c * l[0], c * l[1], c * l[2] };   /* N − (N·l)l, N·l = −c */
    p[k] += sg;
    real np = sqrt(dot3(p, p));
    if (!(np > (real)1e-12)) return Ta * S.x;
    real ex[3];
    cross3(e, p, ex);
    real cc = dot3(e, p), ss = dot3(ex, l), r = cc * cc + ss * ss;
    real Qp = ((cc * cc - ss * ss) * S.y + 2 * cc * ss * S.z) / r;
    return Ta * S.x + Tb * Qp;
}

/* The walk's diffuse branch on an extended face f: cosine-distributed, and
 * for the polarizing model ρ_d·(Ta_i I + Tb_i Q_p)·(Ta_o, Tb_o, 0, 0) in the
 * exit plane (reflect_diffuse of the reference). */
static inline void reflect_diffuse_ext(int f, real u_cos, real u_az, real *l, real *e, real4 *S,
                                       real *w SC_DECL)
{
    const int k = f / 2;
    const real sg = (f % 2) ? (real)-1 : (real)1, rho = MAT_RHO_D(f);
    if (MAT_PDIFF(f)) {
        real ta_i, in = pdiff_inside(f, l, e, *S, &ta_i);
        cosine_direction(k, sg, u_cos, u_az, l);
        real c = sg * l[k], Ta = 0, Tb = 0;
        if (c > 0) transmission(f, fmin(c, (real)1), &Ta, &Tb);
        real p[3] = { -c * l[0], -c * l[1], -c * l[2] };
        p[k] += sg;
        real np = sqrt(dot3(p, p));
        if (np > (real)1e-12) {
            scale3(p, (real)1 / np);
            e[0] = p[0], e[1] = p[1], e[2] = p[2];
        } else {
            any_perpendicular(l, e);
        }
        *S = (real4)(rho * in * Ta, rho * in * Tb, 0, 0);
        *w = rho * (ta_i * *w) * Ta;   /* I's operations: (ρ_d·(Ta_i·I))·Ta_o */
        return;
    }
    cosine_direction(k, sg, u_cos, u_az, l);
    any_perpendicular(l, e);
    *S = (real4)((*S).x * rho, 0, 0, 0);
    *w *= rho;
}

/* A collision on an extended face as an emitter: the incoming light and
 * what the pBRDF needs of it once per event. */
typedef struct {
    int f, k;
    real sg, l[3], e[3], w;
    real4 S;
    real kd, ar, alpha, cos_i, lam_i, inside, ta_i;
} ext_event;

static inline void ext_event_init(ext_event *ev, int f, const real *l, const real *e, real4 S, real w SC_DECL)
{
    ev->f = f, ev->k = f / 2;
    ev->sg = (f % 2) ? (real)-1 : (real)1;
    for (int i = 0; i < 3; i++) ev->l[i] = l[i], ev->e[i] = e[i];
    ev->S = S;
    ev->w = w;
    ev->kd = MAT_KD(f);
    ev->alpha = MAT_ALPHA(f);
    ev->ar = ev->alpha > 0 ? MAT_A(f) : 0;
    ev->cos_i = fmin(-ev->sg * l[ev->k], (real)1);
    const int k = ev->k;
    const real lt2 = k == 0 ? l[1] * l[1] + l[2] * l[2] : (k == 1 ? l[0] * l[0] + l[2] * l[2] : l[0] * l[0] + l[1] * l[1]);
    const real x = ev->alpha * ev->alpha * lt2 / (ev->cos_i * ev->cos_i);
    ev->lam_i = ev->ar > 0 ? x / (2 * (sqrt(1 + x) + 1)) : 0;
    ev->inside = 0, ev->ta_i = 0;
    if (MAT_PDIFF(f) && ev->kd > 0) ev->inside = pdiff_inside(f, l, e, S, &ev->ta_i);
}

/* The collision's pBRDF along the unit lane directions v (polmc_event_pbrdf):
 * the Stokes vector (I, Q, U, V) about the lane's reference ∝ t (⊥ v,
 * unnormalised) and the scalar twin W; 0 where v is below the face. */
static inline void ext_eval_v(const ext_event *ev, realv v0, realv v1, realv v2, realv t0, realv t1,
                              realv t2, realv *I, realv *Q, realv *U, realv *V, realv *W SC_DECL)
{
    const int k = ev->k, f = ev->f;
    const real sg = ev->sg;
    realv vk = k == 0 ? v0 : (k == 1 ? v1 : v2);
    realv cos_o = sg * vk;
    /* sin²θ_o from the tangential components */
    realv vt2 = k == 0 ? v1 * v1 + v2 * v2 : (k == 1 ? v0 * v0 + v2 * v2 : v0 * v0 + v1 * v1);
    maskv ok = cos_o > 0;
    realv co = select(RV(1), fmin(cos_o, RV(1)), ok);
    *I = RV(0), *Q = RV(0), *U = RV(0), *V = RV(0), *W = RV(0);
    if (ev->kd > 0) {
        if (MAT_PDIFF(f)) {
            fblockv T = fresnel_v(co, RV(MAT_N(f)), RV(MAT_INVN2(f)));
            realv Ta = (real)1 - T.A, Tb = -T.B;
            /* the exit plane's reference ∝ N − cos_o·v */
            realv p0 = -co * v0, p1 = -co * v1, p2 = -co * v2, c2, s2;
            if (k == 0) p0 += sg;
            else if (k == 1) p1 += sg;
            else p2 += sg;
            turn_v(p0, p1, p2, t0, t1, t2, v0, v1, v2, &c2, &s2);
            realv X = ev->kd * ev->inside;
            *I = X * Ta;
            *Q = X * Tb * c2;
            *U = -(X * Tb) * s2;
            *W = (ev->kd * (ev->ta_i * ev->w)) * Ta;   /* I's operations */
        } else {
            *I = RV(ev->kd * ev->S.x);
            *W = RV(ev->kd * ev->w);
        }
    }
    if (ev->ar > 0) {
        const real *l = ev->l, *e = ev->e;
        realv h0 = v0 - l[0], h1 = v1 - l[1], h2 = v2 - l[2];
        realv ih = (real)1 / sqrt(h0 * h0 + h1 * h1 + h2 * h2);
        h0 *= ih, h1 *= ih, h2 *= ih;
        realv hk = k == 0 ? h0 : (k == 1 ? h1 : h2);
        realv cos_h = sg * hk;
        realv ht2 = k == 0 ? h1 * h1 + h2 * h2 : (k == 1 ? h0 * h0 + h2 * h2 : h0 * h0 + h1 * h1);
        realv cd = fmin(-(h0 * l[0] + h1 * l[1] + h2 * l[2]), RV(1));
        /* the facet's plane of incidence: s̃ = l × h, p = s̃ × l, p′ = s̃ × v;
         * at exact backscatter (s̃ = 0) p = e and s̃ = l × e */
        realv s0 = l[1] * h2 - l[2] * h1, s1 = l[2] * h0 - l[0] * h2, s2 = l[0] * h1 - l[1] * h0;
        maskv deg = !(s0 * s0 + s1 * s1 + s2 * s2 > (real)1e-24);
        real le[3];
        cross3(l, e, le);
        s0 = select(s0, RV(le[0]), deg), s1 = select(s1, RV(le[1]), deg), s2 = select(s2, RV(le[2]), deg);
        /* the incoming light's (Q, U) turned into the facet's plane; none to
         * turn when it arrives unpolarized (the same for every lane) */
        realv Q1 = RV(0), U1 = RV(0);
        if (ev->S.y != 0 || ev->S.z != 0) {
            realv pi0 = s1 * l[2] - s2 * l[1], pi1 = s2 * l[0] - s0 * l[2], pi2 = s0 * l[1] - s1 * l[0];
            realv ci, si;
            turn_v(RV(e[0]), RV(e[1]), RV(e[2]), pi0, pi1, pi2, RV(l[0]), RV(l[1]), RV(l[2]), &ci, &si);
            Q1 = ci * ev->S.y + si * ev->S.z, U1 = -si * ev->S.y + ci * ev->S.z;
        }
        fblockv F;
#if METAL
        if (MAT_METAL(f)) {
            F = fresnel_metal_v(cd, RV(MAT_N(f)), RV(MAT_K(f)));
        } else
#endif
        {
            F = fresnel_v(cd, RV(MAT_N(f)), RV(MAT_INVN2(f)));
#if METAL
            F.S = RV(0);
#endif
        }
        if (MAT_MODEL(f) == POLMC_FRESNEL_NORMALIZED) F = normalize_block(F, RV(MAT_RHO_S(f)), MV(-1));
        realv I2 = F.A * ev->S.x + F.B * Q1, Q2 = F.B * ev->S.x + F.A * Q1;
#if METAL
        realv U2 = F.C * U1 + F.S * ev->S.w, V2 = F.C * ev->S.w - F.S * U1;
#else
        realv U2 = F.C * U1, V2 = F.C * ev->S.w;
#endif
        realv po0 = s1 * v2 - s2 * v1, po1 = s2 * v0 - s0 * v2, po2 = s0 * v1 - s1 * v0, co2, so2;
        turn_v(po0, po1, po2, t0, t1, t2, v0, v1, v2, &co2, &so2);
        const real a2 = ev->alpha * ev->alpha;
        /* (N·h)²(α² − 1) + 1 = sin²θ_h + α²cos²θ_h, without the
         * cancellation that would cost a narrow lobe's peak 1e-4 in float */
        realv dd = ht2 + a2 * (cos_h * cos_h);
        /* D·G2/(4 cosθ_i cosθ_o) in one division: 1 + Λ_o = (1 + √(1 + x))/2
         * with √(1 + x) = √(cos²θ_o + α² sin²θ_o)/cosθ_o, so
         * 4 cosθ_i cosθ_o (1 + Λ_i + Λ_o) = 2 cosθ_i (cosθ_o (1 + 2Λ_i) + √(cos²θ_o + α² sin²θ_o)) */
        realv so = sqrt(co * co + a2 * select(RV(0), vt2, ok));
        realv den = (R_PI * dd * dd) * ((2 * ev->cos_i) * (co * (1 + 2 * ev->lam_i) + so));
        realv fr = select(RV(0), (ev->ar * a2) / den, cos_h > 0);
        *I += fr * I2;
        *Q += fr * (co2 * Q2 + so2 * U2);
        *U += fr * (-so2 * Q2 + co2 * U2);
        *V += fr * V2;
        *W += fr * (F.A * ev->w);   /* I's operations: fr·(A·I) */
    }
    *I = select(RV(0), *I, ok), *Q = select(RV(0), *Q, ok), *U = select(RV(0), *U, ok);
    *V = select(RV(0), *V, ok), *W = select(RV(0), *W, ok);
}

/* The local estimate of an extended collision at p for every lane, g its
 * kernel G(p→d) (zero where hidden): the pBRDF toward the lane, Q, U, V in
 * the detector frame (METHOD §5.1: ẽ = (1 + cos_d)·r − (r·v)(v − n)). */
static inline void ext_local_v(const ext_event *ev, const real *p, realv g, const detv *d, dscores *x SC_DECL)
{
    maskv on = g != 0;
    if (!any(on)) return;
    realv v0 = d->px - p[0], v1 = d->py - p[1], v2 = d->pz - p[2];
    realv inv = (real)1 / sqrt(select(v0 * v0 + v1 * v1 + v2 * v2, RV(1), ~on));
    v0 *= inv, v1 *= inv, v2 *= inv;
    realv kk = (real)1 - (d->nx * v0 + d->ny * v1 + d->nz * v2);
    realv rv = d->rx * v0 + d->ry * v1 + d->rz * v2;
    realv e0 = kk * d->rx - rv * (v0 - d->nx);
    realv e1 = kk * d->ry - rv * (v1 - d->ny);
    realv e2 = kk * d->rz - rv * (v2 - d->nz);
    realv I, Q, U, V, W;
    ext_eval_v(ev, v0, v1, v2, e0, e1, e2, &I, &Q, &U, &V, &W SC_PASS);
    x->det[POLMC_D_DIF_POL] += select(RV(0), I * g, on);
    x->det[POLMC_D_DIF_SCA] += select(RV(0), W * g, on);
    x->det[POLMC_D_Q] += select(RV(0), Q * g, on);
    x->det[POLMC_D_U] += select(RV(0), U * g, on);
#if ACT_V
    x->det[POLMC_D_V] += select(RV(0), V * g, on);
#endif
}
#define EV_DECL , const ext_event *ev
#define EV_PASS , ev
#define EV_NONE , (const ext_event *)0
#else
#define EV_DECL
#define EV_PASS
#define EV_NONE
#endif
