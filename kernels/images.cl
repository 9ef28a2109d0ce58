/* The image chains (METHOD §5, host/physics/images.c): the specular paths
 * from a scoring point to every detector lane, followed through the
 * unfolded room of mirror images. */

#if IMAGES
/* The image of r for index i on an axis of length L (polmc_image_coord). */
static inline realv image_coord_v(int i, real L, realv r)
{
    return (i % 2 == 0) ? (real)i * L + r : (real)(i + 1) * L - r;
}

/* Folds x into [0, L] (polmc_fold_coord). */
static inline realv fold_v(realv x, real L)
{
    realv m = fmod(x, RV(2 * L));
    m = select(m, m + 2 * L, m < 0);
    return select(m, 2 * L - m, m > L);
}

#if ROOM
/* The room coordinate of the unfolded coordinate y on an axis with image
 * index n (its sign the direction of the crossings) after c crossings of
 * that axis (per lane): the fold of polmc_fold_coord without fmod — y lies
 * in [cL, (c+1)L] (n > 0) or [−cL, (1−c)L] (n < 0), and odd c mirrors it. */
static inline realv unfold_back(realv y, int n, maskv c, real L)
{
    if (n == 0) return y;
    realv cr = CONVERT_REALV(c);
    maskv odd = (c & 1) != 0;
    if (n > 0) return select(y - cr * L, (cr + 1) * L - y, odd);
    return select(y + cr * L, (1 - cr) * L - y, odd);
}
#endif

/* Per-lane material value of face f = 2a + side (a, side per lane). */
#if !CONST_MAT
#define FACE_SEL(MAC, fv) face_sel(MAC(0), MAC(1), MAC(2), MAC(3), MAC(4), MAC(5), fv)
static inline realv face_sel(real m0, real m1, real m2, real m3, real m4, real m5, maskv f)
{
    realv r = RV(m0);
    r = select(r, RV(m1), f == 1);
    r = select(r, RV(m2), f == 2);
    r = select(r, RV(m3), f == 3);
    r = select(r, RV(m4), f == 4);
    return select(r, RV(m5), f == 5);
}
#define MODEL_R(f) ((real)MAT_MODEL(f))
#if METAL
#define METAL_R(f) ((real)MAT_METAL(f))
#endif
#endif

typedef struct {
    realv pol, sca, polK, scaK, q, u;
#if CARRY_V
    realv v;
#endif
} image_sums;

/* The Stokes rotation from the plane of incidence of an axis-a face into
 * that of an axis-b face (b ≠ a, c the third axis) along the unit direction
 * v: with the s-vectors s̃_a = v × e_a, c = s̃_a·s̃_b = −v_a·v_b and
 * s = (s̃_a × s̃_b)·v = ε_abc·v_c, so cos 2φ = (v_a²v_b² − v_c²)/r²,
 * sin 2φ = −2·ε_abc·v_a·v_b·v_c/r², r² = v_a²v_b² + v_c².  The chain
 * negates one component of v per reflection, so after rr reflections
 * v_a·v_b·v_c = (−1)^rr·u_0·u_1·u_2: cos 2φ is the pair's, and sin 2φ its
 * `sn` = 2·u_0·u_1·u_2/r² times −ε_abc·(−1)^rr, chosen per step.  r² = 0 only
 * at exactly normal incidence on a or b: no rotation.  mab = u_a·u_b,
 * uc = u_c, p2 = 2·u_0·u_1·u_2. */
static inline void pair_rotation(realv mab, realv uc, realv p2, realv *cs, realv *sn)
{
    realv m2 = mab * mab, c2 = uc * uc;
    realv r2 = m2 + c2;
    maskv deg = !(r2 > 0);
    realv ir2 = (real)1 / select(r2, RV(1), deg);
    *cs = select((m2 - c2) * ir2, RV(1), deg);
    *sn = select(p2 * ir2, RV(0), deg);
}

