/* The OpenCL engine (see engine_opencl.h and kernels/polmc_history.cl).
 *
 * Kernel build.  The embedded kernel source (kernels/polmc_history.cl with
 * Random123's philox.h and polmc/rng_layout.h inlined at build time) is
 * compiled at run time behind a generated prelude.  The specialised prelude
 * (METHOD §9) turns the scene into constants: the detector count and
 * positions, the room, the source, the materials (one set when all faces
 * agree), and switches off the Fresnel/polarization code when no face is
 * specular, the image chains when K = 0 or no face is specular, and the
 * absorbing-disk code when the disk is not black.  The generic prelude only
 * fixes the precision and the vector width; the scene then comes from
 * buffers.  Both variants share every line that computes a score, so they
 * give bitwise identical tallies on the same device (tested).
 *
 * Accumulation: exact 128-bit fixed point (why: see the kernel's header).
 * The unit of slot s is 2^-E_s with E_s = S − e_s, where 2^e_s is a power of
 * two at or above the largest single contribution to that score and S is 64
 * for sums and 61 for squares and cross moments (choose_scales()).  The bound
 * behind e_s, in units of Φ (weights never exceed Φ: reflection only lowers
 * them, and roulette raises them to w_min = threshold·Φ <= Φ):
 *   detector scores: one contribution (direct, local estimate, one image) is
 *     at most w·cos_p·cos_d/(π D²) <= 1/(π h²), h the smallest positive
 *     distance of the detector (or of its images) from a face plane: cos_p
 *     is the height of the detector above the emitting face over D, so
 *     cos_p/D² <= 1/height² (points on the detector's own plane score 0);
 *   face averages: I/A_f per hit; absorbed flux: at most I per hit.
 * A history makes at most R = (1 + #images)·(1 + max_events) contributions
 * (R = 6.3e6 < 2^23 for the defaults), so |x| < 2^(e_s + log2 R) and, with
 * S reduced where needed, every scaled score stays below 2^XLIM = 2^108: the
 * sum of a launch of at most 2^18 histories fits in 127 bits.  The kernel
 * still checks every score against 2^XLIM (and for NaN) and counts
 * violations, which fail the run: nothing saturates silently.
 *
 * That single worst-case unit is too coarse for the squares of detectors
 * close to a face: (R/(πh²))² is 2^124 at h = 9.5e-7, so the unit 2^17
 * exceeded the squares themselves and Σx² rounded to 0 (SE 0).  So every
 * detector square and cross slot has a second, fine range: unit 2^-E_f,
 * E_f = E_c + G, E_c the worst-case exponent above, G = 72 − 2·e_ref − E_c
 * capped to [0, XLIM − 24] (2^e_ref >= 1/(π Lmax²), a typical score of the
 * room).  The kernel adds a square below 2^XLIM fine units to the fine
 * range and a larger one (rare: a score 2^18 times a typical one at least,
 * or beyond the cap) to the coarse range, where it is >= 2^(XLIM − G) >=
 * 2^24 units: both conversions are exact for float squares >= 2^24 fine
 * units, i.e. squares >= 2^-48 of a typical one keep >= 24 bits, for h
 * down to ~3e-6·Lmax, where G reaches the cap; closer, the fine unit is
 * 2^-191 of the worst-case square (h = 9.5e-7, Lmax = 1: 2^-67, 2^-65 of a
 * typical square).  The host adds the two ranges' values in double
 * (square_value()).
 *
 * The host adds each launch's 128-bit sums into 192-bit accumulators and
 * converts them to double only when it fills the tally: the tally is a
 * function of the exact integer sums, hence bitwise independent of the local
 * size, the histories per work-item and the launch split, and (when
 * polmc_cl_run continues the previous call on the same tally) of how the
 * histories were divided among the calls — at multiples of POLMC_GROUP
 * where the detector sums are converted per group (more than 16 detectors:
 * include/polmc/groups.h; the engine cuts its launches and work-items so).
 */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <CL/cl.h>
#include "engines/opencl/engine_opencl.h"
#include "stats/exact_sum.h"
#include "physics/image_tail.h"
#include "physics/near_wall.h"
#include "polmc/cl_layout.h"
#include "polmc/groups.h"
#include "physics/tail.h"
#include "util/clock.h"

extern const char polmc_kernel_source[];
extern const size_t polmc_kernel_source_len;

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

/* ---- error reporting -------------------------------------------------------- */

static const char *cl_error_name(cl_int e)
{
    switch (e) {
#define E(x) case x: return #x;
    E(CL_SUCCESS) E(CL_DEVICE_NOT_FOUND) E(CL_DEVICE_NOT_AVAILABLE) E(CL_COMPILER_NOT_AVAILABLE)
    E(CL_MEM_OBJECT_ALLOCATION_FAILURE) E(CL_OUT_OF_RESOURCES) E(CL_OUT_OF_HOST_MEMORY)
    E(CL_PROFILING_INFO_NOT_AVAILABLE) E(CL_MEM_COPY_OVERLAP) E(CL_IMAGE_FORMAT_MISMATCH)
    E(CL_IMAGE_FORMAT_NOT_SUPPORTED) E(CL_BUILD_PROGRAM_FAILURE) E(CL_MAP_FAILURE)
    E(CL_MISALIGNED_SUB_BUFFER_OFFSET) E(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
    E(CL_COMPILE_PROGRAM_FAILURE) E(CL_LINKER_NOT_AVAILABLE) E(CL_LINK_PROGRAM_FAILURE)
    E(CL_DEVICE_PARTITION_FAILED) E(CL_KERNEL_ARG_INFO_NOT_AVAILABLE)
    E(CL_INVALID_VALUE) E(CL_INVALID_DEVICE_TYPE) E(CL_INVALID_PLATFORM) E(CL_INVALID_DEVICE)
    E(CL_INVALID_CONTEXT) E(CL_INVALID_QUEUE_PROPERTIES) E(CL_INVALID_COMMAND_QUEUE)
    E(CL_INVALID_HOST_PTR) E(CL_INVALID_MEM_OBJECT) E(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR)
    E(CL_INVALID_IMAGE_SIZE) E(CL_INVALID_SAMPLER) E(CL_INVALID_BINARY) E(CL_INVALID_BUILD_OPTIONS)
    E(CL_INVALID_PROGRAM) E(CL_INVALID_PROGRAM_EXECUTABLE) E(CL_INVALID_KERNEL_NAME)
    E(CL_INVALID_KERNEL_DEFINITION) E(CL_INVALID_KERNEL) E(CL_INVALID_ARG_INDEX)
    E(CL_INVALID_ARG_VALUE) E(CL_INVALID_ARG_SIZE) E(CL_INVALID_KERNEL_ARGS)
    E(CL_INVALID_WORK_DIMENSION) E(CL_INVALID_WORK_GROUP_SIZE) E(CL_INVALID_WORK_ITEM_SIZE)
    E(CL_INVALID_GLOBAL_OFFSET) E(CL_INVALID_EVENT_WAIT_LIST) E(CL_INVALID_EVENT)
    E(CL_INVALID_OPERATION) E(CL_INVALID_GL_OBJECT) E(CL_INVALID_BUFFER_SIZE)
    E(CL_INVALID_MIP_LEVEL) E(CL_INVALID_GLOBAL_WORK_SIZE) E(CL_INVALID_PROPERTY)
    E(CL_INVALID_IMAGE_DESCRIPTOR) E(CL_INVALID_COMPILER_OPTIONS) E(CL_INVALID_LINKER_OPTIONS)
    E(CL_INVALID_DEVICE_PARTITION_COUNT)
#undef E
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR (no OpenCL platform installed)";
    default: return "unknown OpenCL error";
    }
}

#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
static void set_err(char *err, size_t n, const char *fmt, ...)
{
    if (!err || n == 0) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, n, fmt, ap);
    va_end(ap);
}

/* Reports a failed OpenCL call; returns -1. */
static int cl_fail(char *err, size_t n, const char *what, cl_int rc)
{
    set_err(err, n, "OpenCL: %s failed: %s (%d)", what, cl_error_name(rc), (int)rc);
    return -1;
}

#define CL_CHECK(call, what)                                         \
    do {                                                             \
        cl_int rc_ = (call);                                         \
        if (rc_ != CL_SUCCESS) return cl_fail(err, errlen, what, rc_); \
    } while (0)

/* ---- options ------------------------------------------------------------------ */

static int in_range(int v, int hi) { return v >= 0 && v <= hi; }

/* The fields a zero-initialised struct cannot get wrong, checked for
 * options set directly as well as by name; 0, or -1 with err set. */
static int check_options(const polmc_cl_options *o, char *err, size_t errlen)
{
    int vw = o->vector_width;
    const struct { int ok; const char *name, *must; } c[] = {
        { in_range(o->shape, POLMC_CL_SHAPE_GPU), "shape", "auto, cpu or gpu" },
        { vw == 0 || vw == 4 || vw == 8 || vw == 16, "vector_width", "4, 8 or 16" },
        { in_range(o->path, POLMC_CL_PATH_RECORDS), "path", "auto, fused or records" },
        { in_range(o->wg_reduce, POLMC_CL_OFF), "wg_reduce", "auto, on or off" },
        { in_range(o->pieces, POLMC_CL_OFF), "pieces", "auto, on or off" },
        { in_range(o->test_xlim, XLIM), "test_xlim", "at most 108" },
        { in_range(o->test_sq_fine, XLIM), "test_sq_fine", "at most 108" },
    };
    for (size_t i = 0; i < sizeof c / sizeof *c; i++)
        if (!c[i].ok) {
            set_err(err, errlen, "engine option %s: must be %s", c[i].name, c[i].must);
            return -1;
        }
    return 0;
}

typedef enum {
    F_SHAPE, F_VECTOR_WIDTH, F_PATH, F_NO_LANES, F_WG_REDUCE, F_PIECES, F_DET_GLOBAL, F_NO_CHAIN_SKIP,
    F_RECORD_CAP, F_LOCAL_SIZE, F_LAUNCH_SIZE, F_HISTORIES_PER_ITEM, F_SCORE_BLOCK, F_TEST_XLIM,
    F_TEST_SQ_FINE
} option_field;

static const char *const shape_words[] = { "auto", "cpu", "gpu", NULL };
static const char *const path_words[] = { "auto", "fused", "records", NULL };
static const char *const switch_words[] = { "auto", "on", "off", NULL };

/* The options by name (docs/ENVIRONMENT.md lists them for people). */
static const struct {
    const char *name;
    option_field field;
    const char *const *words;   /* the values 0, 1, ... by name; NULL: a number up to max */
    uint64_t max;
} option_names[] = {
    { "shape", F_SHAPE, shape_words, 0 },
    { "vector_width", F_VECTOR_WIDTH, NULL, VW_MAX },
    { "path", F_PATH, path_words, 0 },
    { "no_lanes", F_NO_LANES, NULL, 1 },
    { "wg_reduce", F_WG_REDUCE, switch_words, 0 },
    { "pieces", F_PIECES, switch_words, 0 },
    { "det_global", F_DET_GLOBAL, NULL, 1 },
    { "no_chain_skip", F_NO_CHAIN_SKIP, NULL, 1 },
    { "record_cap", F_RECORD_CAP, NULL, UINT32_MAX },
    { "local_size", F_LOCAL_SIZE, NULL, UINT32_MAX },
    { "launch_size", F_LAUNCH_SIZE, NULL, MAX_LAUNCH },
    { "histories_per_item", F_HISTORIES_PER_ITEM, NULL, UINT32_MAX },
    { "score_block", F_SCORE_BLOCK, NULL, UINT32_MAX },
    { "test_xlim", F_TEST_XLIM, NULL, XLIM },
    { "test_sq_fine", F_TEST_SQ_FINE, NULL, XLIM },
};

static void assign_option(polmc_cl_options *o, option_field f, uint64_t v)
{
    switch (f) {
    case F_SHAPE: o->shape = (polmc_cl_shape)v; break;
    case F_VECTOR_WIDTH: o->vector_width = (int)v; break;
    case F_PATH: o->path = (polmc_cl_path)v; break;
    case F_NO_LANES: o->no_lanes = (int)v; break;
    case F_WG_REDUCE: o->wg_reduce = (polmc_cl_switch)v; break;
    case F_PIECES: o->pieces = (polmc_cl_switch)v; break;
    case F_DET_GLOBAL: o->det_global = (int)v; break;
    case F_NO_CHAIN_SKIP: o->no_chain_skip = (int)v; break;
    case F_RECORD_CAP: o->record_cap = (uint32_t)v; break;
    case F_LOCAL_SIZE: o->local_size = (size_t)v; break;
    case F_LAUNCH_SIZE: o->launch_size = v; break;
    case F_HISTORIES_PER_ITEM: o->histories_per_item = (uint32_t)v; break;
    case F_SCORE_BLOCK: o->score_block = (uint32_t)v; break;
    case F_TEST_XLIM: o->test_xlim = (int)v; break;
    case F_TEST_SQ_FINE: o->test_sq_fine = (int)v; break;
    }
}

