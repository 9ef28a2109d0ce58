/* The engine a `polmc run` uses, from its options: the reference (exact
 * sums), one OpenCL device, several devices (--device all, --device 0,1),
 * and, under mpirun, the MPI ranks on top of any of these; and the
 * checkpoint (--checkpoint, --resume).  main.c only calls this. */
#ifndef POLMC_ENGINE_SETUP_H
#define POLMC_ENGINE_SETUP_H

#include <stddef.h>
#include <stdint.h>
#include "scale/checkpoint.h"
#include "engines/opencl/engine_opencl.h"
#include "scale/runner.h"

typedef struct {
    const char *engine;           /* "reference" or "opencl" (NULL: opencl) */
    polmc_cl_options cl;          /* cl.device: an index, a name, "all" or a comma list */
    const char *checkpoint;       /* --checkpoint FILE, or NULL */
    const char *resume;           /* --resume FILE, or NULL */
    double checkpoint_every;      /* seconds between checkpoints */
    uint64_t seed, photons;
    const char *scene_json;       /* the effective scene, unformatted */
    polmc_message_fn message;     /* warnings (a resumed checkpoint's); NULL: none */
    void *message_ctx;
} polmc_setup_args;

typedef struct polmc_setup polmc_setup;

/* Makes the engine (and on rank 0 the checkpoint, and the MPI layer over
 * the engine).  Returns 0, or the exit code (2: bad input, 3: no usable
 * device, 1: other) with a one-line message in err.  *own is set either
 * way; polmc_setup_free it. */
int polmc_setup_create(const polmc_scene *s, const polmc_setup_args *a, polmc_setup **own,
                       char *err, size_t errlen);
void polmc_setup_free(polmc_setup *own);

/* What MPI ranks must agree on: scene, seed, count, engine configuration. */
uint64_t polmc_setup_fingerprint(const polmc_setup *own);
/* Rank 0 (or a single process): the engine for polmc_run, and the
 * checkpoint (NULL without --checkpoint/--resume). */
polmc_engine *polmc_setup_engine(polmc_setup *own);
polmc_checkpoint *polmc_setup_checkpoint(polmc_setup *own);
/* This process's own exact engine (what an MPI worker serves with). */
const polmc_xengine *polmc_setup_local(const polmc_setup *own);

#endif
