/* Statistical checks of every detector's estimate (METHOD §8.5): whether the
 * standard error printed beside E can itself be trusted.
 *
 * Modelled on the ten checks of MCNP's tally fluctuation chart, made from
 * what the tallies hold: the per-history sums Σx, Σx² of the run, the same
 * sums per batch (host/stats/batch.h; the batch boundaries are the convergence
 * checkpoints, "the last half" is the checkpoints at N/2 … N), and the
 * high-score tail counts (polmc/tail_bins.h).  Each check is applied to the
 * per-history totals of E_pol and of E_sca; a check that cannot be made (too
 * few batches, no light, no tail counts) is "n/a" and fails nothing.
 *
 *   rse        R = SE/|E| ≤ 0.05 (MCNP's bound for point detectors)
 *   rse_trend  R falls like 1/√N: the least-squares slope of ln R against
 *              ln N over the last half lies within max(0.25, fom_tol/(2 ln 2))
 *              of −0.5 (a relative change f of F = 1/(R²N) over the last
 *              half, a factor 2 in N, is a change f/(2 ln 2) of that slope:
 *              the trend is held to the fom check's tolerance)
 *   vov        the variance of the variance, VOV = Var(s²)/s⁴, ≤ 0.1;
 *              Var(s²) by batch means of the batches' own s² (METHOD §8.5
 *              says why batches, not Σx³ and Σx⁴)
 *   vov_trend  VOV does not rise over the last half where it matters: it
 *              fails when VOV(N) > 2·VOV(N/2) and VOV(N) > 0.01 (1/N predicts
 *              VOV(N) = VOV(N/2)/2; the batch estimate from 16 batches at N/2
 *              is noisy enough that ratios up to ~2.6 occur by chance)
 *   fom        the figure of merit per history, F = 1/(R²N) = E²/Var x, is
 *              constant over the last half: |F_k/F − 1| ≤ max(0.05, 3√VOV + 4R)
 *   batch_se   the batch-means SE agrees with the per-history SE:
 *              |SE_batch/SE − 1| ≤ 5/√(2(B−1)), five of the ratio's standard
 *              deviations for iid scores of finite variance
 *   tail       the pdf of the largest scores falls faster than x⁻³ (so the
 *              variance exists): the slope s of a Pareto fit to the largest
 *              scores (25 to 200 of them, polmc_tail_fit_size), pdf ∝ x^−s,
 *              is not significantly below 3 (10: no tail to speak of).  Significantly: the probability
 *              that scores with s = 3 exactly read a slope this low or lower
 *              is below POLMC_CK_ALARM_RATE/(2·ndet), so that a healthy
 *              run of any number of detectors warns for its tails with a
 *              probability of at most POLMC_CK_ALARM_RATE (Bonferroni).  A
 *              slope below 3 that is not significant is what 25 scores can
 *              say: not yet enough to judge; it passes.
 *              MCNP fits its 201 largest; near a face with the bounded
 *              estimate the largest scores form clusters (the near regions'
 *              average kernel times the weights ρ^n) far above the bulk, and
 *              a fit reaching below a cluster reads gap-then-cluster as a
 *              shallow tail: there the fit keeps to the top 25, which see
 *              the cluster's own steep end. */
#ifndef POLMC_CHECKS_H
#define POLMC_CHECKS_H

#include <stdint.h>
#include "polmc/scene.h"
#include "polmc/tally.h"
#include "stats/batch.h"

enum polmc_check {
    POLMC_CK_RSE = 0,
    POLMC_CK_RSE_TREND,
    POLMC_CK_VOV,
    POLMC_CK_VOV_TREND,
    POLMC_CK_FOM,
    POLMC_CK_BATCH_SE,
    POLMC_CK_TAIL,
    POLMC_CK_N
};
extern const char *const polmc_check_names[POLMC_CK_N];

enum { POLMC_CK_NA = -1, POLMC_CK_FAIL = 0, POLMC_CK_PASS = 1 };

#define POLMC_CK_RSE_MAX 0.05
/* A score whose per-history spread, R·√N, is below this is constant to the
 * arithmetic's rounding (a point luminaire's direct light in a black room):
 * exact, with nothing for the checks to judge (METHOD §8.5).  The float
 * kernel's rounded squares alone leave an apparent spread of up to
 * √(2⁻²⁴) ≈ 2.4·10⁻⁴; a Monte Carlo score of any real room spreads by far
 * more than 10⁻³. */
