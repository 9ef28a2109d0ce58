/* Grid summaries; see grid.h and METHOD §8.2. */
#include <math.h>
#include <stdlib.h>
#include "stats/batch.h"
#include "stats/grid.h"

/* The grid's points that count: all but those inside an obstacle (or on
 * its face looking into it), which read 0 by construction. */
typedef struct {
    int first, npts, chan;    /* the grid's detectors, POLMC_D_TOT_POL or _SCA */
    int min_at, max_at;
    const polmc_scene *s;
    const unsigned char *in;  /* per point: it counts; NULL: ask the scene (or no obstacles) */
    int nin;                  /* the points that count */
} stat_ctx;

static int counts(const stat_ctx *c, int d)
{
    if (c->in) return c->in[d - c->first];
    return c->s->nobstacles == 0 || !polmc_detector_in_obstacle(c->s, d);
}

static double grid_sum(const double *sum, const stat_ctx *c, int chan)
{
    double a = 0;
    for (int k = 0; k < c->npts; k++)
        if (counts(c, c->first + k)) a += sum[polmc_chan_det(c->first + k, chan)];
    return a;
}

static double avg_stat(const double *sum, double n, void *ctx)
{
    const stat_ctx *c = ctx;
    return grid_sum(sum, c, c->chan) / (n * c->nin);
}

static double u0_stat(const double *sum, double n, void *ctx)
{
    (void)n;
    const stat_ctx *c = ctx;
    return sum[polmc_chan_det(c->min_at, c->chan)] * c->nin / grid_sum(sum, c, c->chan);
}

static double u1_stat(const double *sum, double n, void *ctx)
{
    (void)n;
    const stat_ctx *c = ctx;
    return sum[polmc_chan_det(c->min_at, c->chan)] / sum[polmc_chan_det(c->max_at, c->chan)];
}

static double delta_stat(const double *sum, double n, void *ctx)
{
    (void)n;
    const stat_ctx *c = ctx;
    return grid_sum(sum, c, POLMC_D_TOT_POL) / grid_sum(sum, c, POLMC_D_TOT_SCA) - 1;
}

/* θ's batch-means SE; NaN without batches.  After polmc_batches_finish the
 * batches' `last` sums are the run's totals (batch.c), so no tally is needed. */
static double batch_se(const polmc_results *r, polmc_batch_stat f, stat_ctx *c)
{
    const polmc_batches *b = r->batches;
    if (!b || b->last_histories == 0) return NAN;
    return polmc_batches_estimate(b, b->last, b->last_histories, f, c).se;
}

static stat_ctx context(const polmc_scene *s, const polmc_grid *gr, const unsigned char *in, int chan)
{
    stat_ctx c = { gr->first, gr->nx * gr->ny, chan, gr->first, gr->first, s, in, 0 };
    for (int k = 0; k < c.npts; k++) c.nin += counts(&c, c.first + k);
    return c;
}

static void stats(const polmc_scene *s, const polmc_results *r, const polmc_grid *gr,
                  const unsigned char *in, int pol, polmc_grid_stats *o)
{
    stat_ctx c = context(s, gr, in, pol ? POLMC_D_TOT_POL : POLMC_D_TOT_SCA);
    o->points = c.nin;
    double acc = 0;
    int d0 = c.first;
    while (d0 + 1 < c.first + c.npts && !counts(&c, d0)) d0++;
    c.min_at = c.max_at = d0;
    for (int d = c.first; d < c.first + c.npts; d++) {
        if (!counts(&c, d)) continue;
        double E = pol ? r->det[d].E_pol.mean : r->det[d].E_sca.mean;
        double Emin = pol ? r->det[c.min_at].E_pol.mean : r->det[c.min_at].E_sca.mean;
        double Emax = pol ? r->det[c.max_at].E_pol.mean : r->det[c.max_at].E_sca.mean;
        acc += E;
        if (E < Emin) c.min_at = d;
        if (E > Emax) c.max_at = d;
    }
    o->min_at = c.min_at;
    o->max_at = c.max_at;
    o->min = pol ? r->det[c.min_at].E_pol : r->det[c.min_at].E_sca;
    o->max = pol ? r->det[c.max_at].E_pol : r->det[c.max_at].E_sca;
    o->avg.mean = c.nin > 0 ? acc / c.nin : NAN;
    o->avg.se = batch_se(r, avg_stat, &c);
    o->u0.mean = o->avg.mean != 0 ? o->min.mean / o->avg.mean : NAN;
    o->u0.se = o->avg.mean != 0 ? batch_se(r, u0_stat, &c) : NAN;
    o->u1.mean = o->max.mean != 0 ? o->min.mean / o->max.mean : NAN;
    o->u1.se = o->max.mean != 0 ? batch_se(r, u1_stat, &c) : NAN;
}

/* The bounds of se_bound (grid.h) where batch means cannot give the SEs. */
static void bound_ses(const polmc_results *r, const polmc_grid *gr, const unsigned char *in,
                      polmc_grid_summary *out)
{
    double sp = 0, ss = 0, sw = 0, sd = 0;
    int n = 0;
    for (int k = 0; k < gr->nx * gr->ny; k++) {
        if (in && !in[k]) continue;
        const polmc_det_result *o = &r->det[gr->first + k];
        sp += o->E_pol.se, ss += o->E_sca.se, n++;
        if (o->E_sca.mean != 0 && isfinite(o->rel_diff.se)) sw += o->E_sca.mean, sd += o->E_sca.mean * o->rel_diff.se;
    }
    if (n == 0) return;
    polmc_grid_stats *st[2] = { &out->pol, &out->sca };
    const double sum[2] = { sp, ss };
    for (int q = 0; q < 2; q++) {
        polmc_grid_stats *o = st[q];
        if (!isnan(o->avg.se)) continue;
        o->avg.se = sum[q] / n;
        double ra = o->avg.mean != 0 ? o->avg.se / fabs(o->avg.mean) : NAN;
        double rmin = o->min.mean != 0 ? o->min.se / fabs(o->min.mean) : NAN;
        double rmax = o->max.mean != 0 ? o->max.se / fabs(o->max.mean) : NAN;
        if (isfinite(o->u0.mean)) o->u0.se = fabs(o->u0.mean) * (rmin + ra);
        if (isfinite(o->u1.mean)) o->u1.se = fabs(o->u1.mean) * (rmin + rmax);
        out->se_bound = 1;
    }
    if (isfinite(out->delta.mean) && isnan(out->delta.se) && sw > 0) out->delta.se = sd / sw;
}

void polmc_grid_summarize(const polmc_scene *s, const polmc_results *r, int g,
                          polmc_grid_summary *out)
{
    out->se_bound = 0;
    const polmc_grid *gr = &s->grid[g];
    /* which points count, once (every batch's statistic sums over them) */
    unsigned char *in = s->nobstacles > 0 ? malloc((size_t)(gr->nx * gr->ny)) : NULL;
    for (int k = 0; in && k < gr->nx * gr->ny; k++) in[k] = !polmc_detector_in_obstacle(s, gr->first + k);
    stats(s, r, gr, in, 1, &out->pol);
    stats(s, r, gr, in, 0, &out->sca);
    stat_ctx c = context(s, gr, in, POLMC_D_TOT_POL);
    if (out->sca.avg.mean != 0) {
        out->delta.mean = out->pol.avg.mean / out->sca.avg.mean - 1;
        out->delta.se = batch_se(r, delta_stat, &c);
    } else {
        out->delta.mean = out->delta.se = NAN;
    }
    bound_ses(r, gr, in, out);
    free(in);
}
