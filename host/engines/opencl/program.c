/* The program the engine builds: its configuration from the scene, the
 * options and the device, the generated prelude, the build, and the source
 * without a device (`polmc kernel-source`).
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
 * give bitwise identical tallies on the same device (tested). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "engines/opencl/cl_internal.h"
#include "physics/tail.h"
#include "physics/draw_threshold.h"
#include "photometry/photometry.h"
#include "util/clock.h"

extern const char polmc_kernel_source[];
extern const size_t polmc_kernel_source_len;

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

static void sb_reals(strbuf *b, int dbl, const char *rt, const char *name, const double *v, size_t n)
{
    sb_printf(b, "__constant %s %s[%zu] = {", rt, name, n ? n : 1);
    if (n == 0) sb_real(b, dbl, 0);
    for (size_t i = 0; i < n; i++) sb_real(b, dbl, v[i]), sb_printf(b, i + 1 < n ? ", " : "");
    sb_printf(b, "};\n");
}

static void sb_uints(strbuf *b, const char *name, const uint32_t *v, size_t n)
{
    sb_printf(b, "__constant uint %s[%zu] = {", name, n ? n : 1);
    if (n == 0) sb_printf(b, "0u");
    for (size_t i = 0; i < n; i++) sb_printf(b, "%uu%s", (unsigned)v[i], i + 1 < n ? ", " : "");
    sb_printf(b, "};\n");
}

/* The tables of a room of sources[] and obstacles[] (kernels/rooms.cl says
 * what each holds).  The source thresholds come from the cumulative
 * fractions Φ_s/Φ summed as the reference's choose_source() sums them, the
 * cells' from the tables' cdf: both engines then choose on the same
 * integer. */
#define SI_N 9
#define SR_N 21

