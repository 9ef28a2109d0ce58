/* The kernel's Philox4x32-10 (include/polmc/rng_layout.h) on Random123's
 * known answers (examples/kat_vectors, philox4x32 with 10 rounds), for both
 * of its instances: the scalar walk's (polmc_philox4x32_10, uint) and the
 * history lanes' (polmc_philox4x32_h, HW lanes, kernels/lanes.cl).
 *
 * The kernel is the one the engine builds (polmc_cl_generate_source, a
 * Lambertian room shaped for a CPU device, so that the lanes are compiled
 * in) with three test kernels appended:
 *   - every known answer in every lane position, the other lanes on made-up
 *     counters with the same key, each lane against Random123's philox4x32
 *     on the host and the known-answer lane against the published words;
 *     the scalar instance on the same counters, lane by lane;
 *   - the layout: the lanes' philox_h (with the counter formed as
 *     lanes_walk forms it) and the scalar polmc_rng_block against
 *     philox4x32((h_lo, h_hi, block, 0), (seed_lo, seed_hi)) on the host;
 *   - u01 (lanes and scalar) of words at the edges of its range (0, 2^31,
 *     the largest, where float clamps) and of Philox words, bitwise against
 *     the mapping of rng_layout.h evaluated on the host.
 * In float (HW 16) and, where the device has cl_khr_fp64, in double (HW 8).
 * First, on the host: the published answers through Random123 itself and
 * through POLMC_PHILOX4X32_10 instantiated with Random123's mulhilo32.
 * Exit 77 (skip) without an OpenCL device, unless the host checks failed. */
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "engines/opencl/engine_opencl.h"
#include "fixture.h"
#include "polmc/rng_layout.h"
#include "splitmix.h"

/* counter (4 words), key (2), answer (4) */
static const uint32_t KAT[][10] = {
    { 0, 0, 0, 0, 0, 0, 0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8 },
    { 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0x408f276d, 0x41c83b0e,
      0xa20bc7c6, 0x6d5451fd },
    { 0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344, 0xa4093822, 0x299f31d0, 0xd16cfe09, 0x94fdcceb,
      0x5001e420, 0x24126ea1 },
};
#define NKAT ((int)(sizeof KAT / sizeof KAT[0]))
#define NRANDOM 8   /* lane vectors on made-up counters and keys only */
#define NLAYOUT 6   /* lane vectors of (history, block) for the layout */

/* the kernel's rounds compiled by the host compiler */
POLMC_PHILOX4X32_10(host_macro_philox, uint32_t, mulhilo32)

static void r123(const uint32_t c[4], uint32_t k0, uint32_t k1, uint32_t out[4])
{
    philox4x32_ctr_t cc = { { c[0], c[1], c[2], c[3] } };
    philox4x32_key_t kk = { { k0, k1 } };
    philox4x32_ctr_t r = philox4x32(cc, kk);
    memcpy(out, r.v, sizeof r.v);
}

static void host_checks(void)
{
    uint64_t st = 0x5eed0001;
    for (int j = 0; j < NKAT; j++) {
        uint32_t a[4], b[4];
        r123(KAT[j], KAT[j][4], KAT[j][5], a);
        host_macro_philox(KAT[j][0], KAT[j][1], KAT[j][2], KAT[j][3], KAT[j][4], KAT[j][5], b);
        CHECK(!memcmp(a, KAT[j] + 6, sizeof a), "host Random123, known answer %d: %08x %08x %08x %08x", j,
              a[0], a[1], a[2], a[3]);
        CHECK(!memcmp(b, KAT[j] + 6, sizeof b), "host POLMC_PHILOX4X32_10, known answer %d: %08x %08x %08x %08x",
              j, b[0], b[1], b[2], b[3]);
    }
    int bad = 0;
    for (int i = 0; i < 4096; i++) {
        uint32_t c[4], a[4], b[4];
        for (int q = 0; q < 4; q++) c[q] = (uint32_t)splitmix_next(&st);
        uint64_t k = splitmix_next(&st);
        r123(c, (uint32_t)k, (uint32_t)(k >> 32), a);
        host_macro_philox(c[0], c[1], c[2], c[3], (uint32_t)k, (uint32_t)(k >> 32), b);
        bad += memcmp(a, b, sizeof a) != 0;
    }
    CHECK(bad == 0, "host POLMC_PHILOX4X32_10 differs from Random123 on %d of 4096 inputs", bad);
}

