/* Random numbers (METHOD §7, include/polmc/rng_layout.h) and what is drawn
 * from them: u01 of a Philox word, cosine-distributed directions, the
 * polarization reference of a new direction, and the identity of a scoring
 * event's stream. */

/* u01(x): a Philox word as u in (0, 1), rng_layout.h's mapping in the
 * kernel's precision: in double the reference's, exact; in float rounded
 * above 1/2 (where (2m+1)·2^-25 needs 25 significant bits) and clamped to
 * 0x1.fffffep-1f so that u is never 0 or 1 (METHOD §7).  POLMC_U01_REAL
 * instantiates it for the history lanes (lanes.cl). */
#if POLMC_DOUBLE
#define POLMC_U01_REAL POLMC_U01_DOUBLE
#else
#define POLMC_U01_REAL POLMC_U01_FLOAT
#endif
POLMC_U01_REAL(u01, uint, real, (real))

static inline void any_perpendicular(const real *l, real *e)
{
    real a0 = fabs(l[0]), a1 = fabs(l[1]), a2 = fabs(l[2]);
    int k = (a0 <= a1 && a0 <= a2) ? 0 : (a1 <= a2 ? 1 : 2);
    real ax[3] = { k == 0, k == 1, k == 2 };
    cross3(l, ax, e);
    scale3(e, (real)1 / sqrt(dot3(e, e)));
}

/* Cosine-distributed direction about sign·e_k (METHOD §7), defined once for
 * the photon (scalars) and for the history lanes (lanes.cl: k, sign and the
 * draws per lane).  The azimuth's cosine and sine are cospi/sinpi of 2u,
 * whose argument reduction is exact (sincos(2πu) needs a general
 * reduction, and 2π·u is rounded first); the components are written by
 * selection rather than by a computed index, so that l stays in registers.
 * SEL(a, b, c) is c ? b : a per lane: ?: for scalars, select() for vectors. */
#define POLMC_COSINE_DIRECTION(NAME, RT, KT, SEL)                                          \
    static inline void NAME(KT k, RT sign, RT u_cos, RT u_az, RT *l)                       \
    {                                                                                      \
        RT ct = sqrt(u_cos), st = sqrt((real)1 - u_cos);                                   \
        RT c = cospi(2 * u_az), s = sinpi(2 * u_az);                                       \
        RT n = sign * ct, t1 = st * c, t2 = st * s; /* along e_k, e_(k+1)%3, e_(k+2)%3 */  \
        l[0] = SEL(SEL(t2, t1, k == 2), n, k == 0);                                        \
        l[1] = SEL(SEL(t2, t1, k == 0), n, k == 1);                                        \
        l[2] = SEL(SEL(t2, t1, k == 1), n, k == 2);                                        \
    }
#define SEL_S(a, b, c) ((c) ? (b) : (a))
POLMC_COSINE_DIRECTION(cosine_direction, real, int, SEL_S)

/* The emission (block 0, METHOD §7): the point x uniform on the source
 * disk at the ceiling and the direction l cosine-distributed about −e_z,
 * from the block's words r, defined once for the photon and the history
 * lanes (U01 and COSDIR the instances of the lanes' types, KT their ints). */
#define POLMC_EMISSION(NAME, RT, UT, KT, U01, COSDIR)                                      \
    static inline void NAME(const UT *r, RT *x, RT *l SC_DECL)                              \
    {                                                                                      \
        RT rr = SRC_R * sqrt(U01(r[POLMC_EMIT_RADIUS]));                                   \
        RT ua = U01(r[POLMC_EMIT_ANGLE]);                                                  \
        RT ca = cospi(2 * ua), sa = sinpi(2 * ua);                                         \
        x[0] = SRC_X + rr * ca;                                                            \
        x[1] = SRC_Y + rr * sa;                                                            \
        x[2] = (RT)(LSIZE(2));                                                             \
        COSDIR((KT)(2), (RT)(-1), U01(r[POLMC_EMIT_COS]), U01(r[POLMC_EMIT_AZIMUTH]), l);  \
    }
POLMC_EMISSION(emission, real, uint, int, u01, cosine_direction)

/* The stream of the scoring event being scored (the image tail's draws):
 * the history, its event number (0 the emission) and the tail's threshold
 * table (include/polmc/image_tail.h). */
typedef struct {
    ulong seed, index;
    uint event;
} event_id;
#define TT_DECL , __constant uint *TT
#define TT_PASS , TT