/* Two photometric tables alike to the bit (the same file, read twice). */
static int same_table(const polmc_photometry *a, const polmc_photometry *b)
{
    size_t nc = (size_t)a->nc, ng = (size_t)a->ng;
    return a->nc == b->nc && a->ng == b->ng && !memcmp(a->c, b->c, nc * sizeof *a->c) &&
           !memcmp(a->g, b->g, ng * sizeof *a->g) && !memcmp(a->I, b->I, nc * ng * sizeof *a->I) &&
           !memcmp(a->cell_cdf, b->cell_cdf, ((nc - 1) * (ng - 1) + 1) * sizeof *a->cell_cdf);
}
static void room_tables(strbuf *b, int dbl, const char *rt, const polmc_scene *s)
{
    int no = s->nobstacles, ns = s->nsources, nabs = 0, phot = 0;
    size_t nC = 0, nG = 0, nI = 0, nT = 0;
    for (int i = 0; i < ns; i++) {
        const polmc_source *src = &s->sources[i];
        if (src->type == POLMC_SOURCE_DISK && src->absorbing) nabs++;
        if (src->type == POLMC_SOURCE_PHOTOMETRIC) {
            const polmc_photometry *p = src->phot;
            phot = 1;
            nC += (size_t)p->nc, nG += (size_t)p->ng, nI += (size_t)p->nc * (size_t)p->ng;
            nT += (size_t)(p->nc - 1) * (size_t)(p->ng - 1) + 1;
        }
    }
    if (ns == 0) {   /* obstacles in a room of the one-source form */
        nabs = s->source.absorbing ? 1 : 0;
    }
    sb_printf(b, "#define S_SOURCES %d\n#define S_PER_SOURCE %d\n", ns > 0, s->per_source);
    sb_printf(b, "#define S_NOBST %d\n#define S_NSRC %d\n#define S_NABS %d\n#define S_PHOT %d\n"
                 "#define S_PHOT_NEWTON_MAX %d\n#define S_VIS_EPS ",
              no, ns > 0 ? ns : 1, nabs, phot, POLMC_PHOT_NEWTON_MAX);
    sb_real(b, dbl, POLMC_VIS_EPS);
    sb_printf(b, "\n");
    double *r = calloc(6 * (size_t)(no ? no : 1) + SR_N * (size_t)(ns ? ns : 1) + 3 * (size_t)(nabs ? nabs : 1) + nC + nG + nI, sizeof *r);
    int *ii = calloc(SI_N * (size_t)(ns ? ns : 1), sizeof *ii);
    uint32_t *T = calloc(nT + (size_t)(ns ? ns : 1), sizeof *T);
    if (!r || !ii || !T) {
        b->oom = 1;
        free(r), free(ii), free(T);
        return;
    }
    for (int o = 0; o < no; o++)
        for (int kk = 0; kk < 3; kk++) r[3 * o + kk] = s->obstacles[o].lo[kk];
    sb_reals(b, dbl, rt, "S_OLO", r, 3 * (size_t)no);
    for (int o = 0; o < no; o++)
        for (int kk = 0; kk < 3; kk++) r[3 * o + kk] = s->obstacles[o].hi[kk];
    sb_reals(b, dbl, rt, "S_OHI", r, 3 * (size_t)no);
    for (int o = 0; o < no; o++)
        for (int f = 0; f < 6; f++) r[6 * o + f] = s->obstacles[o].face[f].rho_d;
    sb_reals(b, dbl, rt, "S_ORHO", r, 6 * (size_t)no);
    for (int o = 0; o < no; o++)
        for (int f = 0; f < 6; f++) {
            const polmc_material *m = &s->obstacles[o].face[f];
            r[6 * o + f] = (1 - m->a) * m->rho_d / PI;
        }
    sb_reals(b, dbl, rt, "S_OKD", r, 6 * (size_t)no);
    /* the sources; the one-source form (obstacles only) as source 0, a disk */
    polmc_source one;
    memset(&one, 0, sizeof one);
    const polmc_source *list = ns ? s->sources : &one;
    int nl = ns ? ns : 1;
    if (!ns) {
        one.type = POLMC_SOURCE_DISK;
        one.center[0] = s->source.center[0], one.center[1] = s->source.center[1];
        one.radius = s->source.radius, one.absorbing = s->source.absorbing, one.flux = s->source.flux;
    }
    double F = 0;
    size_t oc = 0, og = 0, oi = 0, ot = 0;
    double *pc = r + 6 * (size_t)(no ? no : 1) + SR_N * (size_t)nl + 3 * (size_t)(nabs ? nabs : 1);
    double *pg = pc + nC, *pi = pg + nG;
    double *sr = r + 6 * (size_t)(no ? no : 1), *ab = sr + SR_N * (size_t)nl;
    int ia = 0;
    for (int i = 0; i < nl; i++) {
        const polmc_source *src = &list[i];
        if (i + 1 < nl) {
            F += src->flux / s->source.flux;
            T[i] = polmc_draw_threshold(F);
        }
        double *q = sr + SR_N * (size_t)i;
        int *qi = ii + SI_N * (size_t)i;
        q[0] = src->center[0], q[1] = src->center[1], q[2] = src->radius;
        /* the polarization frame (a disk's too: aim −z) and its stokes */
        for (int kk = 0; kk < 3; kk++) {
            q[6 + kk] = src->c0[kk], q[9 + kk] = src->c90[kk], q[12 + kk] = src->aim[kk];
            q[18 + kk] = src->stokes[1 + kk];
        }
        if (src->type == POLMC_SOURCE_DISK) {
            qi[0] = 0;
            qi[8] = POLMC_CEILING;
            if (src->absorbing) ab[3 * ia] = src->center[0], ab[3 * ia + 1] = src->center[1], ab[3 * ia + 2] = src->radius, ia++;
            continue;
        }
        const polmc_photometry *p = src->phot;
        for (int kk = 0; kk < 3; kk++) {
            q[3 + kk] = src->pos[kk], q[6 + kk] = src->c0[kk], q[9 + kk] = src->c90[kk];
            q[12 + kk] = src->aim[kk];
        }
        q[15] = p->length, q[16] = p->width, q[17] = p->flux;
        qi[0] = 1;
        qi[1] = p->opening == POLMC_OPENING_RECT ? 1 : p->opening == POLMC_OPENING_DISK ? 2 : 0;
        qi[2] = p->nc, qi[3] = p->ng;
        qi[8] = polmc_source_face(s, src);
        /* luminaires of one photometric file share its table (constant
         * memory is 64 KiB on many GPUs) */
        int same = -1;
        for (int j = 0; j < i && same < 0; j++)
            if (list[j].type == POLMC_SOURCE_PHOTOMETRIC && same_table(list[j].phot, p)) same = j;
        if (same >= 0) {
            for (int q4 = 4; q4 < 8; q4++) qi[q4] = ii[SI_N * (size_t)same + (size_t)q4];
            continue;
        }
        qi[4] = (int)oc, qi[5] = (int)og, qi[6] = (int)oi, qi[7] = (int)ot;
        for (int c = 0; c < p->nc; c++) pc[oc++] = p->c[c];
        for (int g = 0; g < p->ng; g++) pg[og++] = p->g[g];
        for (size_t c = 0; c < (size_t)p->nc * (size_t)p->ng; c++) pi[oi++] = p->I[c];
        size_t ncell = (size_t)(p->nc - 1) * (size_t)(p->ng - 1);
        for (size_t c = 0; c <= ncell; c++) T[(size_t)nl + ot++] = polmc_draw_threshold(p->cell_cdf[c]);
    }
    sb_uints(b, "S_LUM_T", T, (size_t)nl);
    {   /* Φ_j/Φ: every source's direct term in every history */
        double fr[POLMC_MAX_SOURCES];
        for (int i = 0; i < nl; i++) fr[i] = list[i].flux / s->source.flux;
        sb_reals(b, dbl, rt, "S_LUM_FRAC", fr, (size_t)nl);
    }
    sb_printf(b, "__constant int S_LUM_I[%d] = {", SI_N * nl);
    for (int i = 0; i < SI_N * nl; i++) sb_printf(b, "%d%s", ii[i], i + 1 < SI_N * nl ? ", " : "};\n");
    sb_reals(b, dbl, rt, "S_LUM_R", sr, SR_N * (size_t)nl);
    sb_reals(b, dbl, rt, "S_ABSD", ab, 3 * (size_t)nabs);
    sb_reals(b, dbl, rt, "S_PC", pc, oc);
    sb_reals(b, dbl, rt, "S_PG", pg, og);
    sb_reals(b, dbl, rt, "S_PI", pi, oi);
    sb_uints(b, "S_PT", T + nl, ot);
    free(r), free(ii), free(T);
}

