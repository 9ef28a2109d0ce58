/* The batch loop; see runner.h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "stats/batch.h"
#include "stats/results.h"
#include "scale/checkpoint.h"
#include "stats/checks.h"
#include "engines/reference/engine_reference.h"
#include "polmc/groups.h"
#include "output/report.h"
#include "scale/runner.h"
#include "physics/tail.h"
#include "util/clock.h"

static int reference_fn(void *ctx, const polmc_scene *s, uint64_t seed, uint64_t first,
                        uint64_t count, polmc_tally *t, char *err, size_t errlen)
{
    (void)ctx;
    if (polmc_reference_run(s, seed, first, count, t) != 0) {
        snprintf(err, errlen, "reference engine: out of memory");
        return -1;
    }
    return 0;
}

polmc_engine polmc_engine_reference(void)
{
    polmc_engine e = { "reference", "host CPU (serial, double)", reference_fn, NULL, 200, 20000, NULL };
    return e;
}

double polmc_worst_rse(const polmc_scene *s, const polmc_tally *t)
{
    double worst = 0;
    for (int d = 0; d < s->ndet; d++) {
        int ch[2] = { polmc_chan_det(d, POLMC_D_TOT_POL), polmc_chan_det(d, POLMC_D_TOT_SCA) };
        for (int i = 0; i < 2; i++) {
            polmc_estimate e = polmc_tally_estimate(t, ch[i]);
            double rse = e.mean != 0 ? e.se / fabs(e.mean) : (e.se > 0 ? INFINITY : 0);
            if (rse > worst) worst = rse;
        }
    }
    return worst;
}

double polmc_worst_delta_se(const polmc_scene *s, const polmc_tally *t)
{
    polmc_results r;
    if (polmc_results_from_tally(s, t, &r) != 0) return INFINITY;
    double worst = 0;
    for (int d = 0; d < s->ndet; d++)
        if (r.det[d].E_sca.mean != 0 && !(r.det[d].rel_diff.se <= worst))
            worst = isnan(r.det[d].rel_diff.se) ? INFINITY : r.det[d].rel_diff.se;   /* never reached */
    polmc_results_free(&r);
    return worst;
}

/* One batch: through the exact state where the engine has one. */
static int engine_step(const polmc_engine *e, const polmc_scene *s, uint64_t seed, uint64_t first,
                       uint64_t n, polmc_tally *t, char *err, size_t errlen)
{
    if (!e->x) return e->run(e->ctx, s, seed, first, n, t, err, errlen);
    if (e->x->accumulate(e->x->ctx, seed, first, n, err, errlen) != 0) return -1;
    return e->x->fill(e->x->ctx, t, err, errlen);
}

static void log_checkpoint(FILE *f, const polmc_scene *s, const polmc_tally *t, double seconds)
{
    polmc_results r;
    if (polmc_results_from_tally(s, t, &r) != 0) return;
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *o = &r.det[d];
        char name[2 * POLMC_NAME_MAX + 3];
        polmc_csv_field(name, sizeof name, s->det[d].name);
        fprintf(f, "%llu,%.6f,%s,%.10g,%.4g,%.10g,%.4g,%.8g,%.4g\n",
                (unsigned long long)t->histories, seconds, name, o->E_pol.mean,
                o->E_pol.se, o->E_sca.mean, o->E_sca.se, o->rel_diff.mean, o->rel_diff.se);
    }
    fflush(f);
    polmc_results_free(&r);
}

/* SE ∝ T^−½: the time from here until an SE of se reaches target. */
static double time_to_target(double elapsed, double se, double target)
{
    if (!(se > 0) || !isfinite(se)) return se > 0 ? INFINITY : 0;
    return fmax(elapsed * ((se / target) * (se / target) - 1), 0);
}

/* Where the run stands (polmc_progress): the rate, the worst RSE, the worst
 * SE of Δ (with a target for it) and the time left to whichever rule stops
 * first (both targets, when both are set). */
