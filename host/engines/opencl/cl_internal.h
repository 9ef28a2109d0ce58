/* What the OpenCL engine's files (host/engines/opencl/) share: the layouts
 * of the exact sums and buffers, the engine's state, and the functions one
 * file offers the others.  Not the engine's interface (engine_opencl.h). */
#ifndef POLMC_CL_INTERNAL_H
#define POLMC_CL_INTERNAL_H

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <CL/cl.h>
#include "engines/opencl/engine_opencl.h"
#include "physics/image_tail.h"
#include "polmc/cl_layout.h"

static const double PI = 3.14159265358979323846;

#define VW_MAX 16
/* the layouts the kernel shares (polmc/cl_layout.h, polmc/channels.h) */
#define DSLOTS POLMC_DSLOTS
#define SQ_COARSE POLMC_SQ_COARSE
#define DET_ROWS POLMC_DET_ROWS
#define TAIL_COUNTS(ndet) ((size_t)(ndet) * POLMC_TAIL_ROWS * POLMC_TAIL_BINS)
#define FG_NCHAN POLMC_FG_NCHAN
#define FG_EVENTS POLMC_FG_GLOBAL(POLMC_G_EVENTS)
#define FG_FACES POLMC_FG_GLOBAL(0)   /* the face channels come first */
#define XLIM 108            /* |scaled score| < 2^XLIM */
#define MAX_LAUNCH (1u << 18)   /* histories per launch: 2^18·2^XLIM < 2^127 */
#define S_SUM 64
#define S_SQ 61
#define S_FINE 72           /* the squares' fine unit: 2^-72 of a typical square */
#define REC_FIELDS POLMC_REC_FIELDS

/* Layout of the generic kernel's parameter buffers. */
enum { P_L = 0, P_SRC = 3, P_WMIN = 6, P_AREA = 7, P_A = 13, P_RHO_D = 19, P_DR = 25, P_KD = 31,
       P_N = 37, P_RHO_S = 43, P_INVN2 = 49, P_NEAR_EPS2 = 55, P_K = 56, P_COUNT = 62 };
enum { IP_NDET = 0, IP_K = 1, IP_ABSORBING = 2, IP_MODEL = 3, IP_T = 9, IP_TAIL = 15, IP_METAL = 16,
       IP_COUNT = 22 };

/* The scene as the kernel reads it (kernel_scene.c). */
typedef struct {
    double L[3], src[3], wmin, area[6], a[6], rho_d[6], dr[6], kd[6], n[6], rho_s[6], invn2[6], k[6];
    int model[6];
    int metal[6];   /* k > 0, decided on the host: a float k may round to 0 (METHOD §3.2) */
    uint32_t T[6];
    /* rough and polarizing diffuse faces (METHOD §3.4–3.5) */
    double alpha[6];   /* GGX roughness, 0: smooth */
    int pdiff[6];      /* diffuse_model fresnel */
    int ext[6];        /* polmc_material_is_extended */
    double am[6];      /* the specular fraction as a mirror of the image chains: a, or 0 when rough */
} kscene;

/* A device and its platform (devices.c). */
typedef struct {
    cl_platform_id platform;
    cl_device_id device;
} dev_entry;

/* 192-bit two's complement accumulator. */
typedef struct { uint64_t w[3]; } i192;

/* The engine: its device, program and buffers, the configuration the
 * kernel is built for, and the exact sums of the accumulation in progress. */