size_t polmc_ocl_room_table_bytes(const polmc_scene *s, size_t real_size)
{
    if (!polmc_scene_is_room(s)) return 0;
    size_t n = 12 * (size_t)s->nobstacles + (SR_N + 3) * (size_t)(s->nsources + 1), u = (size_t)s->nsources + 1;
    for (int i = 0; i < s->nsources; i++)
        if (s->sources[i].type == POLMC_SOURCE_PHOTOMETRIC) {
            const polmc_photometry *p = s->sources[i].phot;
            n += (size_t)p->nc + (size_t)p->ng + (size_t)p->nc * (size_t)p->ng;
            u += (size_t)(p->nc - 1) * (size_t)(p->ng - 1) + 1;
        }
    return n * real_size + (u + SI_N * (size_t)(s->nsources + 1)) * 4;
}

char *polmc_ocl_build_prelude(const polmc_cl *e, const polmc_scene *s, const kscene *k)
{
    strbuf b = { NULL, 0, 0, 0 };
    int d = e->dbl;
    /* options.test_xlim lowers the kernel's range check, not the scales */
    int xlim = e->xlim;
    sb_printf(&b, "/* generated by host/engines/opencl/program.c */\n#define POLMC_DOUBLE %d\n"
                  "#define POLMC_GENERIC %d\n#define VW %d\n#define POLMC_XLIM_VALUE 0x1p%d\n"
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
            k->model[f] != k->model[0] || k->rho_s[f] != k->rho_s[0] || k->k[f] != k->k[0] ||
            k->alpha[f] != k->alpha[0] || k->pdiff[f] != k->pdiff[0])
            const_mat = 0;
    /* the complex Fresnel code only where a metal face reflects specularly */
    int metal = 0;
    for (int f = 0; f < 6; f++)
        if (k->metal[f] && k->a[f] > 0) metal = 1;
    sb_printf(&b, "#define S_NDET %d\n#define S_NCHUNK %d\n#define S_HAS_SPEC %d\n#define S_IMAGES %d\n"
                  "#define S_K %d\n#define S_CONST_MAT %d\n#define S_ABSORBING %d\n"
                  "#define S_MAX_EVENTS %ldL\n#define S_TAIL %d\n#define S_METAL %d\n",
              s->ndet, e->nchunk, e->act_sca, e->act_img, s->image_order, const_mat,
              polmc_scene_has_absorbing(s), s->max_events, e->tail->on, metal);
    /* rough and polarizing diffuse faces: their tables, only where there are any */
    sb_printf(&b, "#define S_EXT %d\n", e->ext);
    if (e->ext) {
        sb_printf(&b, "__constant %s S_MALPHA[6] = {", rt);
        for (int f = 0; f < 6; f++) sb_real(&b, d, k->alpha[f]), sb_printf(&b, f < 5 ? ", " : "};\n");
        sb_printf(&b, "__constant %s S_MAM[6] = {", rt);
        for (int f = 0; f < 6; f++) sb_real(&b, d, k->am[f]), sb_printf(&b, f < 5 ? ", " : "};\n");
        sb_printf(&b, "__constant int S_MPDIFF[6] = {%d, %d, %d, %d, %d, %d};\n", k->pdiff[0], k->pdiff[1],
                  k->pdiff[2], k->pdiff[3], k->pdiff[4], k->pdiff[5]);
        sb_printf(&b, "__constant int S_MEXT[6] = {%d, %d, %d, %d, %d, %d};\n", k->ext[0], k->ext[1],
                  k->ext[2], k->ext[3], k->ext[4], k->ext[5]);
    }
    int room = polmc_scene_is_room(s);
    sb_printf(&b, "#define S_ROOM %d\n#define S_POLSRC %d\n#define S_POLSRC_V %d\n", room,
              polmc_scene_polarized_sources(s) > 0, polmc_scene_polarized_sources(s) == 2);
    if (room) room_tables(&b, d, rt, s);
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
    polmc_ocl_chain_index_bounds(s, e->no_chain_skip, lo, hi);
    sb_printf(&b, "#define S_ILO0 %d\n#define S_ILO1 %d\n#define S_ILO2 %d\n"
                  "#define S_IHI0 %d\n#define S_IHI1 %d\n#define S_IHI2 %d\n",
              lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    /* the near-wall remedy only where some region is not empty (S_NEAR 0
     * removes the code: ε = 0 compiles the kernel of before); the regions'
     * mean kernels are rows 6..11 of the detector buffer */
    size_t lanes = (size_t)e->nchunk * (size_t)e->vw;
    double *near = malloc(6 * lanes * sizeof *near);
    if (!near) b.oom = 1;
    int has_near = near && polmc_ocl_near_rows(s, lanes, near);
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

int polmc_ocl_build_kernel(polmc_cl *e, const char *prelude, char *err, size_t errlen)
{
    cl_int rc;
    const char *parts[2] = { prelude, polmc_kernel_source };
    size_t lens[2] = { strlen(prelude), polmc_kernel_source_len };
    e->prog = clCreateProgramWithSource(e->ctx, 2, parts, lens, &rc);
    if (!e->prog) return polmc_ocl_fail(err, errlen, "clCreateProgramWithSource", rc);
    double t0 = polmc_now();
    rc = clBuildProgram(e->prog, 1, &e->dev, e->build_options, NULL, NULL);
    e->compile_seconds = polmc_now() - t0;
    if (rc == CL_SUCCESS && polmc_ocl_verbose()) {
        size_t n = 0;
        clGetProgramBuildInfo(e->prog, e->dev, CL_PROGRAM_BUILD_LOG, 0, NULL, &n);
        char *log = n > 1 ? malloc(n + 1) : NULL;
        if (log && clGetProgramBuildInfo(e->prog, e->dev, CL_PROGRAM_BUILD_LOG, n, log, NULL) == CL_SUCCESS) {
            log[n] = '\0';
            fprintf(stderr, "polmc: OpenCL kernel build log (%s, options \"%s\"):\n%s\n", e->name,
                    e->build_options, log);
        }
        free(log);
    }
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
        polmc_ocl_set_err(err, errlen, "OpenCL: the kernel did not build on %s: %s (%d); build log above",
                          e->name, polmc_ocl_error_name(rc), (int)rc);
        return -1;
    }
    const char *names[5] = { "polmc_trace", "polmc_score", "polmc_histories", "polmc_lanes",
                             "polmc_lanes_trace" };
    cl_kernel *ks[5] = { &e->ktrace, &e->kscore, &e->khist, &e->klanes, &e->klanes_trace };
    for (int i = 0; i < 5; i++) {
        if ((i == 3 && !e->lanes) || (i == 4 && !e->lanes_trace)) continue;
        *ks[i] = clCreateKernel(e->prog, names[i], &rc);
        if (!*ks[i]) return polmc_ocl_fail(err, errlen, "clCreateKernel", rc);
        /* a kernel's own limit (registers) can be below the device's */
        size_t kmax = 0;
        CL_CHECK(clGetKernelWorkGroupInfo(*ks[i], e->dev, CL_KERNEL_WORK_GROUP_SIZE, sizeof kmax,
                                          &kmax, NULL), "clGetKernelWorkGroupInfo");
        if (kmax > 0 && e->local > kmax) {
            if (e->local_from_user) {
                polmc_ocl_set_err(err, errlen, "local size %zu exceeds the maximum work-group size %zu of "
                                               "kernel %s on %s", e->local, kmax, names[i], e->name);
                return -1;
            }
            e->local = kmax;
        }
    }
    return 0;
}

/* What the kernel is built for, from the scene, the options and two device
 * facts (a GPU or not; its constant buffer size): the fields
 * polmc_ocl_build_prelude() reads and the path and lane choices.  Shared by
 * polmc_cl_create and polmc_cl_generate_source, so that
 * `polmc kernel-source` prints exactly the source a device of that kind
 * builds.  Returns 0, or −1 with err set. */
int polmc_ocl_configure(polmc_cl *e, const polmc_scene *s, const polmc_cl_options *o, int gpu,
                        uint64_t constant_bytes, char *err, size_t errlen)
{
    if (polmc_ocl_check_options(o, err, errlen) != 0) return -1;
    e->dbl = o->double_precision ? 1 : 0;
    e->generic = o->generic ? 1 : 0;
    if (e->generic && polmc_scene_is_room(s)) {
        polmc_ocl_set_err(err, errlen, "--generic: the generic kernel does not take sources[] or obstacles[]; "
                                       "leave it out (the specialised kernel does)");
        return -1;
    }
    if (e->generic && polmc_scene_has_extended(s)) {
        polmc_ocl_set_err(err, errlen, "--generic: the generic kernel does not take rough (roughness > 0) or "
                                       "polarizing diffuse (diffuse_model \"fresnel\") faces; leave it out "
                                       "(the specialised kernel does)");
        return -1;
    }
    e->gpu = gpu;
    e->ndet = s->ndet;
    e->nchan = polmc_nchan(s->ndet);
    e->flux = s->source.flux;
    e->max_events = s->max_events;
    e->ht_exp = malloc((size_t)s->ndet * sizeof *e->ht_exp);
    if (!e->ht_exp) {
        polmc_ocl_set_err(err, errlen, "out of memory");
        return -1;
    }
    polmc_tail_thresholds(s, e->ht_exp);
    e->tail = malloc(sizeof *e->tail);
    if (!e->tail || polmc_tail_init(e->tail, s) != 0) {
        polmc_ocl_set_err(err, errlen, "estimator.image_tail_ratio: no threshold table for this ratio");
        return -1;
    }
    /* a polarizing diffuse face makes the scalar twin differ from I too */
    e->ext = polmc_scene_has_extended(s);
    e->act_sca = e->generic || polmc_scene_has_specular(s) || e->ext;
    e->act_img = e->generic || (polmc_scene_has_mirror(s) && (s->image_order > 0 || e->tail->on));
    /* Q, U, V: from the image chains, a polarized source's direct light and
     * the local estimates of rough and polarizing diffuse faces */
    e->act_pol = e->act_img || polmc_scene_polarized_sources(s) > 0 || e->ext;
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
    size_t other = P_COUNT * es + IP_COUNT * sizeof(cl_int) + POLMC_TAIL_TABLE_MAX * sizeof(cl_uint) +
                   polmc_ocl_room_table_bytes(s, es);
    if (polmc_scene_is_room(s) && other > constant_bytes) {
        polmc_ocl_set_err(err, errlen,
                          "sources: the luminaires' and obstacles' tables need %zu bytes of constant "
                          "memory with the kernel's other constants, more than this device's %llu "
                          "(CL_DEVICE_MAX_CONSTANT_BUFFER_SIZE): use fewer distinct photometric files "
                          "or coarser tables%s",
                          other, (unsigned long long)constant_bytes, e->dbl ? ", or --precision float" : "");
        return -1;
    }
    e->det_constant = det_bytes + other <= constant_bytes && !o->det_global;
    e->no_chain_skip = o->no_chain_skip != 0;
    /* One chunk of detectors: trace and score in one pass (records would
     * only add memory traffic); more: trace once, score the records per
     * chunk. */
    e->fused = o->path == POLMC_CL_PATH_FUSED     ? 1
               : o->path == POLMC_CL_PATH_RECORDS ? 0
                                                  : e->nchunk == 1;
    /* a collision on a rough or polarizing-diffuse face scores with the
     * incoming photon's whole state, which the records do not hold: the
     * fused path, which scores on the way */
    if (e->ext) e->fused = 1;
    /* The fused walk with histories as vector lanes (polmc_lanes), for the
     * specialised kernel of a scene without specular faces, black disk or
     * near-wall remedy, on a CPU device. */
    int lanes_ok = !e->generic && !gpu && !polmc_scene_has_specular(s) && !e->ext && !s->source.absorbing &&
                   s->near_wall_radius == 0 && !o->no_lanes && !polmc_scene_is_room(s);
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

/* The complete OpenCL C source polmc_cl_create would build for this scene
 * and these options on a device of the kind gpu with a constant buffer of
 * constant_limit bytes (CL_DEVICE_MAX_CONSTANT_BUFFER_SIZE, which decides
 * where the detector table goes): the generated prelude followed by the
 * embedded kernel, from the same polmc_ocl_configure() as polmc_cl_create;
 * no device is touched.  Returns a malloc'd string, or NULL with err set. */
char *polmc_cl_generate_source(const polmc_scene *s, const polmc_cl_options *o, size_t constant_limit,
                               int gpu, char *err, size_t errlen)
{
    polmc_cl_options def;
    memset(&def, 0, sizeof def);
    if (!o) o = &def;
    if (s->ndet < 1) {
        polmc_ocl_set_err(err, errlen, "the scene has no detectors");
        return NULL;
    }
    polmc_cl e;
    memset(&e, 0, sizeof e);
    if (polmc_ocl_configure(&e, s, o, gpu, constant_limit, err, errlen) != 0) {
        free(e.tail), free(e.ht_exp);
        return NULL;
    }
    kscene k;
    polmc_ocl_kernel_scene(s, &k);
    char *prelude = polmc_ocl_build_prelude(&e, s, &k);
    free(e.tail), free(e.ht_exp);
    size_t n = prelude ? strlen(prelude) : 0;
    char *src = prelude ? malloc(n + polmc_kernel_source_len + 1) : NULL;
    if (!src) {
        free(prelude);
        polmc_ocl_set_err(err, errlen, "out of memory");
        return NULL;
    }
    memcpy(src, prelude, n);
    memcpy(src + n, polmc_kernel_source, polmc_kernel_source_len);
    src[n + polmc_kernel_source_len] = '\0';
    free(prelude);
    return src;
}
