/* polmc: the photon-history kernels (METHOD §4–7): polmc_trace (one
 * work-item per history: transport, face and global tallies, collision
 * records), polmc_score (records × detector chunks) and polmc_histories (the
 * fused path: trace and score in one pass); see "one history" below.
 *
 * The host prepends a generated prelude of #defines (see engine_opencl.c,
 * build_prelude()):
 *   POLMC_DOUBLE   0/1   arithmetic in float or double (needs cl_khr_fp64)
 *   POLMC_GENERIC  0/1   1: the unspecialised kernel, every scene value read
 *                        from the parameter buffers at run time
 *   VW             4/8/16  detectors per vector (one lane per detector)
 *   DET_SPACE      __constant when the detector table fits the device's
 *                  constant buffer (else __global, the default)
 *   POLMC_REC_SOA  0/1   the records' layout (1 on GPUs: coalesced)
 *   P_*, IP_*      layout of the parameter buffers (generic kernel)
 * and, for the specialised kernel (METHOD §9), the scene as constants:
 *   S_NDET, S_NCHUNK, S_HAS_SPEC (some a > 0: Fresnel / polarization code),
 *   S_IMAGES (image chains: some a > 0 and K > 0 or the tail on), S_K,
 *   S_TAIL (the stochastic image tail, include/polmc/image_tail.h),
 *   S_ILO0..2, S_IHI0..2 (the image indices whose chains reflect on
 *   specular faces only), S_CONST_MAT (all faces share one material),
 *   S_METAL (some specular face has a complex index, k > 0: the complex
 *   Fresnel code and V in the image chains; 0 compiles none of it),
 *   S_ABSORBING, room, source, w_min, areas, materials; S_NEAR (the bounded
 *   local estimate near faces, estimator.near_wall_radius > 0 with some near
 *   region not empty) and S_NEAR_EPS2 (ε²).  The detector positions and
 *   normals (rows 0–5), the near regions' mean kernels Ω_f/A_f per face and
 *   lane (−1 where empty; rows 6–11) and the polarization frames' reference
 *   axes (rows 12–14) and the high-score tail's thresholds τ (row 15, NaN
 *   where a lane counts nothing; include/polmc/tail_bins.h) are rows of the
 *   buffer DET in both kernels.
 * Everything else is common code, so that the specialised and the generic
 * kernels perform the same floating-point operations in the same order and
 * give bitwise identical scores (the specialisation only removes code whose
 * result is known: a·x with a = 0, chains through a = 0, loops over K = 0).
 *
 * The kernel mirrors the reference engine (host/engines/reference/engine_reference.c,
 * host/physics/images.c, host/physics/mueller.c) step by step: the same random draws for the
 * same purposes, the same scoring order, the same roulette.  It traces with
 * unit source flux; the host multiplies the tallies by Φ (sums) and Φ²
 * (squares and cross moments).
 *
 * Detectors are vector lanes: a scoring work-item scores one chunk of VW
 * detectors (global id 1) for its histories.
 *
 * Accumulation (why fixed point, why it is exact and deterministic):
 * every per-history score x of slot s becomes the integer X = rint(x·2^E_s)
 * (E_s chosen by the host, see engine_opencl.c, choose_scales()), held as a
 * 128-bit two's complement (lo, hi) pair; work-items add their histories'
 * integers privately and then atomically (atom_add on ulong, carry into the
 * high word) into the global buffer.  Integer addition is associative, so the
 * result does not depend on the local size, on how many histories a
 * work-item takes, on the launch split or on the order the atomics land in:
 * bitwise identical tallies.  Sums: the unit 2^-E_s is 2^-64 of the bound
 * 2^e on one contribution, finer than the ulp of any float score above
 * 2^-40·2^e; smaller scores are rounded to the unit (error <= 2^(e−65) per
 * history).  Squares and the cross slot have two ranges each
 * (acc_sq): a fine unit 2^-72 of a typical square of the room (at most 2^84
 * times finer than the worst-case unit) for every square below 2^XLIM fine
 * units, and the worst-case unit for the rare larger ones, which are then
 * >= 2^24 coarse units.  So every float square of >= 2^24 fine units (2^-48
 * of a typical square, for a detector down to ~3e-6 of the room's size from
 * a face; at h = 9.5e-7 in the unit room the fine unit is 2^-67) is
 * converted exactly, smaller ones are rounded to half a fine unit, and no
 * square can overflow its range unseen.  The accumulated integers are the exact sums of the
 * converted per-history scores (no accumulation error at 10^9 histories or
 * any other N).  A history whose scaled score is not finite or exceeds the
 * range the host guaranteed (|X| >= 2^POLMC_XLIM, in the coarse range for
 * squares) is counted in cnt[0] and not added; the host turns that into an
 * error, so nothing saturates silently.
 */
#pragma OPENCL FP_CONTRACT OFF
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable
#if POLMC_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#endif

#include "polmc/rng_layout.h"
#include "polmc/image_tail.h"
#include "polmc/tail_bins.h"
#include "polmc/groups.h"
#include "polmc/cl_layout.h"

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)

#if POLMC_DOUBLE
typedef double real;
typedef CAT(double, VW) realv;
typedef CAT(long, VW) maskv;      /* what comparisons of realv return */
#define CONVERT_REALV CAT(convert_double, VW)
#define R_PI 3.14159265358979323846
#define R_HUGE HUGE_VAL
#define R_INT_EDGE 0x1p52   /* reals from here up are integers */
/* The reference's u = ((x >> 8) + 0.5)·2^-24, exact in double. */
static inline real u01(uint x) { return ((real)(x >> 8) + 0.5) * (1.0 / 16777216.0); }
#else
typedef float real;
typedef CAT(float, VW) realv;
typedef CAT(int, VW) maskv;
#define CONVERT_REALV CAT(convert_float, VW)
#define R_PI M_PI_F
#define R_HUGE HUGE_VALF
#define R_INT_EDGE 0x1p23f
/* rng_layout.h's float mapping: 24 bits, rounded above 1/2 (where
 * (2m+1)·2^-25 needs 25 significant bits) and clamped to 0x1.fffffep-1f so
 * that u is never 0 or 1 (METHOD §7). */
#define u01 polmc_u01
#endif
typedef CAT(long, VW) longv;
typedef CAT(ulong, VW) ulongv;
#define VLOAD CAT(vload, VW)
#define VSTORE CAT(vstore, VW)
#define RV(x) ((realv)(x))
#define MV(x) ((maskv)(x))

