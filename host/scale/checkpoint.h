/* Checkpoint and resume (--checkpoint FILE, --resume FILE; docs/USER_GUIDE.md
 * "Checkpoints").
 *
 * A checkpoint holds what the rest of a run depends on: the scene (its
 * canonical JSON), the seed, the requested count, the engine configuration
 * (engine, precision, generic or specialised kernel, device kind), the
 * program version, the next history index, the batch-means state (bitwise)
 * and the engine's exact state (host/engines/xengine.h).  Histories are a function
 * of (seed, index) and the tallies a function of the exact sums, so a run
 * resumed from it, any number of times, ends with bitwise the tallies of
 * the run never interrupted.
 *
 * The file is binary, little-endian: an 8-byte magic, the format, the
 * payload's length and its FNV-1a 64 checksum, then the payload.  It is
 * written to FILE.tmp, flushed to the disk and renamed onto FILE, so a
 * crash leaves the previous checkpoint or the new one.  Reading checks the
 * length and the checksum before parsing anything, so a truncated or
 * corrupted file is refused whole, never half-read. */
#ifndef POLMC_CHECKPOINT_H
#define POLMC_CHECKPOINT_H

#include <stddef.h>
#include <stdint.h>
#include "stats/batch.h"
#include "polmc/polmc.h"
#include "polmc/tally.h"
#include "engines/xengine.h"

/* What a run is, for the comparison with a checkpoint (strings are copied). */
typedef struct {
    const char *scene_json;   /* canonical: the effective scene, unformatted */
    uint64_t seed, photons;
    const char *engine;       /* "opencl" or "reference" */
    const char *precision;    /* "float" or "double" */
    int generic;              /* the unspecialised kernel */
    polmc_message_fn message; /* the warnings of a resumed run (another commit or device);
                                 NULL: none */
    void *message_ctx;
} polmc_checkpoint_run;

typedef struct polmc_checkpoint polmc_checkpoint;

/* What a checkpoint holds of its run, for `--resume FILE` alone: its scene
 * (malloc'd, the caller frees), seed, count, engine, precision, kernel. */
typedef struct {
    char *scene_json;
    uint64_t seed, photons;
    char engine[16], precision[8];
    int generic;
} polmc_checkpoint_about;
/* 0, or −1 with a one-line message (the file verified as for a resume). */
int polmc_checkpoint_peek(const char *path, polmc_checkpoint_about *out, char *err, size_t errlen);

/* write_path: where checkpoints go (NULL: resume_path, if any).
 * resume_path: the checkpoint to continue (NULL: a fresh run); it is read,
 * verified and compared with run here, so that a refusal comes before any
 * work.  every: seconds between writes (a write also ends every run).
 * NULL with a one-line message in err when a file cannot be used. */
polmc_checkpoint *polmc_checkpoint_open(const char *write_path, const char *resume_path,
                                        double every, const polmc_checkpoint_run *run, char *err,
                                        size_t errlen);
void polmc_checkpoint_free(polmc_checkpoint *c);

/* Once the engine exists: its device kind ("cpu", "gpu", …, "host" for the
 * reference) and name, and its exact state's size and meaning, which a
 * resumed checkpoint must match.  0, or −1 with the message in err. */
int polmc_checkpoint_bind(polmc_checkpoint *c, const char *device_kind, const char *device,
                          const polmc_xengine *x, char *err, size_t errlen);

/* For the runner (runner.c).  restore: a fresh run leaves everything as it
 * is; a resumed one loads the exact state into x, fills t from it, and
 * restores the batch means and the seconds of the sessions before. */
int polmc_checkpoint_restore(polmc_checkpoint *c, const polmc_xengine *x, polmc_tally *t,
                             polmc_batches *b, double *seconds, char *err, size_t errlen);
/* After a batch: writes when `every` seconds have passed since the last
 * write, or when final.  0, or −1 with the message in err. */
int polmc_checkpoint_step(polmc_checkpoint *c, const polmc_xengine *x, const polmc_tally *t,
                          const polmc_batches *b, double seconds, int final, char *err,
                          size_t errlen);

#endif
