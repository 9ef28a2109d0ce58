/* The high-score tail (METHOD §8.4) in the OpenCL engine.
 *  1. The kernel's bin rule (tail_bin() of kernels/polmc_history.cl, on the
 *     float's or double's bits) at the exact edges, through a tiny kernel
 *     appended to the engine's own source, float and double, against the
 *     host's polmc_tail_bin and the expected bins.
 *  2. The counts against the reference on the same histories: per detector,
 *     row and bin equal, except for histories whose reference score lies
 *     within 1e-5 relative of a bin edge (the float kernel may put those on
 *     the other side): Σ_j |cl_j − ref_j| <= 2 × their number.  Every
 *     scoring path: the history lanes (a = 0), the fused walk, the records
 *     with their overflow fallback (capacity 3), the GPU shape (4 lanes,
 *     structure-of-arrays records, work-group reduction), the generic
 *     kernel, double precision; and they must agree with each other bitwise.
 *  3. A detector 1e-4 m above the floor, looking at it (no near-wall
 *     remedy), has counts far up its tail; one in the middle of the room
 *     has none there.
 * Deterministic (fixed seeds).  Exit 77 (skip) without an OpenCL device. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
/* the engine builds against OpenCL 1.2 (cmake/opencl_engine.cmake); so does this test */
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>
#include "check.h"
#include "engines/opencl/engine_opencl.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"
#include "physics/tail.h"

#define NT(ndet) ((size_t)(ndet) * POLMC_TAIL_ROWS * POLMC_TAIL_BINS)

/* ---- 1. the kernel's bins ------------------------------------------------ */

static const char *test_kernel =
    "\n__kernel void tail_bin_test(__global const real *x, __global const real *tau, __global int *j)\n"
    "{\n    size_t i = get_global_id(0);\n    j[i] = x[i] >= tau[i] ? tail_bin(x[i], tau[i]) : -1;\n}\n";

/* The first device of the first platform that has one. */
static cl_device_id first_device(void)
{
    cl_platform_id pl[8];
    cl_uint np = 0;
    cl_device_id dev = NULL;
    clGetPlatformIDs(8, pl, &np);
    for (cl_uint p = 0; p < np && !dev; p++) {
        cl_uint nd = 0;
        if (clGetDeviceIDs(pl[p], CL_DEVICE_TYPE_ALL, 1, &dev, &nd) != CL_SUCCESS || nd == 0) dev = NULL;
    }
    return dev;
}

/* j[i] = the kernel's bin of x[i] against tau[i] (reals of the precision);
 * 0 on success. */
static int kernel_bins(const polmc_scene *s, int dbl, const void *x, const void *tau, int *j, size_t n)
{
    char err[1024];
    polmc_cl_options o;
    memset(&o, 0, sizeof o);
    o.double_precision = dbl;
    char *src = polmc_cl_generate_source(s, &o, 65536, 0, err, sizeof err);
    CHECK(src != NULL, "%s", err);
    if (!src) return -1;
    size_t len = strlen(src) + strlen(test_kernel) + 1;
    char *full = malloc(len);
    snprintf(full, len, "%s%s", src, test_kernel);
    free(src);
    cl_device_id dev = first_device();
    cl_int rc;
    cl_context ctx = dev ? clCreateContext(NULL, 1, &dev, NULL, NULL, &rc) : NULL;
    cl_command_queue q = ctx ? clCreateCommandQueue(ctx, dev, 0, &rc) : NULL;
    const char *parts[1] = { full };
    cl_program prog = q ? clCreateProgramWithSource(ctx, 1, parts, NULL, &rc) : NULL;
    int ok = prog && clBuildProgram(prog, 1, &dev, "", NULL, NULL) == CL_SUCCESS;
    CHECK(ok, "the tiny kernel did not build (%s)", dbl ? "double" : "float");
    size_t es = dbl ? sizeof(double) : sizeof(float);
    cl_kernel k = ok ? clCreateKernel(prog, "tail_bin_test", &rc) : NULL;
    cl_mem bx = k ? clCreateBuffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * es, (void *)x, &rc) : NULL;
    cl_mem bt = bx ? clCreateBuffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * es, (void *)tau, &rc) : NULL;
    cl_mem bj = bt ? clCreateBuffer(ctx, CL_MEM_WRITE_ONLY, n * sizeof(cl_int), NULL, &rc) : NULL;
    ok = bj && clSetKernelArg(k, 0, sizeof bx, &bx) == CL_SUCCESS &&
         clSetKernelArg(k, 1, sizeof bt, &bt) == CL_SUCCESS && clSetKernelArg(k, 2, sizeof bj, &bj) == CL_SUCCESS &&
         clEnqueueNDRangeKernel(q, k, 1, NULL, &n, NULL, 0, NULL, NULL) == CL_SUCCESS &&
         clEnqueueReadBuffer(q, bj, CL_TRUE, 0, n * sizeof(cl_int), j, 0, NULL, NULL) == CL_SUCCESS;
    CHECK(ok, "the tiny kernel did not run (%s)", dbl ? "double" : "float");
    cl_mem ms[3] = { bx, bt, bj };
    for (int i = 0; i < 3; i++)
        if (ms[i]) clReleaseMemObject(ms[i]);
    if (k) clReleaseKernel(k);
    if (prog) clReleaseProgram(prog);
    if (q) clReleaseCommandQueue(q);
    if (ctx) clReleaseContext(ctx);
    free(full);
    return ok ? 0 : -1;
}