/* ---- scene access: constants (specialised) or parameter buffers (generic) ---- */
#if POLMC_GENERIC
#define HAS_SPEC 1
#define IMAGES 1
#define NDET (IP[IP_NDET])
#define NCHUNK ((int)get_global_size(1))
#define KORD (IP[IP_K])
#define ABSORBING (IP[IP_ABSORBING])
#define LSIZE(k) (P[P_L + (k)])
#define SRC_X (P[P_SRC + 0])
#define SRC_Y (P[P_SRC + 1])
#define SRC_R (P[P_SRC + 2])
#define W_MIN (P[P_WMIN])
#define AREA(f) (P[P_AREA + (f)])
#define MAT_A(f) (P[P_A + (f)])
#define MAT_RHO_D(f) (P[P_RHO_D + (f)])
#define MAT_DR(f) (P[P_DR + (f)])
#define MAT_KD(f) (P[P_KD + (f)])
#define MAT_N(f) (P[P_N + (f)])
#define MAT_INVN2(f) (P[P_INVN2 + (f)])
#define MAT_RHO_S(f) (P[P_RHO_S + (f)])
#define MAT_MODEL(f) (IP[IP_MODEL + (f)])
#define MAT_T(f) ((uint)IP[IP_T + (f)])
#define METAL 1
#define MAT_K(f) (P[P_K + (f)])
#define MAT_METAL(f) (IP[IP_METAL + (f)])
#define CONST_MAT 0
#define DETP(q, c) VLOAD(0, DET + ((q) * NCHUNK + (c)) * VW)
#define NEAR 1
#define NEAR_EPS2 (P[P_NEAR_EPS2])
#define ILO(a) (-(1 << 30))   /* no bound: every chain is computed */
#define IHI(a) (1 << 30)
#define TAIL (IP[IP_TAIL])
#define NEARK(f, c) DETP(POLMC_DET_NEAR + (f), c)
#else
#define HAS_SPEC S_HAS_SPEC
#define IMAGES S_IMAGES
#define NDET S_NDET
#define NCHUNK S_NCHUNK
#define KORD S_K
#define ABSORBING S_ABSORBING
#define LSIZE(k) ((k) == 0 ? S_LX : (k) == 1 ? S_LY : S_LZ)
#define SRC_X S_SRC_X
#define SRC_Y S_SRC_Y
#define SRC_R S_SRC_R
#define W_MIN S_WMIN
#define AREA(f) (S_AREA[f])
#define CONST_MAT S_CONST_MAT
#if S_CONST_MAT
#define MAT_A(f) S_M_A
#define MAT_RHO_D(f) S_M_RHO_D
#define MAT_DR(f) S_M_DR
#define MAT_KD(f) S_M_KD
#define MAT_N(f) S_M_N
#define MAT_INVN2(f) S_M_INVN2
#define MAT_RHO_S(f) S_M_RHO_S
#define MAT_MODEL(f) S_M_MODEL
#define MAT_T(f) S_M_T
#if S_METAL
#define MAT_K(f) S_M_K
#define MAT_METAL(f) S_M_METAL
#endif
#else
#define MAT_A(f) (S_MA[f])
#define MAT_RHO_D(f) (S_MRHO_D[f])
#define MAT_DR(f) (S_MDR[f])
#define MAT_KD(f) (S_MKD[f])
#define MAT_N(f) (S_MN[f])
#define MAT_INVN2(f) (S_MINVN2[f])
#define MAT_RHO_S(f) (S_MRHO_S[f])
#define MAT_MODEL(f) (S_MMODEL[f])
#define MAT_T(f) (S_MT[f])
#if S_METAL
#define MAT_K(f) (S_MK[f])
#define MAT_METAL(f) (S_MMETAL[f])
#endif
#endif
#define METAL S_METAL
#define DETP(q, c) VLOAD(0, DET + ((q) * NCHUNK + (c)) * VW)
#define NEAR S_NEAR
#define TAIL S_TAIL
#define ILO(a) ((a) == 0 ? S_ILO0 : (a) == 1 ? S_ILO1 : S_ILO2)
#define IHI(a) ((a) == 0 ? S_IHI0 : (a) == 1 ? S_IHI1 : S_IHI2)
#if S_NEAR
#define NEAR_EPS2 S_NEAR_EPS2
#define NEARK(f, c) DETP(POLMC_DET_NEAR + (f), c)
#endif
#endif
/* Where the detector table lives: __constant when it fits the device's
 * constant buffer (the host queries CL_DEVICE_MAX_CONSTANT_BUFFER_SIZE and
 * defines DET_SPACE), else __global. */
#ifndef DET_SPACE
#define DET_SPACE __global
#endif

/* The generic kernel reads the scene from P (reals) and IP (ints); every
 * function that touches the scene takes them along. */
#if POLMC_GENERIC
#define SC_DECL , __constant real *P, __constant int *IP
#define SC_PASS , P, IP
#else
#define SC_DECL
#define SC_PASS
#endif

/* The channels, the face/global block and the buffer layouts are the
 * host's by definition: include/polmc/channels.h, include/polmc/cl_layout.h.
 * The block's global channels by their index in it: */
#define FG_ABS_POL POLMC_FG_GLOBAL(POLMC_G_ABS_POL)
#define FG_ABS_SCA POLMC_FG_GLOBAL(POLMC_G_ABS_SCA)
#define FG_EVENTS POLMC_FG_GLOBAL(POLMC_G_EVENTS)

/* Channels the kernel computes; the host fills in the others (SCA = POL
 * when no face is specular, images and Q, U, V 0 without image code).
 * V: a chain starts unpolarized, and a dielectric's block has a real
 * C = r_s·r_p acting on U and V alike, so without a metal V stays exactly 0
 * and is not carried; a metal's block (S ≠ 0) turns U into V, and
 * image_one() carries it (METAL). */
#define ACT_SCA HAS_SPEC
#define ACT_IMG IMAGES
#define ACT_V METAL

#if POLMC_DOUBLE
typedef double4 real4;
#else
typedef float4 real4;
#endif

typedef struct {
    real x[3], l[3], e[3];
    real4 S;     /* Stokes vector (I, Q, U, V) relative to e (METHOD §2) */
    real w;      /* the scalar companion weight (METHOD §6) */
} photon;

/* ---- small helpers (mirroring host/physics/vec3.h and host/physics/mueller.c) ---------------- */

