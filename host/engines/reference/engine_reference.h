/* The serial reference engine: METHOD §2–8 in double precision, plain. */
#ifndef POLMC_ENGINE_REFERENCE_H
#define POLMC_ENGINE_REFERENCE_H

#include <stdint.h>
#include "polmc/scene.h"
#include "polmc/tally.h"

/* Traces history `index` of the stream `seed` and writes its scores
 * x[polmc_nchan(ndet)] (zeroed first).  Returns 1 if the history hit the
 * max_events cap, else 0. */
int polmc_reference_history(const polmc_scene *s, uint64_t seed, uint64_t index, double *x);

/* One collision as an observer sees it (validation only: the analog
 * estimator of METHOD §5, the escape checks of the stiff-case tests): called at
 * every face hit, after the flight and before any scoring or reflection. */
typedef struct {
    long event;          /* 1 for the first collision of the history */
    int face;            /* enum polmc_face */
    const double *from;  /* where the flight started: emission point or previous hit */
    const double *raw;   /* from + t·l as computed, before METHOD §4 step 2 put it on the face */
    const double *x;     /* the hit point, on the face plane */
    const double *l;     /* direction of the flight (unit) */
    const double *S;     /* incoming Stokes vector (the polarized weight) */
    double w;            /* incoming scalar weight */
} polmc_hit;

typedef void (*polmc_hit_fn)(void *ctx, const polmc_hit *h);

/* polmc_reference_history with an observer: hook(ctx, h) at every collision
 * (hook may be NULL).  The history, its random numbers and its scores are
 * exactly those of polmc_reference_history. */
int polmc_reference_history_hook(const polmc_scene *s, uint64_t seed, uint64_t index, double *x,
                                 polmc_hit_fn hook, void *ctx);

/* The kernels the engine scores with, for the tests to check the engine's own
 * code: G(p→d) of METHOD §5 for a point p with inward face normal Np (0
 * unless both cosines are positive; the direct term and the local estimate),
 * and the local estimate's kernel at a collision at p on face f: G, or with
 * the scene's estimator.near_wall_radius ε > 0 and p within ε of d the near
 * region's mean kernel Ω_f/A_f (host/physics/near_wall.h). */
double polmc_reference_geometry_factor(const double p[3], const double Np[3], const polmc_detector *d);
double polmc_reference_local_kernel(const polmc_scene *s, int f, const double p[3],
                                    const polmc_detector *d);

/* Adds histories [first, first+count) into t; −1 when out of memory or
 * when the scene's image_tail_ratio is out of range (an unvalidated scene).
 * The stochastic tail's table is made once per call; a single history made
 * with polmc_reference_history makes it every time (and, when
 * image_tail_ratio is 0, "auto", chooses q every time: C callers tracing
 * many single histories should set it, to polmc_scene_tail_ratio()). */
int polmc_reference_run(const polmc_scene *s, uint64_t seed, uint64_t first, uint64_t count,
                        polmc_tally *t);

/* The same histories handed one by one to fn (index, scores x[nchan], capped)
 * instead of being added to a tally (the exact accumulation of
 * engine_reference_exact.c); stops at fn's first nonzero return and returns
 * it, or −1 as polmc_reference_run. */
typedef int (*polmc_history_fn)(void *ctx, uint64_t index, const double *x, int capped);
int polmc_reference_each(const polmc_scene *s, uint64_t seed, uint64_t first, uint64_t count,
                         polmc_history_fn fn, void *ctx);

#endif
