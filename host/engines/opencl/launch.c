/* The engine's buffers and launches: the kernels run over a range of
 * histories, their exact sums read back and added up, the high-score
 * tail's counters folded. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "engines/opencl/cl_internal.h"
#include "polmc/groups.h"
#include "util/clock.h"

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

int polmc_ocl_create_buffers(polmc_cl *e, const polmc_scene *s, const kscene *k, char *err,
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
        polmc_ocl_set_err(err, errlen, "out of memory");
        return -1;
    }
    for (size_t l = 0; l < lanes; l++)
        for (int q = 0; q < 3; q++) {
            int real_lane = (int)l < s->ndet;
            det[(size_t)(POLMC_DET_POS + q) * lanes + l] = real_lane ? s->det[l].pos[q] : 0.5 * s->size[q];
            det[(size_t)(POLMC_DET_NORMAL + q) * lanes + l] = real_lane ? s->det[l].normal[q] : 0;
        }
    polmc_ocl_near_rows(s, lanes, det + POLMC_DET_NEAR * lanes);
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
    for (size_t l = 0; l < lanes; l++)
        det[POLMC_DET_SRC * lanes + l] = (int)l < s->ndet ? s->det[l].source - 1 : -1;
    polmc_ocl_choose_scales(e, s, scale);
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
        return polmc_ocl_fail(err, errlen, "clCreateBuffer (detectors)", rc);
    }
    e->SC = make_real_buffer(e, scale, e->nslot, &rc);
    free(scale);
    if (!e->SC) return polmc_ocl_fail(err, errlen, "clCreateBuffer (scales)", rc);
    e->P = make_real_buffer(e, P, P_COUNT, &rc);
    if (!e->P) return polmc_ocl_fail(err, errlen, "clCreateBuffer (parameters)", rc);
    e->IP = clCreateBuffer(e->ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof IP, IP, &rc);
    if (!e->IP) return polmc_ocl_fail(err, errlen, "clCreateBuffer (parameters)", rc);
    /* the image tail's threshold table (two entries when the tail is off) */
    {
        cl_uint T2[2] = { 16777216u, 0 };
        const cl_uint *T = e->tail->on ? e->tail->T : T2;
        size_t len = e->tail->on ? (size_t)e->tail->len : 2;
        e->TT = clCreateBuffer(e->ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, len * sizeof(cl_uint),
                               (void *)T, &rc);
        if (!e->TT) return polmc_ocl_fail(err, errlen, "clCreateBuffer (image tail)", rc);
    }
    e->acc = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, 2 * e->nslot * sizeof(cl_ulong), NULL, &rc);
    if (!e->acc) return polmc_ocl_fail(err, errlen, "clCreateBuffer (tallies)", rc);
    e->cnt = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, 4 * sizeof(cl_uint), NULL, &rc);
    if (!e->cnt) return polmc_ocl_fail(err, errlen, "clCreateBuffer (counters)", rc);
    e->TC = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, e->tc_words * sizeof(cl_uint), NULL, &rc);
    if (!e->TC) return polmc_ocl_fail(err, errlen, "clCreateBuffer (tail counts)", rc);
    return zero_tail_counters(e, err, errlen);
}

/* The record buffers for nh histories of cap records each (nh from the
 * byte budget, at most MAX_LAUNCH and at least one work group). */
int polmc_ocl_alloc_records(polmc_cl *e, char *err, size_t errlen)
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
    if (!e->REC) return polmc_ocl_fail(err, errlen, "clCreateBuffer (records)", rc);
    e->TAG = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, (size_t)nh * e->cap * sizeof(cl_uint), NULL, &rc);
    if (!e->TAG) return polmc_ocl_fail(err, errlen, "clCreateBuffer (records)", rc);
    e->NREC = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, (size_t)nh * sizeof(cl_uint), NULL, &rc);
    if (!e->NREC) return polmc_ocl_fail(err, errlen, "clCreateBuffer (records)", rc);
    e->OVF = clCreateBuffer(e->ctx, CL_MEM_READ_WRITE, (size_t)nh * sizeof(cl_uint), NULL, &rc);
    if (!e->OVF) return polmc_ocl_fail(err, errlen, "clCreateBuffer (records)", rc);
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
int polmc_ocl_warm_kernels(polmc_cl *e, char *err, size_t errlen)
{
    double t0 = polmc_now();
    e->warming = 1;
    int rc = launch(e, 0, 0, 0, e->hpw, err, errlen);
    e->warming = 0;
    e->overflowed = 0;
    e->compile_seconds += polmc_now() - t0;
    return rc;
}

static int set_args(cl_kernel k, const char *name, int n, const size_t *sizes, const void **vals,
                    char *err, size_t errlen)
{
    for (int i = 0; i < n; i++) {
        cl_int rc = clSetKernelArg(k, (cl_uint)i, sizes[i], vals[i]);
        if (rc != CL_SUCCESS) {
            char what[64];
            snprintf(what, sizeof what, "clSetKernelArg (%s, %d)", name, i);
            return polmc_ocl_fail(err, errlen, what, rc);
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
 * group when n = 0 (the empty launch of polmc_ocl_warm_kernels). */
static size_t global_size(const polmc_cl *e, uint64_t n, uint64_t per)
{
    return whole_groups(e, n ? (n + per - 1) / per : 1);
}

/* The work-items for n launch histories from absolute index first at per
 * each, as the kernel's range_start() cuts them: with groups, one more for
 * the histories before the first multiple of POLMC_GROUP. */
static uint64_t range_items(const polmc_cl *e, uint64_t first, uint64_t n, uint64_t per)
{
    if (n == 0 || per == 0) return 1;   /* the empty launch of polmc_ocl_warm_kernels */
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
         * cache by every chunk instead of from memory by each
         * (docs/PERFORMANCE.md); the flush, ~2·7·VW atomics per work-item, is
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
        polmc_ocl_set_err(err, errlen,
                          "OpenCL engine: %u score%s of histories %llu..%llu out of the fixed-point "
                          "range (not finite, or above 2^%d units; see host/engines/opencl/exact_sums.c); "
                          "results would be wrong, run stopped",
                          (unsigned)cnt[0], cnt[0] == 1 ? "" : "s", (unsigned long long)first,
                          (unsigned long long)(first + n - 1), e->xlim);
        return -1;
    }
    for (size_t i = 0; i < e->nslot; i++)
        polmc_ocl_i192_add128(&e->sum[i], e->host_words[2 * i], (int64_t)e->host_words[2 * i + 1]);
    e->tc_pending += n;
    e->hist += n;
    e->trunc += cnt[1];
    return 0;
}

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

/* Histories [first, first+count) into the exact sums (e->sum, hist, trunc).
 * Launch sizes: a first small probe, then ~0.1 s per launch; the histories
 * per work-item shrink for small launches so that every compute unit gets
 * work groups.  None of this changes the tallies. */
int polmc_ocl_run_launches(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, char *err,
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
            if (polmc_ocl_alloc_records(e, err, errlen) != 0) return -1;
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
