/* Small 3-vector helpers in double for the reference engine. */
#ifndef POLMC_VEC3_H
#define POLMC_VEC3_H

#include <math.h>

static inline double v3_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void v3_cross(const double a[3], const double b[3], double out[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x, out[1] = y, out[2] = z;
}

static inline double v3_norm(const double a[3]) { return sqrt(v3_dot(a, a)); }

static inline void v3_scale(double a[3], double k) { a[0] *= k, a[1] *= k, a[2] *= k; }

static inline void v3_copy(double dst[3], const double src[3])
{
    dst[0] = src[0], dst[1] = src[1], dst[2] = src[2];
}

/* The inward unit normal of face f (METHOD §1). */
static inline void v3_face_normal(int f, double n[3])
{
    n[0] = n[1] = n[2] = 0;
    n[f / 2] = (f % 2) ? -1.0 : 1.0;
}

#endif