static const char TEST_KERNELS[] =
    "\n/* ---- tests/engine/test_opencl_philox.c ---- */\n"
    "/* lane vector g: word q of lane i of its counter at ctr[(g * 4 + q) * HW + i], its key at\n"
    " * key[2 * g], key[2 * g + 1]; the answers in the same layout */\n"
    "__kernel void polmc_test_philox(__global const uint *ctr, __global const uint *key,\n"
    "                                __global uint *lanes_out, __global uint *scalar_out)\n"
    "{\n"
    "    const size_t g = get_global_id(0);\n"
    "    __global const uint *c = ctr + g * 4 * HW;\n"
    "    uinth r[4];\n"
    "    polmc_philox4x32_h(CAT(vload, HW)(0, c), CAT(vload, HW)(0, c + HW), CAT(vload, HW)(0, c + 2 * HW),\n"
    "                       CAT(vload, HW)(0, c + 3 * HW), key[2 * g], key[2 * g + 1], r);\n"
    "    for (int q = 0; q < 4; q++) CAT(vstore, HW)(r[q], 0, lanes_out + (g * 4 + q) * HW);\n"
    "    for (int i = 0; i < HW; i++) {\n"
    "        uint s[4];\n"
    "        polmc_philox4x32_10(c[i], c[HW + i], c[2 * HW + i], c[3 * HW + i], key[2 * g], key[2 * g + 1], s);\n"
    "        for (int q = 0; q < 4; q++) scalar_out[(g * 4 + q) * HW + i] = s[q];\n"
    "    }\n"
    "}\n"
    "/* lane vector g: histories hist[g * HW + i] and blocks block[g * HW + i] of stream seed;\n"
    " * the words in polmc_test_philox's layout */\n"
    "__kernel void polmc_test_rng_block(__global const ulong *hist, __global const uint *block, ulong seed,\n"
    "                                   __global uint *lanes_out, __global uint *scalar_out)\n"
    "{\n"
    "    const size_t g = get_global_id(0);\n"
    "    const ulongh h = CAT(vload, HW)(0, hist + g * HW);\n"
    "    uinth r[4];\n"
    "    philox_h(CONVERT_UINTH(h & 0xffffffffu), CONVERT_UINTH(h >> 32), CAT(vload, HW)(0, block + g * HW),\n"
    "             seed, r);\n"
    "    for (int q = 0; q < 4; q++) CAT(vstore, HW)(r[q], 0, lanes_out + (g * 4 + q) * HW);\n"
    "    for (int i = 0; i < HW; i++) {\n"
    "        philox4x32_ctr_t s = polmc_rng_block(seed, hist[g * HW + i], block[g * HW + i]);\n"
    "        for (int q = 0; q < 4; q++) scalar_out[(g * 4 + q) * HW + i] = s.v[q];\n"
    "    }\n"
    "}\n"
    "/* u01 of the words x[g * HW + i], lanes and scalar */\n"
    "__kernel void polmc_test_u01(__global const uint *x, __global real *u_lanes, __global real *u_scalar)\n"
    "{\n"
    "    const size_t g = get_global_id(0);\n"
    "    CAT(vstore, HW)(u01_h(CAT(vload, HW)(0, x + g * HW)), 0, u_lanes + g * HW);\n"
    "    for (int i = 0; i < HW; i++) u_scalar[g * HW + i] = u01(x[g * HW + i]);\n"
    "}\n";

/* rng_layout.h's mapping on the host, as the kernel's precision has it */
static float u01_float(uint32_t x)
{
    float u = (float)(x >> 8) * (1.0f / 16777216.0f) + (0.5f / 16777216.0f);
    return fminf(u, 0x1.fffffep-1f);
}

typedef struct {
    cl_context ctx;
    cl_command_queue q;
    cl_device_id dev;
} clenv;

static cl_mem buf(clenv *e, size_t bytes, const void *src)
{
    cl_int rc;
    cl_mem m = clCreateBuffer(e->ctx, src ? CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR : CL_MEM_WRITE_ONLY,
                              bytes, (void *)src, &rc);
    CHECK(rc == CL_SUCCESS, "clCreateBuffer: %d", rc);
    return m;
}

