/* The polarization state at a detector (METHOD §5.1); see stokes.h. */
#include <math.h>
#include "stokes.h"
#include "vec3.h"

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

void polmc_results_stokes(polmc_results *r, const polmc_tally *t)
{
    for (int d = 0; d < r->ndet; d++) {
        polmc_det_result *o = &r->det[d];
        o->S_Q = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_Q));
        o->S_U = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_U));
        o->S_V = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_V));
        o->dop.mean = polmc_dop(o->S_Q.mean, o->S_U.mean, o->S_V.mean, o->E_pol.mean);
        o->aop_deg.mean = polmc_aop_deg(o->S_Q.mean, o->S_U.mean);
        o->dop.se = o->aop_deg.se = NAN;
    }
}

/* The statistics on channel sums (n cancels): the detector's channels, and
 * for the angle the run's own value, so that a batch's angle is taken on the
 * branch nearest to it (the angle is defined modulo 180°). */
typedef struct { int q, u, v, i; double aop_run; } stokes_ctx;

static double dop_of(const double *sum, double n, void *ctx)
{
    (void)n;
    const stokes_ctx *c = ctx;
    return polmc_dop(sum[c->q], sum[c->u], sum[c->v], sum[c->i]);
}

static double aop_of(const double *sum, double n, void *ctx)
{
    (void)n;
    const stokes_ctx *c = ctx;
    double a = polmc_aop_deg(sum[c->q], sum[c->u]);
    if (isnan(a)) return a;
    double dlt = a - c->aop_run;
    dlt -= 180 * floor((dlt + 90) / 180);   /* in [−90, 90) */
    return c->aop_run + dlt;
}

void polmc_results_stokes_batches(polmc_results *r, const polmc_tally *t, const polmc_batches *b)
{
    for (int d = 0; d < r->ndet; d++) {
        polmc_det_result *o = &r->det[d];
        stokes_ctx c = { polmc_chan_det(d, POLMC_D_Q), polmc_chan_det(d, POLMC_D_U),
                         polmc_chan_det(d, POLMC_D_V), polmc_chan_det(d, POLMC_D_TOT_POL),
                         o->aop_deg.mean };
        o->dop.se = polmc_batches_estimate(b, t->sum, t->histories, dop_of, &c).se;
        o->aop_deg.se = isnan(o->aop_deg.mean)
                            ? NAN
                            : polmc_batches_estimate(b, t->sum, t->histories, aop_of, &c).se;
    }
}
