/* The OpenCL engine: one work-item per photon history (METHOD §4–7), kernels
 * compiled for the scene (METHOD §9), tallies accumulated on the device. */
#ifndef POLMC_ENGINE_OPENCL_H
#define POLMC_ENGINE_OPENCL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "polmc/scene.h"
#include "polmc/tally.h"

typedef struct {
    const char *device;   /* NULL: first device; else an index ("0", "1", ...) or a name substring */
    int generic;          /* build the unspecialised kernel */
    int double_precision; /* float64 arithmetic (needs cl_khr_fp64) */
    size_t local_size;    /* 0: the engine chooses */
    uint64_t launch_size; /* histories per kernel launch; 0: the engine chooses (~0.1 s each) */
} polmc_cl_options;

typedef struct polmc_cl polmc_cl;

/* Lists platforms and devices with their indices; returns the number of devices. */
int polmc_cl_list_devices(FILE *out);
/* 1 when at least one OpenCL device exists. */
int polmc_cl_available(void);
/* The number of devices (the indices --device takes: 0 .. count − 1). */
int polmc_cl_device_count(void);

polmc_cl *polmc_cl_create(const polmc_scene *s, const polmc_cl_options *o, char *err, size_t errlen);
/* Adds histories [first, first+count) of stream `seed` into t; 0 on success. */
int polmc_cl_run(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, polmc_tally *t,
                 char *err, size_t errlen);
const char *polmc_cl_device_name(const polmc_cl *e);
/* Seconds clBuildProgram took (PoCL: far less when its kernel cache hits). */
double polmc_cl_compile_seconds(const polmc_cl *e);
void polmc_cl_free(polmc_cl *e);
/* "cpu", "gpu", "accelerator" or "other". */
const char *polmc_cl_device_kind(const polmc_cl *e);

/* The exact state (host/engines/xengine.h; polmc_engine_cl_x in engine_setup.h
 * wraps these): polmc_cl_accumulate adds histories to the engine's exact
 * sums without converting them, exactly as polmc_cl_run accumulates; the
 * state is exported per detector as normalised digits (the same words
 * whatever the device's lane width), added to, cleared, and converted into
 * a tally (overwriting it).  Do not mix with polmc_cl_run on one engine. */
int polmc_cl_accumulate(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, char *err,
                        size_t errlen);
size_t polmc_cl_state_words(const polmc_cl *e);
uint64_t polmc_cl_state_signature(const polmc_cl *e);
void polmc_cl_state_save(const polmc_cl *e, int64_t *w);
void polmc_cl_state_clear(polmc_cl *e);
int polmc_cl_state_add(polmc_cl *e, const int64_t *w, char *err, size_t errlen);
void polmc_cl_state_fill(polmc_cl *e, polmc_tally *t);

/* The complete OpenCL C source (generated prelude + embedded kernel) that
 * polmc_cl_create would build for s and o on a device of the given kind (gpu
 * 1: GPU, 0: CPU) whose constant buffer holds constant_limit bytes (`polmc
 * kernel-source` passes 65536, OpenCL's minimum, unless told), without a
 * device.  A malloc'd string, or NULL with err set. */
char *polmc_cl_generate_source(const polmc_scene *s, const polmc_cl_options *o, size_t constant_limit,
                               int gpu, char *err, size_t errlen);

#endif
