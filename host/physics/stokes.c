/* The polarization state at a detector (METHOD §5.1); see stokes.h. */
#include <math.h>
#include "physics/stokes.h"
#include "physics/vec3.h"

static const double DEG = 57.29577951308232087680;   /* 180/π */

void polmc_detector_frame_axis(const polmc_detector *d, const double v[3], double e[3])
{
    double r[3];
    polmc_detector_reference(d, r);
    const double *n = d->normal;
    double rv = v3_dot(r, v), k = 1 - v3_dot(n, v);
    for (int i = 0; i < 3; i++) e[i] = r[i] - rv * (v[i] - n[i]) / k;
    /* unit and ⊥ v analytically; the norm only removes rounding */
    v3_scale(e, 1 / v3_norm(e));
}

void polmc_source_frame_axis(const polmc_source *src, const double u[3], double e[3])
{
    const double *c = src->c0, *a = src->aim;
    double cu = v3_dot(c, u), k = 1 + v3_dot(a, u);
    if (!(k > 0)) {
        v3_copy(e, c);
        return;
    }
    for (int i = 0; i < 3; i++) e[i] = c[i] - cu * (u[i] + a[i]) / k;
    v3_scale(e, 1 / v3_norm(e));
}

double polmc_dop(double Q, double U, double V, double I)
{
    if (I == 0) return NAN;
    return sqrt(Q * Q + U * U + V * V) / I;
}

double polmc_aop_deg(double Q, double U)
{
    if (Q == 0 && U == 0) return NAN;
    double a = 0.5 * atan2(U, Q) * DEG;   /* in [−90, 90] */
    return a <= -90 ? a + 180 : a;
}

