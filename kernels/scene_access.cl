/* Every scene value the kernels read, by one name: a constant of the
 * prelude (the specialised kernel, METHOD §9) or an entry of the parameter
 * buffers P and IP (the generic kernel), so that both compile the same
 * code. */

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
#define ROOM 0   /* rooms of sources[] and obstacles[]: the specialised kernel only */
#define PHOT 0
#define PER_SOURCE 0
#define POLSRC 0
#define POLSRC_V 0
#define EXT 0   /* rough and polarizing diffuse faces: the specialised kernel only */
#define MAT_AM(f) MAT_A(f)
#define ILO(a) (-(1 << 30))   /* no bound: every chain is computed */
#define IHI(a) (1 << 30)
#define TAIL (IP[IP_TAIL])
#define NEARK(f, c) DETP(POLMC_DET_NEAR + (f), c)
#else
#define HAS_SPEC S_HAS_SPEC
#define IMAGES S_IMAGES
#define ROOM S_ROOM   /* sources[] or obstacles[] (rooms.cl) */
#define POLSRC S_POLSRC   /* some source emits polarized light (a sources[] room) */
#define POLSRC_V S_POLSRC_V   /* ... with a circular part */
#if S_ROOM
#define PHOT S_PHOT   /* some photometric source */
#define PER_SOURCE S_PER_SOURCE   /* copies of the detectors per source */
#else
#define PHOT 0
#define PER_SOURCE 0
#endif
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
/* rough and polarizing diffuse faces (METHOD §3.4–3.5, rough.cl); MAT_AM
 * is a as the image chains see it: 0 on a rough face, which is no mirror */
#define EXT S_EXT
#if S_EXT
#define MAT_ALPHA(f) (S_MALPHA[f])
#define MAT_AM(f) (S_MAM[f])
#define MAT_PDIFF(f) (S_MPDIFF[f])
#define MAT_EXT(f) (S_MEXT[f])
#else
#define MAT_AM(f) MAT_A(f)
#endif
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
#define FG_ABS_OBST_POL POLMC_FG_GLOBAL(POLMC_G_ABS_OBST_POL)
#define FG_ABS_OBST_SCA POLMC_FG_GLOBAL(POLMC_G_ABS_OBST_SCA)
#define FG_EVENTS POLMC_FG_GLOBAL(POLMC_G_EVENTS)

/* Channels the kernel computes; the host fills in the others (SCA = POL
 * when no face is specular, images 0 without image code, Q, U, V 0
 * without images or polarized sources).
 * V: a chain from an unpolarized emitter starts unpolarized, and a
 * dielectric's block has a real C = r_s·r_p acting on U and V alike, so
 * without a metal V stays exactly 0 and is not carried; a metal's block
 * (S ≠ 0) turns U into V, and image_one() carries it (METAL), as it does a
 * source's own V (POLSRC_V), which a dielectric scales by C. */
#define ACT_SCA HAS_SPEC
#define ACT_IMG IMAGES
#define ACT_POL (IMAGES || POLSRC || EXT)
#define ACT_V (METAL || POLSRC_V)
#define CARRY_V (METAL || POLSRC_V)