static int have_fp64(void)
{
    cl_device_id dev = first_device();
    cl_device_fp_config fp = 0;
    return dev && clGetDeviceInfo(dev, CL_DEVICE_DOUBLE_FP_CONFIG, sizeof fp, &fp, NULL) == CL_SUCCESS && fp;
}

static void test_kernel_bins(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    enum { NE = 4, NC = 14 };
    const int es[NE] = { 0, -3, -126, 90 };
    /* multiples of τ = 2^e: the edges, the values just below them (as
     * nextafter in the kernel's precision), the clamp; expected bins */
    const double mult[NC] = { 1, 1, 1.5, 1.5, 2, 2, 3, 3, 0x1.8p31, 0x1.8p31, 0x1p31, 0x1p32, 0x1p36, 1 };
    const int below[NC] = { 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 0, 0, 0 };
    const int expect[NC] = { 0, -1, 1, 0, 2, 1, 3, 2, 63, 62, 62, 63, 63, -1 };   /* the last: τ off (NaN) */
    for (int dbl = 0; dbl < 2; dbl++) {
        if (dbl && !have_fp64()) {
            printf("kernel bins, double: no fp64 on the device, skipped\n");
            continue;
        }
        float xf[NE * NC], tf[NE * NC];
        double xd[NE * NC], td[NE * NC];
        for (int a = 0; a < NE; a++)
            for (int c = 0; c < NC; c++) {
                int i = a * NC + c;
                double t = ldexp(1.0, es[a]), x = ldexp(mult[c], es[a]);
                if (dbl) xd[i] = below[c] ? nextafter(x, 0) : x, td[i] = c == NC - 1 ? NAN : t;
                else xf[i] = below[c] ? nextafterf((float)x, 0) : (float)x, tf[i] = c == NC - 1 ? NAN : (float)t;
            }
        int j[NE * NC];
        if (kernel_bins(&s, dbl, dbl ? (void *)xd : (void *)xf, dbl ? (void *)td : (void *)tf, j, NE * NC))
            continue;
        int bad = 0;
        for (int a = 0; a < NE; a++)
            for (int c = 0; c < NC; c++) {
                int i = a * NC + c;
                double x = dbl ? xd[i] : (double)xf[i];
                int host = polmc_tail_bin(x, c == NC - 1 ? POLMC_TAIL_OFF : es[a]);
                CHECK(j[i] == expect[c] && host == expect[c],
                      "%s, e = %d, x = %a: kernel bin %d, host bin %d, expected %d", dbl ? "double" : "float",
                      es[a], x, j[i], host, expect[c]);
                bad += j[i] != expect[c];
            }
        printf("kernel bins, %s: %d edge cases, %s\n", dbl ? "double" : "float", NE * NC,
               bad ? "WRONG" : "all as the host's and tail_bins.h's");
    }
    polmc_scene_free(&s);
}

/* ---- 2. the counts against the reference ------------------------------- */

/* The paper's room at a, its nine floor detectors, and two that look down at
 * the floor: 1e-4 m above it and in the middle of the room. */
