/* The OpenCL engine: one work-item per photon history (METHOD §4–7), kernels
 * compiled for the scene (METHOD §9), tallies accumulated on the device. */
#ifndef POLMC_ENGINE_OPENCL_H
#define POLMC_ENGINE_OPENCL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "polmc/scene.h"
#include "polmc/tally.h"

/* A choice the engine makes unless told: 0 leaves it to the engine. */
typedef enum { POLMC_CL_AUTO = 0, POLMC_CL_ON, POLMC_CL_OFF } polmc_cl_switch;
typedef enum { POLMC_CL_PATH_AUTO = 0, POLMC_CL_PATH_FUSED, POLMC_CL_PATH_RECORDS } polmc_cl_path;
typedef enum { POLMC_CL_SHAPE_AUTO = 0, POLMC_CL_SHAPE_CPU, POLMC_CL_SHAPE_GPU } polmc_cl_shape;

/* Zero-initialised options are the engine's defaults.  The fields after
 * double_precision are tuning knobs and test handles: none changes a tally
 * (the tests compare them bitwise) except test_xlim and test_sq_fine, which
 * exist so that a test can reach code that real scores rarely do.  By name:
 * polmc_cl_options_set, `polmc run --engine-option` (docs/ENVIRONMENT.md). */
typedef struct {
    const char *device;   /* NULL: first device; else an index ("0", "1", ...) or a name substring */
    int generic;          /* build the unspecialised kernel */
    int double_precision; /* float64 arithmetic (needs cl_khr_fp64) */
    size_t local_size;    /* work-items per work group; 0: 64 on a GPU, 8 on a CPU */
    uint64_t launch_size; /* histories per kernel launch (at most 2^18); 0: the engine sizes
                             launches to ~0.1 s each */
    /* The kind of device the kernels are shaped for (vector widths, record
     * layout, reductions, local size), so that PoCL can run the GPU shape
     * and a simulated GPU the CPU one; 0: POLMC_CL_SHAPE from the
     * environment if set, else the device's own kind.  polmc_cl_create only. */
    polmc_cl_shape shape;
    int vector_width;     /* detector lanes per work-item, 4, 8 or 16; 0: 4 on a GPU, else the
                             narrowest that holds every detector */
    polmc_cl_path path;   /* 0: fused (trace and score in one pass) for one chunk of detectors,
                             else records (trace once, score the records per chunk) */
    int no_lanes;         /* 1: never walk histories as vector lanes (the scalar walk instead) */
    polmc_cl_switch wg_reduce; /* exact sums reduced per work group in local memory; 0: on a GPU */
    polmc_cl_switch pieces;    /* per-history exact sums added as 24-bit pieces; 0: on a CPU */
    int det_global;       /* 1: the detector table in global memory even where constant memory
                             would hold it */
    int no_chain_skip;    /* 1: also compute the image chains whose weight is exactly 0 */
    uint32_t record_cap;  /* collision records per history, fixed; 0: 32, doubled while more
                             than 1 % of a launch's histories overflow them */
    uint32_t histories_per_item; /* at most, per trace work-item; 0: 2 on a GPU, 16 on a CPU */
    uint32_t score_block; /* histories per scoring work-item on a CPU device; 0: 256 */
    int test_xlim;        /* the kernel's range check lowered to 2^test_xlim units (at most 108),
                             so that a test sees an out-of-range score fail the run; 0: 108 */
    int test_sq_fine;     /* the squares' fine range lowered to 2^test_sq_fine fine units (at
                             most 108), so that a test sends squares through the coarse range;
                             0: 108 */
} polmc_cl_options;

/* Sets the option an assignment "NAME=VALUE" names (the field's name; the
 * enumerations by word: shape=auto|cpu|gpu, path=auto|fused|records,
 * wg_reduce and pieces =auto|on|off).  0, or -1 with a one-line err for an
 * unknown name or a bad value; o is unchanged then. */
int polmc_cl_options_set(polmc_cl_options *o, const char *assignment, char *err, size_t errlen);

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
