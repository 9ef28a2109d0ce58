/* The batch loop shared by both engines: histories are run in batches until
 * the requested count, a time limit, a target relative error or a signal
 * stops the run; every batch boundary is a checkpoint of the convergence log. */
#ifndef POLMC_RUNNER_H
#define POLMC_RUNNER_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "polmc/polmc.h"
#include "polmc/scene.h"
#include "polmc/tally.h"
#include "engines/xengine.h"

/* Adds histories [first, first+count) of stream seed into t; 0 on success. */
typedef int (*polmc_engine_fn)(void *ctx, const polmc_scene *s, uint64_t seed, uint64_t first,
                               uint64_t count, polmc_tally *t, char *err, size_t errlen);

typedef struct {
    const char *name;     /* "reference" or "opencl" */
    const char *device;   /* what runs it */
    polmc_engine_fn run;
    void *ctx;
    uint64_t min_batch;   /* a batch worth launching */
    uint64_t max_batch;   /* keeps one batch well under a second */
    /* The engine's exact state (host/engines/xengine.h), or NULL: when set, the
     * runner runs batches through it (accumulate, then fill) instead of
     * run, and checkpoints can save and restore it. */
    const polmc_xengine *x;
} polmc_engine;

/* --target-rse and --target-delta-se never stop a run before this many histories. */
#define POLMC_TARGET_MIN_HISTORIES 1000

typedef struct {
    uint64_t photons;         /* histories to run (the upper bound when other rules apply) */
    uint64_t seed;
    double time_limit;        /* seconds of wall time (time_spent, then the tracing); 0: none */
    double target_rse;        /* stop when every detector's E_pol and E_sca RSE ≤ this
                                 (after at least POLMC_TARGET_MIN_HISTORIES); 0: none */
    FILE *convergence;        /* CSV log, or NULL */
    volatile sig_atomic_t *stop_flag;  /* set asynchronously to stop after the batch in flight */
    polmc_progress_fn progress;  /* after every batch and at the end (polmc/polmc.h); NULL: none */
    double target_delta_se;   /* stop when every detector's SE of Δ ≤ this (detectors where
                                 Δ is undefined, E_sca = 0, do not count); with target_rse,
                                 both must hold; 0: none */
    void *progress_ctx;
    polmc_message_fn message;  /* notes (the cost of a very long run), one line each; NULL: none */
    void *message_ctx;
    double time_spent;        /* seconds of the time limit spent before the tracing (the
                                 setup, the kernel's build); the limit bounds it + the tracing */
} polmc_run_config;

/* The reference engine as a polmc_engine (ctx unused). */
polmc_engine polmc_engine_reference(void);

/* Runs; fills r (caller frees).  Returns 0 on success, −1 on an engine error
 * (message in err).  r->partial is set when a signal stopped the run. */
int polmc_run(const polmc_scene *s, const polmc_engine *e, const polmc_run_config *c,
              polmc_results *r, char *err, size_t errlen);

/* The same with --checkpoint / --resume (host/scale/checkpoint.h; ck may be NULL):
 * a resumed run starts from the checkpoint's state, and the state is saved
 * every few seconds and at the end.  Needs an engine with an exact state. */
struct polmc_checkpoint;
int polmc_run_checkpointed(const polmc_scene *s, const polmc_engine *e, const polmc_run_config *c,
                           struct polmc_checkpoint *ck, polmc_results *r, char *err, size_t errlen);

/* The worst relative standard error over the detectors (E_pol and E_sca). */
double polmc_worst_rse(const polmc_scene *s, const polmc_tally *t);

/* The worst SE of Δ over the detectors where Δ is defined (E_sca ≠ 0); 0 when
 * it is defined nowhere. */
double polmc_worst_delta_se(const polmc_scene *s, const polmc_tally *t);

#endif
