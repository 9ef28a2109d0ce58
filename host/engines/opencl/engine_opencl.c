/* The OpenCL engine (see engine_opencl.h and kernels/polmc_history.cl): its
 * creation, runs and end.  The other files of host/engines/opencl/, by
 * concept, share cl_internal.h: errors.c, options.c, devices.c,
 * kernel_scene.c (the scene as the kernel sees it), exact_sums.c (the units
 * of the exact sums and why they suffice; the 192-bit totals), program.c
 * (the generated prelude and the build), launch.c (buffers and launches),
 * state.c (the exact state of checkpoints and scale-out). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "engines/opencl/cl_internal.h"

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

polmc_cl *polmc_cl_create(const polmc_scene *s, const polmc_cl_options *o, char *err, size_t errlen)
{
    polmc_cl_options def;
    memset(&def, 0, sizeof def);
    if (!o) o = &def;
    if (s->ndet < 1) {
        polmc_ocl_set_err(err, errlen, "the scene has no detectors");
        return NULL;
    }
    dev_entry de;
    if (polmc_ocl_select_device(o->device, &de, err, errlen) != 0) return NULL;
    polmc_cl *e = calloc(1, sizeof *e);
    if (!e) {
        polmc_ocl_set_err(err, errlen, "out of memory");
        return NULL;
    }
    e->dev = de.device;
    polmc_ocl_dev_string(e->dev, CL_DEVICE_NAME, e->name, sizeof e->name);
    if (!polmc_ocl_has_extension(e->dev, "cl_khr_int64_base_atomics")) {
        polmc_ocl_set_err(err, errlen, "OpenCL device %s lacks cl_khr_int64_base_atomics, which the exact "
                                       "fixed-point tallies need; pick another device (polmc devices) or use "
                                       "--engine reference", e->name);
        goto fail;
    }
    if (o->double_precision && !polmc_ocl_has_extension(e->dev, "cl_khr_fp64")) {
        polmc_ocl_set_err(err, errlen, "--precision double: OpenCL device %s has no double precision "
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
        polmc_ocl_fail(err, errlen, "clGetDeviceInfo", qrc);
        goto fail;
    }
    int gpu = (type & CL_DEVICE_TYPE_GPU) != 0;
    snprintf(e->kind, sizeof e->kind, "%s", gpu ? "gpu" : (type & CL_DEVICE_TYPE_CPU) ? "cpu"
                                            : (type & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator"
                                                                                  : "other");
    if (polmc_ocl_shape_for(o, &gpu, err, errlen) != 0) goto fail;
    if (polmc_ocl_configure(e, s, o, gpu, cmax, err, errlen) != 0) goto fail;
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
        polmc_ocl_set_err(err, errlen, "out of memory");
        goto fail;
    }
    /* Correctly rounded float division and square root where the device
     * offers them (an OpenCL device may otherwise round them to 2.5 ulp, and
     * differently in the specialised and the generic kernel). */
    {
        cl_device_fp_config fp = 0;
        /* -w (OpenCL's "inhibit all warning messages"): a compiler's
         * warnings about the kernel (PoCL prints "N warnings generated." on
         * stderr) are for its developers; POLMC_CL_VERBOSE=1 shows them
         * with the build log (docs/ENVIRONMENT.md).  Errors are always shown. */
        snprintf(e->build_options, sizeof e->build_options, "%s", polmc_ocl_verbose() ? "" : "-w");
        if (clGetDeviceInfo(e->dev, CL_DEVICE_SINGLE_FP_CONFIG, sizeof fp, &fp, NULL) == CL_SUCCESS &&
            (fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT)) {
            size_t used = strlen(e->build_options);
            snprintf(e->build_options + used, sizeof e->build_options - used, "%s%s", used ? " " : "",
                     "-cl-fp32-correctly-rounded-divide-sqrt");
        }
        /* POLMC_CL_BUILD_OPTIONS: appended, for tools (oclgrind needs
         * -cl-opt-disable: its LLVM does not know the noalias intrinsics
         * that the optimiser inserts; tests/engine/oclgrind.sh). */
        const char *extra = getenv("POLMC_CL_BUILD_OPTIONS");
        if (extra && *extra) {
            size_t used = strlen(e->build_options);
            if (used + 1 + strlen(extra) >= sizeof e->build_options) {
                polmc_ocl_set_err(err, errlen, "POLMC_CL_BUILD_OPTIONS: longer than %zu characters",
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
        polmc_ocl_set_err(err, errlen, "local size %zu exceeds the device's maximum work-group size %zu",
                          e->local, maxwg);
        goto fail;
    }

    cl_int rc;
    cl_context_properties props[] = { CL_CONTEXT_PLATFORM, (cl_context_properties)de.platform, 0 };
    e->ctx = clCreateContext(props, 1, &e->dev, NULL, NULL, &rc);
    if (!e->ctx) {
        polmc_ocl_fail(err, errlen, "clCreateContext", rc);
        goto fail;
    }
    e->q = clCreateCommandQueue(e->ctx, e->dev, 0, &rc);
    if (!e->q) {
        polmc_ocl_fail(err, errlen, "clCreateCommandQueue", rc);
        goto fail;
    }
    kscene k;
    polmc_ocl_kernel_scene(s, &k);
    if (polmc_ocl_create_buffers(e, s, &k, err, errlen) != 0) goto fail;
    if (polmc_ocl_alloc_records(e, err, errlen) != 0) goto fail;
    char *prelude = polmc_ocl_build_prelude(e, s, &k);
    if (!prelude) {
        polmc_ocl_set_err(err, errlen, "out of memory");
        goto fail;
    }
    int brc = polmc_ocl_build_kernel(e, prelude, err, errlen);
    free(prelude);
    if (brc != 0 || polmc_ocl_warm_kernels(e, err, errlen) != 0) goto fail;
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

/* tally arrays <-> one flat vector: sum[nchan], sumsq[nchan], cross[ndet] */
static void tally_pack(const polmc_tally *t, double *v)
{
    memcpy(v, t->sum, (size_t)t->nchan * sizeof *v);
    memcpy(v + t->nchan, t->sumsq, (size_t)t->nchan * sizeof *v);
    memcpy(v + 2 * t->nchan, t->cross, (size_t)t->ndet * sizeof *v);
}

int polmc_cl_run(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, polmc_tally *t,
                 char *err, size_t errlen)
{
    if (!e || !t || t->ndet != e->ndet || t->nchan != e->nchan) {
        polmc_ocl_set_err(err, errlen, "polmc_cl_run: the tally does not match the scene");
        return -1;
    }
    if (count == 0) return 0;
    /* Continue the exact accumulation if t is the tally we wrote last and
     * nobody touched it since; else start afresh on top of t's contents. */
    size_t nt = 2 * (size_t)e->nchan + (size_t)e->ndet;
    double *cur = malloc(nt * sizeof *cur);
    if (!cur) {
        polmc_ocl_set_err(err, errlen, "out of memory");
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
    if (polmc_ocl_run_launches(e, seed, first, count, err, errlen) != 0) return -1;
    polmc_ocl_fill_tally(e, t);
    tally_pack(t, e->snap);
    memcpy(e->ht_snap, t->tail, TAIL_COUNTS(e->ndet) * sizeof *t->tail);
    e->ct = t;
    e->ct_seed = seed;
    e->ct_next = first + count;
    return 0;
}

const char *polmc_cl_device_kind(const polmc_cl *e) { return e ? e->kind : "none"; }