static void get(clenv *e, cl_mem m, size_t bytes, void *dst)
{
    cl_int rc = clEnqueueReadBuffer(e->q, m, CL_TRUE, 0, bytes, dst, 0, NULL, NULL);
    CHECK(rc == CL_SUCCESS, "clEnqueueReadBuffer: %d", rc);
}

static void run(clenv *e, cl_kernel k, size_t n)
{
    cl_int rc = clEnqueueNDRangeKernel(e->q, k, 1, NULL, &n, NULL, 0, NULL, NULL);
    CHECK(rc == CL_SUCCESS, "clEnqueueNDRangeKernel: %d", rc);
    if (rc == CL_SUCCESS) clFinish(e->q);
}

/* the known answers and made-up counters through both instances */
static void check_rounds(clenv *e, cl_program prog, int hw, const char *label)
{
    cl_int rc;
    cl_kernel k = clCreateKernel(prog, "polmc_test_philox", &rc);
    CHECK(rc == CL_SUCCESS, "%s: polmc_test_philox: %d", label, rc);
    if (rc != CL_SUCCESS) return;
    /* vectors 0 .. NKAT·hw − 1: known answer j in lane i0 (vector j·hw + i0); then NRANDOM */
    const int nv = NKAT * hw + NRANDOM;
    const size_t nw = (size_t)nv * 4 * (size_t)hw;
    uint32_t *ctr = calloc(nw, 4), *key = calloc((size_t)nv * 2, 4), *lo = calloc(nw, 4),
             *so = calloc(nw, 4);
    uint64_t st = 0x5eed0002;
    for (int g = 0; g < nv; g++) {
        int j = g < NKAT * hw ? g / hw : -1, i0 = g < NKAT * hw ? g % hw : -1;
        uint64_t made = splitmix_next(&st);
        key[2 * g] = j >= 0 ? KAT[j][4] : (uint32_t)made;
        key[2 * g + 1] = j >= 0 ? KAT[j][5] : (uint32_t)(made >> 32);
        for (int i = 0; i < hw; i++)
            for (int q = 0; q < 4; q++)
                ctr[((size_t)g * 4 + (size_t)q) * (size_t)hw + (size_t)i] =
                    i == i0 ? KAT[j][q] : (uint32_t)splitmix_next(&st);
    }
    cl_mem bc = buf(e, nw * 4, ctr), bk = buf(e, (size_t)nv * 8, key), bl = buf(e, nw * 4, NULL),
           bs = buf(e, nw * 4, NULL);
    clSetKernelArg(k, 0, sizeof bc, &bc);
    clSetKernelArg(k, 1, sizeof bk, &bk);
    clSetKernelArg(k, 2, sizeof bl, &bl);
    clSetKernelArg(k, 3, sizeof bs, &bs);
    run(e, k, (size_t)nv);
    get(e, bl, nw * 4, lo);
    get(e, bs, nw * 4, so);
    int bad_lanes = 0, bad_scalar = 0, bad_kat_lanes = 0, bad_kat_scalar = 0;
    for (int g = 0; g < nv; g++) {
        int j = g < NKAT * hw ? g / hw : -1, i0 = g < NKAT * hw ? g % hw : -1;
        for (int i = 0; i < hw; i++) {
            uint32_t c[4], want[4], gl[4], gs[4];
            for (int q = 0; q < 4; q++) {
                size_t at = ((size_t)g * 4 + (size_t)q) * (size_t)hw + (size_t)i;
                c[q] = ctr[at], gl[q] = lo[at], gs[q] = so[at];
            }
            r123(c, key[2 * g], key[2 * g + 1], want);
            int dl = memcmp(gl, want, sizeof want) != 0, ds = memcmp(gs, want, sizeof want) != 0;
            if (dl && bad_lanes < 3)
                printf("  %s: lane %d of vector %d: %08x %08x %08x %08x, Random123 %08x %08x %08x %08x\n",
                       label, i, g, gl[0], gl[1], gl[2], gl[3], want[0], want[1], want[2], want[3]);
            bad_lanes += dl, bad_scalar += ds;
            if (i == i0) {
                bad_kat_lanes += memcmp(gl, KAT[j] + 6, 16) != 0;
                bad_kat_scalar += memcmp(gs, KAT[j] + 6, 16) != 0;
            }
        }
    }
    CHECK(bad_kat_lanes == 0, "%s: the lanes' Philox misses %d of %d known answers (each answer in each lane)",
          label, bad_kat_lanes, NKAT * hw);
    CHECK(bad_kat_scalar == 0, "%s: the scalar Philox misses %d of %d known answers", label, bad_kat_scalar,
          NKAT * hw);
    CHECK(bad_lanes == 0, "%s: the lanes' Philox differs from Random123 in %d of %d lanes", label, bad_lanes,
          nv * hw);
    CHECK(bad_scalar == 0, "%s: the scalar Philox differs from Random123 in %d of %d counters", label,
          bad_scalar, nv * hw);
    printf("%s: %d known answers in each of %d lanes and %d lane vectors of made-up counters: lanes %s, "
           "scalar %s\n",
           label, NKAT, hw, NRANDOM, bad_lanes || bad_kat_lanes ? "DIFFER" : "ok",
           bad_scalar || bad_kat_scalar ? "DIFFER" : "ok");
    clReleaseMemObject(bc), clReleaseMemObject(bk), clReleaseMemObject(bl), clReleaseMemObject(bs);
    clReleaseKernel(k);
    free(ctr), free(key), free(lo), free(so);
}

