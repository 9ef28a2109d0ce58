/* The engine's options by name (polmc_cl_options_set, `--engine-option`),
 * the checks of their values, and the kind of device the kernels are
 * shaped for. */
#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include "engines/opencl/cl_internal.h"

static int in_range(int v, int hi) { return v >= 0 && v <= hi; }

/* The fields a zero-initialised struct cannot get wrong, checked for
 * options set directly as well as by name; 0, or -1 with err set. */
int polmc_ocl_check_options(const polmc_cl_options *o, char *err, size_t errlen)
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
            polmc_ocl_set_err(err, errlen, "engine option %s: must be %s", c[i].name, c[i].must);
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
        polmc_ocl_set_err(err, errlen, "engine option '%.*s': no such option (see docs/ENVIRONMENT.md)",
                          (int)len, assignment);
        return -1;
    }
    if (!eq) {
        polmc_ocl_set_err(err, errlen, "engine option %s: expects %s=VALUE", option_names[i].name,
                          option_names[i].name);
        return -1;
    }
    uint64_t v;
    if (parse_option_value(eq + 1, option_names[i].words, option_names[i].max, &v) != 0) {
        if (option_names[i].words)
            polmc_ocl_set_err(err, errlen, "engine option %s: '%s' is not one of %s, %s, %s",
                              option_names[i].name, eq + 1, option_names[i].words[0],
                              option_names[i].words[1], option_names[i].words[2]);
        else
            polmc_ocl_set_err(err, errlen, "engine option %s: '%s' is not a whole number from 0 to %llu",
                              option_names[i].name, eq + 1, (unsigned long long)option_names[i].max);
        return -1;
    }
    polmc_cl_options t = *o;
    assign_option(&t, option_names[i].field, v);
    if (polmc_ocl_check_options(&t, err, errlen) != 0) return -1;
    *o = t;
    return 0;
}

/* The kind of device the kernels are shaped for: the options' shape, else
 * POLMC_CL_SHAPE from the environment (for people: e.g. the CPU shape under
 * oclgrind, a "GPU", tests/oclgrind.sh), else the device's own kind (*gpu
 * on entry).  The results are the same to rounding. */
int polmc_ocl_shape_for(const polmc_cl_options *o, int *gpu, char *err, size_t errlen)
{
    if (o->shape) {
        *gpu = o->shape == POLMC_CL_SHAPE_GPU;
        return 0;
    }
    const char *shape = getenv("POLMC_CL_SHAPE");
    if (!shape || !*shape) return 0;
    if (strcmp(shape, "cpu") && strcmp(shape, "gpu")) {
        polmc_ocl_set_err(err, errlen, "POLMC_CL_SHAPE: must be cpu or gpu (got '%s')", shape);
        return -1;
    }
    *gpu = !strcmp(shape, "gpu");
    return 0;
}