static inline real dot3(const real *a, const real *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static inline void cross3(const real *a, const real *b, real *o)
{
    real x = a[1] * b[2] - a[2] * b[1];
    real y = a[2] * b[0] - a[0] * b[2];
    real z = a[0] * b[1] - a[1] * b[0];
    o[0] = x, o[1] = y, o[2] = z;
}

static inline void scale3(real *a, real k) { a[0] *= k, a[1] *= k, a[2] *= k; }

static inline void any_perpendicular(const real *l, real *e)
{
    real a0 = fabs(l[0]), a1 = fabs(l[1]), a2 = fabs(l[2]);
    int k = (a0 <= a1 && a0 <= a2) ? 0 : (a1 <= a2 ? 1 : 2);
    real ax[3] = { k == 0, k == 1, k == 2 };
    cross3(l, ax, e);
    scale3(e, (real)1 / sqrt(dot3(e, e)));
}

/* Cosine-distributed direction about ±e_k (METHOD §7). */
/* The azimuth's cosine and sine are cospi/sinpi of 2u, whose argument
 * reduction is exact (sincos(2πu) needs a general reduction, and 2π·u is
 * rounded first); the components are written by selection rather than by
 * a computed index, so that l stays in registers. */
static inline void cosine_direction(int k, real sign, real u_cos, real u_az, real *l)
{
    real ct = sqrt(u_cos), st = sqrt((real)1 - u_cos);
    real c = cospi(2 * u_az), s = sinpi(2 * u_az);
    real n = sign * ct, t1 = st * c, t2 = st * s;   /* along e_k, e_(k+1)%3, e_(k+2)%3 */
    l[0] = k == 0 ? n : (k == 2 ? t1 : t2);
    l[1] = k == 1 ? n : (k == 0 ? t1 : t2);
    l[2] = k == 2 ? n : (k == 1 ? t1 : t2);
}

/* The Fresnel block [[A, B, 0, 0], [B, A, 0, 0], [0, 0, C, S], [0, 0, −S, C]]
 * (METHOD §3.2); S only where a face can be a metal. */
typedef struct {
    real A, B, C;
#if METAL
    real S;
#endif
} fblock;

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
        M.A = (real)0.5 * (rp * rp + rs * rs);
        M.B = (real)0.5 * (rp * rp - rs * rs);
        M.C = rs * rp;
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

/* Specular reflection of (l, e, S) on face f (polmc_reflect_specular);
 * returns M[0][0]. */
static inline real reflect_specular(int f, real *l, real *e, real4 *S SC_DECL)
{
    int k = f / 2;
    real sg = (f % 2) ? -1 : 1;
    real N[3] = { k == 0 ? sg : 0, k == 1 ? sg : 0, k == 2 ? sg : 0 };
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

/* ---- detectors as vector lanes ------------------------------------------------- */

typedef struct {
    realv px, py, pz, nx, ny, nz;
    realv hf[6];   /* Np·(r_d − p) for p on face f: the lane's height over the plane of f */
#if NEAR
    realv nk[6];   /* Ω_f/A_f of the lane's near region on face f, −1: none */
#endif
#if IMAGES
    realv rx, ry, rz;   /* the polarization frame's reference axis (METHOD §5.1) */
#endif
} detv;

/* (np·nd)/(r2·r2) where np > 0 and nd > 0, else 0, with one mask: the
 * clamps fmax(·, 0) give the same product where both are positive and 0
 * (or −0, which adds as 0) elsewhere; only r2 = 0 (then np = nd = 0, and
 * 0/0) needs the select.  ((np > 0) & (nd > 0) & (r2 != 0) as a mask of 16
 * lanes compiled, on AVX2, to packs and unpacks of three compares through
 * bytes.) */
static inline realv g_clamped(realv np, realv nd, realv r2)
{
    return select(RV(0), (fmax(np, RV(0)) * fmax(nd, RV(0))) / (r2 * r2), r2 != 0);
}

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

/* G(p→d) = cos_p·cos_d/|r_d − p|² for all lanes, p on face f with normal Np.
 * With u = r_d − p unnormalised, cos_p·cos_d = (Np·u)(−n_d·u)/r², so
 * G = (Np·u)(−n_d·u)/(r²)²: one division and no square root (the hot loop
 * of the scoring; r² down to 1e-19 m², i.e. r ≥ 3e-10 m, keeps (r²)² a
 * normal float).  Np·u is the face's height table (face_heights), indexed
 * by f: the face changes from record to record at random, and choosing u's
 * component by the axis, or Np's components, compiled to branches that were
 * mispredicted about half the time.  Rounding differs from the reference's
 * normalised form by an ulp or two. */
static inline realv geometry_v(const real *p, int f, const detv *d)
{
    realv ux = d->px - p[0], uy = d->py - p[1], uz = d->pz - p[2];
    realv r2 = ux * ux + uy * uy + uz * uz;
    realv nd = -(d->nx * ux + d->ny * uy + d->nz * uz);
    return g_clamped(d->hf[f], nd, r2);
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
#if METAL
    realv v;
#endif
} image_sums;
typedef struct {
    realv A, B, C;
#if METAL
    realv S;
#endif
} fblockv;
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
    fblockv M;
    M.A = (real)0.5 * (rp * rp + rs * rs);
    M.B = (real)0.5 * (rp * rp - rs * rs);
    M.C = rs * rp;
    return M;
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
 * (METAL) the block's S turns U into V and back, and V joins the state. */
typedef struct {
    realv pol, sca, q, u;   /* I, the scalar weight, Q and U in the detector frame */
#if METAL
    realv v;                /* V: no rotation changes it */
#endif
} image_term;

/* The chain of image (i, j, k), 1 <= |i|+|j|+|k| = order, from p (on face
 * axis pa, plane side pside, normal sgn·e_a) to all lanes: chain·cos_p·cos_d/D²
 * for the polarized and the scalar weight (polmc_image_chain_one); 0 in the
 * lanes where the image is behind p, the detector does not face it, the
 * crossing count is wrong or the black disk blocks it. */
static inline image_term image_one(const real *p, int pa, int pside, real sgn, int i, int j, int k,
                                   const detv *d SC_DECL)
{
    const image_term z = { RV(0), RV(0), RV(0), RV(0) };
    int ai = abs(i), aj = abs(j), ak = abs(k);
    int order = ai + aj + ak;
    int idx[3] = { i, j, k };
    /* Behind the emitter for every detector: the reference skips
     * these by cos_p <= 0 (p lies exactly on its plane). */
    if (pside == 0 ? idx[pa] < 0 : idx[pa] > 0) return z;
    realv q0 = image_coord_v(i, LSIZE(0), d->px);
    realv q1 = image_coord_v(j, LSIZE(1), d->py);
    realv q2 = image_coord_v(k, LSIZE(2), d->pz);
    realv u0 = q0 - p[0], u1 = q1 - p[1], u2 = q2 - p[2];
    /* A quick look before the square root: no detector is in
     * front of p, or none faces the final direction (signs of the
     * unnormalised vectors; the exact test follows). */
    {
        realv e0 = (ai & 1) ? -u0 : u0, e1 = (aj & 1) ? -u1 : u1, e2 = (ak & 1) ? -u2 : u2;
        maskv pre = (sgn * (pa == 0 ? u0 : (pa == 1 ? u1 : u2)) > 0) &
                    (d->nx * e0 + d->ny * e1 + d->nz * e2 < 0);
        if (!any(pre)) return z;
    }
    realv D2 = u0 * u0 + u1 * u1 + u2 * u2, D = sqrt(D2);
    realv invD = (real)1 / D;
    u0 *= invD, u1 *= invD, u2 *= invD;
    realv cos_p = sgn * (pa == 0 ? u0 : (pa == 1 ? u1 : u2));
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
    const real af = MAT_A(0);
#endif
    /* Follow the chain in every lane. */
    realv I = RV(1), Q = RV(0), U = RV(0), w = RV(1);
#if METAL
    realv V = RV(0);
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
#if !CONST_MAT || POLMC_GENERIC || S_ABSORBING
    realv v0 = u0, v1 = u1, v2 = u2;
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
        realv va = select(select(v2, v1, isy), v0, isx);
        maskv side = va > 0;
        maskv fv = select(select(MV(4), MV(2), isy), MV(0), isx) + (side & 1);
        realv af = FACE_SEL(MAT_A, fv);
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
#if POLMC_GENERIC || S_ABSORBING
        if (ABSORBING) {
            /* a reflection inside the black source disk blocks the chain */
#if CONST_MAT
            maskv side = select(select(v2, v1, isy), v0, isx) > 0;
#endif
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
#endif
        w *= af * A;
        pv0 = isx, pv1 = isy, pv2 = isz;
#if !CONST_MAT || POLMC_GENERIC || S_ABSORBING
        /* flip the reflected component */
        v0 = select(v0, -v0, isx);
        v1 = select(v1, -v1, isy);
        v2 = select(v2, -v2, isz);
#endif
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
        }
    }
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
#if METAL
    t.v = select(RV(0), V * g, ok);
#endif
    return t;
}

static image_sums image_chains(const real *p, int pa, int pside, real sgn, const detv *d SC_DECL)
{
    image_sums r = { RV(0), RV(0), RV(0), RV(0), RV(0), RV(0) };
    const int K = KORD;
    /* ILO(a)..IHI(a): the image indices on axis a whose chains reflect only
     * on faces with a > 0 (the others are exactly 0; the host computes the
     * bounds, engine_opencl.c chain_index_bounds()). */
    for (int i = max(-K, ILO(0)); i <= min(K, IHI(0)); i++) {
        int ai = abs(i);
        for (int j = max(-K + ai, ILO(1)); j <= min(K - ai, IHI(1)); j++) {
            int aj = abs(j);
            for (int k = max(-K + ai + aj, ILO(2)); k <= min(K - ai - aj, IHI(2)); k++) {
                int ak = abs(k);
                int order = ai + aj + ak;
                if (order == 0) continue;
                image_term t = image_one(p, pa, pside, sgn, i, j, k, d SC_PASS);
                r.pol += t.pol;
                r.sca += t.sca;
                r.q += t.q;
                r.u += t.u;
#if METAL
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

/* ---- fixed-point accumulation ----------------------------------------------- */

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
 * comment of engine_opencl.c).
 *
 * POS(lo, hi, Y): adds rint(Y·2^64) for Y >= 0 (and < 2^63) without a
 * branch: h = floor(Y), taken by truncation to an integer (one conversion
 * where a vector floor is emulated) and back — the integer part of a float
 * is a float, so h is exact — and l = (Y − h)·2^64 < 2^64 − 2^11 (a float's
 * fractional part scaled by a power of two), so rint(l) does not wrap.
 *
 * SQ(flo, fhi, clo, chi, x2, sf, sc, bad): a squared score x2 >= 0 (x²,
 * (x_pol − x_sca)²) in two exact ranges (engine_opencl.c, choose_scales()).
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
 * by lane: AVX2 has no such instruction; README "Performance").  rint(X),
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

/* ---- one history ----------------------------------------------------------------
 *
 * The engine runs in two passes over a launch of histories (engine_opencl.c):
 *   polmc_trace: one work-item per history follows the photon (emission,
 *     flights, reflections, roulette), tallies the face and global channels
 *     and writes one collision record per scoring event (the emission point
 *     and every collision with a non-zero diffuse emitter factor): position,
 *     face, the emitter factors of the polarized and the scalar weight, and
 *     the event number (the image tail's random block);
 *   polmc_score: work-item (history block, detector chunk) reads the records
 *     of its histories and scores them for its VW detector lanes: the direct
 *     and local estimates and the image chains, per history, then the exact
 *     fixed-point sums of x and x².
 * So the path is traced once, whatever the number of detectors, and scoring
 * runs over records with control flow that is uniform across the lanes.  A
 * history with more scoring events than the record capacity is marked by
 * polmc_trace and scored by polmc_histories, which traces it again and scores
 * on the way, for every chunk: the same events, in the same order, through
 * the same score_event(), so its scores are bitwise those the records would
 * give (tested with a capacity of 1 record). */

typedef struct {
    realv det[POLMC_D_NCHAN];   /* per-lane detector scores of one history */
} dscores;

typedef struct {
    real fg[POLMC_FG_NCHAN];    /* face channels f*4+c, then global ABS_POL, ABS_SCA (EVENTS unused) */
    long events;
    int capped;
} fscores;

#if POLMC_GENERIC
#define MAX_EVENTS maxev
#else
#define MAX_EVENTS ((long)S_MAX_EVENTS)
#endif

/* The stream of the scoring event being scored (the image tail's draws):
 * the history, its event number (0 the emission) and the tail's threshold
 * table (include/polmc/image_tail.h). */
typedef struct {
    ulong seed, index;
    uint event;
} event_id;
#define TT_DECL , __constant uint *TT
#define TT_PASS , TT

/* The image chains from p with the emitter factors f_pol, f_sca: orders
 * 1..K exactly, then, with the stochastic series (TAIL), one image of order
 * n > K drawn from block POLMC_TAIL_BLOCK + event, times its weight W, the
 * same image for every lane (the reference's score_images).  The IMGK
 * channels get order K, or the drawn tail. */
static inline void add_images(const real *p, int pa, int pside, real sgn, real f_pol, real f_sca,
                              const detv *d, dscores *x, event_id id TT_DECL SC_DECL)
{
#if IMAGES
    if (f_pol == 0 && f_sca == 0) return;
    if (KORD > 0) {
        image_sums is = image_chains(p, pa, pside, sgn, d SC_PASS);
        x->det[POLMC_D_IMG_POL] += f_pol * is.pol;
        x->det[POLMC_D_IMG_SCA] += f_sca * is.sca;
        x->det[POLMC_D_Q] += f_pol * is.q;
        x->det[POLMC_D_U] += f_pol * is.u;
#if METAL
        x->det[POLMC_D_V] += f_pol * is.v;
#endif
        if (!TAIL) {
            x->det[POLMC_D_IMGK_POL] += f_pol * is.polK;
            x->det[POLMC_D_IMGK_SCA] += f_sca * is.scaK;
        }
    }
    if (TAIL) {
        philox4x32_ctr_t v = polmc_rng_block(id.seed, id.index, POLMC_TAIL_BLOCK + id.event);
        int M = polmc_tail_order(polmc_tail_m(v.v[POLMC_TAIL_WORD_ORDER]), TT);
        uint n = (uint)KORD + 1u + (uint)M;
        uint C = polmc_tail_count(n);
        uint t = polmc_tail_pick(polmc_tail_m(v.v[POLMC_TAIL_WORD_IMAGE]), C);
        uint kt = polmc_tail_kt(t, C);
        int idx[3];
        polmc_tail_image(n, t, pa, pside ? -1 : 1, idx);
        /* a chain through a face with a = 0 is exactly 0 (left out: x + 0 = x) */
        int live = 1;
        for (int a = 0; a < 3; a++) live &= idx[a] >= ILO(a) && idx[a] <= IHI(a);
        if (live) {
            real W = ((real)16777216 / (real)(TT[M] - TT[M + 1])) * ((real)16777216 / (real)kt);
            image_term it = image_one(p, pa, pside, sgn, idx[0], idx[1], idx[2], d SC_PASS);
            realv sp = f_pol * (W * it.pol), ss = f_sca * (W * it.sca);
            x->det[POLMC_D_IMG_POL] += sp;
            x->det[POLMC_D_IMG_SCA] += ss;
            x->det[POLMC_D_IMGK_POL] += sp;
            x->det[POLMC_D_IMGK_SCA] += ss;
            x->det[POLMC_D_Q] += f_pol * (W * it.q);
            x->det[POLMC_D_U] += f_pol * (W * it.u);
#if METAL
            x->det[POLMC_D_V] += f_pol * (W * it.v);
#endif
        }
    }
#endif
}

/* One scoring event for all lanes: the emission point (event 0: the direct
 * estimate, emitter factor 1/π) or a collision on `face` (the local
 * estimate through the diffuse part, factors kd·I and kd·w), then the image
 * chains from it.  The one function both the record path and the fused path
 * call, so that they give bitwise the same scores. */
static inline void score_event(const real *p, int face, event_id id, real fp, real fs,
                               const detv *d, dscores *x TT_DECL SC_DECL)
{
    const int emission = id.event == 0;
    int k = face / 2, side = face % 2;
    real sgn = side ? -1 : 1;
    realv g = geometry_v(p, face, d);
    if (emission) {
        x->det[POLMC_D_DIRECT] += fp * g;
    } else {
#if NEAR
        g = near_v(g, p, face, d SC_PASS);
#endif
        x->det[POLMC_D_DIF_POL] += fp * g;
        x->det[POLMC_D_DIF_SCA] += fs * g;
    }
    add_images(p, k, side, sgn, fp, fs, d, x, id TT_PASS SC_PASS);
}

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

/* Collision records of a launch.  On a GPU (POLMC_REC_SOA 1) a structure
 * of arrays with the history fastest, so that neighbouring work-items
 * (histories) touch neighbouring words: field q of record r of launch
 * history h at REC[(r·POLMC_REC_FIELDS + q)·nh + h], its event number at
 * TAG[r·nh + h].  On a CPU each history's records are contiguous (one
 * work-item reads and writes them in sequence, and strides of nh words would
 * cost a cache line, and a TLB entry, per word):
 * REC[(h·cap + r)·POLMC_REC_FIELDS + q], TAG[h·cap + r]. */
#define POLMC_REC_FIELDS 6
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
#define SCORING_EVENT(P_, FACE_, FP_, FS_, EV_)                                            \
    do {                                                                                   \
        if (mode == MODE_FUSED) {                                                          \
            event_id id_ = { seed, index, (uint)(EV_) };                                   \
            score_event(P_, FACE_, id_, FP_, FS_, d, xd TT_PASS SC_PASS);                  \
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
    {
        philox4x32_ctr_t r = polmc_rng_block(seed, index, 0);
        real rr = SRC_R * sqrt(u01(r.v[POLMC_EMIT_RADIUS]));
        real ua = u01(r.v[POLMC_EMIT_ANGLE]);
        real ca = cospi(2 * ua), sa = sinpi(2 * ua);
        ph.x[0] = SRC_X + rr * ca;
        ph.x[1] = SRC_Y + rr * sa;
        ph.x[2] = LSIZE(2);
        cosine_direction(2, -1, u01(r.v[POLMC_EMIT_COS]), u01(r.v[POLMC_EMIT_AZIMUTH]), ph.l);
        any_perpendicular(ph.l, ph.e);
        ph.S = (real4)(1, 0, 0, 0);
        ph.w = 1;
        SCORING_EVENT(ph.x, POLMC_CEILING, (real)1 / R_PI, (real)1 / R_PI, 0);
    }

    const real w_min = W_MIN;
    long events = 0;
    for (;;) {
        if (events >= MAX_EVENTS) { xf->capped = 1; break; }
        int face = fly(&ph SC_PASS);
        events++;
        philox4x32_ctr_t r = polmc_rng_block(seed, index, (uint)events);
        int k = face / 2, side = face % 2;
        real A = AREA(face);
        real I = ph.S.x;
#if HAS_SPEC
        real w = ph.w;
#else
        real w = I;   /* no specular face: the scalar weight is I */
#endif
#if POLMC_GENERIC || S_ABSORBING
        if (ABSORBING && face == POLMC_CEILING) {
            real dx = ph.x[0] - SRC_X, dy = ph.x[1] - SRC_Y;
            if (dx * dx + dy * dy <= SRC_R * SRC_R) {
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
#endif
        real a = MAT_A(face);
        /* The specular outcome, needed by the absorbed flux even when the
         * diffuse branch is taken; with a = 0 its terms a·x vanish and it is
         * not computed. */
        photon spec = ph;
        real spec_I = 0, spec_w = 0;
#if HAS_SPEC
        if (a > 0) {
            spec.w *= reflect_specular(face, spec.l, spec.e, &spec.S SC_PASS);
            spec_I = spec.S.x;
            spec_w = spec.w;
        }
#endif
        /* Scoring with the incoming S (score_collision). */
        xf->fg[POLMC_FG_FACE(face, POLMC_F_INC_POL)] += I / A;
        xf->fg[POLMC_FG_FACE(face, POLMC_F_INC_SCA)] += w / A;
        real abs_pol = I - (a * spec_I + MAT_DR(face) * I);
        real abs_sca = w - (a * spec_w + MAT_DR(face) * w);
        xf->fg[POLMC_FG_FACE(face, POLMC_F_ABS_POL)] += abs_pol;
        xf->fg[POLMC_FG_FACE(face, POLMC_F_ABS_SCA)] += abs_sca;
        xf->fg[FG_ABS_POL] += abs_pol;
        xf->fg[FG_ABS_SCA] += abs_sca;
        real kd = MAT_KD(face);
        real fp = kd * I, fs = kd * w;
        if (fp != 0 || fs != 0) SCORING_EVENT(ph.x, face, fp, fs, events);

        /* Reflection: specular iff u0 < a, decided on the integer m = x >> 8
         * so that it is exactly the reference's double comparison
         * ((m + 0.5)·2^-24 < a  <=>  m < T, T from the host). */
        real sgn = side ? -1 : 1;
#if HAS_SPEC
        if ((r.v[POLMC_HIT_SPECULAR] >> 8) < MAT_T(face)) {
            ph = spec;
        } else
#endif
        {
            cosine_direction(k, sgn, u01(r.v[POLMC_HIT_COS]), u01(r.v[POLMC_HIT_AZIMUTH]), ph.l);
            any_perpendicular(ph.l, ph.e);
            ph.S = (real4)(ph.S.x * MAT_RHO_D(face), 0, 0, 0);
            ph.w *= MAT_RHO_D(face);
        }
        /* Russian roulette on max(I, w); both weights share the decision. */
#if HAS_SPEC
        real wr = fmax(ph.S.x, ph.w);
#else
        real wr = ph.S.x;
#endif
        if (!(wr >= w_min)) {
            real pr = wr / w_min;
            if (!(u01(r.v[POLMC_HIT_ROULETTE]) < pr)) break;
            ph.S /= pr;
            ph.w /= pr;
        }
    }
#undef SCORING_EVENT
    xf->events = events;
    *nrec = nr;
}

/* The per-history totals, in the reference's order: (direct + images) + diffuse. */
static inline void totals(dscores *x)
{
    x->det[POLMC_D_TOT_POL] = x->det[POLMC_D_DIRECT] + x->det[POLMC_D_IMG_POL] + x->det[POLMC_D_DIF_POL];
    x->det[POLMC_D_TOT_SCA] = x->det[POLMC_D_DIRECT] + x->det[POLMC_D_IMG_SCA] + x->det[POLMC_D_DIF_SCA];
}

/* ---- the high-score tail (include/polmc/tail_bins.h, METHOD §8.4) ----------
 *
 * A history's total x of detector d counts once in bin j of row TOT_POL (0)
 * or TOT_SCA (1) when x >= τ_d = 2^e_d, into the counters
 * TC[(d·TAIL_RA + row)·POLMC_TAIL_BINS + j], TAIL_RA the rows the kernel
 * computes (TOT_SCA only with ACT_SCA).  32-bit counters: the host folds
 * them into its 64-bit counts and zeroes them before 2^32 histories have
 * run (engine_opencl.c, fold_tail), and 32-bit atomics are core OpenCL.
 * Integers again: the counts are the same whatever the order of the
 * increments, the launch split, the path or the shape. */
#define TAIL_RA (ACT_SCA ? 2 : 1)

/* The bin of x >= tau, both normal (tau = 2^e, e in [−126, 127]): twice the
 * difference of their exponent fields plus x's first significand bit
 * (x/2^floor(log2 x) >= 1.5), clamped to the open top bin. */
static inline int tail_bin(real x, real tau)
{
#if POLMC_DOUBLE
    const ulong bx = as_ulong(x), bt = as_ulong(tau);
    const int o = (int)((bx >> 52) & 0x7ff) - (int)((bt >> 52) & 0x7ff);
    const int sb = (int)((bx >> 51) & 1);
#else
    const uint bx = as_uint(x), bt = as_uint(tau);
    const int o = (int)((bx >> 23) & 0xff) - (int)((bt >> 23) & 0xff);
    const int sb = (int)((bx >> 22) & 1);
#endif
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

/* Which per-detector sums the kernel tallies (the host derives the rest). */
#define DACT(c) ((c) == POLMC_D_DIRECT || (c) == POLMC_D_DIF_POL || (c) == POLMC_D_TOT_POL || \
                 (ACT_IMG && ((c) == POLMC_D_IMG_POL || (c) == POLMC_D_IMGK_POL)) || \
                 (ACT_IMG && ((c) == POLMC_D_Q || (c) == POLMC_D_U || (ACT_V && (c) == POLMC_D_V))) || \
                 (ACT_SCA && ((c) == POLMC_D_DIF_SCA || (c) == POLMC_D_TOT_SCA)) || \
                 (ACT_IMG && ACT_SCA && ((c) == POLMC_D_IMG_SCA || (c) == POLMC_D_IMGK_SCA)))
#define FACT(c) ((c) < POLMC_FG_GLOBAL(0) ? (ACT_SCA || ((c) % 2) == 0) : (c) == FG_ABS_POL || ACT_SCA)

static inline void add_u128(ulong *lo, long *hi, ulong v)
{
    ulong nl = *lo + v;
    *hi += nl < *lo ? 1 : 0;
    *lo = nl;
}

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
#if IMAGES
    d.rx = DETP(POLMC_DET_REF + 0, chunk), d.ry = DETP(POLMC_DET_REF + 1, chunk);
    d.rz = DETP(POLMC_DET_REF + 2, chunk);
#endif
    return d;
}

/* The private 128-bit accumulators of one detector chunk, and their flush
 * into the global tallies (layout: see polmc_score). */
typedef struct {
    ulongv lo[POLMC_DSLOTS];
    longv hi[POLMC_DSLOTS];
#if POLMC_PIECES
    intv p[PSLOTS][NPIECE];   /* piece sums not yet folded into (lo, hi) */
    int unfolded;             /* histories added to them */
#endif
#if POLMC_GROUPED
    realv gs[POLMC_D_NCHAN], gsl[POLMC_D_NCHAN];       /* the open group's Σx as gs + gsl (grp_add) */
    realv gq[POLMC_D_NCHAN + 1], gl[POLMC_D_NCHAN + 1]; /* and its Σx² as gq + gl */
#endif
} dacc;

static inline int slot_active(int s);

#if POLMC_PIECES
static inline void dacc_fold(dacc *A)
{
    for (int s = 0; s < PSLOTS; s++)
        if (slot_active(s)) piece_fold(&A->lo[s], &A->hi[s], A->p[s]);
    A->unfolded = 0;
}
#endif

/* The sums s[c] (x) and squares q[c] (x², and q[POLMC_D_NCHAN] = (x_pol − x_sca)²)
 * of one history, or of one group of them, into the exact sums. */
static inline void dacc_add_sq(dacc *A, const realv *s, const realv *q2, const realv *sc, uint *bad)
{
    for (int c = 0; c < POLMC_D_NCHAN; c++) {
        if (!DACT(c)) continue;
        const int q = POLMC_SLOT_SQ(c), qc = POLMC_SQ_COARSE + q;
#if POLMC_PIECES
        pacc_v(A->p[c], s[c] * sc[c], bad);
        pacc_sq(A->p[q], &A->lo[qc], &A->hi[qc], q2[c], sc[q], sc[qc], bad);
#else
        acc_v(&A->lo[c], &A->hi[c], s[c] * sc[c], bad);
        acc_sq(&A->lo[q], &A->hi[q], &A->lo[qc], &A->hi[qc], q2[c], sc[q], sc[qc], bad);
#endif
    }
    if (ACT_SCA) {
        const int q = POLMC_SLOT_CROSS, qc = POLMC_SQ_COARSE + q;
#if POLMC_PIECES
        pacc_sq(A->p[q], &A->lo[qc], &A->hi[qc], q2[POLMC_D_NCHAN], sc[q], sc[qc], bad);
#else
        acc_sq(&A->lo[q], &A->hi[q], &A->lo[qc], &A->hi[qc], q2[POLMC_D_NCHAN], sc[q], sc[qc], bad);
#endif
    }
#if POLMC_PIECES
    if (++A->unfolded == PIECE_FOLD) dacc_fold(A);
#endif
}

/* A history's squares, in the one way every path forms them. */
static inline void det_squares(const dscores *x, realv *q2)
{
    for (int c = 0; c < POLMC_D_NCHAN; c++)
        if (DACT(c)) q2[c] = x->det[c] * x->det[c];
    if (ACT_SCA) {
        realv dx = x->det[POLMC_D_TOT_POL] - x->det[POLMC_D_TOT_SCA];
        q2[POLMC_D_NCHAN] = dx * dx;
    }
}

/* One history's scores, converted on their own. */
static inline void dacc_add(dacc *A, const dscores *x, const realv *sc, uint *bad)
{
    realv q2[POLMC_D_NCHAN + 1];
    det_squares(x, q2);
    dacc_add_sq(A, x->det, q2, sc, bad);
}

#if POLMC_GROUPED
/* ---- groups of histories (include/polmc/groups.h) ----------------------------
 *
 * The histories of a group that lies wholly inside a launch are summed
 * member by member in index order (grp_add) and the group is converted
 * once (grp_close).  Every path (records, fused walk, overflow fallback;
 * every shape) computes a history's scores bitwise alike and forms the
 * same sums, so the integers are the same.  The engine cuts launches and
 * work-item ranges at multiples of POLMC_GROUP (range_start), so only a
 * call's first and last group can be cut; their histories are converted
 * one by one.
 *
 * Not in plain float: the host forms a variance as Σx²/N − (Σx/N)², which
 * loses the digits that a float group sum of x or x² would lose (a direct
 * term nearly constant over the source disk has a variance 10⁻⁵ of its
 * mean squared and below; plain float group sums moved its SE by 1e-4).
 * So the group's Σx and Σx² are unevaluated sums hi + lo, added with
 * Knuth's two-sum (no multiplication: nothing to contract), error ~2^-48
 * of the sum; x² enters split exactly, x² = h + l with h = fl(x²) (sq_err:
 * l by a fused multiply-add, or Dekker's product where the device has no
 * fast one: the same l).  The hi and lo parts are converted separately,
 * the squares' lo parts signed into the fine range.  A group sum is at
 * most POLMC_GROUP times the bound on one score (engine_opencl.c): the
 * range check still applies, and fails the run rather than saturate. */
static inline int grp_whole(ulong first, ulong count, ulong h)
{
    const ulong a = first + h, g0 = a - a % POLMC_GROUP;
    return g0 >= first && g0 + POLMC_GROUP <= first + count;
}

/* x·x − fl(x·x): exact unless x² underflows, and then far below the fine
 * unit of the squares; an x² that overflows gives NaN, which the range
 * check counts (the run fails, as a per-history square would make it) */
static inline realv sq_err(realv x, realv h)
{
#if (POLMC_DOUBLE ? defined(FP_FAST_FMA) : defined(FP_FAST_FMAF)) || defined(__FMA__) || \
    defined(__aarch64__) || defined(__NVPTX__) || defined(__AMDGCN__)
    return fma(x, x, -h);
#else
    const real split = POLMC_DOUBLE ? (real)134217729.0 : (real)4097.0;   /* 2^27 + 1, 2^12 + 1 */
    realv c = split * x;
    realv t = c - x;
    realv xh = c - t;
    realv xl = x - xh;
    realv e = xh * xh - h;
    e = e + (real)2 * xh * xl;
    return e + xl * xl;
#endif
}

/* (hi, lo) += v + vl: two-sum of hi and v, the rounding error and vl to lo */
static inline void two_add(realv *hi, realv *lo, realv v, realv vl, int member)
{
    if (!member) {
        *hi = v, *lo = vl;
        return;
    }
    realv s = *hi + v;
    realv bb = s - *hi;
    realv e = (*hi - (s - bb)) + (v - bb);
    *lo = *lo + (vl + e);
    *hi = s;
}

static inline void grp_sq(realv *gq, realv *gl, realv x, int member)
{
    realv h = x * x;
    two_add(gq, gl, h, sq_err(x, h), member);
}

static inline void grp_add(dacc *A, const dscores *x, int member)
{
    for (int c = 0; c < POLMC_D_NCHAN; c++) {
        if (!DACT(c)) continue;
        two_add(&A->gs[c], &A->gsl[c], x->det[c], RV(0), member);
        grp_sq(&A->gq[c], &A->gl[c], x->det[c], member);
    }
    if (ACT_SCA) grp_sq(&A->gq[POLMC_D_NCHAN], &A->gl[POLMC_D_NCHAN], x->det[POLMC_D_TOT_POL] - x->det[POLMC_D_TOT_SCA], member);
}

static inline void grp_close(dacc *A, const realv *sc, uint *bad)
{
    dacc_add_sq(A, A->gs, A->gq, sc, bad);
    /* the low parts: the sums' in their unit, the squares' signed in the
     * fine unit (sc = 2^(E_f − 64)) */
    for (int c = 0; c < POLMC_D_NCHAN; c++) {
        if (!DACT(c)) continue;
#if POLMC_PIECES
        pacc_v(A->p[c], A->gsl[c] * sc[c], bad);
#else
        acc_v(&A->lo[c], &A->hi[c], A->gsl[c] * sc[c], bad);
#endif
    }
    for (int c = 0; c <= POLMC_D_NCHAN; c++) {
        if (c < POLMC_D_NCHAN ? !DACT(c) : !ACT_SCA) continue;
        const int q = POLMC_SLOT_SQ(c);   /* c = POLMC_D_NCHAN: the cross slot */
        realv X = A->gl[c] * sc[q] * (real)0x1p64;
#if POLMC_PIECES
        pacc_v(A->p[q], X, bad);
#else
        acc_v(&A->lo[q], &A->hi[q], X, bad);
#endif
    }
}
#endif

/* A history's scores: into its group's sums (member: its place in the
 * group) or, outside a whole group, converted on their own. */
static inline void add_scores(dacc *A, const dscores *x, int whole, int member, const realv *sc, uint *bad)
{
#if POLMC_GROUPED
    if (whole) {
        grp_add(A, x, member);
        return;
    }
#else
    (void)whole, (void)member;
#endif
    dacc_add(A, x, sc, bad);
}

/* The first launch history of work-item g when each takes `per` histories
 * (count in all): with groups, work-item 0 takes those before the first
 * multiple of POLMC_GROUP of the absolute index, and per is a multiple of
 * it (the host's), so no work-item cuts a group. */
static inline ulong range_start(ulong g, ulong per, ulong first, ulong count)
{
#if POLMC_GROUPED
    const ulong o = min((ulong)((POLMC_GROUP - first % POLMC_GROUP) % POLMC_GROUP), count);
    return g == 0 ? 0 : min(o + (g - 1) * per, count);
#else
    (void)first;
    return min(g * per, count);
#endif
}

#define WG_SLOTS 16   /* slots per reduction: L holds 2·WG_SLOTS words per work-item */

/* Work-group reduction (POLMC_WG_REDUCE, on GPUs): the 128-bit values of
 * nv <= WG_SLOTS slots (one per lane) of every work-item of the group are
 * added in local memory L (2·nv·local_size words) and flushed with one atomic add per slot
 * and group — instead of one per slot and work-item.  Integer addition, so
 * the tallies are bitwise those of the per-work-item flush (tested).  Every
 * work-item of the group must call it (it has barriers). */
static inline void wg_flush(__global ulong *const *dst, const ulong *lo, const long *hi, int nv,
                            __local ulong *L)
{
    const int lid = (int)get_local_id(0), n = (int)get_local_size(0);
    for (int k = 0; k < nv; k++) {
        L[2 * (lid * nv + k)] = lo[k];
        L[2 * (lid * nv + k) + 1] = (ulong)hi[k];
    }
    barrier(CLK_LOCAL_MEM_FENCE);
    for (int k = lid; k < nv; k += n) {
        ulong slo = 0;
        long shi = 0;
        for (int i = 0; i < n; i++) {
            ulong nl = slo + L[2 * (i * nv + k)];
            shi += (long)L[2 * (i * nv + k) + 1] + (nl < slo ? 1 : 0);
            slo = nl;
        }
        if (dst[k]) atomic_add128(dst[k], slo, shi);
    }
    barrier(CLK_LOCAL_MEM_FENCE);
}

/* Whether the kernel tallies detector slot s: the slots of channels it does
 * not compute stay 0, and are neither initialised nor flushed (a scoring
 * work-item of a Lambertian room with many detectors takes few and cheap
 * histories, for which the Stokes slots would be dead weight). */
static inline int slot_active(int s)
{
    int c;   /* the channel of slot s (-1: the squared difference) */
    if (s < POLMC_D_NCHAN) c = s;
    else if (s < POLMC_SLOT_CROSS) c = s - POLMC_SLOT_SQ(0);
    else if (s == POLMC_SLOT_CROSS || s == POLMC_SQ_COARSE + POLMC_SLOT_CROSS) c = -1;
    else c = s - POLMC_SQ_COARSE - POLMC_SLOT_SQ(0);
    return c >= 0 ? DACT(c) : ACT_SCA;
}

static inline void dacc_flush(__global ulong *acc, dacc *A, int chunk, __local ulong *L SC_DECL)
{
#if POLMC_PIECES
    dacc_fold(A);
#endif
    for (int s = 0; s < POLMC_DSLOTS; s++) {
        if (!slot_active(s)) continue;
        ulong lo[VW];
        long hi[VW];
        VSTORE(A->lo[s], 0, lo);
        VSTORE(A->hi[s], 0, hi);
#if POLMC_WG_REDUCE
        __global ulong *dst[VW];
        for (int l = 0; l < VW; l++)
            dst[l] = chunk * VW + l < NDET ? acc + 2 * ((chunk * POLMC_DSLOTS + s) * VW + l) : (__global ulong *)0;
        wg_flush(dst, lo, hi, VW, L);
#else
        (void)L;
        for (int l = 0; l < VW; l++)
            if (chunk * VW + l < NDET)
                atomic_add128(acc + 2 * ((chunk * POLMC_DSLOTS + s) * VW + l), lo[l], hi[l]);
#endif
    }
}

/* The face and global slots' flush (per work-item, or per group). */
static inline void fg_flush(__global ulong *acc, int fgbase, const ulong *flo, const long *fhi,
                            __local ulong *L)
{
#if POLMC_WG_REDUCE
    /* in groups of at most WG_SLOTS slots (the size of L) */
    for (int c0 = 0; c0 < 2 * POLMC_FG_NCHAN; c0 += WG_SLOTS) {
        int nv = min(WG_SLOTS, 2 * POLMC_FG_NCHAN - c0);
        __global ulong *dst[WG_SLOTS];
        for (int k = 0; k < nv; k++) dst[k] = acc + 2 * (fgbase + c0 + k);
        wg_flush(dst, flo + c0, fhi + c0, nv, L);
    }
#else
    (void)L;
    for (int c = 0; c < 2 * POLMC_FG_NCHAN; c++) atomic_add128(acc + 2 * (fgbase + c), flo[c], fhi[c]);
#endif
}

static inline void dacc_init(dacc *A, realv *sc, __global const real *SC, int chunk)
{
    for (int s = 0; s < POLMC_DSLOTS; s++) {
        if (!slot_active(s)) continue;
        sc[s] = VLOAD(0, SC + (chunk * POLMC_DSLOTS + s) * VW);
        A->lo[s] = (ulongv)(0);
        A->hi[s] = (longv)(0);
#if POLMC_PIECES
        if (s < PSLOTS)
            for (int k = 0; k < NPIECE; k++) A->p[s][k] = (intv)(0);
#endif
    }
#if POLMC_PIECES
    A->unfolded = 0;
#endif
}

/* Adds one history's face and global channels to the private sums. */
static inline void fg_add(ulong *flo, long *fhi, const fscores *x, __global const real *SC, int fgbase,
                          uint *bad)
{
    for (int c = 0; c < FG_EVENTS; c++) {
        if (!FACT(c) || x->fg[c] == 0) continue;
        acc_s(&flo[c], &fhi[c], x->fg[c] * SC[fgbase + c], bad);
        acc_s(&flo[POLMC_FG_NCHAN + c], &fhi[POLMC_FG_NCHAN + c], (x->fg[c] * x->fg[c]) * SC[fgbase + POLMC_FG_NCHAN + c],
              bad);
    }
    ulong ev = (ulong)x->events;   /* <= 1e9: the square fits in 64 bits */
    add_u128(&flo[FG_EVENTS], &fhi[FG_EVENTS], ev);
    add_u128(&flo[POLMC_FG_NCHAN + FG_EVENTS], &fhi[POLMC_FG_NCHAN + FG_EVENTS], ev * ev);
}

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
#if !POLMC_GENERIC
    (void)P, (void)IP;
#endif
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
#if !POLMC_REC_SOA
    (void)nh;
#else
    (void)cap;
#endif
    for (int c = 0; c < POLMC_D_NCHAN; c++) x->det[c] = RV(0);
    for (uint r = 0; r < n; r++) {
        real p[3] = { REC[REC_AT(r, POLMC_REC_P + 0)], REC[REC_AT(r, POLMC_REC_P + 1)], REC[REC_AT(r, POLMC_REC_P + 2)] };
        int face = (int)REC[REC_AT(r, POLMC_REC_FACE)];
        event_id id = { seed, first + hl, TAG[TAG_AT(r)] };
        score_event(p, face, id, REC[REC_AT(r, POLMC_REC_FP)], REC[REC_AT(r, POLMC_REC_FS)], d, x TT_PASS SC_PASS);
    }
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
#if !POLMC_GENERIC
    (void)P, (void)IP;
#endif
    detv d = load_lanes(DET, chunk SC_PASS);
    const realv tau = DETP(POLMC_DET_TAU, chunk);
    realv sc[POLMC_DSLOTS];
    dacc A;
    dacc_init(&A, sc, SC, chunk);
    uint bad = 0;
    for (ulong hl = begin; hl < end; hl++) {
        int whole = 0;
#if POLMC_GROUPED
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
        const ulong hend = whole ? hl + POLMC_GROUP : hl + 1;
#else
        const ulong hend = hl + 1;
#endif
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
#if !POLMC_GROUPED
    (void)NREC, (void)cap, (void)count;
#endif
#if !POLMC_GENERIC
    (void)P, (void)IP;
#endif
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
#if POLMC_GROUPED
        /* A whole group (of the launch's count histories): walked whole,
         * from its first member.  From the list of histories whose records
         * did not fit (polmc_score left their whole groups out), by the
         * group's first such member only. */
        const ulong lc = from_list ? count : n;
        whole = grp_whole(first, lc, h);
        if (whole) {
            const ulong g0 = h - (first + h) % POLMC_GROUP;
            if (from_list) {
                int lead = 1;
                for (ulong k = g0; k < h; k++) lead &= NREC[k] <= cap;
                if (!lead) continue;
            }
            h = g0, hend = g0 + POLMC_GROUP;
        }
#endif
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
 * test_opencl_paths, test_opencl_generic).  Only for the specialised kernel
 * of a scene with no specular face, no black disk and no near-wall remedy,
 * and one detector chunk (engine_opencl.c chooses; on a GPU each lane is a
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

/* Random123's philox4x32-10 (polmc_rng_block's layout, METHOD §7) in every lane:
 * counter (h_lo, h_hi, block, 0), key (seed_lo, seed_hi). */
static inline void philox_h(uinth c0, uinth c1, uinth c2, ulong seed, uinth out[4])
{
    uinth c3 = (uinth)(0);
    uint k0 = (uint)(seed & 0xffffffffu), k1 = (uint)(seed >> 32);
    for (int r = 0; r < 10; r++) {
        if (r > 0) k0 += 0x9E3779B9u, k1 += 0xBB67AE85u;
        uinth hi0 = mul_hi((uinth)(0xD2511F53u), c0), lo0 = (uinth)(0xD2511F53u) * c0;
        uinth hi1 = mul_hi((uinth)(0xCD9E8D57u), c2), lo1 = (uinth)(0xCD9E8D57u) * c2;
        c0 = hi1 ^ c1 ^ (uinth)(k0);
        c1 = lo1;
        c2 = hi0 ^ c3 ^ (uinth)(k1);
        c3 = lo0;
    }
    out[0] = c0, out[1] = c1, out[2] = c2, out[3] = c3;
}

/* u01 of every lane, as the scalar u01 */
static inline realh u01_h(uinth x)
{
#if POLMC_DOUBLE
    return (CONVERT_REALH(x >> 8) + 0.5) * (1.0 / 16777216.0);
#else
    realh u = CONVERT_REALH(x >> 8) * (1.0f / 16777216.0f) + (0.5f / 16777216.0f);
    return fmin(u, RH(0x1.fffffep-1f));
#endif
}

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

/* cosine_direction() in every lane (axis k, sign per lane) */
static inline void cosine_direction_h(inth k, realh sign, realh u_cos, realh u_az, realh *l)
{
    realh ct = sqrt(u_cos), st = sqrt((real)1 - u_cos);
    realh c = cospi(2 * u_az), s = sinpi(2 * u_az);
    realh n = sign * ct, t1 = st * c, t2 = st * s;
    l[0] = select(select(t2, t1, MASK_H(k == 2)), n, MASK_H(k == 0));
    l[1] = select(select(t2, t1, MASK_H(k == 0)), n, MASK_H(k == 1));
    l[2] = select(select(t2, t1, MASK_H(k == 1)), n, MASK_H(k == 2));
}

/* geometry_v() for lane points p (axis a, sign sgn per lane) and one detector */
static inline realh geometry_h(const realh *p, inth a, realh sgn, real dx, real dy, real dz, real nx,
                               real ny, real nz)
{
    realh ux = dx - p[0], uy = dy - p[1], uz = dz - p[2];
    realh r2 = ux * ux + uy * uy + uz * uz;
    realh ua = select(select(uz, uy, MASK_H(a == 1)), ux, MASK_H(a == 0));
    realh np = sgn * ua;
    realh nd = -(nx * ux + ny * uy + nz * uz);
    return select(RH(0), (fmax(np, RH(0)) * fmax(nd, RH(0))) / (r2 * r2), r2 != 0);   /* g_clamped() */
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
        realh rr = SRC_R * sqrt(u01_h(r[POLMC_EMIT_RADIUS]));
        realh ua = u01_h(r[POLMC_EMIT_ANGLE]);
        realh ca = cospi(2 * ua), sa = sinpi(2 * ua);
        x[0] = SRC_X + rr * ca;
        x[1] = SRC_Y + rr * sa;
        x[2] = RH(LSIZE(2));
        cosine_direction_h((inth)(2), RH(-1), u01_h(r[POLMC_EMIT_COS]), u01_h(r[POLMC_EMIT_AZIMUTH]), l);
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