/* the layout, lanes and scalar */
static void check_layout(clenv *e, cl_program prog, int hw, const char *label)
{
    cl_int rc;
    cl_kernel k = clCreateKernel(prog, "polmc_test_rng_block", &rc);
    CHECK(rc == CL_SUCCESS, "%s: polmc_test_rng_block: %d", label, rc);
    if (rc != CL_SUCCESS) return;
    const size_t nh = (size_t)NLAYOUT * (size_t)hw, nw = nh * 4;
    uint64_t *hist = calloc(nh, 8);
    uint32_t *block = calloc(nh, 4), *lo = calloc(nw, 4), *so = calloc(nw, 4);
    const uint64_t seed = 0x0123456789abcdefull;
    const uint64_t edge[] = { 0, 1, 0xffffffffull, 0x100000000ull, ~0ull };
    const uint32_t eblock[] = { 0, 1, 7, POLMC_TAIL_BLOCK, POLMC_TAIL_BLOCK + 3, 0xC0000000u };
    uint64_t st = 0x5eed0003;
    for (size_t i = 0; i < nh; i++) {
        hist[i] = i < sizeof edge / sizeof edge[0] ? edge[i] : splitmix_next(&st);
        block[i] = i < sizeof eblock / sizeof eblock[0] ? eblock[i] : (uint32_t)splitmix_next(&st) >> 2;
    }
    cl_mem bh = buf(e, nh * 8, hist), bb = buf(e, nh * 4, block), bl = buf(e, nw * 4, NULL),
           bs = buf(e, nw * 4, NULL);
    cl_ulong sd = seed;
    clSetKernelArg(k, 0, sizeof bh, &bh);
    clSetKernelArg(k, 1, sizeof bb, &bb);
    clSetKernelArg(k, 2, sizeof sd, &sd);
    clSetKernelArg(k, 3, sizeof bl, &bl);
    clSetKernelArg(k, 4, sizeof bs, &bs);
    run(e, k, NLAYOUT);
    get(e, bl, nw * 4, lo);
    get(e, bs, nw * 4, so);
    int bad_lanes = 0, bad_scalar = 0;
    for (size_t g = 0; g < NLAYOUT; g++)
        for (size_t i = 0; i < (size_t)hw; i++) {
            const size_t h = g * (size_t)hw + i;
            const uint32_t c[4] = { (uint32_t)hist[h], (uint32_t)(hist[h] >> 32), block[h], 0 };
            uint32_t want[4];
            r123(c, (uint32_t)seed, (uint32_t)(seed >> 32), want);
            for (int q = 0; q < 4; q++) {
                const size_t at = (g * 4 + (size_t)q) * (size_t)hw + i;
                bad_lanes += lo[at] != want[q];
                bad_scalar += so[at] != want[q];
            }
        }
    CHECK(bad_lanes == 0, "%s: the lanes' layout (philox_h) differs from Random123 in %d of %zu words", label,
          bad_lanes, nw);
    CHECK(bad_scalar == 0, "%s: polmc_rng_block differs from Random123 in %d of %zu words", label, bad_scalar,
          nw);
    printf("%s: the layout on %zu (history, block) pairs, lanes and scalar: %s\n", label, nh,
           bad_lanes || bad_scalar ? "DIFFER" : "ok");
    clReleaseMemObject(bh), clReleaseMemObject(bb), clReleaseMemObject(bl), clReleaseMemObject(bs);
    clReleaseKernel(k);
    free(hist), free(block), free(lo), free(so);
}