/* Image chains from p (on face axis pa, plane side pside, normal sgn·e_pa) to
 * all lanes (polmc_image_chains): the same images in the same order, the same
 * skips, per detector the same sum.
 *
 * The chain of one image is followed along its folded path.  The crossings
 * of each axis come in increasing distance; at each step the axis with the
 * nearest next crossing reflects (ties: the lower axis, as the reference's
 * stable sort).  The incidence cosine on an axis-a face is |v_a| = |u_a|
 * throughout, exactly the reference's −N·l, so with one material the
 * Fresnel block of each axis is computed once per image; the final folded
 * direction (u with the components of odd index count negated) is known
 * before the chain, so images that no detector faces are skipped early.  The
 * order of the crossings needs no division: the next crossing of axis a
 * lies h_a/|u_a| along the path, compared across axes by cross
 * multiplication.  The Stokes rotation between two reflections comes from
 * the two planes' s-vectors, s̃ = v × e_a, unnormalised: the reference's
 * e = p' = s × l' and next p = s_next × l' give c = s·s_next and
 * s = (s × s_next)·l', and cos 2φ, sin 2φ are invariant under scaling and
 * sign of s̃ (c, s scale together); since v is u with components negated,
 * the rotation of each pair of axes is computed once per image
 * (pair_rotation), and two reflections on one axis share their plane (no
 * rotation).  A dielectric's block only scales V, which then never feeds
 * back into I, and the first rotation acts on (1,0,0,0), so the state is
 * (I, Q, U) and the first reflection needs no rotation; with a metal face
 * (METAL) the block's S turns U into V and back, and V joins the state.  A
 * polarized source's chains (ps >= 0) start from its stokes, turned from its
 * frame into the first reflection's plane, with its V (POLSRC_V). */
typedef struct {
    realv pol, sca, q, u;   /* I, the scalar weight, Q and U in the detector frame */
#if CARRY_V
    realv v;                /* V: no rotation changes it */
#endif
} image_term;

/* Where image_one() follows the chain's direction v (u with the reflected
 * components flipped): to find the face of each reflection where the
 * material varies from face to face, and for the black disk's test.
 * Elsewhere v, va and side are unused (and removed by the compiler). */
/* the obstacles' visibility along the chain's legs (which needs v too) */
#if ROOM
#define OBST_CHAINS (S_NOBST > 0)
#else
#define OBST_CHAINS 0
#endif
#define CHAIN_V (!CONST_MAT || ABSORBING || OBST_CHAINS)

/* The chain of image (i, j, k), 1 <= |i|+|j|+|k| = order, from p (on face
 * axis pa, plane side pside, normal sgn·e_a) to all lanes: chain·cos_p·cos_d/D²
 * for the polarized and the scalar weight (polmc_image_chain_one); 0 in the
 * lanes where the image is behind p, the detector does not face it, the
 * crossing count is wrong or the black disk blocks it. */
