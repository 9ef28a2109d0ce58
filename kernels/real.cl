/* The arithmetic types of the kernels: real (float, or double with
 * POLMC_DOUBLE), realv and maskv (VW lanes, one per detector, and what their
 * comparisons return), real4 (a Stokes vector), real_bits (a real's bits),
 * and the 3-vector helpers. */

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
typedef ulong real_bits;     /* a real's bits (AS_REAL_BITS), R_MANT_BITS of them the significand's */
#define AS_REAL_BITS as_ulong
#define R_MANT_BITS 52
#define R_EXP_MASK 0x7ff     /* the exponent field, after the shift by R_MANT_BITS */
#else
typedef float real;
typedef CAT(float, VW) realv;
typedef CAT(int, VW) maskv;
#define CONVERT_REALV CAT(convert_float, VW)
#define R_PI M_PI_F
#define R_HUGE HUGE_VALF
#define R_INT_EDGE 0x1p23f
typedef uint real_bits;
#define AS_REAL_BITS as_uint
#define R_MANT_BITS 23
#define R_EXP_MASK 0xff
#endif
typedef CAT(long, VW) longv;
typedef CAT(ulong, VW) ulongv;
#define VLOAD CAT(vload, VW)
#define VSTORE CAT(vstore, VW)
#define RV(x) ((realv)(x))
#define MV(x) ((maskv)(x))

#if POLMC_DOUBLE
typedef double4 real4;
#else
typedef float4 real4;
#endif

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