/* The value of a word, or of a decimal number up to max; -1 if neither. */
static int parse_option_value(const char *v, const char *const *words, uint64_t max, uint64_t *out)
{
    if (words) {
        for (uint64_t i = 0; words[i]; i++)
            if (!strcmp(v, words[i])) return *out = i, 0;
        return -1;
    }
    if (!isdigit((unsigned char)*v)) return -1;
    char *end;
    errno = 0;
    unsigned long long x = strtoull(v, &end, 10);
    if (errno || *end || x > max) return -1;
    *out = x;
    return 0;
}

int polmc_cl_options_set(polmc_cl_options *o, const char *assignment, char *err, size_t errlen)
{
    const char *eq = strchr(assignment, '=');
    size_t len = eq ? (size_t)(eq - assignment) : strlen(assignment);
    size_t i = 0, n = sizeof option_names / sizeof *option_names;
    while (i < n && !(strlen(option_names[i].name) == len && !strncmp(option_names[i].name, assignment, len)))
        i++;
    if (i == n) {
        set_err(err, errlen, "engine option '%.*s': no such option (see docs/ENVIRONMENT.md)", (int)len,
                assignment);
        return -1;
    }
    if (!eq) {
        set_err(err, errlen, "engine option %s: expects %s=VALUE", option_names[i].name, option_names[i].name);
        return -1;
    }
    uint64_t v;
    if (parse_option_value(eq + 1, option_names[i].words, option_names[i].max, &v) != 0) {
        if (option_names[i].words)
            set_err(err, errlen, "engine option %s: '%s' is not one of %s, %s, %s", option_names[i].name,
                    eq + 1, option_names[i].words[0], option_names[i].words[1], option_names[i].words[2]);
        else
            set_err(err, errlen, "engine option %s: '%s' is not a whole number from 0 to %llu",
                    option_names[i].name, eq + 1, (unsigned long long)option_names[i].max);
        return -1;
    }
    polmc_cl_options t = *o;
    assign_option(&t, option_names[i].field, v);
    if (check_options(&t, err, errlen) != 0) return -1;
    *o = t;
    return 0;
}

/* ---- devices ------------------------------------------------------------------ */

typedef struct {
    cl_platform_id platform;
    cl_device_id device;
} dev_entry;

/* All devices of all platforms, in platform order; NULL (n = 0) if none. */
static dev_entry *enumerate_devices(int *n, cl_int *why)
{
    *n = 0;
    *why = CL_SUCCESS;
    cl_uint np = 0;
    cl_int rc = clGetPlatformIDs(0, NULL, &np);
    if (rc != CL_SUCCESS || np == 0) {
        *why = rc != CL_SUCCESS ? rc : CL_DEVICE_NOT_FOUND;
        return NULL;
    }
    cl_platform_id *pl = calloc(np, sizeof *pl);
    if (!pl) return NULL;
    if (clGetPlatformIDs(np, pl, NULL) != CL_SUCCESS) {
        free(pl);
        return NULL;
    }
    dev_entry *all = NULL;
    for (cl_uint p = 0; p < np; p++) {
        cl_uint nd = 0;
        if (clGetDeviceIDs(pl[p], CL_DEVICE_TYPE_ALL, 0, NULL, &nd) != CL_SUCCESS || nd == 0) continue;
        cl_device_id *ds = calloc(nd, sizeof *ds);
        dev_entry *grown = ds ? realloc(all, (size_t)(*n + (int)nd) * sizeof *all) : NULL;
        if (!grown) {
            free(ds);
            break;
        }
        all = grown;
        if (clGetDeviceIDs(pl[p], CL_DEVICE_TYPE_ALL, nd, ds, NULL) == CL_SUCCESS)
            for (cl_uint d = 0; d < nd; d++) {
                all[*n].platform = pl[p];
                all[*n].device = ds[d];
                (*n)++;
            }
        free(ds);
    }
    free(pl);
    if (*n == 0) {
        free(all);
        all = NULL;
        *why = CL_DEVICE_NOT_FOUND;
    }
    return all;
}

static void dev_string(cl_device_id d, cl_device_info what, char *buf, size_t n)
{
    buf[0] = '\0';
    if (clGetDeviceInfo(d, what, n, buf, NULL) != CL_SUCCESS) snprintf(buf, n, "?");
    buf[n - 1] = '\0';
}

static int has_extension(cl_device_id d, const char *ext)
{
    size_t n = 0;
    if (clGetDeviceInfo(d, CL_DEVICE_EXTENSIONS, 0, NULL, &n) != CL_SUCCESS || n == 0) return 0;
    char *s = malloc(n + 1);
    if (!s) return 0;
    int found = 0;
    if (clGetDeviceInfo(d, CL_DEVICE_EXTENSIONS, n, s, NULL) == CL_SUCCESS) {
        s[n] = '\0';
        size_t k = strlen(ext);
        for (char *p = strstr(s, ext); p; p = strstr(p + 1, ext))
            if ((p == s || p[-1] == ' ') && (p[k] == ' ' || p[k] == '\0')) {
                found = 1;
                break;
            }
    }
    free(s);
    return found;
}

int polmc_cl_list_devices(FILE *out)
{
    int n;
    cl_int why;
    dev_entry *all = enumerate_devices(&n, &why);
    if (!all) {
        fprintf(out, "no OpenCL device found (%s); install an OpenCL driver, e.g. pocl-opencl-icd, "
                     "or use --engine reference\n", cl_error_name(why));
        return 0;
    }
    cl_platform_id last = NULL;
    int pidx = -1;
    for (int i = 0; i < n; i++) {
        char name[256], ver[256];
        if (all[i].platform != last) {
            last = all[i].platform;
            pidx++;
            char pname[256], pver[256];
            if (clGetPlatformInfo(last, CL_PLATFORM_NAME, sizeof pname, pname, NULL) != CL_SUCCESS)
                snprintf(pname, sizeof pname, "?");
            if (clGetPlatformInfo(last, CL_PLATFORM_VERSION, sizeof pver, pver, NULL) != CL_SUCCESS)
                snprintf(pver, sizeof pver, "?");
            pname[sizeof pname - 1] = pver[sizeof pver - 1] = '\0';
            fprintf(out, "platform %d: %s (%s)\n", pidx, pname, pver);
        }
        dev_string(all[i].device, CL_DEVICE_NAME, name, sizeof name);
        dev_string(all[i].device, CL_DEVICE_VERSION, ver, sizeof ver);
        cl_uint cu = 0;
        cl_ulong mem = 0;
        cl_device_type type = 0;
        clGetDeviceInfo(all[i].device, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof cu, &cu, NULL);
        clGetDeviceInfo(all[i].device, CL_DEVICE_GLOBAL_MEM_SIZE, sizeof mem, &mem, NULL);
        clGetDeviceInfo(all[i].device, CL_DEVICE_TYPE, sizeof type, &type, NULL);
        const char *ts = (type & CL_DEVICE_TYPE_GPU) ? "GPU"
                         : (type & CL_DEVICE_TYPE_CPU) ? "CPU"
                         : (type & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator" : "other";
        fprintf(out, "  device %d: %s\n    %s, %s, %u compute units, %.1f GiB; double: %s; "
                     "64-bit atomics: %s\n",
                i, name, ts, ver, (unsigned)cu, (double)mem / 1073741824.0,
                has_extension(all[i].device, "cl_khr_fp64") ? "yes" : "no",
                has_extension(all[i].device, "cl_khr_int64_base_atomics") ? "yes" : "no (unusable)");
    }
    free(all);
    return n;
}

int polmc_cl_device_count(void)
{
    int n;
    cl_int why;
    dev_entry *all = enumerate_devices(&n, &why);
    free(all);
    return n;
}

int polmc_cl_available(void)
{
    int n;
    cl_int why;
    dev_entry *all = enumerate_devices(&n, &why);
    free(all);
    return n > 0;
}

static int contains_nocase(const char *hay, const char *needle)
{
    for (const char *p = hay; *p; p++) {
        size_t k = 0;
        while (needle[k] && p[k] && tolower((unsigned char)p[k]) == tolower((unsigned char)needle[k]))
            k++;
        if (!needle[k]) return 1;
    }
    return !*needle;
}

/* Picks a device by index or by a case-insensitive name substring. */
static int select_device(const char *want, dev_entry *out, char *err, size_t errlen)
{
    int n;
    cl_int why;
    dev_entry *all = enumerate_devices(&n, &why);
    if (!all) {
        set_err(err, errlen, "no OpenCL device found (%s); install an OpenCL driver "
                             "(e.g. pocl-opencl-icd) or use --engine reference", cl_error_name(why));
        return -1;
    }
    int pick = -1;
    if (!want || !*want) {
        pick = 0;
    } else {
        char *end;
        long idx = strtol(want, &end, 10);
        if (*end == '\0') {
            if (idx < 0 || idx >= n) {
                set_err(err, errlen, "--device %s: no such device index (%d device%s: 0..%d; "
                                     "see polmc devices)", want, n, n == 1 ? "" : "s", n - 1);
                free(all);
                return -1;
            }
            pick = (int)idx;
        } else {
            /* the first device whose name contains it, else the first
             * device of a platform whose name contains it */
            for (int pass = 0; pass < 2 && pick < 0; pass++)
                for (int i = 0; i < n && pick < 0; i++) {
                    char name[256];
                    if (pass == 0) {
                        dev_string(all[i].device, CL_DEVICE_NAME, name, sizeof name);
                    } else if (clGetPlatformInfo(all[i].platform, CL_PLATFORM_NAME, sizeof name, name,
                                                 NULL) != CL_SUCCESS) {
                        continue;
                    }
                    name[sizeof name - 1] = '\0';
                    if (contains_nocase(name, want)) pick = i;
                }
            if (pick < 0) {
                set_err(err, errlen, "--device '%s': no device or platform name contains it "
                                     "(see polmc devices)", want);
                free(all);
                return -1;
            }
        }
    }
    *out = all[pick];
    free(all);
    return 0;
}

/* ---- the scene for the kernel ------------------------------------------------- */

/* Layout of the generic kernel's parameter buffers. */
enum { P_L = 0, P_SRC = 3, P_WMIN = 6, P_AREA = 7, P_A = 13, P_RHO_D = 19, P_DR = 25, P_KD = 31,
       P_N = 37, P_RHO_S = 43, P_INVN2 = 49, P_NEAR_EPS2 = 55, P_K = 56, P_COUNT = 62 };
enum { IP_NDET = 0, IP_K = 1, IP_ABSORBING = 2, IP_MODEL = 3, IP_T = 9, IP_TAIL = 15, IP_METAL = 16,
       IP_COUNT = 22 };

/* T = #{m in [0, 2^24): (m + 0.5)·2^-24 < a}: the kernel's "m < T" is the
 * reference's double comparison u0 < a exactly. */
static uint32_t specular_threshold(double a)
{
    double x = a * 16777216.0 - 0.5;   /* exact */
    if (!(x > 0)) return 0;
    double t = ceil(x);
    if (t > 16777216.0) t = 16777216.0;
    uint32_t T = (uint32_t)t;
    while (T > 0 && !(((double)(T - 1) + 0.5) * (1.0 / 16777216.0) < a)) T--;
    while (T < 16777216u && ((double)T + 0.5) * (1.0 / 16777216.0) < a) T++;
    return T;
}

/* Appends to a growing string. */
typedef struct {
    char *s;
    size_t len, cap;
    int oom;
} strbuf;

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void sb_printf(strbuf *b, const char *fmt, ...)
{
    if (b->oom) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(b->s + b->len, b->cap - b->len, fmt, ap);
        va_end(ap);
        if (k < 0) {
            b->oom = 1;
            return;
        }
        if (b->len + (size_t)k < b->cap) {
            b->len += (size_t)k;
            return;
        }
        size_t cap = 2 * b->cap + (size_t)k + 4096;
        char *s = realloc(b->s, cap);
        if (!s) {
            b->oom = 1;
            return;
        }
        b->s = s;
        b->cap = cap;
    }
}

/* A real literal that the kernel reads back as exactly the value the
 * buffers would hold (float or double). */
static void sb_real(strbuf *b, int dbl, double v)
{
    if (dbl) sb_printf(b, "(%a)", v);
    else sb_printf(b, "(%af)", (double)(float)v);
}

typedef struct {
    double L[3], src[3], wmin, area[6], a[6], rho_d[6], dr[6], kd[6], n[6], rho_s[6], invn2[6], k[6];
    int model[6];
    int metal[6];   /* k > 0, decided here: a float k may round to 0 (METHOD §3.2) */
    uint32_t T[6];
} kscene;

