/* The detectors as vector lanes: a scoring work-item scores one chunk of VW
 * detectors (global id 1) for its histories.  The lanes' table, the
 * geometry factor G(p→d) of the local estimate, and the per-lane scores of
 * one history. */

typedef struct {
    realv px, py, pz, nx, ny, nz;
    realv hf[6];   /* Np·(r_d − p) for p on face f: the lane's height over the plane of f */
#if NEAR
    realv nk[6];   /* Ω_f/A_f of the lane's near region on face f, −1: none */
#endif
#if IMAGES || POLSRC || EXT
    realv rx, ry, rz;   /* the polarization frame's reference axis (METHOD §5.1) */
#endif
#if PER_SOURCE
    realv src;   /* the source whose histories the lane scores, −1: all */
#endif
} detv;

/* The geometry factor G(p→d) = cos_p·cos_d/|r_d − p|² of the local
 * estimate from u = r_d − p unnormalised, the detector normal n_d and
 * np = Np·u: cos_p·cos_d = (Np·u)(−n_d·u)/r², so G = (Np·u)(−n_d·u)/(r²)²,
 * one division and no square root (r² down to 1e-19 m², i.e. r ≥ 3e-10 m,
 * keeps (r²)² a normal float), where np > 0 and nd > 0, else 0.  One mask:
 * the clamps fmax(·, 0) give the same product where both are positive and
 * 0 (or −0, which adds as 0) elsewhere; only r² = 0 (then np = nd = 0, and
 * 0/0) needs the select.  ((np > 0) & (nd > 0) & (r2 != 0) as a mask of 16
 * lanes compiled, on AVX2, to packs and unpacks of three compares through
 * bytes.)  Defined once for the detector lanes (RT = realv, NT = realv:
 * geometry_v) and for the history lanes (RT = realh, one detector: NT =
 * real, lanes.cl). */
#define POLMC_GEOMETRY(NAME, RT, NT)                                                       \
    static inline RT NAME(RT ux, RT uy, RT uz, NT nx, NT ny, NT nz, RT np)                 \
    {                                                                                      \
        RT r2 = ux * ux + uy * uy + uz * uz;                                               \
        RT nd = -(nx * ux + ny * uy + nz * uz);                                            \
        return select((RT)(0), (fmax(np, (RT)(0)) * fmax(nd, (RT)(0))) / (r2 * r2), r2 != 0); \
    }
POLMC_GEOMETRY(geometry_u, realv, realv)

/* Np·(r_d − p) for a point p on face f = 2a + side, Np = sgn·e_a: p_a is
 * the plane's coordinate exactly (fly() and the emission put it there), so
 * sgn·(r_d,a − p_a) is a per-lane constant of the face, computed once per
 * chunk with the same two roundings as from the record's p. */
static inline void face_heights(detv *d SC_DECL)
{
    for (int f = 0; f < 6; f++) {
        const int a = f / 2, side = f % 2;
        const real plane = side ? LSIZE(a) : (real)0, sgn = side ? (real)-1 : (real)1;
        const realv ra = a == 0 ? d->px : (a == 1 ? d->py : d->pz);
        d->hf[f] = sgn * (ra - plane);
    }
}

/* G(p→d) for all lanes, p on face f (POLMC_GEOMETRY).  Np·u is the face's
 * height table (face_heights), indexed by f: the face changes from record
 * to record at random, and choosing u's component by the axis, or Np's
 * components, compiled to branches that were mispredicted about half the
 * time.  Rounding differs from the reference's normalised form by an ulp or
 * two. */
static inline realv geometry_v(const real *p, int f, const detv *d)
{
    realv ux = d->px - p[0], uy = d->py - p[1], uz = d->pz - p[2];
    return geometry_u(ux, uy, uz, d->nx, d->ny, d->nz, d->hf[f]);
}

#if NEAR
/* The bounded local estimate near faces (host/physics/near_wall.h; the reference's
 * local_kernel()): a collision at p on face f within ε of the detector, on a
 * face where its near region is not empty, scores the region's mean kernel
 * Ω_f/A_f instead of G.  The image chains keep their kernel (near_wall.h
 * says why).  In the generic kernel ε = 0 gives r² < 0: G itself. */
static inline realv near_v(realv g, const real *p, int f, const detv *d SC_DECL)
{
    realv ux = d->px - p[0], uy = d->py - p[1], uz = d->pz - p[2];
    realv r2 = ux * ux + uy * uy + uz * uz;
    realv nk = d->nk[f];
    return select(g, nk, (r2 < NEAR_EPS2) & (nk >= 0));
}
#endif

typedef struct {
    realv det[POLMC_D_NCHAN];   /* per-lane detector scores of one history */
} dscores;

static inline detv load_lanes(DET_SPACE const real *DET, int chunk SC_DECL)
{
    detv d;
    d.px = DETP(POLMC_DET_POS + 0, chunk), d.py = DETP(POLMC_DET_POS + 1, chunk);
    d.pz = DETP(POLMC_DET_POS + 2, chunk);
    d.nx = DETP(POLMC_DET_NORMAL + 0, chunk), d.ny = DETP(POLMC_DET_NORMAL + 1, chunk);
    d.nz = DETP(POLMC_DET_NORMAL + 2, chunk);
    face_heights(&d SC_PASS);
#if NEAR
    for (int f = 0; f < 6; f++) d.nk[f] = NEARK(f, chunk);
#endif
#if IMAGES || POLSRC || EXT
    d.rx = DETP(POLMC_DET_REF + 0, chunk), d.ry = DETP(POLMC_DET_REF + 1, chunk);
    d.rz = DETP(POLMC_DET_REF + 2, chunk);
#endif
#if PER_SOURCE
    d.src = DETP(POLMC_DET_SRC, chunk);
#endif
    return d;
}

#if POLSRC || EXT
/* cos 2φ and sin 2φ of the turn from the reference vector ∝ (a0, a1, a2)
 * to ∝ (b0, b1, b2), both ⊥ the unit direction v, per lane (METHOD §2:
 * c = a·b, s = (a × b)·v over c² + s²); no turn where c² + s² = 0. */
static inline void turn_v(realv a0, realv a1, realv a2, realv b0, realv b1, realv b2, realv v0,
                          realv v1, realv v2, realv *c2, realv *s2)
{
    realv c = a0 * b0 + a1 * b1 + a2 * b2;
    realv s = (a1 * b2 - a2 * b1) * v0 + (a2 * b0 - a0 * b2) * v1 + (a0 * b1 - a1 * b0) * v2;
    realv r2 = c * c + s * s;
    maskv deg = !(r2 > 0);
    realv ir = (real)1 / select(r2, RV(1), deg);
    *c2 = select((c * c - s * s) * ir, RV(1), deg);
    *s2 = select(2 * c * s * ir, RV(0), deg);
}
#endif