static inline image_term image_one(const real *p, int pa, int pside, real sgn, int em, int ps, int i,
                                   int j, int k, const detv *d EV_DECL SC_DECL)
{
    (void)ps;   /* the polarized source, POLSRC only */
    const image_term z = { RV(0), RV(0), RV(0), RV(0) };
    int ai = abs(i), aj = abs(j), ak = abs(k);
    int order = ai + aj + ak;
    int idx[3] = { i, j, k };
    /* Behind the emitter for every detector: the reference skips
     * these by cos_p <= 0 (p lies exactly on its plane). */
    const int lum = ROOM && em >= 0;   /* a luminaire: π·Î(u) in place of cos_p, no side */
    if (!lum && (pside == 0 ? idx[pa] < 0 : idx[pa] > 0)) return z;
    realv q0 = image_coord_v(i, LSIZE(0), d->px);
    realv q1 = image_coord_v(j, LSIZE(1), d->py);
    realv q2 = image_coord_v(k, LSIZE(2), d->pz);
    realv u0 = q0 - p[0], u1 = q1 - p[1], u2 = q2 - p[2];
    /* A quick look before the square root: no detector is in
     * front of p, or none faces the final direction (signs of the
     * unnormalised vectors; the exact test follows). */
    {
        realv e0 = (ai & 1) ? -u0 : u0, e1 = (aj & 1) ? -u1 : u1, e2 = (ak & 1) ? -u2 : u2;
        maskv pre = (lum ? MV(-1) : (sgn * (pa == 0 ? u0 : (pa == 1 ? u1 : u2)) > 0)) &
                    (d->nx * e0 + d->ny * e1 + d->nz * e2 < 0);
        if (!any(pre)) return z;
    }
    realv D2 = u0 * u0 + u1 * u1 + u2 * u2, D = sqrt(D2);
    realv invD = (real)1 / D;
    u0 *= invD, u1 *= invD, u2 *= invD;
    realv cos_p = sgn * (pa == 0 ? u0 : (pa == 1 ? u1 : u2));
#if PHOT
    if (lum) cos_p = phot_pi_intensity_v(em, u0, u1, u2);
#endif
    maskv ok = cos_p > 0;
    /* Crossing count = |i|+|j|+|k| (find_crossings): on an axis
     * with index n > 0 iff p_a < L and q_a > n·L; n < 0 iff
     * p_a > 0 and q_a < (n+1)·L; in terms of the detector
     * coordinate r: n even > 0 or odd < 0 need r > 0, the
     * others r < L (exact, also when r lies on a plane). */
    for (int a = 0; a < 3; a++) {
        int n = idx[a];
        if (n == 0) continue;
        real L = LSIZE(a);
        realv ra = a == 0 ? d->px : (a == 1 ? d->py : d->pz);
        if (n > 0 ? !(p[a] < L) : !(p[a] > 0)) ok = MV(0);
        int need_pos = (n > 0) == (n % 2 == 0);
        ok &= need_pos ? (ra > 0) : (ra < L);
    }
    /* cos_d with the final folded direction (the chain flips
     * component a exactly |idx_a| times; negation is exact) */
    realv f0 = (ai & 1) ? -u0 : u0, f1 = (aj & 1) ? -u1 : u1, f2 = (ak & 1) ? -u2 : u2;
    realv cos_d = -(d->nx * f0 + d->ny * f1 + d->nz * f2);
    ok &= cos_d > 0;
    if (!any(ok)) return z;

#if CONST_MAT
    /* the block of each reflecting axis, once */
    fblockv F0, F1, F2;
#if METAL
    /* one material with a > 0 and k > 0: every face is that metal */
    const realv nn = RV(MAT_N(0)), kk = RV(MAT_K(0));
#define CONST_BLOCK(c) fresnel_metal_v(c, nn, kk)
#else
    const realv nn = RV(MAT_N(0)), in2 = RV(MAT_INVN2(0));
#define CONST_BLOCK(c) fresnel_v(c, nn, in2)
#endif
    const maskv normm = MV(MAT_MODEL(0) == POLMC_FRESNEL_NORMALIZED ? -1 : 0);
    if (ai) {
        F0 = CONST_BLOCK(fmin(fabs(u0), RV(1)));
        if (MAT_MODEL(0) == POLMC_FRESNEL_NORMALIZED) F0 = normalize_block(F0, RV(MAT_RHO_S(0)), normm);
    }
    if (aj) {
        F1 = CONST_BLOCK(fmin(fabs(u1), RV(1)));
        if (MAT_MODEL(0) == POLMC_FRESNEL_NORMALIZED) F1 = normalize_block(F1, RV(MAT_RHO_S(0)), normm);
    }
    if (ak) {
        F2 = CONST_BLOCK(fmin(fabs(u2), RV(1)));
        if (MAT_MODEL(0) == POLMC_FRESNEL_NORMALIZED) F2 = normalize_block(F2, RV(MAT_RHO_S(0)), normm);
    }
#undef CONST_BLOCK
    const real af = MAT_AM(0);
#endif
    /* Follow the chain in every lane. */
    realv I = RV(1), Q = RV(0), U = RV(0), w = RV(1);
#if CARRY_V
    realv V = RV(0);
#if POLSRC_V
    if (ps >= 0) V = RV(LUM_R(ps, SR_STOKES + 2));
#endif
#endif
    const realv a0 = fabs(u0), a1 = fabs(u1), a2 = fabs(u2);
    const int naxes = (ai != 0) + (aj != 0) + (ak != 0);
    /* The rotation between the planes of incidence of two axes, per pair
     * (pair_rotation): cos 2φ, and sin 2φ up to the sign each step gives it. */
    realv c01 = RV(1), s01 = RV(0), c12 = RV(1), s12 = RV(0), c20 = RV(1), s20 = RV(0);
    if (naxes > 1) {
        const realv P2 = (real)2 * (u0 * u1) * u2;
        if (ai && aj) pair_rotation(u0 * u1, u2, P2, &c01, &s01);
        if (aj && ak) pair_rotation(u1 * u2, u0, P2, &c12, &s12);
        if (ak && ai) pair_rotation(u2 * u0, u1, P2, &c20, &s20);
    }
    /* The next crossing per axis, as its distance h along the axis from p
     * (planes m·L, m from 1 upwards for index > 0, from 0 downwards for
     * index < 0); at distance h_a/|u_a| along the path. */
    realv h0 = RV(i > 0 ? LSIZE(0) - p[0] : p[0]);
    realv h1 = RV(j > 0 ? LSIZE(1) - p[1] : p[1]);
    realv h2 = RV(k > 0 ? LSIZE(2) - p[2] : p[2]);
    maskv rem0 = MV(ai), rem1 = MV(aj), rem2 = MV(ak);
    maskv pv0 = MV(0), pv1 = MV(0), pv2 = MV(0);   /* the previous reflection's axis */
    realv v0 = u0, v1 = u1, v2 = u2;   /* the direction along the chain (CHAIN_V) */
#if ROOM
    /* the start of the chain's current leg, and the reflections made so far
     * on each axis (OBST_CHAINS) */
    realv l0 = RV(p[0]), l1 = RV(p[1]), l2 = RV(p[2]);
    maskv k0 = MV(0), k1 = MV(0), k2 = MV(0);
#endif
    for (int rr = 0; rr < order; rr++) {
        maskv isx, isy, isz;
        if (naxes == 1) {
            isx = MV(ai ? -1 : 0), isy = MV(aj ? -1 : 0), isz = MV(ak ? -1 : 0);
        } else {
            /* the nearest crossing: h_a/|u_a| <= h_b/|u_b| as
             * h_a·|u_b| <= h_b·|u_a| (ties: the lower axis) */
            maskv r0 = rem0 > 0, r1 = rem1 > 0, r2 = rem2 > 0;
            maskv x_y = MV(-1), x_z = MV(-1), y_z = MV(-1);
            if (ai && aj) x_y = h0 * a1 <= h1 * a0;
            if (ai && ak) x_z = h0 * a2 <= h2 * a0;
            if (aj && ak) y_z = h1 * a2 <= h2 * a1;
            isx = r0 & (~r1 | x_y) & (~r2 | x_z);
            isy = ~isx & r1 & (~r2 | y_z);
            isz = ~isx & ~isy & r2;
        }
        /* v's reflected component and the side of the face it meets */
        const realv va = select(select(v2, v1, isy), v0, isx);
        const maskv side = va > 0;
#if CONST_MAT
        realv A, B, C;
#if METAL
        realv Sk;
#endif
        if (naxes == 1) {
            fblockv F = ai ? F0 : (aj ? F1 : F2);
            A = F.A, B = F.B, C = F.C;
#if METAL
            Sk = F.S;
#endif
        } else {
            A = select(select(F2.A, F1.A, isy), F0.A, isx);
            B = select(select(F2.B, F1.B, isy), F0.B, isx);
            C = select(select(F2.C, F1.C, isy), F0.C, isx);
#if METAL
            Sk = select(select(F2.S, F1.S, isy), F0.S, isx);
#endif
        }
#else
        maskv fv = select(select(MV(4), MV(2), isy), MV(0), isx) + (side & 1);
        realv af = FACE_SEL(MAT_AM, fv);
        fblockv F = fresnel_v(fmin(fabs(va), RV(1)), FACE_SEL(MAT_N, fv),
                              FACE_SEL(MAT_INVN2, fv));
#if METAL
        /* lanes on a metal face take the complex block (the real one's
         * values there, NaN for n < 1, are dropped by the selection) */
        maskv met = FACE_SEL(METAL_R, fv) == 1;
        F.S = RV(0);
        if (any(met)) {
            fblockv G = fresnel_metal_v(fmin(fabs(va), RV(1)), FACE_SEL(MAT_N, fv),
                                        FACE_SEL(MAT_K, fv));
            F.A = select(F.A, G.A, met);
            F.B = select(F.B, G.B, met);
            F.C = select(F.C, G.C, met);
            F.S = select(F.S, G.S, met);
        }
#endif
        maskv norm = FACE_SEL(MODEL_R, fv) == POLMC_FRESNEL_NORMALIZED;
        if (any(norm)) F = normalize_block(F, FACE_SEL(MAT_RHO_S, fv), norm);
        realv A = F.A, B = F.B, C = F.C;
#if METAL
        realv Sk = F.S;
#endif
#endif
#if ROOM
        if (OBST_CHAINS && any(ok)) {
            /* the reflection point (folded, on its plane): a black disk
             * there, or an obstacle across the leg to it, blocks the chain */
            realv hs = select(select(h2, h1, isy), h0, isx), as = select(select(a2, a1, isy), a0, isx);
            realv t = hs / as;
            realv x0 = unfold_back(p[0] + t * u0, i, k0, LSIZE(0));
            realv x1 = unfold_back(p[1] + t * u1, j, k1, LSIZE(1));
            realv x2 = unfold_back(p[2] + t * u2, k, k2, LSIZE(2));
            x0 = select(x0, select(RV(0), RV(LSIZE(0)), side), isx);
            x1 = select(x1, select(RV(0), RV(LSIZE(1)), side), isy);
            x2 = select(x2, select(RV(0), RV(LSIZE(2)), side), isz);
#if ABSORBING
            ok &= ~(isz & side & in_black_disk_v(x0, x1));
#endif
            ok &= ~blocked_v(l0, l1, l2, x0, x1, x2);
            l0 = x0, l1 = x1, l2 = x2;
        } else if (ABSORBING) {
            maskv on_ceil = isz & side;
            if (any(on_ceil & ok)) {
                realv t2 = h2 / a2;
                realv x0 = fold_v(p[0] + t2 * u0, LSIZE(0));
                realv x1 = fold_v(p[1] + t2 * u1, LSIZE(1));
                ok &= ~(on_ceil & in_black_disk_v(x0, x1));
            }
        }
#else
        if (ABSORBING) {
            /* a reflection inside the black source disk blocks the chain */
            maskv on_ceil = isz & side;
            if (any(on_ceil & ok)) {
                realv t2 = h2 / a2;
                realv x0 = fold_v(p[0] + t2 * u0, LSIZE(0));
                realv x1 = fold_v(p[1] + t2 * u1, LSIZE(1));
                realv dx = x0 - SRC_X, dy = x1 - SRC_Y;
                ok &= ~(on_ceil & (dx * dx + dy * dy <= SRC_R * SRC_R));
            }
        }
#endif
        if (rr > 0 && naxes > 1) {
            /* from the previous reflection's plane into this one's: the
             * pair's rotation where the axis changes, the sign of sin 2φ
             * by the pair's orientation and the parity of rr */
            maskv fwd = (pv0 & isy) | (pv1 & isz) | (pv2 & isx);
            realv cos2, sm;
            if (naxes == 2) {
                maskv turn = (isx & ~pv0) | (isy & ~pv1) | (isz & ~pv2);
                realv pc = (ai && aj) ? c01 : ((aj && ak) ? c12 : c20);
                realv ps = (ai && aj) ? s01 : ((aj && ak) ? s12 : s20);
                cos2 = select(RV(1), pc, turn);
                sm = select(RV(0), ps, turn);
            } else {
                maskv t01 = (pv0 & isy) | (pv1 & isx);
                maskv t12 = (pv1 & isz) | (pv2 & isy);
                maskv t20 = (pv2 & isx) | (pv0 & isz);
                cos2 = select(select(select(RV(1), c20, t20), c12, t12), c01, t01);
                sm = select(select(select(RV(0), s20, t20), s12, t12), s01, t01);
            }
            realv sin2 = select(-sm, sm, fwd);
            if (!(rr & 1)) sin2 = -sin2;
            realv Qr = cos2 * Q + sin2 * U;
            U = -sin2 * Q + cos2 * U;
            Q = Qr;
        }
#if POLSRC
        if (rr == 0 && ps >= 0) {
            /* the source's (q, u) from its frame about u into the first
             * reflection's plane: p̃ = e_a − u_a·u, polmc_reflect_specular's
             * p = s × l up to length and sign (no turn at normal incidence) */
            realv ua = select(select(u2, u1, isy), u0, isx);
            realv p0 = select(RV(0), RV(1), isx) - ua * u0;
            realv p1 = select(RV(0), RV(1), isy) - ua * u1;
            realv p2 = select(RV(0), RV(1), isz) - ua * u2;
            realv s0, s1, s2, c2, s2n;
            src_frame_v(ps, u0, u1, u2, &s0, &s1, &s2);
            turn_v(s0, s1, s2, p0, p1, p2, u0, u1, u2, &c2, &s2n);
            const real q = LUM_R(ps, SR_STOKES), uq = LUM_R(ps, SR_STOKES + 1);
            Q = c2 * q + s2n * uq;
            U = c2 * uq - s2n * q;
        }
#endif
#if EXT
        if (rr == 0 && ev) {
            /* a rough or polarizing-diffuse collision: its pBRDF along the
             * first leg u, about the first reflection's plane p̃ = e_a − u_a·u
             * (as the polarized source's), with its scalar twin */
            realv ua = select(select(u2, u1, isy), u0, isx);
            realv p0 = select(RV(0), RV(1), isx) - ua * u0;
            realv p1 = select(RV(0), RV(1), isy) - ua * u1;
            realv p2 = select(RV(0), RV(1), isz) - ua * u2;
            realv Ie, Qe, Ue, Ve, We;
            ext_eval_v(ev, u0, u1, u2, p0, p1, p2, &Ie, &Qe, &Ue, &Ve, &We SC_PASS);
            I = Ie, Q = Qe, U = Ue, w = We;
#if CARRY_V
            V = Ve;
#endif
        }
#endif
        realv In = A * I + B * Q;
        realv Qn = B * I + A * Q;
        I = In * af;
        Q = Qn * af;
#if METAL
        realv Un = U * C + V * Sk;
        V = (V * C - U * Sk) * af;
        U = Un * af;
#else
        U = (U * C) * af;
#if CARRY_V
        V = (V * C) * af;
#endif
#endif
        w *= af * A;
        pv0 = isx, pv1 = isy, pv2 = isz;
#if ROOM
        if (OBST_CHAINS) k0 -= isx, k1 -= isy, k2 -= isz;   /* a true mask is −1 */
#endif
        if (CHAIN_V) {
            /* flip the reflected component */
            v0 = select(v0, -v0, isx);
            v1 = select(v1, -v1, isy);
            v2 = select(v2, -v2, isz);
        }
        if (rr + 1 < order) {
            /* advance the reflected axis */
            if (naxes > 1) {
                rem0 -= isx & 1, rem1 -= isy & 1, rem2 -= isz & 1;
                if (ai) h0 = select(h0, h0 + LSIZE(0), isx);
                if (aj) h1 = select(h1, h1 + LSIZE(1), isy);
                if (ak) h2 = select(h2, h2 + LSIZE(2), isz);
            } else if (ABSORBING && ak) {
                h2 += LSIZE(2);
            }
            if (OBST_CHAINS && naxes == 1) {
                if (ai) h0 += LSIZE(0);
                if (aj) h1 += LSIZE(1);
                if (!ABSORBING && ak) h2 += LSIZE(2);
            }
        }
    }
#if ROOM
    if (OBST_CHAINS && any(ok)) ok &= ~blocked_v(l0, l1, l2, d->px, d->py, d->pz);
#endif
    /* s̃ of the last reflection: v × e_a with v's a-component not yet
     * flipped, i.e. f × e_a with the final direction f. */
    realv sp0 = select(select(f1, -f2, pv1), RV(0), pv0);
    realv sp1 = select(select(-f0, RV(0), pv1), f2, pv0);
    realv sp2 = select(select(RV(0), f0, pv1), -f1, pv0);
    /* Into the detector frame (METHOD §5.1): from the last reflection's
     * reference p' ∝ p̃ = s̃ × v to e'(v) ∝ ẽ = (1 + cos_d)·r − (r·v)(v − n),
     * both unnormalised: cos 2φ and sin 2φ depend on the ratio of
     * c = p̃·ẽ and s = (p̃ × ẽ)·v = s̃·ẽ only (v = f, the final direction), and on c² + s² for the norm (a
     * division of its own: I·g must not depend on the frame).  (c = ẽ_a
     * analytically, since p̃ = e_a − v_a·v, but that form loses the accuracy
     * of the angle when the last reflection is near normal incidence.)
     * Degenerate only where that reflection is at exactly normal incidence
     * (s̃ = 0): no rotation, as between reflections. */
    realv g, gq, c2n, s2n;
    {
        realv kk = (real)1 + cos_d;
        realv rv = d->rx * f0 + d->ry * f1 + d->rz * f2;
        realv e0 = kk * d->rx - rv * (f0 - d->nx);
        realv e1 = kk * d->ry - rv * (f1 - d->ny);
        realv e2 = kk * d->rz - rv * (f2 - d->nz);
        realv p0 = sp1 * f2 - sp2 * f1, p1 = sp2 * f0 - sp0 * f2, p2 = sp0 * f1 - sp1 * f0;
        realv cc = p0 * e0 + p1 * e1 + p2 * e2;
        realv ss = sp0 * e0 + sp1 * e1 + sp2 * e2;
        realv r2 = cc * cc + ss * ss;
        maskv deg = !(r2 > 0);
        r2 = select(r2, RV(1), deg);
        c2n = select(cc * cc - ss * ss, RV(1), deg);
        s2n = select(2 * cc * ss, RV(0), deg);
        g = cos_p * cos_d / D2;
        gq = g / r2;
    }
    image_term t = { select(RV(0), I * g, ok), select(RV(0), w * g, ok),
                     select(RV(0), (c2n * Q + s2n * U) * gq, ok),
                     select(RV(0), (c2n * U - s2n * Q) * gq, ok) };
#if CARRY_V
    t.v = select(RV(0), V * g, ok);
#endif
    return t;
}