static void kernel_scene(const polmc_scene *s, kscene *k)
{
    for (int i = 0; i < 3; i++) k->L[i] = s->size[i];
    k->src[0] = s->source.center[0];
    k->src[1] = s->source.center[1];
    k->src[2] = s->source.radius;
    k->wmin = s->roulette_threshold;   /* in units of Φ: the kernel traces Φ = 1 */
    for (int f = 0; f < 6; f++) {
        const polmc_material *m = &s->face[f];
        k->area[f] = polmc_face_area(s, f);
        k->a[f] = m->a;
        k->rho_d[f] = m->rho_d;
        k->dr[f] = (1 - m->a) * m->rho_d;
        k->kd[f] = (1 - m->a) * m->rho_d / PI;
        k->n[f] = m->n;
        k->invn2[f] = 1 / (m->n * m->n);
        k->k[f] = m->k;
        k->metal[f] = m->k > 0;
        k->rho_s[f] = m->model == POLMC_FRESNEL_NORMALIZED ? m->rho_s : 1.0;
        k->model[f] = m->model == POLMC_FRESNEL_NORMALIZED ? POLMC_FRESNEL_NORMALIZED : POLMC_FRESNEL;
        k->T[f] = specular_threshold(m->a);
    }
}

/* ---- the engine ---------------------------------------------------------------- */

/* 192-bit two's complement accumulator. */
typedef struct { uint64_t w[3]; } i192;

static void i192_add128(i192 *a, uint64_t lo, int64_t hi)
{
    uint64_t uh = (uint64_t)hi, ext = hi < 0 ? UINT64_MAX : 0;
    uint64_t s0 = a->w[0] + lo;
    uint64_t c0 = s0 < lo;
    uint64_t s1 = a->w[1] + uh;
    uint64_t c1 = s1 < uh;
    uint64_t s1c = s1 + c0;
    c1 += s1c < c0;
    a->w[0] = s0;
    a->w[1] = s1c;
    a->w[2] += ext + c1;
}

/* A deterministic conversion (a pure function of the integer), relative
 * error ~2^-52. */
static double i192_to_double(const i192 *a)
{
    uint64_t w0 = a->w[0], w1 = a->w[1], w2 = a->w[2];
    int neg = (int64_t)w2 < 0;
    if (neg) {   /* negate: ~x + 1 */
        w0 = ~w0, w1 = ~w1, w2 = ~w2;
        if (++w0 == 0 && ++w1 == 0) ++w2;
    }
    long double v = ldexpl((long double)w2, 128) + ldexpl((long double)w1, 64) + (long double)w0;
    return neg ? -(double)v : (double)v;
}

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
    int warming;                  /* the empty launch of polmc_cl_create (warm_kernels) */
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
    int act_sca, act_img;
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

const char *polmc_cl_device_name(const polmc_cl *e) { return e ? e->name : "none"; }

double polmc_cl_compile_seconds(const polmc_cl *e) { return e ? e->compile_seconds : 0; }

void polmc_cl_free(polmc_cl *e)
{
    if (!e) return;
    cl_mem *mems[] = { &e->acc, &e->cnt, &e->P, &e->IP, &e->DET, &e->SC, &e->REC, &e->TAG, &e->NREC,
                       &e->OVF, &e->TT, &e->TC };
    for (size_t i = 0; i < sizeof mems / sizeof *mems; i++)
        if (*mems[i]) clReleaseMemObject(*mems[i]);
    cl_kernel ks[] = { e->ktrace, e->kscore, e->khist, e->klanes, e->klanes_trace };
    for (size_t i = 0; i < 5; i++)
        if (ks[i]) clReleaseKernel(ks[i]);
    if (e->prog) clReleaseProgram(e->prog);
    if (e->q) clReleaseCommandQueue(e->q);
    if (e->ctx) clReleaseContext(e->ctx);
    free(e->tail);
    free(e->ht_exp);
    free(e->ht);
    free(e->ht_words);
    free(e->ht_base);
    free(e->ht_snap);
    free(e->E);
    free(e->host_words);
    free(e->sum);
    free(e->base);
    free(e->snap);
    free(e);
}

/* Number of images (i,j,k) with 1 <= |i|+|j|+|k| <= K. */
static double image_count(int K)
{
    double n = 0;
    for (int i = -K; i <= K; i++)
        for (int j = -K + abs(i); j <= K - abs(i); j++) n += 2 * (K - abs(i) - abs(j)) + 1;
    return n - 1;
}

/* Smallest positive distance of a detector, or of one of its images, from a
 * face plane (choose_scales). */
static double detector_height(const polmc_scene *s, const polmc_detector *d)
{
    double h = INFINITY;
    for (int k = 0; k < 3; k++) {
        double L = s->size[k], r = d->pos[k];
        double c[2] = { fabs(r), fabs(L - r) };
        int any = 0;
        for (int i = 0; i < 2; i++)
            if (c[i] > 0) {
                any = 1;
                if (c[i] < h) h = c[i];
            }
        if (!any && L < h) h = L;
    }
    return h;
}

static int ceil_log2(double x)
{
    int e;
    double m = frexp(x, &e);   /* x = m·2^e, m in [0.5, 1) */
    return m == 0.5 ? e - 1 : e;
}

/* The exponents E of every slot, and the scales for the kernel: 2^E, and
 * 2^(E − 64) for the detector squares (the kernel's acc_sq).
 *
 * Squares and the cross slot have two ranges each (see the header): the
 * coarse unit 2^-E_c is the old single unit, set by the worst case
 * (R/(πh²))², the fine unit 2^-E_f with E_f = E_c + G targets 2^-S_FINE of
 * q_ref = 2^(2·e_ref), 2^e_ref >= 1/(π Lmax²) the scale of a typical score
 * in the room (the local estimate from a face a room size away), capped at
 * G <= XLIM − 24 so that a square the kernel routes to the coarse range
 * (>= 2^XLIM fine units) is >= 2^24 coarse units. */
static void choose_scales(polmc_cl *e, const polmc_scene *s, double *scale)
{
    double wmax = s->roulette_threshold > 1 ? s->roulette_threshold : 1;
    double R_det = (1 + image_count(s->image_order)) * (1 + (double)s->max_events) * wmax;
    double R_face = (1 + (double)s->max_events) * wmax;
    int lr_det = ceil_log2(R_det), lr_face = ceil_log2(R_face);
    int s1_det = S_SUM, s2_det = S_SQ, s1_face = S_SUM, s2_face = S_SQ;
    /* reduce S where the bound demands it (never below 24: the kernel's
     * range check then guards the rest) */
    if (s1_det > XLIM - 1 - lr_det) s1_det = XLIM - 1 - lr_det;
    if (s2_det > XLIM - 1 - 2 * lr_det) s2_det = XLIM - 1 - 2 * lr_det;
    if (s1_face > XLIM - 1 - lr_face) s1_face = XLIM - 1 - lr_face;
    if (s2_face > XLIM - 1 - 2 * lr_face) s2_face = XLIM - 1 - 2 * lr_face;
    if (s1_det < 24) s1_det = 24;
    if (s2_det < 24) s2_det = 24;
    if (s1_face < 24) s1_face = 24;
    if (s2_face < 24) s2_face = 24;
    double Lmax = fmax(s->size[0], fmax(s->size[1], s->size[2]));
    int eref = ceil_log2(1 / (PI * Lmax * Lmax));
    int emin = e->dbl ? -1000 : -126, emax = e->dbl ? 1000 : 127;
    for (size_t i = 0; i < e->nslot; i++) e->E[i] = 0;
    for (size_t i = 0; i < e->nslot; i++) scale[i] = 0;
    for (int c = 0; c < e->nchunk; c++)
        for (int l = 0; l < e->vw; l++) {
            int d = c * e->vw + l;
            int es = 0;
            if (d < s->ndet) {
                double h = detector_height(s, &s->det[d]);
                es = ceil_log2(1 / (PI * h * h));
            }
            size_t at = (size_t)c * DSLOTS * (size_t)e->vw + (size_t)l;
            for (int sl = 0; sl < POLMC_D_NCHAN; sl++) {
                int E = s1_det - es;
                if (E < emin) E = emin;
                if (E > emax) E = emax;
                e->E[at + (size_t)sl * (size_t)e->vw] = E;
                scale[at + (size_t)sl * (size_t)e->vw] = ldexp(1.0, E);
            }
            for (int sl = POLMC_SLOT_SQ(0); sl <= POLMC_SLOT_CROSS; sl++) {
                /* the cross slot holds (x_pol − x_sca)² <= 4·max(x_pol², x_sca²);
                 * |Q|, |U|, |V| <= I per contribution share I's bound */
                int Ec = s2_det - 2 * es - (sl == POLMC_SLOT_CROSS ? 2 : 0);
                if (Ec - 64 < emin) Ec = emin + 64;
                if (Ec - 64 > emax) Ec = emax + 64;
                int G = S_FINE - 2 * eref - Ec;
                if (G > XLIM - 24) G = XLIM - 24;
                if (G < 0) G = 0;
                int Ef = Ec + G;
                if (Ef - 64 > emax) Ef = emax + 64;
                size_t fi = at + (size_t)sl * (size_t)e->vw, ci = fi + (size_t)SQ_COARSE * (size_t)e->vw;
                e->E[fi] = Ef, e->E[ci] = Ec;
                scale[fi] = ldexp(1.0, Ef - 64), scale[ci] = ldexp(1.0, Ec - 64);
            }
        }
    size_t fg = (size_t)e->nchunk * DSLOTS * (size_t)e->vw;
    for (int c = 0; c < FG_NCHAN; c++) {
        int es = 0;
        int fc = c % POLMC_F_NCHAN;
        if (c < FG_FACES && (fc == POLMC_F_INC_POL || fc == POLMC_F_INC_SCA))
            es = ceil_log2(1 / polmc_face_area(s, c / POLMC_F_NCHAN));
        e->E[fg + (size_t)c] = c == FG_EVENTS ? 0 : s1_face - es;
        e->E[fg + FG_NCHAN + (size_t)c] = c == FG_EVENTS ? 0 : s2_face - 2 * es;
    }
    for (size_t i = fg; i < e->nslot; i++) {
        if (e->E[i] < emin) e->E[i] = emin;
        if (e->E[i] > emax) e->E[i] = emax;
        scale[i] = ldexp(1.0, e->E[i]);
    }
}

/* The bounded local estimate near faces (host/physics/near_wall.h): for every face f
 * and lane l, rows[f·lanes + l] = Ω_f/A_f of detector l's near region on f,
 * or −1 where the region is empty (ε = 0, h >= ε, the detector's own plane,
 * padding lanes).  The kernel scores it instead of G when the collision lies
 * within ε of the detector and the row is >= 0 (engine_reference.c,
 * local_kernel(), computes the same function where it needs it).  Returns
 * whether any region is non-empty. */
static int near_rows(const polmc_scene *s, size_t lanes, double *rows)
{
    int any = 0;
    for (int f = 0; f < POLMC_NFACES; f++)
        for (size_t l = 0; l < lanes; l++) {
            double v = -1;
            if ((int)l < s->ndet && s->near_wall_radius > 0) {
                polmc_near_region r = polmc_near_region_of(s, &s->det[l], f, s->near_wall_radius);
                if (r.area > 0) v = r.omega / r.area, any = 1;
            }
            rows[(size_t)f * lanes + l] = v;
        }
    return any;
}

/* The image indices on each axis whose chains reflect only on faces with a
 * specular part: an image of index i > 0 on axis k reflects first on the
 * side-1 face (x_k = L_k), then alternately on the side-0 and side-1 faces;
 * i < 0 starts on the side-0 face.  A chain through a face with a = 0 has
 * weight exactly 0 (the factor a), so leaving it out changes no sum
 * (x + 0 = x); `off` keeps every index (the test of that claim). */
static void chain_index_bounds(const polmc_scene *s, int off, int lo[3], int hi[3])
{
    const int none = 1 << 30;   /* no bound (the image tail goes beyond K) */
    for (int k = 0; k < 3; k++) {
        int a0 = s->face[2 * k].a > 0, a1 = s->face[2 * k + 1].a > 0;
        hi[k] = off ? none : (a1 ? (a0 ? none : 1) : 0);
        lo[k] = off ? -none : (a0 ? (a1 ? -none : -1) : 0);
    }
}

