/* The serial reference engine: SPEC §2–8 in double precision, plain. */
#ifndef POLMC_ENGINE_REFERENCE_H
#define POLMC_ENGINE_REFERENCE_H

#include <stdint.h>
#include "polmc/scene.h"
#include "polmc/tally.h"

/* Traces history `index` of the stream `seed` and writes its scores
 * x[polmc_nchan(ndet)] (zeroed first).  Returns 1 if the history hit the
 * max_events cap, else 0. */
int polmc_reference_history(const polmc_scene *s, uint64_t seed, uint64_t index, double *x);

/* Adds histories [first, first+count) into t. */
int polmc_reference_run(const polmc_scene *s, uint64_t seed, uint64_t first, uint64_t count,
                        polmc_tally *t);

#endif