static image_sums image_chains(const real *p, int pa, int pside, real sgn, int em, int ps,
                               const detv *d EV_DECL SC_DECL)
{
    image_sums r = { RV(0), RV(0), RV(0), RV(0), RV(0), RV(0) };
    const int K = KORD;
    /* ILO(a)..IHI(a): the image indices on axis a whose chains reflect only
     * on faces with a > 0 (the others are exactly 0; the host computes the
     * bounds, kernel_scene.c, polmc_ocl_chain_index_bounds()). */
    for (int i = max(-K, ILO(0)); i <= min(K, IHI(0)); i++) {
        int ai = abs(i);
        for (int j = max(-K + ai, ILO(1)); j <= min(K - ai, IHI(1)); j++) {
            int aj = abs(j);
            for (int k = max(-K + ai + aj, ILO(2)); k <= min(K - ai - aj, IHI(2)); k++) {
                int ak = abs(k);
                int order = ai + aj + ak;
                if (order == 0) continue;
                image_term t = image_one(p, pa, pside, sgn, em, ps, i, j, k, d EV_PASS SC_PASS);
                r.pol += t.pol;
                r.sca += t.sca;
                r.q += t.q;
                r.u += t.u;
#if CARRY_V
                r.v += t.v;
#endif
                if (!TAIL && order == K) {
                    r.polK += t.pol;
                    r.scaK += t.sca;
                }
            }
        }
    }
    return r;
}
#endif