static void report_progress(const polmc_scene *s, const polmc_tally *t, const polmc_run_config *c,
                            double elapsed, int failing, int final)
{
    polmc_progress p;
    memset(&p, 0, sizeof p);
    p.histories = t->histories;
    p.photons = c->photons < POLMC_MAX_PHOTONS ? c->photons : 0;
    p.seconds = elapsed + c->time_spent;
    p.time_limit = c->time_limit;
    p.rate = elapsed > 0 ? (double)t->histories / elapsed : 0;
    p.worst_rse = polmc_worst_rse(s, t);
    p.target_rse = c->target_rse;
    p.worst_delta_se = NAN;
    p.target_delta_se = c->target_delta_se;
    p.checks_failing = failing > 0 ? failing : 0;
    p.final = final;
    double eta = INFINITY;
    if (c->time_limit > 0) eta = fmax(c->time_limit - c->time_spent - elapsed, 0);
    if (p.photons && p.rate > 0) eta = fmin(eta, (double)(c->photons - t->histories) / p.rate);
    double to_targets = 0;
    if (c->target_rse > 0) to_targets = time_to_target(elapsed, p.worst_rse, c->target_rse);
    if (c->target_delta_se > 0) {
        p.worst_delta_se = polmc_worst_delta_se(s, t);
        to_targets = fmax(to_targets, time_to_target(elapsed, p.worst_delta_se, c->target_delta_se));
    }
    if (c->target_rse > 0 || c->target_delta_se > 0) eta = fmin(eta, to_targets);
    p.eta = eta;
    c->progress(c->progress_ctx, &p);
}

/* A run of an enormous number of histories says, once, after its first
 * batch, what it will cost at the rate measured so far. */
static void warn_duration(const polmc_run_config *c, const polmc_tally *t, double elapsed)
{
    if (!c->message || c->time_limit > 0 || c->target_rse > 0 || c->target_delta_se > 0 ||
        elapsed <= 0 || t->histories == 0)
        return;
    double rate = (double)t->histories / elapsed;
    double total = (double)c->photons / rate;
    if (total < 3600) return;
    static const struct { double s; const char *unit; } units[] = {
        { 365.25 * 86400, "years" }, { 86400, "days" }, { 3600, "hours" }
    };
    int u = 0;
    while (u < 2 && total < units[u].s) u++;
    char line[256];
    snprintf(line, sizeof line,
             "polmc: note: at %.3g histories/s, %llu histories take ~%.3g %s; SIGINT (Ctrl-C) "
             "stops with the results so far",
             rate, (unsigned long long)c->photons, total / units[u].s, units[u].unit);
    c->message(c->message_ctx, line);
}

int polmc_run(const polmc_scene *s, const polmc_engine *e, const polmc_run_config *c,
              polmc_results *r, char *err, size_t errlen)
{
    return polmc_run_checkpointed(s, e, c, NULL, r, err, errlen);
}

