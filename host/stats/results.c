/* The results of a run assembled from its tally (means and per-history
 * SEs), its batches (batch-means SEs) and the Stokes channels (DoP, AoP):
 * the one module above tally, batch and stokes. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "stats/results.h"
#include "physics/stokes.h"
#include "physics/tail.h"

/* Order K's part of Δ = P/S − 1: removing the order-K terms P_K, S_K from
 * both totals changes Δ by P/S − (P − P_K)/(S − S_K) ≈ (P_K − (P/S)·S_K)/S
 * to first order in the (small) order-K share.  In a series that decays by
 * r per order the orders beyond K add about r/(1 − r) times this: the
 * truncation bias of Δ, within a factor ~1 for r ≈ 1/2 and far less for
 * physical Fresnel (r ≈ 0.05–0.1). */
static double delta_truncation(const polmc_det_result *o)
{
    double P = o->E_pol.mean, S = o->E_sca.mean;
    if (S == 0) return 0;
    return (o->imgK_pol.mean - (P / S) * o->imgK_sca.mean) / S;
}

int polmc_results_from_tally(const polmc_scene *s, const polmc_tally *t, polmc_results *r)
{
    memset(r, 0, sizeof *r);
    r->ndet = s->ndet;
    r->det = calloc((size_t)(s->ndet > 0 ? s->ndet : 1), sizeof *r->det);
    if (!r->det) return -1;
    for (int d = 0; d < s->ndet; d++) {
        r->det[d].E_pol_batch_se = r->det[d].E_sca_batch_se = NAN;
        r->det[d].rel_diff_batch_se = NAN;
    }
    r->photons = t->histories;
    r->truncated_histories = t->truncated;
    for (int d = 0; d < s->ndet; d++) {
        polmc_det_result *o = &r->det[d];
        o->E_pol = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_TOT_POL));
        o->E_sca = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_TOT_SCA));
        o->rel_diff = polmc_tally_rel_diff(t, d);
        o->direct = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_DIRECT));
        o->images_pol = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_IMG_POL));
        o->images_sca = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_IMG_SCA));
        o->diffuse_pol = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_DIF_POL));
        o->diffuse_sca = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_DIF_SCA));
        o->imgK_pol = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_IMGK_POL));
        o->imgK_sca = polmc_tally_estimate(t, polmc_chan_det(d, POLMC_D_IMGK_SCA));
        o->tail_exp = t->tail_exp[d];
        memcpy(o->tail, t->tail + (size_t)d * POLMC_TAIL_ROWS * POLMC_TAIL_BINS, sizeof o->tail);
        /* Truncation indicator: the share of the highest image order in the
         * whole estimate, the larger of the polarized and scalar ones; its
         * error neglects the (positive) covariance with E, so it is an upper
         * estimate. */
        double sp = o->E_pol.mean > 0 ? fabs(o->imgK_pol.mean) / o->E_pol.mean : 0;
        double ss = o->E_sca.mean > 0 ? fabs(o->imgK_sca.mean) / o->E_sca.mean : 0;
        if (sp >= ss) {
            o->truncation_share = sp;
            o->truncation_share_se = o->E_pol.mean > 0 ? o->imgK_pol.se / o->E_pol.mean : 0;
        } else {
            o->truncation_share = ss;
            o->truncation_share_se = o->imgK_sca.se / o->E_sca.mean;
        }
        if (o->truncation_share >= r->image_truncation_share) {
            r->image_truncation_share = o->truncation_share;
            r->image_truncation_share_se = o->truncation_share_se;
        }
        if (s->image_series == POLMC_SERIES_DETERMINISTIC) {
            o->delta_truncation = delta_truncation(o);
            double se = o->rel_diff.se, dt = fabs(o->delta_truncation);
            o->delta_truncation_over_se = dt == 0 ? 0 : se > 0 ? dt / se : INFINITY;
            if (o->delta_truncation_over_se > r->delta_truncation_over_se) {
                r->delta_truncation_over_se = o->delta_truncation_over_se;
                r->delta_truncation_worst = d;
            }
        }
    }
    polmc_results_stokes(r, t);
    for (int f = 0; f < POLMC_NFACES; f++) {
        polmc_face_result *o = &r->face[f];
        o->E_avg_pol = polmc_tally_estimate(t, polmc_chan_face(s->ndet, f, POLMC_F_INC_POL));
        o->E_avg_sca = polmc_tally_estimate(t, polmc_chan_face(s->ndet, f, POLMC_F_INC_SCA));
        o->absorbed_pol = polmc_tally_estimate(t, polmc_chan_face(s->ndet, f, POLMC_F_ABS_POL));
        o->absorbed_sca = polmc_tally_estimate(t, polmc_chan_face(s->ndet, f, POLMC_F_ABS_SCA));
    }
    r->absorbed_total = polmc_tally_estimate(t, polmc_chan_global(s->ndet, POLMC_G_ABS_POL));
    r->absorbed_total_sca = polmc_tally_estimate(t, polmc_chan_global(s->ndet, POLMC_G_ABS_SCA));
    r->absorbed_obstacles = polmc_tally_estimate(t, polmc_chan_global(s->ndet, POLMC_G_ABS_OBST_POL));
    r->absorbed_obstacles_sca = polmc_tally_estimate(t, polmc_chan_global(s->ndet, POLMC_G_ABS_OBST_SCA));
    r->events_per_history = polmc_tally_estimate(t, polmc_chan_global(s->ndet, POLMC_G_EVENTS));
    return 0;
}

void polmc_results_free(polmc_results *r)
{
    free(r->det);
    r->det = NULL;
    free(r->checks);
    r->checks = NULL;
    if (r->batches) polmc_batches_free(r->batches);
    free(r->batches);
    r->batches = NULL;
}

static double rel_diff_of(const double *sum, double n, void *ctx)
{
    (void)n;
    const int *c = ctx;
    return sum[c[0]] / sum[c[1]] - 1;
}

void polmc_results_take_batches(polmc_results *r, const polmc_tally *t, polmc_batches *b)
{
    polmc_batches *own = malloc(sizeof *own);
    if (!own) {
        polmc_batches_free(b);
        return;
    }
    *own = *b;
    r->batches = own;
    r->nbatch = b->nbatch;
    for (int d = 0; d < r->ndet; d++) {
        polmc_det_result *o = &r->det[d];
        int c[2] = { polmc_chan_det(d, POLMC_D_TOT_POL), polmc_chan_det(d, POLMC_D_TOT_SCA) };
        o->E_pol_batch_se = polmc_batches_channel_se(own, t->sum, t->histories, c[0]);
        o->E_sca_batch_se = polmc_batches_channel_se(own, t->sum, t->histories, c[1]);
        o->rel_diff_batch_se = t->sum[c[1]] != 0 && t->sum[c[0]] != 0
            ? polmc_batches_estimate(own, t->sum, t->histories, rel_diff_of, c).se : NAN;
    }
    polmc_results_stokes_batches(r, t, own);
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
        o->v_over_i.mean = o->E_pol.mean != 0 ? o->S_V.mean / o->E_pol.mean : NAN;
        o->dop.se = o->aop_deg.se = o->v_over_i.se = NAN;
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

static double v_over_i_of(const double *sum, double n, void *ctx)
{
    (void)n;
    const stokes_ctx *c = ctx;
    return sum[c->i] != 0 ? sum[c->v] / sum[c->i] : NAN;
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
        o->v_over_i.se = isnan(o->v_over_i.mean)
                             ? NAN
                             : polmc_batches_estimate(b, t->sum, t->histories, v_over_i_of, &c).se;
    }
}