static polmc_scene tail_scene(double a)
{
    polmc_scene s = fixture_paper_room(0.5, a, 1.5, POLMC_FRESNEL, 0);
    s.image_series = POLMC_SERIES_STOCHASTIC;
    s.image_tail_ratio = 0.6;
    double pos[11][3], nrm[11][3];
    for (int d = 0; d < 9; d++) memcpy(pos[d], s.det[d].pos, sizeof pos[d]), memcpy(nrm[d], s.det[d].normal, sizeof nrm[d]);
    double p9[3] = { 0.37, 0.41, 1e-4 }, p10[3] = { 0.37, 0.41, 0.5 }, down[3] = { 0, 0, -1 };
    memcpy(pos[9], p9, sizeof p9), memcpy(pos[10], p10, sizeof p10);
    memcpy(nrm[9], down, sizeof down), memcpy(nrm[10], down, sizeof down);
    fixture_set_detectors(&s, 11, (const double(*)[3])pos, (const double(*)[3])nrm);
    return s;
}

typedef struct {
    const polmc_scene *s;
    polmc_tally *t;
    int *e;
    uint64_t *amb;   /* [ndet·ROWS] histories within 1e-5 relative of a bin edge */
} ref_ctx;

static int ref_history(void *ctx, uint64_t index, const double *x, int capped)
{
    (void)index;
    ref_ctx *c = ctx;
    c->t->truncated += (uint64_t)capped;
    polmc_tally_add_history(c->t, x, c->s->source.flux);
    for (int d = 0; d < c->s->ndet; d++)
        for (int row = 0; row < POLMC_TAIL_ROWS; row++) {
            double v = x[polmc_chan_det(d, row ? POLMC_D_TOT_SCA : POLMC_D_TOT_POL)] / c->s->source.flux;
            if (polmc_tail_bin(v * (1 + 1e-5), c->e[d]) != polmc_tail_bin(v * (1 - 1e-5), c->e[d]))
                c->amb[d * POLMC_TAIL_ROWS + row]++;
        }
    return 0;
}

/* n histories of the OpenCL engine with the options o. */
static int cl_counts(const polmc_scene *s, const polmc_cl_options *o, uint64_t n, polmc_tally *t)
{
    char err[1024];
    polmc_cl *e = polmc_cl_create(s, o, err, sizeof err);
    CHECK(e != NULL, "%s", err);
    if (!e) return -1;
    int rc = polmc_cl_run(e, 23, 0, n, t, err, sizeof err);
    CHECK(rc == 0, "%s", err);
    polmc_cl_free(e);
    return rc;
}

static void test_against_reference(double a, uint64_t n)
{
    polmc_scene s = tail_scene(a);
    int e[11];
    polmc_tail_thresholds(&s, e);
    polmc_tally tr;
    polmc_tally_init(&tr, s.ndet);
    memcpy(tr.tail_exp, e, sizeof e);
    uint64_t amb[11 * POLMC_TAIL_ROWS] = { 0 };
    ref_ctx rc = { &s, &tr, e, amb };
    polmc_reference_each(&s, 23, 0, n, ref_history, &rc);
    uint64_t total = 0, namb = 0;
    for (int d = 0; d < s.ndet; d++) total += fixture_tail_total(&tr, d, 0) + fixture_tail_total(&tr, d, 1);
    for (int i = 0; i < s.ndet * POLMC_TAIL_ROWS; i++) namb += amb[i];
    CHECK(total >= 200, "a = %g: only %llu counts in the reference's tails", a, (unsigned long long)total);

    struct { const char *name; polmc_cl_options o; } v[] = {
        { "default", { 0 } },
        { "fused scalar walk", { .no_lanes = 1, .path = POLMC_CL_PATH_FUSED } },
        { "records, capacity 3", { .path = POLMC_CL_PATH_RECORDS, .record_cap = 3 } },
        { "GPU shape", { .shape = POLMC_CL_SHAPE_GPU } },
        { "GPU shape, records", { .shape = POLMC_CL_SHAPE_GPU, .path = POLMC_CL_PATH_RECORDS } },
        { "generic", { .generic = 1 } },
        { "double", { .double_precision = 1 } },
    };
    int nv = (int)(sizeof v / sizeof *v);
    polmc_tally first;
    polmc_tally_init(&first, s.ndet);
    for (int k = 0; k < nv; k++) {
        if (v[k].o.double_precision && !have_fp64()) continue;
        polmc_tally tc;
        polmc_tally_init(&tc, s.ndet);
        if (cl_counts(&s, &v[k].o, n, &tc) != 0) {
            polmc_tally_free(&tc);
            continue;
        }
        CHECK(!memcmp(tc.tail_exp, e, sizeof e), "a = %g, %s: other thresholds", a, v[k].name);
        uint64_t diff = 0;
        for (int d = 0; d < s.ndet; d++)
            for (int row = 0; row < POLMC_TAIL_ROWS; row++) {
                uint64_t dd = 0;
                for (int j = 0; j < POLMC_TAIL_BINS; j++) {
                    size_t i = ((size_t)d * POLMC_TAIL_ROWS + (size_t)row) * POLMC_TAIL_BINS + (size_t)j;
                    dd += tc.tail[i] > tr.tail[i] ? tc.tail[i] - tr.tail[i] : tr.tail[i] - tc.tail[i];
                }
                CHECK(dd <= 2 * amb[d * POLMC_TAIL_ROWS + row],
                      "a = %g, %s, %s row %d: counts differ by %llu, %llu histories near an edge", a,
                      v[k].name, s.det[d].name, row, (unsigned long long)dd,
                      (unsigned long long)amb[d * POLMC_TAIL_ROWS + row]);
                diff += dd;
            }
        /* the float variants count the same float scores: bitwise */
        if (k == 0) memcpy(first.tail, tc.tail, NT(s.ndet) * sizeof *tc.tail);
        else if (!v[k].o.double_precision)
            CHECK(!memcmp(first.tail, tc.tail, NT(s.ndet) * sizeof *tc.tail),
                  "a = %g, %s: counts differ from the default run's", a, v[k].name);
        printf("a = %g, %llu histories, %s: %llu counts in the reference, |cl - ref| summed over bins "
               "%llu (%llu histories within 1e-5 of an edge)\n",
               a, (unsigned long long)n, v[k].name, (unsigned long long)total, (unsigned long long)diff,
               (unsigned long long)namb);
        polmc_tally_free(&tc);
    }
    polmc_tally_free(&first);
    polmc_tally_free(&tr);
    polmc_scene_free(&s);
}

