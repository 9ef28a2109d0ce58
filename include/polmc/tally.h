/* Per-history tallies and the statistics made from them (METHOD §5, §6, §8).
 *
 * Every history starts with weight w0 = Φ and produces one score x_c per
 * channel c; the estimate is the mean over histories and its standard error
 * sqrt((<x²> - <x>²)/N).  (Summing with w0 = Φ/N, METHOD §4, is the
 * same estimator, and the mean form lets a run stop at any N.)
 *
 * Both engines fill the same polmc_tally: sums of x_c and x_c² per channel,
 * and per detector Σ (x_tot_pol − x_tot_sca)², which the error of
 * Δ = E_pol/E_sca - 1 needs (delta method; the squared difference rather
 * than the product Σ x_pol·x_sca, whose use cancels catastrophically when
 * the two differ little, see tally.c).  The channel layout is shared by
 * definition; how an engine accumulates it is its own business.
 */
#ifndef POLMC_TALLY_H
#define POLMC_TALLY_H

#include <stdint.h>
#include "polmc/polmc.h"
#include "polmc/scene.h"
#include "polmc/channels.h"
#include "polmc/tail_bins.h"

static inline int polmc_chan_det(int d, int c) { return d * POLMC_D_NCHAN + c; }
static inline int polmc_chan_face(int ndet, int f, int c)
{
    return ndet * POLMC_D_NCHAN + f * POLMC_F_NCHAN + c;
}
static inline int polmc_chan_global(int ndet, int c)
{
    return ndet * POLMC_D_NCHAN + POLMC_NFACES * POLMC_F_NCHAN + c;
}
static inline int polmc_nchan(int ndet) { return polmc_chan_global(ndet, POLMC_G_NCHAN); }

typedef struct {
    int ndet, nchan;
    uint64_t histories;
    uint64_t truncated;   /* histories stopped by max_events */
    double *sum;          /* [nchan] Σ x */
    double *sumsq;        /* [nchan] Σ x² */
    double *cross;        /* [ndet]  Σ (x_tot_pol − x_tot_sca)² */
    /* The high-score tail (polmc/tail_bins.h): tail[(d·POLMC_TAIL_ROWS + row)·POLMC_TAIL_BINS + j]
     * histories in bin j of detector d's threshold 2^tail_exp[d]. */
    uint64_t *tail;       /* [ndet·POLMC_TAIL_ROWS·POLMC_TAIL_BINS] */
    int *tail_exp;        /* [ndet], POLMC_TAIL_OFF where none */
} polmc_tally;

int polmc_tally_init(polmc_tally *t, int ndet);
void polmc_tally_zero(polmc_tally *t);
void polmc_tally_free(polmc_tally *t);
/* t += o (same layout). */
void polmc_tally_add(polmc_tally *t, const polmc_tally *o);
/* Adds one history's scores x[nchan], traced with source flux Φ = flux:
 * the tail counts (polmc/tail_bins.h) bin x_tot/Φ above 2^tail_exp[d]. */
void polmc_tally_add_history(polmc_tally *t, const double *x, double flux);

typedef struct { double mean, se; } polmc_estimate;

typedef struct {
    polmc_estimate E_pol, E_sca, rel_diff;
    polmc_estimate direct, images_pol, images_sca, diffuse_pol, diffuse_sca;
    polmc_estimate imgK_pol, imgK_sca;
    double truncation_share;      /* the IMGK channels' share of E (order K, or the sampled
                                     tail), the larger of pol and sca; see tally.c */
    double truncation_share_se;
    /* Deterministic series only (0 otherwise): order K's part of Δ,
     * (P_K − (P/S)·S_K)/S, and |that|/SE(Δ) (+inf when SE(Δ) = 0 and it is not 0).
     * The orders beyond K that the series leaves out are of this size or
     * less when the orders decay by 1/2 or faster. */
    double delta_truncation, delta_truncation_over_se;
    /* The same SEs from batch means (host/stats/batch.h), NaN when the run has
     * fewer than POLMC_BATCH_MIN batches or no batches (polmc check). */
    double E_pol_batch_se, E_sca_batch_se, rel_diff_batch_se;
    /* The polarization state (METHOD §5.1, host/physics/stokes.h): Q, U, V of the
     * irradiance in the detector frame (per-history SEs), the degree and the
     * angle of polarization (SEs from batch means: NaN without enough
     * batches; the means NaN where undefined: no light, or no linear part
     * for the angle). */
    polmc_estimate S_Q, S_U, S_V;
    polmc_estimate dop, aop_deg;
    polmc_estimate v_over_i;   /* the circular part V/I (SE from batch means, as dop's) */
    /* The high-score tail's counts (polmc/tail_bins.h): row 0 TOT_POL, row 1
     * TOT_SCA, above 2^tail_exp (POLMC_TAIL_OFF: none counted). */
    int tail_exp;
    uint64_t tail[POLMC_TAIL_ROWS * POLMC_TAIL_BINS];
} polmc_det_result;

typedef struct {
    polmc_estimate E_avg_pol, E_avg_sca, absorbed_pol, absorbed_sca;
} polmc_face_result;

typedef struct {
    char engine[32];
    char device[128];
    char precision[8];            /* "float" or "double" (the reference: double) */
    char kernel[16];              /* "specialised", "generic"; "none" for the reference */
    char scene_hash[32];          /* "fnv1a64:" + 16 hex digits of the effective scene's compact JSON */
    uint64_t photons, seed;
    double seconds;
    double setup_seconds;         /* before the tracing: the scene's build, the kernel's compilation */
    int partial;                  /* run stopped before the requested N */
    char stop_reason[16];         /* "histories", "target_rse", "target_delta_se",
                                     "time_limit" or "interrupted" */
    uint64_t truncated_histories;
    polmc_estimate events_per_history;
    polmc_estimate absorbed_total, absorbed_total_sca;
    polmc_estimate absorbed_obstacles, absorbed_obstacles_sca;   /* part of the total */
    double image_truncation_share, image_truncation_share_se; /* the worst detector */
    double delta_truncation_over_se;  /* the worst detector's (deterministic series) */
    int delta_truncation_worst;       /* its index */
    int ndet;
    polmc_det_result *det;        /* [ndet] */
    polmc_face_result face[POLMC_NFACES];
    int nbatch;                   /* batches behind the *_batch_se, 0 if none */
    struct polmc_batches *batches;  /* owned, or NULL (host/stats/batch.h) */
    struct polmc_det_checks *checks;  /* [ndet], owned, or NULL: the statistical checks
                                         (host/stats/checks.h) */
    /* --target-rse/--target-delta-se: the SE targets were met at some
     * point while the statistical checks had not passed (the run then went
     * on, and stopped by another rule if stop_reason is not a target) */
    int target_met_checks_failed;
} polmc_results;

/* Above this |order K's part of Δ| / SE(Δ) a run with the deterministic
 * series warns that Δ is truncated; above this share of E, that E is. */
#define POLMC_DELTA_TRUNCATION_WARN 0.1
#define POLMC_E_TRUNCATION_WARN 1e-3

/* Means, standard errors, Δ with its delta-method error. */
int polmc_results_from_tally(const polmc_scene *s, const polmc_tally *t, polmc_results *r);
void polmc_results_free(polmc_results *r);

/* Mean and standard error of a channel. */
polmc_estimate polmc_tally_estimate(const polmc_tally *t, int chan);

/* Detector d's Δ = E_pol/E_sca − 1 with its delta-method SE (METHOD §8). */
polmc_estimate polmc_tally_rel_diff(const polmc_tally *t, int d);

#endif
