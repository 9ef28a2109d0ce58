/* Reflection optics (METHOD §2–3): the Fresnel blocks of dielectric and
 * absorbing faces, for the transported photon (scalars) and the image
 * chains (detector lanes), the Mueller matrices, and the specular
 * reflection of the photon.  Frames: a Stokes vector (I, Q, U, V) is
 * relative to its reference vector e ⊥ l; the block acts in the
 * s/p frame of the plane of incidence. */

/* The Fresnel block [[A, B, 0, 0], [B, A, 0, 0], [0, 0, C, S], [0, 0, −S, C]]
 * (METHOD §3.2); S only where a face can be a metal. */
typedef struct {
    real A, B, C;
#if METAL
    real S;
#endif
} fblock;

/* The block of a dielectric face from its amplitude ratios r_s, r_p (real
 * for a real index): A = (r_p² + r_s²)/2, B = (r_p² − r_s²)/2, C = r_s·r_p
 * (METHOD §3.2).  Defined once for the photon (specular_block) and for the
 * detector lanes (fresnel_v), which reach r_s and r_p by different
 * roundings (fresnel_v's common denominator); S, where the block has one,
 * is the caller's. */
#define POLMC_FRESNEL_DIELECTRIC(NAME, T, BT)                                              \
    static inline BT NAME(T rs, T rp)                                                      \
    {                                                                                      \
        BT M;                                                                              \
        M.A = (real)0.5 * (rp * rp + rs * rs);                                             \
        M.B = (real)0.5 * (rp * rp - rs * rs);                                             \
        M.C = rs * rp;                                                                     \
        return M;                                                                          \
    }
POLMC_FRESNEL_DIELECTRIC(fresnel_dielectric, real, fblock)

#if METAL
/* The block of an absorbing face, N = n + ik (METHOD §3.2, complex case),
 * in pairs of reals: u = N·cosθ_t = sqrt(N² − sin²θ) on the principal branch
 * (Re u >= 0, Im u >= 0 since Im(N² − sin²θ) = 2nk >= 0: the transmitted
 * wave decays), r_s = (c − u)/(c + u), r_p = (N²c − u)/(N²c + u), then
 * A, B from |r_s|², |r_p|² and C + iS = r_p·conj(r_s).  The square root is
 * the cancellation-free form: t = sqrt((|z| + |x|)/2) is the larger of the
 * two parts and y/(2t) the other.  Defined once for scalars (the transport)
 * and for the detector lanes (the image chains): only arithmetic, sqrt,
 * fabs and ?:, which OpenCL C applies per component to vectors. */
#define POLMC_FRESNEL_METAL(NAME, T, BT)                                                   \
    static inline BT NAME(T c, T n, T k)                                                   \
    {                                                                                      \
        T P = n * n - k * k, Q = 2 * n * k;            /* N² = P + iQ */                   \
        T x = P - ((T)1 - c * c), y = Q;               /* N² − sin²θ */                    \
        T t = sqrt((sqrt(x * x + y * y) + fabs(x)) * (T)0.5);                              \
        T h = t > 0 ? y / (2 * t) : (T)0;                                                  \
        T ua = x >= 0 ? t : h, ub = x >= 0 ? h : t;    /* u */                             \
        /* r_s = (c − u)/(c + u) */                                                        \
        T sa = c - ua, sb = -ub, da = c + ua, db = ub;                                     \
        T is = (T)1 / (da * da + db * db);                                                 \
        T rsa = (sa * da + sb * db) * is, rsb = (sb * da - sa * db) * is;                  \
        /* r_p = (N²c − u)/(N²c + u) */                                                    \
        T pa = P * c - ua, pb = Q * c - ub, ea = P * c + ua, eb = Q * c + ub;              \
        T ip = (T)1 / (ea * ea + eb * eb);                                                 \
        T rpa = (pa * ea + pb * eb) * ip, rpb = (pb * ea - pa * eb) * ip;                  \
        T Rs = rsa * rsa + rsb * rsb, Rp = rpa * rpa + rpb * rpb;                          \
        BT M;                                                                              \
        M.A = (T)0.5 * (Rp + Rs);                                                          \
        M.B = (T)0.5 * (Rp - Rs);                                                          \
        M.C = rpa * rsa + rpb * rsb;                                                       \
        M.S = rpb * rsa - rpa * rsb;                                                       \
        return M;                                                                          \
    }
POLMC_FRESNEL_METAL(fresnel_metal, real, fblock)
#endif

static inline fblock specular_block(int f, real cos_i SC_DECL)
{
    fblock M;
#if METAL
    if (MAT_METAL(f)) {
        M = fresnel_metal(cos_i, MAT_N(f), MAT_K(f));
    } else
#endif
    {
        real n = MAT_N(f);
        real sin2_i = (real)1 - cos_i * cos_i;
        real cos_t = sqrt((real)1 - sin2_i / (n * n));
        real rs = (cos_i - n * cos_t) / (cos_i + n * cos_t);
        real rp = (n * cos_i - cos_t) / (n * cos_i + cos_t);
        M = fresnel_dielectric(rs, rp);
#if METAL
        M.S = 0;
#endif
    }
    if (MAT_MODEL(f) == POLMC_FRESNEL_NORMALIZED) {
        real k = MAT_RHO_S(f) / M.A;
        M.A = MAT_RHO_S(f);
        M.B *= k;
        M.C *= k;
#if METAL
        M.S *= k;
#endif
    }
    return M;
}