#define POLMC_CK_EXACT_SPREAD 1e-3
#define POLMC_CK_VOV_MAX 0.1
#define POLMC_CK_VOV_TREND_FLOOR 0.01
#define POLMC_CK_TAIL_MIN 3.0
/* The share of healthy runs, of any size, the tail check may warn in. */
#define POLMC_CK_ALARM_RATE 0.01
#define POLMC_CK_TAIL_CAP 10.0      /* the slope reported when the fit finds no tail */
#define POLMC_CK_TAIL_FIT 25        /* the fewest histories the tail fit aims at */
#define POLMC_CK_TAIL_FIT_MAX 200   /* the most (MCNP: 201) */
#define POLMC_CK_TAIL_PER 500       /* one more per this many histories of the run */
#define POLMC_CK_TAIL_FEWEST 25     /* fewer above the threshold and the slope is n/a */
/* A failing detector this close to a face, without estimator.near_wall_radius,
 * is said to be failing because of the wall (docs/USER_GUIDE.md "Near walls"). */
#define POLMC_CK_NEAR_WALL 0.01
/* Fewer effective histories (Σx)²/Σx² than this is a cause of its own. */
#define POLMC_CK_FEW 100

/* The Pareto fit of one row of tail counts. */
typedef struct {
    double slope, se;   /* pdf ∝ x^−slope (capped at POLMC_CK_TAIL_CAP; se NaN then) */
    int floor_bin;      /* the fit uses the bins from this one up */
    uint64_t n;         /* histories in the fit */
} polmc_tail_fit;

/* How many of the largest scores the tail fit aims at in a run of N
 * histories: N/POLMC_CK_TAIL_PER within [POLMC_CK_TAIL_FIT, _MAX], so the
 * slope's SE (≈ α/√n) shrinks as the run grows; POLMC_CK_TAIL_FIT alone
 * where the detector is `clustered`, within estimator.near_wall_radius of a
 * face: its bounded near-region scores form clusters far above the bulk,
 * and a fit reaching below a cluster reads gap-then-cluster as a shallow
 * tail (METHOD §8.5). */
int polmc_tail_fit_size(double histories, int clustered);

/* The maximum-likelihood Pareto index of counts c[POLMC_TAIL_BINS] (the bin
 * edges of polmc/tail_bins.h, the top bin open) over the bins from the
 * highest one below which ≥ n_fit histories lie above; n = 0 and slope NaN
 * when fewer than POLMC_CK_TAIL_FEWEST. */
polmc_tail_fit polmc_tail_fit_counts(const uint64_t *c, int n_fit);

/* P(a fit of n scores from a tail with slope exactly 3 reads f.slope or less):
 * the ML index of n Pareto scores above a known floor is a = n/Σ ln(x/x₀), and
 * for index 2 (slope 3) 2Σ is a Gamma(n, 1) variate, so the probability is
 * Q(n, 2n/a), the regularized upper incomplete gamma function (a before
 * the (n−1)/n bias correction).  1 where the slope is capped; NaN where the
 * fit is n/a. */
double polmc_tail_p_value(polmc_tail_fit f);

/* Q(s, x) = Γ(s, x)/Γ(s), s > 0, x ≥ 0. */
double polmc_gamma_q(double s, double x);

/* The lower edge of tail bin j, in units of the threshold τ. */
double polmc_tail_edge(int j);

typedef struct {
    double mean, rse, n_eff;
    double rse_slope;               /* NaN: n/a */
    double vov, vov_half;           /* at the last checkpoint and near N/2 (NaN: n/a) */
    double fom_per_history;         /* 1/(R²N) at the end */
    double fom;                     /* 1/(R² T), 1/s; NaN without a time */
    double fom_spread, fom_tol;     /* max |F_k/F − 1| over the last half, and its bound */
    double batch_ratio, batch_tol;  /* SE_batch/SE, and the bound on |ratio − 1| */
    polmc_tail_fit tail;
    double tail_p, tail_alpha;      /* polmc_tail_p_value, and the bound it fails below */
    double rse_slope_tol;           /* the bound on |rse_slope + 0.5| */
    double tail_floor;              /* the fit's lowest score, in the estimate's units */
    signed char status[POLMC_CK_N];
} polmc_check_row;

enum { POLMC_CAUSE_NEAR_WALL = 1, POLMC_CAUSE_FEW = 2 };

typedef struct polmc_det_checks {
    polmc_check_row q[2];   /* E_pol, E_sca */
    int passed;             /* no check failed for either */
    unsigned causes;        /* POLMC_CAUSE_* where a check failed and the cause is known */
    double wall_distance;   /* to the nearest face whose plane the detector is not on */
    int wall_face;
} polmc_det_checks;

/* c[ndet] from the tally t, its closed batches b (NULL: none) and the run's
 * seconds (≤ 0: unknown).  The batches must cover exactly t's histories
 * (after polmc_batches_finish), or the checks use the closed ones only
 * (mid-run: then R and F are those of the last closed batch). */
void polmc_checks_compute(const polmc_scene *s, const polmc_tally *t, const polmc_batches *b,
                          double seconds, polmc_det_checks *c);

/* Detectors with a failed check. */
int polmc_checks_failed(const polmc_det_checks *c, int ndet);

/* Whether the checks can say anything: enough batches for the trends. */
int polmc_checks_applicable(const polmc_batches *b);

#endif