static char *build_prelude(const polmc_cl *e, const polmc_scene *s, const kscene *k)
{
    strbuf b = { NULL, 0, 0, 0 };
    int d = e->dbl;
    /* options.test_xlim lowers the kernel's range check, not the scales */
    int xlim = e->xlim;
    sb_printf(&b, "/* generated by engine_opencl.c */\n#define POLMC_DOUBLE %d\n#define POLMC_GENERIC %d\n"
                  "#define VW %d\n#define POLMC_XLIM_VALUE 0x1p%d\n"
                  "#define POLMC_SQ_XLIM_VALUE 0x1p%d\n#define POLMC_SQ_FINE_LIM 0x1p%d\n",
              d, e->generic, e->vw, xlim, xlim - 64, e->sq_fine - 64);
    if (e->det_constant) sb_printf(&b, "#define DET_SPACE __constant\n");
    sb_printf(&b, "#define POLMC_REC_SOA %d\n#define POLMC_WG_REDUCE %d\n#define POLMC_PIECES %d\n", e->gpu,
              e->wg_reduce, e->pieces);
    sb_printf(&b, "#define POLMC_GROUPED %d\n", e->grouped);
    if (e->lanes || e->lanes_trace) sb_printf(&b, "#define HW %d\n", e->hw);
    if (e->generic) {
        sb_printf(&b, "#define P_L %d\n#define P_SRC %d\n#define P_WMIN %d\n#define P_AREA %d\n"
                      "#define P_A %d\n#define P_RHO_D %d\n#define P_DR %d\n#define P_KD %d\n"
                      "#define P_N %d\n#define P_RHO_S %d\n#define P_INVN2 %d\n#define P_NEAR_EPS2 %d\n"
                      "#define P_K %d\n",
                  P_L, P_SRC, P_WMIN, P_AREA, P_A, P_RHO_D, P_DR, P_KD, P_N, P_RHO_S, P_INVN2,
                  P_NEAR_EPS2, P_K);
        sb_printf(&b, "#define IP_NDET %d\n#define IP_K %d\n#define IP_ABSORBING %d\n"
                      "#define IP_MODEL %d\n#define IP_T %d\n#define IP_TAIL %d\n#define IP_METAL %d\n",
                  IP_NDET, IP_K, IP_ABSORBING, IP_MODEL, IP_T, IP_TAIL, IP_METAL);
        return b.oom ? (free(b.s), NULL) : b.s;
    }
    /* the tables below come before the kernel's typedef of real */
    const char *rt = d ? "double" : "float";
    if (d) sb_printf(&b, "#pragma OPENCL EXTENSION cl_khr_fp64 : enable\n");
    int const_mat = 1;
    for (int f = 1; f < 6; f++)
        if (k->a[f] != k->a[0] || k->rho_d[f] != k->rho_d[0] || k->n[f] != k->n[0] ||
            k->model[f] != k->model[0] || k->rho_s[f] != k->rho_s[0] || k->k[f] != k->k[0])
            const_mat = 0;
    /* the complex Fresnel code only where a metal face reflects specularly */
    int metal = 0;
    for (int f = 0; f < 6; f++)
        if (k->metal[f] && k->a[f] > 0) metal = 1;
    sb_printf(&b, "#define S_NDET %d\n#define S_NCHUNK %d\n#define S_HAS_SPEC %d\n#define S_IMAGES %d\n"
                  "#define S_K %d\n#define S_CONST_MAT %d\n#define S_ABSORBING %d\n"
                  "#define S_MAX_EVENTS %ldL\n#define S_TAIL %d\n#define S_METAL %d\n",
              s->ndet, e->nchunk, e->act_sca, e->act_img, s->image_order, const_mat,
              s->source.absorbing ? 1 : 0, s->max_events, e->tail->on, metal);
    const char *names[] = { "S_LX", "S_LY", "S_LZ" };
    for (int i = 0; i < 3; i++) {
        sb_printf(&b, "#define %s ", names[i]);
        sb_real(&b, d, k->L[i]);
        sb_printf(&b, "\n");
    }
    sb_printf(&b, "#define S_SRC_X "), sb_real(&b, d, k->src[0]);
    sb_printf(&b, "\n#define S_SRC_Y "), sb_real(&b, d, k->src[1]);
    sb_printf(&b, "\n#define S_SRC_R "), sb_real(&b, d, k->src[2]);
    sb_printf(&b, "\n#define S_WMIN "), sb_real(&b, d, k->wmin);
    sb_printf(&b, "\n__constant %s S_AREA[6] = {", rt);
    for (int f = 0; f < 6; f++) sb_real(&b, d, k->area[f]), sb_printf(&b, f < 5 ? ", " : "};\n");
    struct { const char *c, *a; const double *v; } rm[] = {
        { "S_M_A", "S_MA", k->a }, { "S_M_RHO_D", "S_MRHO_D", k->rho_d }, { "S_M_DR", "S_MDR", k->dr },
        { "S_M_KD", "S_MKD", k->kd }, { "S_M_N", "S_MN", k->n }, { "S_M_RHO_S", "S_MRHO_S", k->rho_s },
        { "S_M_INVN2", "S_MINVN2", k->invn2 }, { "S_M_K", "S_MK", k->k } };
    size_t nrm = sizeof rm / sizeof *rm - (metal ? 0 : 1);   /* k only for a metal kernel */
    for (size_t i = 0; i < nrm; i++) {
        if (const_mat) {
            sb_printf(&b, "#define %s ", rm[i].c);
            sb_real(&b, d, rm[i].v[0]);
            sb_printf(&b, "\n");
        } else {
            sb_printf(&b, "__constant %s %s[6] = {", rt, rm[i].a);
            for (int f = 0; f < 6; f++) sb_real(&b, d, rm[i].v[f]), sb_printf(&b, f < 5 ? ", " : "};\n");
        }
    }
    if (const_mat) {
        sb_printf(&b, "#define S_M_MODEL %d\n#define S_M_T %uu\n", k->model[0], (unsigned)k->T[0]);
        if (metal) sb_printf(&b, "#define S_M_METAL %d\n", k->metal[0]);
    } else {
        sb_printf(&b, "__constant int S_MMODEL[6] = {%d, %d, %d, %d, %d, %d};\n", k->model[0],
                  k->model[1], k->model[2], k->model[3], k->model[4], k->model[5]);
        sb_printf(&b, "__constant uint S_MT[6] = {%uu, %uu, %uu, %uu, %uu, %uu};\n", (unsigned)k->T[0],
                  (unsigned)k->T[1], (unsigned)k->T[2], (unsigned)k->T[3], (unsigned)k->T[4],
                  (unsigned)k->T[5]);
        if (metal)
            sb_printf(&b, "__constant int S_MMETAL[6] = {%d, %d, %d, %d, %d, %d};\n", k->metal[0],
                      k->metal[1], k->metal[2], k->metal[3], k->metal[4], k->metal[5]);
    }
    /* the image indices whose chains reflect on specular faces only */
    int lo[3], hi[3];
    chain_index_bounds(s, e->no_chain_skip, lo, hi);
    sb_printf(&b, "#define S_ILO0 %d\n#define S_ILO1 %d\n#define S_ILO2 %d\n"
                  "#define S_IHI0 %d\n#define S_IHI1 %d\n#define S_IHI2 %d\n",
              lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    /* the near-wall remedy only where some region is not empty (S_NEAR 0
     * removes the code: ε = 0 compiles the kernel of before); the regions'
     * mean kernels are rows 6..11 of the detector buffer */
    size_t lanes = (size_t)e->nchunk * (size_t)e->vw;
    double *near = malloc(6 * lanes * sizeof *near);
    if (!near) b.oom = 1;
    int has_near = near && near_rows(s, lanes, near);
    sb_printf(&b, "#define S_NEAR %d\n", has_near);
    if (has_near) {
        sb_printf(&b, "#define S_NEAR_EPS2 ");
        sb_real(&b, d, s->near_wall_radius * s->near_wall_radius);
        sb_printf(&b, "\n");
    }
    free(near);
    if (b.oom) {
        free(b.s);
        return NULL;
    }
    return b.s;
}

/* Writes n reals (double values converted to the kernel's type) to a buffer. */
static cl_mem make_real_buffer(polmc_cl *e, const double *v, size_t n, cl_int *rc)
{
    size_t es = e->dbl ? sizeof(double) : sizeof(float);
    void *tmp = malloc(n * es + 1);
    if (!tmp) {
        *rc = CL_OUT_OF_HOST_MEMORY;
        return NULL;
    }
    for (size_t i = 0; i < n; i++) {
        if (e->dbl) ((double *)tmp)[i] = v[i];
        else ((float *)tmp)[i] = (float)v[i];
    }
    cl_mem m = clCreateBuffer(e->ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * es, tmp, rc);
    free(tmp);
    return m;
}

/* The device's tail counters set to 0 by writing zeros (e->ht_words, read
 * back already), not by clEnqueueFillBuffer, whose contents oclgrind takes
 * for uninitialised (tests/engine/oclgrind.sh). */
static int zero_tail_counters(polmc_cl *e, char *err, size_t errlen)
{
    memset(e->ht_words, 0, e->tc_words * sizeof *e->ht_words);
    CL_CHECK(clEnqueueWriteBuffer(e->q, e->TC, CL_TRUE, 0, e->tc_words * sizeof(cl_uint), e->ht_words, 0, NULL,
                                  NULL), "clEnqueueWriteBuffer (tail counts)");
    return 0;
}

static int create_buffers(polmc_cl *e, const polmc_scene *s, const kscene *k, char *err,
                          size_t errlen)
{
    cl_int rc;
    size_t lanes = (size_t)e->nchunk * (size_t)e->vw;
    double *det = calloc(DET_ROWS * lanes, sizeof *det);
    double *scale = calloc(e->nslot, sizeof *scale);
    double P[P_COUNT];
    cl_int IP[IP_COUNT];
    if (!det || !scale) {
        free(det);
        free(scale);
        set_err(err, errlen, "out of memory");
        return -1;
    }
    for (size_t l = 0; l < lanes; l++)
        for (int q = 0; q < 3; q++) {
            int real_lane = (int)l < s->ndet;
            det[(size_t)(POLMC_DET_POS + q) * lanes + l] = real_lane ? s->det[l].pos[q] : 0.5 * s->size[q];
            det[(size_t)(POLMC_DET_NORMAL + q) * lanes + l] = real_lane ? s->det[l].normal[q] : 0;
        }
    near_rows(s, lanes, det + POLMC_DET_NEAR * lanes);
    /* the polarization frames' reference axes (METHOD §5.1); padding lanes
     * get any unit vector (they score nothing) */
    for (size_t l = 0; l < lanes; l++) {
        double r[3] = { 1, 0, 0 };
        if ((int)l < s->ndet) polmc_detector_reference(&s->det[l], r);
        for (int q = 0; q < 3; q++) det[(size_t)(POLMC_DET_REF + q) * lanes + l] = r[q];
    }
    /* the high-score tail's thresholds τ = 2^e, exact in float (e in
     * [−126, 127], polmc_tail_thresholds); NaN, which no score reaches, for
     * padding lanes and detectors without a threshold */
    for (size_t l = 0; l < lanes; l++)
        det[POLMC_DET_TAU * lanes + l] = (int)l < s->ndet && e->ht_exp[l] != POLMC_TAIL_OFF ? ldexp(1.0, e->ht_exp[l]) : NAN;
    choose_scales(e, s, scale);
    for (int i = 0; i < 3; i++) P[P_L + i] = k->L[i], P[P_SRC + i] = k->src[i];
    P[P_WMIN] = k->wmin;
    P[P_NEAR_EPS2] = s->near_wall_radius * s->near_wall_radius;   /* 0: r² < 0 never holds */
    for (int f = 0; f < 6; f++) {
        P[P_AREA + f] = k->area[f];
        P[P_A + f] = k->a[f];
        P[P_RHO_D + f] = k->rho_d[f];
        P[P_DR + f] = k->dr[f];
        P[P_KD + f] = k->kd[f];
        P[P_N + f] = k->n[f];
        P[P_RHO_S + f] = k->rho_s[f];
        P[P_INVN2 + f] = k->invn2[f];
        P[P_K + f] = k->k[f];
        IP[IP_MODEL + f] = k->model[f];
        IP[IP_METAL + f] = k->metal[f];
        IP[IP_T + f] = (cl_int)k->T[f];
    }
    IP[IP_NDET] = s->ndet;
    IP[IP_K] = s->image_order;
    IP[IP_ABSORBING] = s->source.absorbing ? 1 : 0;
    IP[IP_TAIL] = e->tail->on;

    e->DET = make_real_buffer(e, det, DET_ROWS * lanes, &rc);
    free(det);
    if (!e->DET) {
        free(scale);
        return cl_fail(err, errlen, "clCreateBuffer (detectors)", rc);
    }
    e->SC = make_real_buffer(e, scale, e->nslot, &rc);
    free(scale);
    if (!e->SC) return cl_fail(err, errlen, "clCreateBuffer (scales)", rc);
    e->P = make_real_buffer(e, P, P_COUNT, &rc);
    if (!e->P) return cl_fail(err, errlen, "clCreateBuffer (parameters)", rc);
    e->IP = clCreateBuffer(e->ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof IP, IP, &rc);
    if (!e->IP) return cl_fail(err, errlen, "clCreateBuffer (parameters)", rc);
    /* the image tail's threshold table (two entries when the tail is off) */
    {
        cl_uint T2[2] = { 16777216u, 0 };
        const cl_uint *T = e->tail->on ? e->tail->T : T2;
        size_t len = e->tail->on ? (size_t)e->tail->len : 2;
        e->TT = clCreateBuffer(e->ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, len * sizeof(cl_uint),
                               (void *)T, &rc);
        if (!e->TT) return cl_fail(err, errlen, "clCreateBuffer (image tail)", rc);
    }
    e->acc = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, 2 * e->nslot * sizeof(cl_ulong), NULL, &rc);
    if (!e->acc) return cl_fail(err, errlen, "clCreateBuffer (tallies)", rc);
    e->cnt = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, 4 * sizeof(cl_uint), NULL, &rc);
    if (!e->cnt) return cl_fail(err, errlen, "clCreateBuffer (counters)", rc);
    e->TC = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, e->tc_words * sizeof(cl_uint), NULL, &rc);
    if (!e->TC) return cl_fail(err, errlen, "clCreateBuffer (tail counts)", rc);
    return zero_tail_counters(e, err, errlen);
}