/* Stokes vectors of the transported photon are real4 (float4, or double4
 * with POLMC_DOUBLE) and the reflection acts on them as a 4×4 Mueller
 * matrix, rows r[0..3] (METHOD §2–3).  The image chains (the hot loop) keep
 * only the three distinct numbers of the Fresnel block and (I, Q, U) per
 * detector lane; see image_chains(). */
typedef struct { real4 r[4]; } mueller4;

static inline real4 mueller_apply(const mueller4 *M, real4 S)
{
    return (real4)(dot(M->r[0], S), dot(M->r[1], S), dot(M->r[2], S), dot(M->r[3], S));
}

/* R(φ) of METHOD §2 for the turn of the reference vector from e to e2 about
 * l, without trigonometry: c = e·e2, s = (e×e2)·l, normalised by c²+s². */
static inline mueller4 rotation_mueller(const real *e, const real *e2, const real *l)
{
    real ex[3];
    cross3(e, e2, ex);
    real c = dot3(e, e2), s = dot3(ex, l);
    real r = c * c + s * s;
    real c2 = (c * c - s * s) / r, s2 = 2 * c * s / r;
    mueller4 R;
    R.r[0] = (real4)(1, 0, 0, 0);
    R.r[1] = (real4)(0, c2, s2, 0);
    R.r[2] = (real4)(0, -s2, c2, 0);
    R.r[3] = (real4)(0, 0, 0, 1);
    return R;
}

/* M_F of METHOD §3.2 (or its normalised form, §3.3) in the p → p' frame. */
static inline mueller4 fresnel_mueller(fblock F)
{
    mueller4 M;
    M.r[0] = (real4)(F.A, F.B, 0, 0);
    M.r[1] = (real4)(F.B, F.A, 0, 0);
#if METAL
    M.r[2] = (real4)(0, 0, F.C, F.S);
    M.r[3] = (real4)(0, 0, -F.S, F.C);
#else
    M.r[2] = (real4)(0, 0, F.C, 0);
    M.r[3] = (real4)(0, 0, 0, F.C);
#endif
    return M;
}

/* Specular reflection of (l, e, S) with the material of face f on a plane of
 * unit normal N (N·l < 0): the face's own normal, or a microfacet's
 * (rough.cl); returns M[0][0]. */
static inline real reflect_on(int f, const real *N, real *l, real *e, real4 *S SC_DECL)
{
    real cos_i = -dot3(N, l);
    real s[3], p[3], lr[3];
    cross3(l, N, s);
    real ns = sqrt(dot3(s, s));
    if (ns > (real)1e-12) {
        scale3(s, (real)1 / ns);
        cross3(s, l, p);
    } else {
        p[0] = e[0], p[1] = e[1], p[2] = e[2];
        cross3(l, p, s);
    }
    for (int i = 0; i < 3; i++) lr[i] = l[i] + 2 * cos_i * N[i];
    mueller4 R = rotation_mueller(e, p, l);
    fblock F = specular_block(f, cos_i > 1 ? (real)1 : cos_i SC_PASS);
    mueller4 M = fresnel_mueller(F);
    *S = mueller_apply(&M, mueller_apply(&R, *S));
    cross3(s, lr, e);
    scale3(e, (real)1 / sqrt(dot3(e, e)));
    l[0] = lr[0], l[1] = lr[1], l[2] = lr[2];
    return F.A;
}

/* Specular reflection of (l, e, S) on face f (polmc_reflect_specular);
 * returns M[0][0]. */
static inline real reflect_specular(int f, real *l, real *e, real4 *S SC_DECL)
{
    int k = f / 2;
    real sg = (f % 2) ? -1 : 1;
    real N[3] = { k == 0 ? sg : 0, k == 1 ? sg : 0, k == 2 ? sg : 0 };
    return reflect_on(f, N, l, e, S SC_PASS);
}

#if IMAGES || EXT
typedef struct {
    realv A, B, C;
#if METAL
    realv S;
#endif
} fblockv;
POLMC_FRESNEL_DIELECTRIC(fresnel_dielectric_v, realv, fblockv)
#if METAL
POLMC_FRESNEL_METAL(fresnel_metal_v, realv, fblockv)
#endif

/* The Fresnel block for all lanes (specular_block), with one division:
 * r_s = (c − n c_t)/(c + n c_t) and r_p = (n c − c_t)/(n c + c_t) over the
 * common denominator; 1/n² comes from the host.  Rounding differs from the
 * reference's by an ulp or two. */
static inline fblockv fresnel_v(realv cos_i, realv n, realv inv_n2)
{
    realv sin2_i = (real)1 - cos_i * cos_i;
    realv cos_t = sqrt((real)1 - sin2_i * inv_n2);
    realv nct = n * cos_t, nci = n * cos_i;
    realv d1 = cos_i + nct, d2 = nci + cos_t;
    realv inv = (real)1 / (d1 * d2);
    realv rs = ((cos_i - nct) * d2) * inv;
    realv rp = ((nci - cos_t) * d1) * inv;
    return fresnel_dielectric_v(rs, rp);
}

static inline fblockv normalize_block(fblockv M, realv rho_s, maskv norm)
{
    realv kk = rho_s / M.A;
    M.A = select(M.A, rho_s, norm);
    M.B = select(M.B, M.B * kk, norm);
    M.C = select(M.C, M.C * kk, norm);
#if METAL
    M.S = select(M.S, M.S * kk, norm);
#endif
    return M;
}
#endif