struct polmc_cl {
    cl_device_id dev;
    cl_context ctx;
    cl_command_queue q;
    cl_program prog;
    cl_kernel ktrace, kscore, khist;
    cl_mem acc, cnt, P, IP, DET, SC;
    cl_mem REC, TAG, NREC, OVF;   /* the collision records of a launch (see the kernel) */
    cl_mem TT;                    /* the image tail's threshold table */
    cl_mem TC;                    /* the high-score tail's 32-bit counters on the device (fold_tail) */
    size_t tc_words;              /* their number: ndet × the rows computed × POLMC_TAIL_BINS */
    uint64_t tc_pending;          /* histories run since the device counters were last folded */
    int tc_dirty;                 /* they may hold counts of a call that failed */
    int *ht_exp;                  /* [ndet] their thresholds 2^e (polmc_tail_thresholds) */
    uint64_t *ht;                 /* [TAIL_COUNTS] the counts of the accumulation in progress */
    cl_uint *ht_words;            /* [tc_words] the device counters, read back */
    uint64_t *ht_base, *ht_snap;  /* [TAIL_COUNTS] the tally's counts, like base and snap */
    polmc_tail *tail;             /* the image tail (host/physics/image_tail.h): on, q, table */
    uint32_t cap;                 /* records per history */
    int cap_fixed;                /* by the options: cap never grows */
    uint32_t overflowed;          /* histories of the last launch whose records did not fit */
    int warming;                  /* the empty launch of polmc_cl_create (polmc_ocl_warm_kernels) */
    uint64_t nh;                  /* histories per launch the record buffers hold */
    int det_constant;             /* the detector table fits the device's constant memory */
    int gpu;                      /* CL_DEVICE_TYPE_GPU */
    int fused;                    /* trace and score in one pass (one detector chunk) */
    int lanes, hw;                /* the fused walk with hw histories as vector lanes */
    int lanes_trace;              /* the trace pass with hw histories as lanes */
    int wg_reduce;                /* exact sums reduced per work group (local memory) */
    int pieces;                   /* exact sums added as 24-bit pieces (POLMC_PIECES) */
    cl_kernel klanes, klanes_trace;
    int no_chain_skip;            /* keep the zero image chains (options.no_chain_skip) */
    size_t rec_budget;            /* bytes for the record buffers */
    char name[256];
    int dbl, generic, vw, nchunk, ndet, nchan;
    char build_options[256];
    int act_sca, act_img, act_pol;
    int ext;   /* some face is rough or polarizing diffuse (METHOD §3.4–3.5) */
    size_t nslot;             /* 128-bit slots */
    size_t local;
    int local_from_user;
    uint64_t score_block;     /* histories per scoring work-item on a CPU device (launch) */
    int grouped;              /* the detector sums converted per group of POLMC_GROUP histories */
    int xlim;                 /* the kernel's range check, 2^xlim units */
    int sq_fine;              /* the squares' fine range: below 2^sq_fine fine units */
    uint32_t cu;              /* compute units */
    uint32_t hpw;             /* histories per work-item (at most) */
    uint64_t launch_fixed;    /* histories per launch if the user fixed it, else 0 */
    double sec_per_hist;      /* measured, for the launch size */
    double compile_seconds;
    double flux;
    long max_events;
    int *E;                   /* [nslot] exponent of the slot's unit 2^-E */
    uint64_t *host_words;     /* [2·nslot] read-back */
    i192 *sum;                /* [nslot] the accumulation in progress */
    uint64_t hist, trunc;
    /* the tally being continued (see polmc_cl_run) */
    const polmc_tally *ct;
    uint64_t ct_seed, ct_next;
    uint64_t base_hist, base_trunc;
    double *base, *snap;      /* [2·nchan + ndet] tally arrays at the start / as last written */
    char kind[16];            /* "cpu", "gpu", "accelerator" or "other" (checkpoints) */
};

/* The functions below are shared by the files named; polmc_ocl_ keeps them
 * apart from the engine's interface (polmc_cl_) and, like every symbol of
 * libpolmc, under polmc_. */

/* ---- errors.c */
const char *polmc_ocl_error_name(cl_int e);
#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
void polmc_ocl_set_err(char *err, size_t n, const char *fmt, ...);
/* Reports a failed OpenCL call; returns -1. */
int polmc_ocl_fail(char *err, size_t n, const char *what, cl_int rc);

/* Returns -1 from the calling function, whose err and errlen get the
 * message, when the OpenCL call fails. */
#define CL_CHECK(call, what)                                                  \
    do {                                                                      \
        cl_int rc_ = (call);                                                  \
        if (rc_ != CL_SUCCESS) return polmc_ocl_fail(err, errlen, what, rc_); \
    } while (0)

/* ---- options.c */
int polmc_ocl_check_options(const polmc_cl_options *o, char *err, size_t errlen);
int polmc_ocl_shape_for(const polmc_cl_options *o, int *gpu, char *err, size_t errlen);

/* ---- devices.c */
int polmc_ocl_select_device(const char *want, dev_entry *out, char *err, size_t errlen);
void polmc_ocl_dev_string(cl_device_id d, cl_device_info what, char *buf, size_t n);
int polmc_ocl_has_extension(cl_device_id d, const char *ext);

/* ---- kernel_scene.c */
void polmc_ocl_kernel_scene(const polmc_scene *s, kscene *k);
int polmc_ocl_near_rows(const polmc_scene *s, size_t lanes, double *rows);
void polmc_ocl_chain_index_bounds(const polmc_scene *s, int off, int lo[3], int hi[3]);

/* ---- exact_sums.c */
void polmc_ocl_i192_add128(i192 *a, uint64_t lo, int64_t hi);
void polmc_ocl_choose_scales(polmc_cl *e, const polmc_scene *s, double *scale);
void polmc_ocl_fill_tally(const polmc_cl *e, polmc_tally *t);

/* POLMC_CL_VERBOSE set and not "0": the compiler's warnings and the build
 * log of every kernel build on stderr (engine_opencl.c) */
static inline int polmc_ocl_verbose(void)
{
    const char *v = getenv("POLMC_CL_VERBOSE");
    return v && *v && strcmp(v, "0") != 0;
}

/* ---- program.c */
int polmc_ocl_configure(polmc_cl *e, const polmc_scene *s, const polmc_cl_options *o, int gpu,
                        uint64_t constant_bytes, char *err, size_t errlen);
char *polmc_ocl_build_prelude(const polmc_cl *e, const polmc_scene *s, const kscene *k);
/* the bytes of the constant tables of a room of sources[] or obstacles[] */
size_t polmc_ocl_room_table_bytes(const polmc_scene *s, size_t real_size);
int polmc_ocl_build_kernel(polmc_cl *e, const char *prelude, char *err, size_t errlen);

/* ---- launch.c */
int polmc_ocl_create_buffers(polmc_cl *e, const polmc_scene *s, const kscene *k, char *err,
                             size_t errlen);
int polmc_ocl_alloc_records(polmc_cl *e, char *err, size_t errlen);
int polmc_ocl_warm_kernels(polmc_cl *e, char *err, size_t errlen);
int polmc_ocl_run_launches(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, char *err,
                           size_t errlen);

#endif
