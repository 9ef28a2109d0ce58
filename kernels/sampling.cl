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


/* The stream of the scoring event being scored (the image tail's draws):
 * the history, its event number (0 the emission) and the tail's threshold
 * table (include/polmc/image_tail.h). */
typedef struct {
    ulong seed, index;
    uint event;
} event_id;
#define TT_DECL , __constant uint *TT
#define TT_PASS , TT