/* ---- 3. near the floor --------------------------------------------------- */

static void test_near_floor(void)
{
    polmc_scene s = tail_scene(0);
    /* only the two that look at the floor (the lanes walk: fast) */
    double pos[2][3], nrm[2][3];
    for (int k = 0; k < 2; k++) memcpy(pos[k], s.det[9 + k].pos, sizeof pos[k]), memcpy(nrm[k], s.det[9 + k].normal, sizeof nrm[k]);
    fixture_set_detectors(&s, 2, (const double(*)[3])pos, (const double(*)[3])nrm);
    polmc_tally t;
    polmc_tally_init(&t, s.ndet);
    const uint64_t n = 2000000;
    if (cl_counts(&s, NULL, n, &t) == 0) {
        uint64_t hi[2] = { 0, 0 };
        const int d[2] = { 0, 1 };    /* near the floor, mid-room */
        const int from = 8;           /* scores >= 16 τ */
        for (int k = 0; k < 2; k++)
            for (int j = from; j < POLMC_TAIL_BINS; j++)
                hi[k] += t.tail[((size_t)d[k] * POLMC_TAIL_ROWS) * POLMC_TAIL_BINS + (size_t)j];
        int top = -1;
        for (int j = 0; j < POLMC_TAIL_BINS; j++)
            if (t.tail[(size_t)d[0] * POLMC_TAIL_ROWS * POLMC_TAIL_BINS + (size_t)j]) top = j;
        CHECK(hi[0] >= 20 && hi[1] == 0,
              "1e-4 m above the floor: %llu histories at >= 16 tau, mid-room %llu (expected >= 20 and 0)",
              (unsigned long long)hi[0], (unsigned long long)hi[1]);
        CHECK(top >= 20, "1e-4 m above the floor: highest bin %d, expected >= 20 (1/h^2 scores)", top);
        printf("%llu histories: at >= 16 tau, %llu 1e-4 m above the floor (highest bin %d), %llu mid-room\n",
               (unsigned long long)n, (unsigned long long)hi[0], top, (unsigned long long)hi[1]);
    }
    polmc_tally_free(&t);
    polmc_scene_free(&s);
}

int main(void)
{
    if (!polmc_cl_available()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd)\n");
        return 77;
    }
    test_kernel_bins();
    test_against_reference(0, 20000);
    test_against_reference(0.6, 3000);
    test_near_floor();
    return check_finish("test_opencl_tail");
}