/* The record buffers for nh histories of cap records each (nh from the
 * byte budget, at most MAX_LAUNCH and at least one work group). */
static int alloc_records(polmc_cl *e, char *err, size_t errlen)
{
    cl_mem *ms[4] = { &e->REC, &e->TAG, &e->NREC, &e->OVF };
    for (int i = 0; i < 4; i++)
        if (*ms[i]) clReleaseMemObject(*ms[i]), *ms[i] = NULL;
    size_t es = e->dbl ? sizeof(double) : sizeof(float);
    size_t per = (size_t)e->cap * (REC_FIELDS * es + sizeof(cl_uint)) + 2 * sizeof(cl_uint);
    uint64_t nh = e->rec_budget / per;
    if (nh > MAX_LAUNCH) nh = MAX_LAUNCH;
    if (nh < e->local) nh = e->local;
    e->nh = nh;
    cl_int rc;
    e->REC = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, (size_t)nh * e->cap * REC_FIELDS * es, NULL, &rc);
    if (!e->REC) return cl_fail(err, errlen, "clCreateBuffer (records)", rc);
    e->TAG = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, (size_t)nh * e->cap * sizeof(cl_uint), NULL, &rc);
    if (!e->TAG) return cl_fail(err, errlen, "clCreateBuffer (records)", rc);
    e->NREC = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, (size_t)nh * sizeof(cl_uint), NULL, &rc);
    if (!e->NREC) return cl_fail(err, errlen, "clCreateBuffer (records)", rc);
    e->OVF = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, (size_t)nh * sizeof(cl_uint), NULL, &rc);
    if (!e->OVF) return cl_fail(err, errlen, "clCreateBuffer (records)", rc);
    return 0;
}

static int build_kernel(polmc_cl *e, const char *prelude, char *err, size_t errlen)
{
    cl_int rc;
    const char *parts[2] = { prelude, polmc_kernel_source };
    size_t lens[2] = { strlen(prelude), polmc_kernel_source_len };
    e->prog = clCreateProgramWithSource(e->ctx, 2, parts, lens, &rc);
    if (!e->prog) return cl_fail(err, errlen, "clCreateProgramWithSource", rc);
    double t0 = polmc_now();
    rc = clBuildProgram(e->prog, 1, &e->dev, e->build_options, NULL, NULL);
    e->compile_seconds = polmc_now() - t0;
    if (rc != CL_SUCCESS) {
        size_t n = 0;
        clGetProgramBuildInfo(e->prog, e->dev, CL_PROGRAM_BUILD_LOG, 0, NULL, &n);
        char *log = malloc(n + 1);
        if (log && clGetProgramBuildInfo(e->prog, e->dev, CL_PROGRAM_BUILD_LOG, n, log, NULL) ==
                       CL_SUCCESS) {
            log[n] = '\0';
            fprintf(stderr, "polmc: OpenCL kernel build log:\n%s\n", log);
        }
        free(log);
        set_err(err, errlen, "OpenCL: the kernel did not build on %s: %s (%d); build log above",
                e->name, cl_error_name(rc), (int)rc);
        return -1;
    }
    const char *names[5] = { "polmc_trace", "polmc_score", "polmc_histories", "polmc_lanes",
                             "polmc_lanes_trace" };
    cl_kernel *ks[5] = { &e->ktrace, &e->kscore, &e->khist, &e->klanes, &e->klanes_trace };
    for (int i = 0; i < 5; i++) {
        if ((i == 3 && !e->lanes) || (i == 4 && !e->lanes_trace)) continue;
        *ks[i] = clCreateKernel(e->prog, names[i], &rc);
        if (!*ks[i]) return cl_fail(err, errlen, "clCreateKernel", rc);
        /* a kernel's own limit (registers) can be below the device's */
        size_t kmax = 0;
        CL_CHECK(clGetKernelWorkGroupInfo(*ks[i], e->dev, CL_KERNEL_WORK_GROUP_SIZE, sizeof kmax,
                                          &kmax, NULL), "clGetKernelWorkGroupInfo");
        if (kmax > 0 && e->local > kmax) {
            if (e->local_from_user) {
                set_err(err, errlen, "local size %zu exceeds the maximum work-group size %zu of "
                                     "kernel %s on %s", e->local, kmax, names[i], e->name);
                return -1;
            }
            e->local = kmax;
        }
    }
    return 0;
}

/* What the kernel is built for, from the scene, the options and two device
 * facts (a GPU or not; its constant buffer size): the fields build_prelude()
 * reads and the path and lane choices.  Shared by polmc_cl_create and
 * polmc_cl_generate_source, so that `polmc kernel-source` prints exactly the
 * source a device of that kind builds.  Returns 0, or −1 with err set. */
static int configure(polmc_cl *e, const polmc_scene *s, const polmc_cl_options *o, int gpu,
                     uint64_t constant_bytes, char *err, size_t errlen)
{
    if (check_options(o, err, errlen) != 0) return -1;
    e->dbl = o->double_precision ? 1 : 0;
    e->generic = o->generic ? 1 : 0;
    e->gpu = gpu;
    e->ndet = s->ndet;
    e->nchan = polmc_nchan(s->ndet);
    e->flux = s->source.flux;
    e->max_events = s->max_events;
    e->ht_exp = malloc((size_t)s->ndet * sizeof *e->ht_exp);
    if (!e->ht_exp) {
        set_err(err, errlen, "out of memory");
        return -1;
    }
    polmc_tail_thresholds(s, e->ht_exp);
    e->tail = malloc(sizeof *e->tail);
    if (!e->tail || polmc_tail_init(e->tail, s) != 0) {
        set_err(err, errlen, "estimator.image_tail_ratio: no threshold table for this ratio");
        return -1;
    }
    e->act_sca = e->generic || polmc_scene_has_specular(s);
    e->act_img = e->generic || (e->act_sca && (s->image_order > 0 || e->tail->on));
    /* the tail rows the kernel counts: TOT_SCA only where it computes it */
    e->tc_words = (size_t)e->ndet * (e->act_sca ? 2 : 1) * POLMC_TAIL_BINS;
    /* Detector lanes: wide vectors on a CPU device (PoCL maps them onto its
     * SIMD registers), 4 on a GPU, where a work-item is one SIMT lane and
     * wide vectors only cost registers; more chunks then run as more
     * work-items. */
    if (o->vector_width) e->vw = o->vector_width;
    else if (gpu) e->vw = 4;
    else e->vw = s->ndet <= 4 ? 4 : (s->ndet <= 8 ? 8 : 16);
    e->nchunk = (s->ndet + e->vw - 1) / e->vw;
    e->nslot = (size_t)e->nchunk * DSLOTS * (size_t)e->vw + 2 * FG_NCHAN;
    /* The detector table (DET_ROWS rows of lanes) in constant memory only
     * where it fits beside the other constant arguments; else global memory. */
    size_t es = e->dbl ? sizeof(double) : sizeof(float);
    size_t det_bytes = DET_ROWS * (size_t)e->nchunk * (size_t)e->vw * es;
    size_t other = P_COUNT * es + IP_COUNT * sizeof(cl_int) + POLMC_TAIL_TABLE_MAX * sizeof(cl_uint);
    e->det_constant = det_bytes + other <= constant_bytes && !o->det_global;
    e->no_chain_skip = o->no_chain_skip != 0;
    /* One chunk of detectors: trace and score in one pass (records would
     * only add memory traffic); more: trace once, score the records per
     * chunk. */
    e->fused = o->path == POLMC_CL_PATH_FUSED     ? 1
               : o->path == POLMC_CL_PATH_RECORDS ? 0
                                                  : e->nchunk == 1;
    /* The fused walk with histories as vector lanes (polmc_lanes), for the
     * specialised kernel of a scene without specular faces, black disk or
     * near-wall remedy, on a CPU device. */
    int lanes_ok = !e->generic && !gpu && !polmc_scene_has_specular(s) && !s->source.absorbing &&
                   s->near_wall_radius == 0 && !o->no_lanes;
    e->lanes = lanes_ok && e->fused && e->nchunk == 1;
    /* more chunks: the trace pass walks the lanes too (polmc_lanes_trace) */
    e->lanes_trace = lanes_ok && !e->fused;
    e->hw = e->lanes || e->lanes_trace ? (e->dbl ? 8 : 16) : 1;
    /* Detector sums converted per group of histories (include/polmc/groups.h)
     * beyond one CPU chunk of detectors, where no path sums across history
     * lanes: a property of the scene, so every path and shape agrees. */
    e->grouped = s->ndet > VW_MAX;
    /* Exact sums reduced per work group in local memory on a GPU (many
     * work-items, few histories each); per work-item on a CPU, where a
     * work-item takes many histories. */
    e->wg_reduce = o->wg_reduce ? o->wg_reduce == POLMC_CL_ON : gpu;
    /* The per-history exact sums of the detector and history lanes as 24-bit
     * pieces in 32-bit lanes (the kernel's POLMC_PIECE_ADDS): on CPU devices,
     * whose vector units lack (AVX2) or split (AVX-512) float-to-64-bit
     * conversions; a GPU work-item converts its own scalars anyway.  The
     * same integers either way (tests/cli/shape.sh). */
    e->pieces = o->pieces ? o->pieces == POLMC_CL_ON : !gpu;
    e->xlim = o->test_xlim ? o->test_xlim : XLIM;
    e->sq_fine = o->test_sq_fine ? o->test_sq_fine : XLIM;
    return 0;
}

static int launch(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t n, uint32_t hpw, char *err,
                  size_t errlen);

/* One launch of no histories through every kernel the engine may use here,
 * the overflow fallback included: PoCL compiles a kernel's work-group
 * function at its first launch, and that belongs to the engine's
 * creation, not to the first batch that happens to need it (a time-limited
 * run would spend its budget on it, and measured rates would include it).
 * The launch adds zeros to the tallies. */
static int warm_kernels(polmc_cl *e, char *err, size_t errlen)
{
    double t0 = polmc_now();
    e->warming = 1;
    int rc = launch(e, 0, 0, 0, e->hpw, err, errlen);
    e->warming = 0;
    e->overflowed = 0;
    e->compile_seconds += polmc_now() - t0;
    return rc;
}

/* The kind of device the kernels are shaped for: the options' shape, else
 * POLMC_CL_SHAPE from the environment (for people: e.g. the CPU shape under
 * oclgrind, a "GPU", tests/oclgrind.sh), else the device's own kind (*gpu
 * on entry).  The results are the same to rounding. */
static int shape_for(const polmc_cl_options *o, int *gpu, char *err, size_t errlen)
{
    if (o->shape) {
        *gpu = o->shape == POLMC_CL_SHAPE_GPU;
        return 0;
    }
    const char *shape = getenv("POLMC_CL_SHAPE");
    if (!shape || !*shape) return 0;
    if (strcmp(shape, "cpu") && strcmp(shape, "gpu")) {
        set_err(err, errlen, "POLMC_CL_SHAPE: must be cpu or gpu (got '%s')", shape);
        return -1;
    }
    *gpu = !strcmp(shape, "gpu");
    return 0;
}

