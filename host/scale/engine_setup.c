/* The engine of a run; see engine_setup.h. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "engines/reference/engine_reference_exact.h"
#include "scale/engine_setup.h"
#include "stats/exact_sum.h"
#include "scale/mpi_run.h"
#include "scale/multi_device.h"
#include "output/report.h"
#include "util/files.h"

struct polmc_setup {
    polmc_xref *ref;
    polmc_cl *cl;
    polmc_multi *multi;
    polmc_xengine local;   /* this process's engine */
    polmc_xengine mpi;     /* rank 0: over all ranks */
    polmc_engine e;
    polmc_checkpoint *ck;
    uint64_t fingerprint;
    char device[256];
};

/* ---- one OpenCL device as an exact engine -------------------------------------------- */

static int cl_accumulate(void *ctx, uint64_t seed, uint64_t first, uint64_t count, char *err,
                         size_t errlen)
{
    return polmc_cl_accumulate(ctx, seed, first, count, err, errlen);
}
static void cl_save(void *ctx, int64_t *w) { polmc_cl_state_save(ctx, w); }
static void cl_clear(void *ctx) { polmc_cl_state_clear(ctx); }
static int cl_add(void *ctx, const int64_t *w, char *err, size_t errlen)
{
    return polmc_cl_state_add(ctx, w, err, errlen);
}
static int cl_fill(void *ctx, polmc_tally *t, char *err, size_t errlen)
{
    (void)err, (void)errlen;
    polmc_cl_state_fill(ctx, t);
    return 0;
}

static polmc_xengine cl_engine(polmc_cl *cl)
{
    polmc_xengine x = { cl, polmc_cl_state_words(cl), polmc_cl_state_signature(cl), cl_accumulate,
                        cl_save, cl_clear, cl_add, cl_fill };
    return x;
}

/* The runner's run() for an engine driven through its exact state (unused:
 * the runner prefers x; kept so that the engine is complete). */
static int x_run(void *ctx, const polmc_scene *s, uint64_t seed, uint64_t first, uint64_t count,
                 polmc_tally *t, char *err, size_t errlen)
{
    (void)s;
    const polmc_xengine *x = ctx;
    if (x->accumulate(x->ctx, seed, first, count, err, errlen) != 0) return -1;
    return x->fill(x->ctx, t, err, errlen);
}

/* ---- the setup --------------------------------------------------------------------------- */

int polmc_setup_create(const polmc_scene *s, const polmc_setup_args *a, polmc_setup **own,
                       char *err, size_t errlen)
{
    polmc_setup *u = calloc(1, sizeof *u);
    *own = u;
    if (!u) {
        snprintf(err, errlen, "out of memory");
        return 1;
    }
    int reference = a->engine && !strcmp(a->engine, "reference");
    int root = polmc_mpi_rank() == 0;
    const char *precision = reference || a->cl.double_precision ? "double" : "float";
    /* checkpoint first: a refusal comes before the kernel builds */
    if (root && (a->checkpoint || a->resume)) {
        const char *wp = a->checkpoint ? a->checkpoint : a->resume;
        if (polmc_check_output_path(wp, err, errlen) != 0) return 2;
        polmc_checkpoint_run run = { a->scene_json, a->seed, a->photons,
                                     reference ? "reference" : "opencl", precision,
                                     reference ? 0 : a->cl.generic, a->message,
                                     a->message_ctx };
        if (!(u->ck = polmc_checkpoint_open(a->checkpoint, a->resume, a->checkpoint_every, &run,
                                            err, errlen)))
            return 2;
    }
    const char *kind;
    if (reference) {
        if (!(u->ref = polmc_xref_create(s))) {
            snprintf(err, errlen, "out of memory for %d detectors", s->ndet);
            return 1;
        }
        u->local = polmc_xref_engine(u->ref);
        kind = "host";
        snprintf(u->device, sizeof u->device, "host CPU (serial, double)");
    } else {
        if (!polmc_cl_available()) {
            snprintf(err, errlen, "no OpenCL device found (install pocl-opencl-icd, or use --engine reference)");
            return 3;
        }
        if (polmc_multi_requested(a->cl.device)) {
            int input;
            if (!(u->multi = polmc_multi_create(s, &a->cl, a->cl.device, &input, err, errlen)))
                return input ? 2 : 3;
            u->local = polmc_multi_engine(u->multi);
            kind = polmc_multi_device_kind(u->multi);
            snprintf(u->device, sizeof u->device, "%s", polmc_multi_device_name(u->multi));
        } else {
            if (!(u->cl = polmc_cl_create(s, &a->cl, err, errlen))) return 3;
            u->local = cl_engine(u->cl);
            kind = polmc_cl_device_kind(u->cl);
            snprintf(u->device, sizeof u->device, "%s", polmc_cl_device_name(u->cl));
        }
    }
    if (u->ck && polmc_checkpoint_bind(u->ck, kind, u->device, &u->local, err, errlen) != 0) return 2;
    uint64_t h = polmc_fnv1a64(POLMC_FNV1A64_INIT, a->scene_json, strlen(a->scene_json));
    uint64_t v[7] = { a->seed, a->photons, (uint64_t)reference, (uint64_t)a->cl.generic,
                      (uint64_t)a->cl.double_precision, (uint64_t)u->local.words,
                      u->local.signature };
    u->fingerprint = polmc_fnv1a64(h, v, sizeof v);

    u->e.name = reference ? "reference" : "opencl";
    u->e.min_batch = reference ? 200 : 1 << 14;
    u->e.max_batch = reference ? 20000 : 1 << 20;
    u->e.x = &u->local;
    if (polmc_mpi_active() && root) {
        u->mpi = polmc_mpi_engine(&u->local);
        u->e.x = &u->mpi;
        /* the ranks share each batch; the batch-means schedule does not
         * depend on this (only on --photons and min_batch) */
        u->e.max_batch *= (uint64_t)polmc_mpi_size();
        size_t n = strlen(u->device);
        snprintf(u->device + n, sizeof u->device - n, " x %d MPI ranks", polmc_mpi_size());
    }
    u->e.run = x_run;
    u->e.ctx = (void *)u->e.x;
    u->e.device = u->device;
    return 0;
}

void polmc_setup_free(polmc_setup *u)
{
    if (!u) return;
    polmc_checkpoint_free(u->ck);
    polmc_xref_free(u->ref);
    polmc_cl_free(u->cl);
    polmc_multi_free(u->multi);
    free(u);
}

uint64_t polmc_setup_fingerprint(const polmc_setup *u) { return u->fingerprint; }
polmc_engine *polmc_setup_engine(polmc_setup *u) { return &u->e; }
polmc_checkpoint *polmc_setup_checkpoint(polmc_setup *u) { return u->ck; }
const polmc_xengine *polmc_setup_local(const polmc_setup *u) { return &u->local; }