/* u01, lanes and scalar, against rng_layout.h's mapping on the host */
static void check_u01(clenv *e, cl_program prog, int hw, int dbl, const char *label)
{
    cl_int rc;
    cl_kernel k = clCreateKernel(prog, "polmc_test_u01", &rc);
    CHECK(rc == CL_SUCCESS, "%s: polmc_test_u01: %d", label, rc);
    if (rc != CL_SUCCESS) return;
    const size_t nv = 4, n = nv * (size_t)hw, rs = dbl ? 8 : 4;
    const uint32_t edge[] = { 0,          0xff,       0x100,      0x7fffffff, 0x80000000, 0x800000ff,
                              0xfffffdff, 0xfffffe00, 0xfffffeff, 0xffffff00, 0xffffffff };
    uint32_t *x = calloc(n, 4);
    unsigned char *ul = calloc(n, rs), *us = calloc(n, rs);
    uint64_t st = 0x5eed0004;
    for (size_t i = 0; i < n; i++) {
        uint32_t c[4] = { (uint32_t)i, 0, 0, 0 }, w[4];
        r123(c, (uint32_t)st, 0, w);
        x[i] = i < sizeof edge / sizeof edge[0] ? edge[i] : w[i % 4];
    }
    cl_mem bx = buf(e, n * 4, x), bl = buf(e, n * rs, NULL), bs = buf(e, n * rs, NULL);
    clSetKernelArg(k, 0, sizeof bx, &bx);
    clSetKernelArg(k, 1, sizeof bl, &bl);
    clSetKernelArg(k, 2, sizeof bs, &bs);
    run(e, k, nv);
    get(e, bl, n * rs, ul);
    get(e, bs, n * rs, us);
    int bad_lanes = 0, bad_scalar = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char u[8];
        if (dbl) {
            double v = polmc_u01(x[i]);
            memcpy(u, &v, 8);
        } else {
            float v = u01_float(x[i]);
            memcpy(u, &v, 4);
        }
        int dl = memcmp(ul + i * rs, u, rs) != 0, ds = memcmp(us + i * rs, u, rs) != 0;
        if ((dl || ds) && bad_lanes + bad_scalar < 3)
            printf("  %s: u01(%08x) differs from rng_layout.h's mapping:%s%s\n", label, x[i], dl ? " lanes" : "",
                   ds ? " scalar" : "");
        bad_lanes += dl, bad_scalar += ds;
    }
    CHECK(bad_lanes == 0, "%s: the lanes' u01 differs from rng_layout.h's mapping in %d of %zu words", label,
          bad_lanes, n);
    CHECK(bad_scalar == 0, "%s: the scalar u01 differs from rng_layout.h's mapping in %d of %zu words", label,
          bad_scalar, n);
    printf("%s: u01 of %zu words (%zu at the edges), lanes and scalar: %s\n", label, n,
           sizeof edge / sizeof edge[0], bad_lanes || bad_scalar ? "DIFFER" : "ok");
    clReleaseMemObject(bx), clReleaseMemObject(bl), clReleaseMemObject(bs);
    clReleaseKernel(k);
    free(x), free(ul), free(us);
}