polmc_cl *polmc_cl_create(const polmc_scene *s, const polmc_cl_options *o, char *err, size_t errlen)
{
    polmc_cl_options def;
    memset(&def, 0, sizeof def);
    if (!o) o = &def;
    if (s->ndet < 1) {
        set_err(err, errlen, "the scene has no detectors");
        return NULL;
    }
    dev_entry de;
    if (select_device(o->device, &de, err, errlen) != 0) return NULL;
    polmc_cl *e = calloc(1, sizeof *e);
    if (!e) {
        set_err(err, errlen, "out of memory");
        return NULL;
    }
    e->dev = de.device;
    dev_string(e->dev, CL_DEVICE_NAME, e->name, sizeof e->name);
    if (!has_extension(e->dev, "cl_khr_int64_base_atomics")) {
        set_err(err, errlen, "OpenCL device %s lacks cl_khr_int64_base_atomics, which the exact "
                             "fixed-point tallies need; pick another device (polmc devices) or use "
                             "--engine reference", e->name);
        goto fail;
    }
    if (o->double_precision && !has_extension(e->dev, "cl_khr_fp64")) {
        set_err(err, errlen, "--precision double: OpenCL device %s has no double precision "
                             "(cl_khr_fp64); use --precision float", e->name);
        goto fail;
    }
    cl_device_type type = 0;
    cl_uint cu = 1;
    cl_ulong cmax = 0, amax = 0;
    size_t maxwg = 0;
    cl_int qrc = clGetDeviceInfo(e->dev, CL_DEVICE_TYPE, sizeof type, &type, NULL);
    if (qrc == CL_SUCCESS) qrc = clGetDeviceInfo(e->dev, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof cu, &cu, NULL);
    if (qrc == CL_SUCCESS)
        qrc = clGetDeviceInfo(e->dev, CL_DEVICE_MAX_CONSTANT_BUFFER_SIZE, sizeof cmax, &cmax, NULL);
    if (qrc == CL_SUCCESS)
        qrc = clGetDeviceInfo(e->dev, CL_DEVICE_MAX_MEM_ALLOC_SIZE, sizeof amax, &amax, NULL);
    if (qrc == CL_SUCCESS)
        qrc = clGetDeviceInfo(e->dev, CL_DEVICE_MAX_WORK_GROUP_SIZE, sizeof maxwg, &maxwg, NULL);
    if (qrc != CL_SUCCESS) {
        cl_fail(err, errlen, "clGetDeviceInfo", qrc);
        goto fail;
    }
    int gpu = (type & CL_DEVICE_TYPE_GPU) != 0;
    snprintf(e->kind, sizeof e->kind, "%s", gpu ? "gpu" : (type & CL_DEVICE_TYPE_CPU) ? "cpu"
                                            : (type & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator"
                                                                                  : "other");
    if (shape_for(o, &gpu, err, errlen) != 0) goto fail;
    if (configure(e, s, o, gpu, cmax, err, errlen) != 0) goto fail;
    e->cu = cu > 0 ? cu : 1;
    e->E = calloc(e->nslot, sizeof *e->E);
    e->host_words = calloc(2 * e->nslot, sizeof *e->host_words);
    e->sum = calloc(e->nslot, sizeof *e->sum);
    size_t nt = 2 * (size_t)e->nchan + (size_t)e->ndet;
    e->base = calloc(nt, sizeof *e->base);
    e->snap = calloc(nt, sizeof *e->snap);
    e->ht = calloc(TAIL_COUNTS(e->ndet), sizeof *e->ht);
    e->ht_words = calloc(e->tc_words, sizeof *e->ht_words);
    e->ht_base = calloc(TAIL_COUNTS(e->ndet), sizeof *e->ht_base);
    e->ht_snap = calloc(TAIL_COUNTS(e->ndet), sizeof *e->ht_snap);
    if (!e->E || !e->host_words || !e->sum || !e->base || !e->snap || !e->ht || !e->ht_words ||
        !e->ht_base || !e->ht_snap) {
        set_err(err, errlen, "out of memory");
        goto fail;
    }
    /* Correctly rounded float division and square root where the device
     * offers them (an OpenCL device may otherwise round them to 2.5 ulp, and
     * differently in the specialised and the generic kernel). */
    {
        cl_device_fp_config fp = 0;
        e->build_options[0] = '\0';
        if (clGetDeviceInfo(e->dev, CL_DEVICE_SINGLE_FP_CONFIG, sizeof fp, &fp, NULL) == CL_SUCCESS &&
            (fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT))
            snprintf(e->build_options, sizeof e->build_options,
                     "-cl-fp32-correctly-rounded-divide-sqrt");
        /* POLMC_CL_BUILD_OPTIONS: appended, for tools (oclgrind needs
         * -cl-opt-disable: its LLVM does not know the noalias intrinsics
         * that the optimiser inserts; tests/engine/oclgrind.sh). */
        const char *extra = getenv("POLMC_CL_BUILD_OPTIONS");
        if (extra && *extra) {
            size_t used = strlen(e->build_options);
            if (used + 1 + strlen(extra) >= sizeof e->build_options) {
                set_err(err, errlen, "POLMC_CL_BUILD_OPTIONS: longer than %zu characters",
                        sizeof e->build_options - used - 2);
                goto fail;
            }
            snprintf(e->build_options + used, sizeof e->build_options - used, "%s%s",
                     used ? " " : "", extra);
        }
    }
    /* Records per history: fixed by the options (the tests force the fused
     * fallback with 1), else 32, doubled while more than 1 % of the
     * histories of a launch overflow (polmc_cl_run). */
    e->cap = o->record_cap ? o->record_cap : 32;
    e->cap_fixed = o->record_cap != 0;
    if (amax == 0) amax = 1u << 27;
    e->rec_budget = amax / 2 < (64u << 20) ? (size_t)(amax / 2) : (size_t)(64u << 20);
    if (e->fused) e->rec_budget = 0;   /* no records: the smallest buffers */
    e->local = o->local_size ? o->local_size : (gpu ? 64 : 8);
    e->local_from_user = o->local_size != 0;
    e->score_block = o->score_block ? o->score_block : 256;
    e->hpw = o->histories_per_item ? o->histories_per_item : (gpu ? 2 : 16);
    e->launch_fixed = o->launch_size;
    if (e->launch_fixed > MAX_LAUNCH) e->launch_fixed = MAX_LAUNCH;
    if (maxwg && e->local > maxwg) {
        set_err(err, errlen, "local size %zu exceeds the device's maximum work-group size %zu",
                e->local, maxwg);
        goto fail;
    }

    cl_int rc;
    cl_context_properties props[] = { CL_CONTEXT_PLATFORM, (cl_context_properties)de.platform, 0 };
    e->ctx = clCreateContext(props, 1, &e->dev, NULL, NULL, &rc);
    if (!e->ctx) {
        cl_fail(err, errlen, "clCreateContext", rc);
        goto fail;
    }
    e->q = clCreateCommandQueue(e->ctx, e->dev, 0, &rc);
    if (!e->q) {
        cl_fail(err, errlen, "clCreateCommandQueue", rc);
        goto fail;
    }
    kscene k;
    kernel_scene(s, &k);
    if (create_buffers(e, s, &k, err, errlen) != 0) goto fail;
    if (alloc_records(e, err, errlen) != 0) goto fail;
    char *prelude = build_prelude(e, s, &k);
    if (!prelude) {
        set_err(err, errlen, "out of memory");
        goto fail;
    }
    int brc = build_kernel(e, prelude, err, errlen);
    free(prelude);
    if (brc != 0 || warm_kernels(e, err, errlen) != 0) goto fail;
    if (getenv("POLMC_CL_VERBOSE"))
        fprintf(stderr, "polmc: %s kernel (%s, %d detector lanes x %d chunks, %s path, detectors in "
                        "%s memory) built in %.2f s on %s\n",
                e->generic ? "generic" : "specialised", e->dbl ? "double" : "float", e->vw,
                e->nchunk, e->lanes ? "fused, histories as lanes" : e->fused ? "fused"
                           : e->lanes_trace ? "records, trace with histories as lanes" : "records",
                e->det_constant ? "constant" : "global",
                e->compile_seconds, e->name);
    return e;
fail:
    polmc_cl_free(e);
    return NULL;
}

/* ---- running ------------------------------------------------------------------- */

static int set_args(cl_kernel k, const char *name, int n, const size_t *sizes, const void **vals,
                    char *err, size_t errlen)
{
    for (int i = 0; i < n; i++) {
        cl_int rc = clSetKernelArg(k, (cl_uint)i, sizes[i], vals[i]);
        if (rc != CL_SUCCESS) {
            char what[64];
            snprintf(what, sizeof what, "clSetKernelArg (%s, %d)", name, i);
            return cl_fail(err, errlen, what, rc);
        }
    }
    return 0;
}

static int finish_launch(polmc_cl *e, uint64_t first, uint64_t n, char *err, size_t errlen);

/* items work-items rounded up to whole work groups (a global size) */
static size_t whole_groups(const polmc_cl *e, uint64_t items)
{
    return (size_t)((items + e->local - 1) / e->local * e->local);
}

/* The global size for n histories at per histories per work-item; one
 * group when n = 0 (the empty launch of warm_kernels). */
static size_t global_size(const polmc_cl *e, uint64_t n, uint64_t per)
{
    return whole_groups(e, n ? (n + per - 1) / per : 1);
}

/* The work-items for n launch histories from absolute index first at per
 * each, as the kernel's range_start() cuts them: with groups, one more for
 * the histories before the first multiple of POLMC_GROUP. */
static uint64_t range_items(const polmc_cl *e, uint64_t first, uint64_t n, uint64_t per)
{
    if (n == 0 || per == 0) return 1;   /* the empty launch of warm_kernels */
    if (!e->grouped) return (n + per - 1) / per;
    uint64_t o = (POLMC_GROUP - first % POLMC_GROUP) % POLMC_GROUP;
    if (o > n) o = n;
    return 1 + (n - o + per - 1) / per;
}

/* per rounded up to a multiple of POLMC_GROUP when the sums are grouped */
static uint64_t group_multiple(const polmc_cl *e, uint64_t per)
{
    return e->grouped ? (per + POLMC_GROUP - 1) / POLMC_GROUP * POLMC_GROUP : per;
}

/* The lanes kernels' groups of hw histories per work-item: as many as leave
 * every compute unit a few work groups (each work-item flushes once). */
static cl_uint lane_groups(const polmc_cl *e, uint64_t n)
{
    uint64_t per = n / ((uint64_t)e->local * e->cu * 4 * (uint64_t)e->hw);
    return per < 1 ? 1 : (per > 4096 ? 4096 : (cl_uint)per);
}

/* One launch of n <= nh histories: polmc_trace, polmc_score over the
 * records, polmc_histories over the histories whose records did not fit. */
static int launch(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t n, uint32_t hpw, char *err,
                  size_t errlen)
{
    cl_ulong zero = 0;
    CL_CHECK(clEnqueueFillBuffer(e->q, e->acc, &zero, sizeof zero, 0, 2 * e->nslot * sizeof(cl_ulong),
                                 0, NULL, NULL), "clEnqueueFillBuffer (tallies)");
    /* written, not filled: oclgrind (tests/engine/oclgrind.sh) takes a filled
     * buffer's contents for uninitialised, and these are 16 bytes */
    static const cl_uint cnt0[4] = { 0, 0, 0, 0 };
    CL_CHECK(clEnqueueWriteBuffer(e->q, e->cnt, CL_FALSE, 0, sizeof cnt0, cnt0, 0, NULL, NULL),
             "clEnqueueWriteBuffer (counters)");
    cl_ulong cseed = seed, cfirst = first, ccount = n, cnh = e->nh;
    cl_uint chpw = hpw, ccap = e->cap, cnchunk = (cl_uint)e->nchunk;
    cl_long cmax = e->max_events;
    size_t M = sizeof(cl_mem);
    /* the work-group reduction's local memory: 2·WG_SLOTS (16) words per
     * work-item (kernel: wg_flush) */
    size_t lbytes = e->local * 2 * 16 * sizeof(cl_ulong);
    if (e->lanes) {
        cl_uint groups = lane_groups(e, n);
        const void *v[] = { &e->acc, &e->cnt, &e->TC, &e->DET, &e->SC, &cseed, &cfirst, &ccount, &groups };
        size_t z[] = { M, M, M, M, M, 8, 8, 8, 4 };
        if (set_args(e->klanes, "polmc_lanes", 9, z, v, err, errlen)) return -1;
        size_t gsz = global_size(e, n, (uint64_t)groups * (uint64_t)e->hw), lsz = e->local;
        CL_CHECK(clEnqueueNDRangeKernel(e->q, e->klanes, 1, NULL, &gsz, &lsz, 0, NULL, NULL),
                 "clEnqueueNDRangeKernel (polmc_lanes)");
        e->overflowed = 0;
        return finish_launch(e, first, n, err, errlen);
    }
    if (e->fused) {
        cl_uint from_list = 0;
        hpw = (uint32_t)group_multiple(e, hpw);
        chpw = hpw;
        const void *v[] = { &e->acc, &e->cnt, &e->TC, &e->P, &e->IP, &e->DET, &e->SC, &e->OVF, &e->TT,
                            &cseed, &cfirst, &ccount, &chpw, &cmax, &from_list, &e->NREC, &ccap, &ccount,
                            NULL };
        size_t z[] = { M, M, M, M, M, M, M, M, M, 8, 8, 8, 4, 8, 4, M, 4, 8, lbytes };
        if (set_args(e->khist, "polmc_histories", 19, z, v, err, errlen)) return -1;
        size_t gsz[2] = { whole_groups(e, range_items(e, first, n, hpw)), (size_t)e->nchunk };
        size_t lsz[2] = { e->local, 1 };
        CL_CHECK(clEnqueueNDRangeKernel(e->q, e->khist, 2, NULL, gsz, lsz, 0, NULL, NULL),
                 "clEnqueueNDRangeKernel (polmc_histories)");
        e->overflowed = 0;
        return finish_launch(e, first, n, err, errlen);
    }
    if (e->lanes_trace) {
        cl_uint groups = lane_groups(e, n);
        const void *v[] = { &e->acc, &e->cnt, &e->SC, &e->REC, &e->TAG, &e->NREC, &e->OVF,
                            &cseed, &cfirst, &ccount, &groups, &ccap, &cnh };
        size_t z[] = { M, M, M, M, M, M, M, 8, 8, 8, 4, 4, 8 };
        if (set_args(e->klanes_trace, "polmc_lanes_trace", 13, z, v, err, errlen)) return -1;
        size_t gsz = global_size(e, n, (uint64_t)groups * (uint64_t)e->hw), lsz = e->local;
        CL_CHECK(clEnqueueNDRangeKernel(e->q, e->klanes_trace, 1, NULL, &gsz, &lsz, 0, NULL, NULL),
                 "clEnqueueNDRangeKernel (polmc_lanes_trace)");
    } else {
        const void *v[] = { &e->acc, &e->cnt, &e->P, &e->IP, &e->SC, &e->REC, &e->TAG, &e->NREC,
                            &e->OVF, &cseed, &cfirst, &ccount, &chpw, &cmax, &ccap, &cnh, &cnchunk, NULL };
        size_t z[] = { M, M, M, M, M, M, M, M, M, 8, 8, 8, 4, 8, 4, 8, 4, lbytes };
        if (set_args(e->ktrace, "polmc_trace", 18, z, v, err, errlen)) return -1;
        size_t gsz = global_size(e, n, hpw), lsz = e->local;
        CL_CHECK(clEnqueueNDRangeKernel(e->q, e->ktrace, 1, NULL, &gsz, &lsz, 0, NULL, NULL),
                 "clEnqueueNDRangeKernel (polmc_trace)");
    }
    {
        /* Histories per scoring work-item (hps) and the work groups.  On a
         * GPU, and wherever the sums are reduced per work group (whose
         * reduction spans the group's first dimension): as many as leave
         * every compute unit a few work groups, since each work-item flushes
         * its exact sums once (atomics), one detector chunk per group.
         * Otherwise a CPU device runs the work-items of a group one
         * after another on one thread, so there a group is one block of
         * score_block histories and up to 16 of its chunks: the block's
         * records are then read from the
         * cache by every chunk instead of from memory by each (README
         * "Performance"); the flush, ~2·7·VW atomics per work-item, is
         * spread over the block.  Which work-item adds which history does
         * not change the integer sums. */
        uint64_t hps;
        size_t gsz[2], lsz[2];
        if (e->gpu || e->wg_reduce) {   /* the reduction spans a group's first dimension */
            uint64_t target = (uint64_t)e->cu * e->local * (e->gpu ? 16 : 4);
            hps = (n * (uint64_t)e->nchunk + target - 1) / target;
            if (hps > n) hps = n;
            if (hps < 1) hps = 1;
            if (hps > 0x7fffffffu) hps = 0x7fffffffu;
            hps = group_multiple(e, hps);
            gsz[0] = whole_groups(e, range_items(e, first, n, hps)), lsz[0] = e->local;
            lsz[1] = 1;
        } else {
            hps = e->score_block < n ? e->score_block : (n ? n : 1);
            hps = group_multiple(e, hps);
            gsz[0] = (size_t)range_items(e, first, n, hps), lsz[0] = 1;
            lsz[1] = 1;
            for (size_t c = 2; c <= 16; c++)
                if ((size_t)e->nchunk % c == 0) lsz[1] = c;
        }
        gsz[1] = (size_t)e->nchunk;
        cl_uint chps = (cl_uint)hps;
        const void *v[] = { &e->acc, &e->cnt, &e->TC, &e->P, &e->IP, &e->DET, &e->SC, &e->REC, &e->TAG,
                            &e->NREC, &e->TT, &cseed, &cfirst, &ccount, &chps, &ccap, &cnh, NULL };
        size_t z[] = { M, M, M, M, M, M, M, M, M, M, M, 8, 8, 8, 4, 4, 8, lbytes };
        if (set_args(e->kscore, "polmc_score", 18, z, v, err, errlen)) return -1;
        CL_CHECK(clEnqueueNDRangeKernel(e->q, e->kscore, 2, NULL, gsz, lsz, 0, NULL, NULL),
                 "clEnqueueNDRangeKernel (polmc_score)");
    }
    cl_uint cnt[4];
    CL_CHECK(clEnqueueReadBuffer(e->q, e->cnt, CL_TRUE, 0, sizeof cnt, cnt, 0, NULL, NULL),
             "clEnqueueReadBuffer (counters)");
    e->overflowed = cnt[2];
    if (cnt[2] > 0 || e->warming) {
        cl_ulong novf = cnt[2];
        cl_uint h1 = 1, from_list = 1;
        const void *v[] = { &e->acc, &e->cnt, &e->TC, &e->P, &e->IP, &e->DET, &e->SC, &e->OVF, &e->TT,
                            &cseed, &cfirst, &novf, &h1, &cmax, &from_list, &e->NREC, &ccap, &ccount,
                            NULL };
        size_t z[] = { M, M, M, M, M, M, M, M, M, 8, 8, 8, 4, 8, 4, M, 4, 8, lbytes };
        if (set_args(e->khist, "polmc_histories", 19, z, v, err, errlen)) return -1;
        size_t gsz[2] = { global_size(e, novf, 1), (size_t)e->nchunk };
        size_t lsz[2] = { e->local, 1 };
        CL_CHECK(clEnqueueNDRangeKernel(e->q, e->khist, 2, NULL, gsz, lsz, 0, NULL, NULL),
                 "clEnqueueNDRangeKernel (polmc_histories)");
    }
    return finish_launch(e, first, n, err, errlen);
}

/* Reads a launch's counters and tallies back and adds them up. */
static int finish_launch(polmc_cl *e, uint64_t first, uint64_t n, char *err, size_t errlen)
{
    cl_uint cnt[4];
    CL_CHECK(clEnqueueReadBuffer(e->q, e->cnt, CL_TRUE, 0, sizeof cnt, cnt, 0, NULL, NULL),
             "clEnqueueReadBuffer (counters)");
    CL_CHECK(clEnqueueReadBuffer(e->q, e->acc, CL_TRUE, 0, 2 * e->nslot * sizeof(cl_ulong),
                                 e->host_words, 0, NULL, NULL), "clEnqueueReadBuffer (tallies)");
    if (cnt[0] != 0) {
        set_err(err, errlen, "OpenCL engine: %u score%s of histories %llu..%llu out of the fixed-point "
                             "range (not finite, or above 2^%d units; see engine_opencl.c); "
                             "results would be wrong, run stopped",
                (unsigned)cnt[0], cnt[0] == 1 ? "" : "s", (unsigned long long)first,
                (unsigned long long)(first + n - 1), e->xlim);
        return -1;
    }
    for (size_t i = 0; i < e->nslot; i++)
        i192_add128(&e->sum[i], e->host_words[2 * i], (int64_t)e->host_words[2 * i + 1]);
    e->tc_pending += n;
    e->hist += n;
    e->trunc += cnt[1];
    return 0;
}

/* The tally value of a slot. */
static double slot_value(const polmc_cl *e, size_t slot, int power)
{
    double v = ldexp(i192_to_double(&e->sum[slot]), -e->E[slot]);
    for (int i = 0; i < power; i++) v *= e->flux;
    return v;
}

/* The tally value of a detector's squared slot: its fine range plus its
 * coarse range (SQ_COARSE slots further on), each a function of its exact
 * integer sum. */
static double square_value(const polmc_cl *e, size_t slot)
{
    double v = ldexp(i192_to_double(&e->sum[slot]), -e->E[slot]);
    size_t cs = slot + (size_t)SQ_COARSE * (size_t)e->vw;
    v += ldexp(i192_to_double(&e->sum[cs]), -e->E[cs]);
    return v * e->flux * e->flux;
}

/* tally arrays <-> one flat vector: sum[nchan], sumsq[nchan], cross[ndet] */
static void tally_pack(const polmc_tally *t, double *v)
{
    memcpy(v, t->sum, (size_t)t->nchan * sizeof *v);
    memcpy(v + t->nchan, t->sumsq, (size_t)t->nchan * sizeof *v);
    memcpy(v + 2 * t->nchan, t->cross, (size_t)t->ndet * sizeof *v);
}

static void fill_tally(const polmc_cl *e, polmc_tally *t)
{
    int nd = e->ndet, nc = e->nchan;
    double *sum = t->sum, *sq = t->sumsq, *cross = t->cross;
    const double *bs = e->base, *bq = e->base + nc, *bc = e->base + 2 * nc;
    for (int d = 0; d < nd; d++) {
        int c = d / e->vw, l = d % e->vw;
        size_t base = (size_t)c * DSLOTS * (size_t)e->vw + (size_t)l;
        double vs[POLMC_D_NCHAN], vq[POLMC_D_NCHAN];
        for (int ch = 0; ch < POLMC_D_NCHAN; ch++) {
            vs[ch] = slot_value(e, base + (size_t)ch * (size_t)e->vw, 1);
            vq[ch] = square_value(e, base + (size_t)POLMC_SLOT_SQ(ch) * (size_t)e->vw);
        }
        double vc = square_value(e, base + (size_t)POLMC_SLOT_CROSS * (size_t)e->vw);
        if (!e->act_img) {
            int z[] = { POLMC_D_IMG_POL, POLMC_D_IMG_SCA, POLMC_D_IMGK_POL, POLMC_D_IMGK_SCA,
                        POLMC_D_Q, POLMC_D_U, POLMC_D_V };
            for (int i = 0; i < 7; i++) vs[z[i]] = vq[z[i]] = 0;
        }
        if (!e->act_sca) {
            int from[] = { POLMC_D_IMG_POL, POLMC_D_DIF_POL, POLMC_D_IMGK_POL, POLMC_D_TOT_POL };
            int to[] = { POLMC_D_IMG_SCA, POLMC_D_DIF_SCA, POLMC_D_IMGK_SCA, POLMC_D_TOT_SCA };
            for (int i = 0; i < 4; i++) vs[to[i]] = vs[from[i]], vq[to[i]] = vq[from[i]];
            vc = 0;   /* x_pol − x_sca = 0 */
        }
        for (int ch = 0; ch < POLMC_D_NCHAN; ch++) {
            int tc = polmc_chan_det(d, ch);
            sum[tc] = bs[tc] + vs[ch];
            sq[tc] = bq[tc] + vq[ch];
        }
        cross[d] = bc[d] + vc;
    }
    size_t fg = (size_t)e->nchunk * DSLOTS * (size_t)e->vw;
    double fs[FG_NCHAN], fq[FG_NCHAN];
    for (int c = 0; c < FG_NCHAN; c++) {
        int p = c == FG_EVENTS ? 0 : 1;
        fs[c] = slot_value(e, fg + (size_t)c, p);
        fq[c] = slot_value(e, fg + FG_NCHAN + (size_t)c, 2 * p);
    }
    if (!e->act_sca)
        for (int c = 0; c < FG_EVENTS; c += 2) fs[c + 1] = fs[c], fq[c + 1] = fq[c];
    for (int c = 0; c < FG_NCHAN; c++) {
        int tc = c < FG_FACES ? polmc_chan_face(nd, c / POLMC_F_NCHAN, c % POLMC_F_NCHAN)
                              : polmc_chan_global(nd, c - FG_FACES);
        sum[tc] = bs[tc] + fs[c];
        sq[tc] = bq[tc] + fq[c];
    }
    for (size_t i = 0; i < TAIL_COUNTS(nd); i++) t->tail[i] = e->ht_base[i] + e->ht[i];
    memcpy(t->tail_exp, e->ht_exp, (size_t)nd * sizeof *t->tail_exp);
    t->histories = e->base_hist + e->hist;
    t->truncated = e->base_trunc + e->trunc;
}

static int run_launches(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, char *err,
                        size_t errlen);

/* The device's tail counters into the host's counts, and zeroed.  They are
 * 32-bit (a history adds at most 1 to a counter), so this is due before
 * 2^32 histories have run since the last fold, and is done at the end of
 * every call that runs histories: once per batch, not per launch (reading
 * and zeroing ndet·128 counters per launch weighs on many detectors in
 * small launches).  Without a specular face the kernel counts
 * TOT_POL only, and TOT_SCA is the same score. */
static int fold_tail(polmc_cl *e, char *err, size_t errlen)
{
    CL_CHECK(clEnqueueReadBuffer(e->q, e->TC, CL_TRUE, 0, e->tc_words * sizeof(cl_uint), e->ht_words, 0,
                                 NULL, NULL), "clEnqueueReadBuffer (tail counts)");
    const int ra = e->act_sca ? 2 : 1;
    for (int d = 0; d < e->ndet; d++) {
        const cl_uint *src = e->ht_words + (size_t)d * (size_t)ra * POLMC_TAIL_BINS;
        uint64_t *dst = e->ht + (size_t)d * POLMC_TAIL_ROWS * POLMC_TAIL_BINS;
        for (int j = 0; j < POLMC_TAIL_BINS; j++) {
            if (!src[j] && !src[(ra - 1) * POLMC_TAIL_BINS + j]) continue;
            dst[j] += src[j];
            dst[POLMC_TAIL_BINS + j] += src[(ra - 1) * POLMC_TAIL_BINS + j];
        }
    }
    e->tc_pending = 0;
    e->tc_dirty = 0;
    return zero_tail_counters(e, err, errlen);
}

int polmc_cl_run(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, polmc_tally *t,
                 char *err, size_t errlen)
{
    if (!e || !t || t->ndet != e->ndet || t->nchan != e->nchan) {
        set_err(err, errlen, "polmc_cl_run: the tally does not match the scene");
        return -1;
    }
    if (count == 0) return 0;
    /* Continue the exact accumulation if t is the tally we wrote last and
     * nobody touched it since; else start afresh on top of t's contents. */
    size_t nt = 2 * (size_t)e->nchan + (size_t)e->ndet;
    double *cur = malloc(nt * sizeof *cur);
    if (!cur) {
        set_err(err, errlen, "out of memory");
        return -1;
    }
    tally_pack(t, cur);
    int cont = e->ct == t && e->ct_seed == seed && e->ct_next == first &&
               t->histories == e->base_hist + e->hist && t->truncated == e->base_trunc + e->trunc &&
               memcmp(cur, e->snap, nt * sizeof *cur) == 0 &&
               memcmp(t->tail, e->ht_snap, TAIL_COUNTS(e->ndet) * sizeof *t->tail) == 0;
    if (!cont) {
        memcpy(e->base, cur, nt * sizeof *cur);
        memcpy(e->ht_base, t->tail, TAIL_COUNTS(e->ndet) * sizeof *t->tail);
        memset(e->ht, 0, TAIL_COUNTS(e->ndet) * sizeof *e->ht);
        e->base_hist = t->histories;
        e->base_trunc = t->truncated;
        memset(e->sum, 0, e->nslot * sizeof *e->sum);
        e->hist = e->trunc = 0;
    }
    free(cur);
    e->ct = NULL;   /* invalid until this call succeeds */
    if (run_launches(e, seed, first, count, err, errlen) != 0) return -1;
    fill_tally(e, t);
    tally_pack(t, e->snap);
    memcpy(e->ht_snap, t->tail, TAIL_COUNTS(e->ndet) * sizeof *t->tail);
    e->ct = t;
    e->ct_seed = seed;
    e->ct_next = first + count;
    return 0;
}

/* Histories [first, first+count) into the exact sums (e->sum, hist, trunc).
 * Launch sizes: a first small probe, then ~0.1 s per launch; the histories
 * per work-item shrink for small launches so that every compute unit gets
 * work groups.  None of this changes the tallies. */
static int run_launches(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, char *err,
                        size_t errlen)
{
    if (e->tc_dirty) {   /* counts of a failed call: not the state's */
        if (zero_tail_counters(e, err, errlen) != 0) return -1;
        e->tc_pending = 0;
    }
    e->tc_dirty = 1;
    uint64_t done = 0;
    while (done < count) {
        uint64_t n;
        if (e->launch_fixed) {
            n = e->launch_fixed;
        } else if (e->sec_per_hist > 0) {
            double want = 0.1 / e->sec_per_hist;
            n = want < (double)e->local ? e->local : (want > MAX_LAUNCH ? MAX_LAUNCH : (uint64_t)want);
        } else {
            n = (uint64_t)e->local * e->cu;
        }
        if (n > MAX_LAUNCH) n = MAX_LAUNCH;
        if (!e->fused && n > e->nh) n = e->nh;
        if (n > count - done) n = count - done;
        if (e->grouped && done + n < count) {
            /* end the launch at a group boundary (only the call's ends cut groups) */
            n = polmc_group_step(first + done, n);
            if (n > count - done) n = count - done;
        }
        if (e->tc_pending + n > UINT32_MAX && fold_tail(e, err, errlen) != 0) return -1;
        uint64_t per = n / ((uint64_t)e->local * e->cu * 4);
        uint32_t hpw = per < 1 ? 1 : (per < e->hpw ? (uint32_t)per : e->hpw);
        double t0 = polmc_now();
        if (launch(e, seed, first + done, n, hpw, err, errlen) != 0) return -1;
        /* long histories: more records per history, so that few take the
         * fused path (the tallies do not depend on it) */
        if (!e->fused && e->overflowed > n / 100 && e->cap < 1024 && !e->cap_fixed) {
            e->cap *= 2;
            if (alloc_records(e, err, errlen) != 0) return -1;
        }
        double dt = polmc_now() - t0;
        if (dt > 0) {
            double r = dt / (double)n;
            e->sec_per_hist = e->sec_per_hist > 0 ? 0.5 * (e->sec_per_hist + r) : r;
        }
        done += n;
    }
    return fold_tail(e, err, errlen);
}

/* ---- the source without a device (polmc kernel-source) --------------------------- */

/* The complete OpenCL C source polmc_cl_create would build for this scene
 * and these options on a device of the kind gpu with a constant buffer of
 * constant_limit bytes (CL_DEVICE_MAX_CONSTANT_BUFFER_SIZE, which decides
 * where the detector table goes): the generated prelude followed by the
 * embedded kernel, from the same configure() as polmc_cl_create; no device
 * is touched.  Returns a malloc'd string, or NULL with err set. */
char *polmc_cl_generate_source(const polmc_scene *s, const polmc_cl_options *o, size_t constant_limit,
                               int gpu, char *err, size_t errlen)
{
    polmc_cl_options def;
    memset(&def, 0, sizeof def);
    if (!o) o = &def;
    if (s->ndet < 1) {
        set_err(err, errlen, "the scene has no detectors");
        return NULL;
    }
    polmc_cl e;
    memset(&e, 0, sizeof e);
    if (configure(&e, s, o, gpu, constant_limit, err, errlen) != 0) {
        free(e.tail), free(e.ht_exp);
        return NULL;
    }
    kscene k;
    kernel_scene(s, &k);
    char *prelude = build_prelude(&e, s, &k);
    free(e.tail), free(e.ht_exp);
    size_t n = prelude ? strlen(prelude) : 0;
    char *src = prelude ? malloc(n + polmc_kernel_source_len + 1) : NULL;
    if (!src) {
        free(prelude);
        set_err(err, errlen, "out of memory");
        return NULL;
    }
    memcpy(src, prelude, n);
    memcpy(src + n, polmc_kernel_source, polmc_kernel_source_len);
    src[n + polmc_kernel_source_len] = '\0';
    free(prelude);
    return src;
}

/* ---- the exact state (host/engines/xengine.h) ----------------------------------------------
 *
 * Exported per detector, not per lane slot: detector d's DSLOTS slots, then
 * the face and global slots, each 192-bit sum as six 32-bit digits
 * (host/stats/exact_sum.h), after the history and truncation counts; then the
 * high-score tail's counts (tally.h's layout, 2 digits each).  A slot's
 * unit 2^-E depends on the scene and the precision only (choose_scales()),
 * not on the lane width or the path, so engines on devices of different
 * kinds export states that add; the signature hashes the units, the
 * channels computed and the tail's layout and thresholds, so states of
 * different meaning never do. */

#define I192_DIGITS 6
#define STATE_HEAD 4

/* These two mirror configure()'s nslot and fill_tally()'s layout (chunk,
 * slot, lane): a new slot group must appear in both (test_opencl_state and
 * the scale-out tests fail otherwise: the added states would lack it). */
static size_t canonical_slots(const polmc_cl *e)
{
    return (size_t)e->ndet * DSLOTS + 2 * FG_NCHAN;
}

/* The lane slot of canonical slot i. */
static size_t lane_slot(const polmc_cl *e, size_t i)
{
    size_t per_det = (size_t)e->ndet * DSLOTS;
    if (i >= per_det) return (size_t)e->nchunk * DSLOTS * (size_t)e->vw + (i - per_det);
    size_t d = i / DSLOTS, k = i % DSLOTS, vw = (size_t)e->vw;
    return d / vw * DSLOTS * vw + k * vw + d % vw;
}

size_t polmc_cl_state_words(const polmc_cl *e)
{
    return STATE_HEAD + canonical_slots(e) * I192_DIGITS + 2 * TAIL_COUNTS(e->ndet);
}

uint64_t polmc_cl_state_signature(const polmc_cl *e)
{
    uint64_t h = polmc_fnv1a64(POLMC_FNV1A64_INIT, "opencl/i192", 11);
    int dims[5] = { e->ndet, e->nchan, e->dbl, e->act_sca, e->act_img };
    h = polmc_fnv1a64(h, dims, sizeof dims);
    for (size_t i = 0; i < canonical_slots(e); i++) h = polmc_fnv1a64(h, &e->E[lane_slot(e, i)], sizeof(int));
    int tdims[3] = { POLMC_TAIL_ROWS, POLMC_TAIL_BINS, POLMC_TAIL_SUB };
    h = polmc_fnv1a64(h, "tail", 4);
    h = polmc_fnv1a64(h, tdims, sizeof tdims);
    return polmc_fnv1a64(h, e->ht_exp, (size_t)e->ndet * sizeof *e->ht_exp);
}

int polmc_cl_accumulate(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, char *err,
                        size_t errlen)
{
    e->ct = NULL;   /* polmc_cl_run must not take the state for its own */
    return count ? run_launches(e, seed, first, count, err, errlen) : 0;
}

void polmc_cl_state_save(const polmc_cl *e, int64_t *w)
{
    polmc_digits_from_u64(e->hist, w);
    polmc_digits_from_u64(e->trunc, w + 2);
    for (size_t i = 0; i < canonical_slots(e); i++) {
        const i192 *a = &e->sum[lane_slot(e, i)];
        int64_t *d = w + STATE_HEAD + i * I192_DIGITS;
        for (int k = 0; k < 3; k++) {
            d[2 * k] = (int64_t)(a->w[k] & 0xffffffffu);
            d[2 * k + 1] = (int64_t)(a->w[k] >> 32);
        }
        if (d[5] >= 2147483648LL) d[5] -= 4294967296LL;   /* the sign digit */
    }
    int64_t *wt = w + STATE_HEAD + canonical_slots(e) * I192_DIGITS;
    for (size_t i = 0; i < TAIL_COUNTS(e->ndet); i++) polmc_digits_from_u64(e->ht[i], wt + 2 * i);
}

void polmc_cl_state_clear(polmc_cl *e)
{
    memset(e->sum, 0, e->nslot * sizeof *e->sum);
    memset(e->ht, 0, TAIL_COUNTS(e->ndet) * sizeof *e->ht);
    e->hist = e->trunc = 0;
    e->ct = NULL;
}

int polmc_cl_state_add(polmc_cl *e, const int64_t *w, char *err, size_t errlen)
{
    int64_t h[2] = { w[0], w[1] }, tr[2] = { w[2], w[3] };
    polmc_digits_normalize(h, 2);
    polmc_digits_normalize(tr, 2);
    e->hist += polmc_digits_to_u64(h);
    e->trunc += polmc_digits_to_u64(tr);
    for (size_t i = 0; i < canonical_slots(e); i++) {
        int64_t d[I192_DIGITS];
        memcpy(d, w + STATE_HEAD + i * I192_DIGITS, sizeof d);
        /* most slots of a large scene are zero (unused channels, coarse squares) */
        if (!(d[0] | d[1] | d[2] | d[3] | d[4] | d[5])) continue;
        polmc_digits_normalize(d, I192_DIGITS);
        if (d[5] < INT32_MIN || d[5] > INT32_MAX) {
            set_err(err, errlen, "OpenCL engine: an added state exceeds 192 bits");
            return -1;
        }
        /* two's complement words; the sign digit's bits fill the top half */
        uint64_t lo = (uint64_t)d[0] | (uint64_t)d[1] << 32, mid = (uint64_t)d[2] | (uint64_t)d[3] << 32;
        uint64_t hi = (uint64_t)d[4] | (uint64_t)d[5] << 32;
        i192 *a = &e->sum[lane_slot(e, i)];
        uint64_t s0 = a->w[0] + lo, c0 = s0 < lo;
        uint64_t s1 = a->w[1] + mid, c1 = s1 < mid;
        uint64_t s1c = s1 + c0;
        c1 += s1c < c0;
        a->w[0] = s0, a->w[1] = s1c, a->w[2] += hi + c1;
    }
    const int64_t *wt = w + STATE_HEAD + canonical_slots(e) * I192_DIGITS;
    for (size_t i = 0; i < TAIL_COUNTS(e->ndet); i++) {
        int64_t c[2] = { wt[2 * i], wt[2 * i + 1] };
        polmc_digits_normalize(c, 2);
        e->ht[i] += polmc_digits_to_u64(c);
    }
    e->ct = NULL;
    return 0;
}

void polmc_cl_state_fill(polmc_cl *e, polmc_tally *t)
{
    size_t nt = 2 * (size_t)e->nchan + (size_t)e->ndet;
    memset(e->base, 0, nt * sizeof *e->base);
    memset(e->ht_base, 0, TAIL_COUNTS(e->ndet) * sizeof *e->ht_base);
    e->base_hist = e->base_trunc = 0;
    fill_tally(e, t);
    e->ct = NULL;
}

const char *polmc_cl_device_kind(const polmc_cl *e) { return e ? e->kind : "none"; }