int polmc_run_checkpointed(const polmc_scene *s, const polmc_engine *e, const polmc_run_config *c,
                           struct polmc_checkpoint *ck, polmc_results *r, char *err, size_t errlen)
{
    polmc_tally t;
    polmc_batches bm;
    memset(r, 0, sizeof *r);
    if (polmc_tally_init(&t, s->ndet) != 0) {
        snprintf(err, errlen, "out of memory for %d detectors", s->ndet);
        return -1;
    }
    polmc_tail_thresholds(s, t.tail_exp);   /* the tail counts (METHOD §8.4) */
    /* With a stopping rule the count is only an upper bound: batches sized
     * from it (--photons 1e12 --time-limit 60) would leave one batch. */
    int ruled = c->time_limit > 0 || c->target_rse > 0 || c->target_delta_se > 0;
    uint64_t planned = ruled ? POLMC_MAX_PHOTONS : c->photons;
    if (polmc_batches_init(&bm, s->ndet,
                           polmc_batches_first_size(planned, e->min_batch >= 1024 ? e->min_batch / 16 : 64,
                                                    e->min_batch / 64)) != 0) {
        polmc_tally_free(&t);
        snprintf(err, errlen, "out of memory for %d detectors", s->ndet);
        return -1;
    }
    if (c->convergence)
        fprintf(c->convergence,
                "histories,seconds,detector,E_pol,E_pol_se,E_sca,E_sca_se,rel_diff,rel_diff_se\n");
    /* --resume: the tally, the batch means and the time of the sessions before */
    double prior = 0;
    if (ck &&
        polmc_checkpoint_restore(ck, e->x, &t, &bm, &prior, err, errlen) != 0) {
        polmc_batches_free(&bm);
        polmc_tally_free(&t);
        return -1;
    }
    double t0 = polmc_now();
    /* A small first batch measures the rate, so that a slow scene (high
     * image orders) cannot overrun a time limit by a whole min_batch. */
    uint64_t batch = e->min_batch >= 16 ? e->min_batch / 16 : 1;
    int stopped = 0, rc = 0;
    const char *reason = "histories";
    /* Checkpoints of the log grow geometrically (×1.25) whatever the batch
     * sizes; the final state is always logged. */
    uint64_t next_log = 0, logged = 0;
    double elapsed = 0;
    /* The SE targets stop a run only once the statistical checks pass
     * (host/stats/checks.h): an SE that looks small early is often one that has
     * not yet met the rare large scores.  failing: detectors failing them
     * when the targets were last met (-1: not met). */
    int failing = -1, targets_met_failing = 0;
    polmc_det_checks *ck_now = NULL;
    if (c->target_rse > 0 || c->target_delta_se > 0) {
        ck_now = malloc((size_t)(s->ndet > 0 ? s->ndet : 1) * sizeof *ck_now);
        if (!ck_now) {
            snprintf(err, errlen, "out of memory for %d detectors", s->ndet);
            polmc_batches_free(&bm);
            polmc_tally_free(&t);
            return -1;
        }
    }
    /* POLMC_TEST_STEP: engine calls of this many histories (before the cuts
     * below), in place of the clock's choice (the tests: a machine of
     * another speed) */
    const char *test_step = getenv("POLMC_TEST_STEP");
    uint64_t fixed_step = test_step ? strtoull(test_step, NULL, 10) : 0;
    while (t.histories < c->photons) {
        if (c->stop_flag && *c->stop_flag) { stopped = 1; reason = "interrupted"; break; }
        uint64_t n = fixed_step ? fixed_step : batch;
        if (n > c->photons - t.histories) n = c->photons - t.histories;
        /* Launches end at batch-means boundaries (batch.h); the engines'
         * tallies do not depend on how a run is split into launches. */
        uint64_t room = polmc_batches_room(&bm, t.histories);
        if (n > room) n = room;
        /* ...and otherwise at multiples of POLMC_GROUP (or at the run's
         * end): the OpenCL engine sums groups of histories that lie inside
         * one call (include/polmc/groups.h), and the call sizes follow the
         * clock, so only the batch-means boundaries, fixed by the count, may
         * cut a group. */
        if (n < room && t.histories + n < c->photons) {
            uint64_t left = c->photons - t.histories;
            n = polmc_group_step(t.histories, n);
            if (n > room) n = room;
            if (n > left) n = left;
        }
        if (engine_step(e, s, c->seed, t.histories, n, &t, err, errlen) != 0) { rc = -1; break; }
        polmc_batches_update(&bm, &t);
        elapsed = polmc_now() - t0;
        if (ck &&
            polmc_checkpoint_step(ck, e->x, &t, &bm, prior + elapsed, 0, err, errlen) != 0) {
            rc = -1;
            break;
        }
        if (t.histories == n) warn_duration(c, &t, elapsed);
        if (c->convergence && t.histories >= next_log) {
            log_checkpoint(c->convergence, s, &t, elapsed);
            logged = t.histories;
            next_log = t.histories + t.histories / 4;
        }
        /* The SE is itself an estimate, noisy at small N (relative error
         * ≳ 1/sqrt(2N), worse for heavy-tailed scores): the target rules wait
         * for POLMC_TARGET_MIN_HISTORIES, and for the checks, before they may
         * stop a run. */
        failing = -1;
        if ((c->target_rse > 0 || c->target_delta_se > 0) &&
            t.histories >= POLMC_TARGET_MIN_HISTORIES &&
            (!(c->target_rse > 0) || polmc_worst_rse(s, &t) <= c->target_rse) &&
            (!(c->target_delta_se > 0) || polmc_worst_delta_se(s, &t) <= c->target_delta_se)) {
            failing = s->ndet;
            if (polmc_checks_applicable(&bm)) {
                polmc_checks_compute(s, &t, &bm, 0, ck_now);
                failing = polmc_checks_failed(ck_now, s->ndet);
            }
            if (failing == 0) {
                reason = c->target_delta_se > 0 ? "target_delta_se" : "target_rse";
                if (c->progress) report_progress(s, &t, c, elapsed, 0, 0);
                break;
            }
            targets_met_failing = 1;
        }
        if (c->progress) report_progress(s, &t, c, elapsed, failing, 0);
        if (c->time_limit > 0 && elapsed + c->time_spent >= c->time_limit) {
            reason = "time_limit";
            break;
        }
        /* Geometric checkpoints (×1.25 per batch), at most max_batch, and
         * at most ~0.25 s of work at the rate measured so far so that a
         * signal or a time limit is honoured promptly; with a time limit the
         * last batch is cut to the time that is left.  (The reference's tally
         * does not depend on the batch sizes; see the engines for theirs.) */
        uint64_t next = t.histories / 4;
        next = next < e->min_batch ? e->min_batch : (next > e->max_batch ? e->max_batch : next);
        double rate = elapsed > 0 ? (double)t.histories / elapsed : 0;
        if (rate > 0) {
            double budget = 0.25;
            double left = c->time_limit - c->time_spent - elapsed;
            if (c->time_limit > 0 && left < budget) budget = left;
            double cap = rate * budget;
            if ((double)next > cap) next = cap >= 1 ? (uint64_t)cap : 1;
        }
        batch = next;
    }
    if (c->convergence && rc == 0 && t.histories > 0 && logged != t.histories)
        log_checkpoint(c->convergence, s, &t, elapsed);
    if (c->progress) report_progress(s, &t, c, polmc_now() - t0, 0, 1);
    double seconds = prior + (polmc_now() - t0);
    /* the state before the open batch is closed: what a resumed run continues */
    if (rc == 0 && ck &&
        polmc_checkpoint_step(ck, e->x, &t, &bm, seconds, 1, err, errlen) != 0)
        rc = -1;
    if (rc == 0 && polmc_results_from_tally(s, &t, r) != 0) {
        snprintf(err, errlen, "out of memory");
        rc = -1;
    }
    free(ck_now);
    if (rc == 0) {
        polmc_batches_finish(&bm, &t);
        polmc_results_take_batches(r, &t, &bm);
        r->checks = malloc((size_t)(s->ndet > 0 ? s->ndet : 1) * sizeof *r->checks);
        if (!r->checks) {
            snprintf(err, errlen, "out of memory");
            rc = -1;
        } else {
            polmc_checks_compute(s, &t, r->batches, seconds, r->checks);
        }
        r->target_met_checks_failed = targets_met_failing && strncmp(reason, "target", 6) != 0;
    } else {
        polmc_batches_free(&bm);
    }
    if (rc == 0) {
        snprintf(r->engine, sizeof r->engine, "%s", e->name);
        snprintf(r->device, sizeof r->device, "%s", e->device);
        r->seed = c->seed;
        r->seconds = seconds;
        r->partial = stopped;
        snprintf(r->stop_reason, sizeof r->stop_reason, "%s", reason);
    }
    polmc_tally_free(&t);
    return rc;
}