static void check_precision(clenv *e, int dbl)
{
    const char *label = dbl ? "double" : "float";
    char err[1024];
    polmc_scene s = fixture_paper_room(0.5, 0.0, 1.5, POLMC_FRESNEL, 0);   /* a = 0: the lanes' scene */
    polmc_cl_options o;
    memset(&o, 0, sizeof o);
    o.double_precision = dbl;
    char *src = polmc_cl_generate_source(&s, &o, 65536, 0, err, sizeof err);
    polmc_scene_free(&s);
    CHECK(src != NULL, "%s: polmc_cl_generate_source: %s", label, err);
    if (!src) return;
    int hw = 0;
    const char *d = strstr(src, "\n#define HW ");
    if (d) hw = atoi(d + strlen("\n#define HW "));
    CHECK(hw > 1, "%s: the source has no history lanes (#define HW)", label);
    size_t n = strlen(src);
    char *full = malloc(n + sizeof TEST_KERNELS);
    if (hw <= 1 || !full) {
        free(src), free(full);
        return;
    }
    memcpy(full, src, n);
    memcpy(full + n, TEST_KERNELS, sizeof TEST_KERNELS);
    free(src);
    cl_int rc;
    const char *p = full;
    cl_program prog = clCreateProgramWithSource(e->ctx, 1, &p, NULL, &rc);
    CHECK(rc == CL_SUCCESS, "%s: clCreateProgramWithSource: %d", label, rc);
    if (rc == CL_SUCCESS) {
        rc = clBuildProgram(prog, 1, &e->dev, "", NULL, NULL);
        if (rc != CL_SUCCESS) {
            size_t ln = 0;
            clGetProgramBuildInfo(prog, e->dev, CL_PROGRAM_BUILD_LOG, 0, NULL, &ln);
            char *log = malloc(ln + 1);
            if (log && clGetProgramBuildInfo(prog, e->dev, CL_PROGRAM_BUILD_LOG, ln, log, NULL) == CL_SUCCESS) {
                log[ln] = '\0';
                printf("%.4000s\n", log);
            }
            free(log);
        }
        CHECK(rc == CL_SUCCESS, "%s: clBuildProgram: %d", label, rc);
        if (rc == CL_SUCCESS) {
            char l[64];
            snprintf(l, sizeof l, "%s, HW %d", label, hw);
            check_rounds(e, prog, hw, l);
            check_layout(e, prog, hw, l);
            check_u01(e, prog, hw, dbl, l);
        }
        clReleaseProgram(prog);
    }
    free(full);
}

int main(void)
{
    host_checks();
    if (!polmc_cl_available()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd)\n");
        return check_failed ? check_finish("test_opencl_philox") : 77;
    }
    /* the first device, as the engine's default */
    clenv e;
    memset(&e, 0, sizeof e);
    cl_uint np = 0;
    cl_platform_id pl[16];
    if (clGetPlatformIDs(16, pl, &np) == CL_SUCCESS)
        for (cl_uint i = 0; i < np && i < 16 && !e.dev; i++) {
            cl_uint nd = 0;
            if (clGetDeviceIDs(pl[i], CL_DEVICE_TYPE_ALL, 1, &e.dev, &nd) != CL_SUCCESS || nd == 0) e.dev = NULL;
        }
    CHECK(e.dev != NULL, "no OpenCL device, though polmc_cl_available() found one");
    if (!e.dev) return check_finish("test_opencl_philox");
    char name[256] = "";
    clGetDeviceInfo(e.dev, CL_DEVICE_NAME, sizeof name, name, NULL);
    printf("device: %s\n", name);
    cl_int rc;
    e.ctx = clCreateContext(NULL, 1, &e.dev, NULL, NULL, &rc);
    CHECK(rc == CL_SUCCESS, "clCreateContext: %d", rc);
    if (rc != CL_SUCCESS) return check_finish("test_opencl_philox");
    e.q = clCreateCommandQueue(e.ctx, e.dev, 0, &rc);
    CHECK(rc == CL_SUCCESS, "clCreateCommandQueue: %d", rc);
    if (rc == CL_SUCCESS) {
        check_precision(&e, 0);
        cl_device_fp_config fp64 = 0;
        clGetDeviceInfo(e.dev, CL_DEVICE_DOUBLE_FP_CONFIG, sizeof fp64, &fp64, NULL);
        if (fp64)
            check_precision(&e, 1);
        else
            printf("double: the device has no cl_khr_fp64, not checked\n");
        clReleaseCommandQueue(e.q);
    }
    clReleaseContext(e.ctx);
    return check_finish("test_opencl_philox");
}
