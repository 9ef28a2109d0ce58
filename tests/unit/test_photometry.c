/* Photometric files (host/photometry/): the IES LM-63 and EULUMDAT readers,
 * the full-circle table, its exact flux and its sampling (photometry.h).
 *
 *   - files written here as strings, values split across lines at random
 *     places, blanks and commas, LF and CRLF: every IES symmetry (one plane,
 *     0..90, 0..180, 90..270, 0..360; γ 0..90, 90..180, 0..180) and every
 *     EULUMDAT Isym 0..4 give the same I(C,γ) as the equivalent full-circle
 *     IES file at 2000 random (C,γ) each (1e-12 relative), and the same flux;
 *   - the 1986 (no header), 1991, 1995, 2002 and 2019 forms: format string,
 *     the ballast-lamp factor counted only before 2002; lumens −1
 *     (absolute), feet vs metres, negative width = disk, point, rectangle;
 *     EULUMDAT lamp sets summed, negative number of lamps (absolute);
 *   - interpolation: exact at table angles, bilinear by hand between them,
 *     0 beyond the last γ and before the first, C taken mod 2π;
 *   - flux: the exact cell integrals against Gauss–Legendre quadrature of
 *     polmc_photometry_intensity (1e-9 relative), 4π I0 for an isotropic
 *     table, π I0 (from below, within the interpolation error 1e-4) for a
 *     Lambertian 0..90 table of 1° steps;
 *   - polmc_photometry_gamma_integral against quadrature (tiny cells, cells
 *     at 0 and π); polmc_photometry_sample_gamma inverts the partial
 *     integral to 1e-12 and stays in the cell;
 *   - sampling: a histogram of 400 000 directions (fixed-seed splitmix64)
 *     against the cell probabilities by χ² (threshold at a false-failure
 *     chance of 1e-6), zero cells never hit; inside one cell the γ and C
 *     marginals by Kolmogorov–Smirnov against quadrature (each at 1e-6);
 *   - polmc_photometry_angles inverts the direction (1e-12) and keeps γ
 *     exact near the poles (atan2, not acos: acos(cos 1e-9) = 0);
 *   - bad files each refused with one line naming the file and the problem;
 *     a missing file;
 *   - copy then free the original; free and copy of an empty struct;
 *   - the shipped docs/examples/downlight.ies and batwing.ldt: their flux
 *     within 2 % of their stated lumens.
 * The Monte Carlo checks use fixed seeds: all of them together fail by
 * chance with probability below 5e-6.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "splitmix.h"
#include "photometry/photometry.h"

#ifndef POLMC_SOURCE_DIR
#define POLMC_SOURCE_DIR "."
#endif

static const double PI = 3.14159265358979323846;
static double rad(double d) { return d * PI / 180.0; }

/* ---- text building ------------------------------------------------------- */

typedef struct {
    char *s;
    size_t n, cap;
} sbuf;

static void sb_add(sbuf *b, const char *fmt, ...)
{
    va_list ap;
    for (;;) {
        va_start(ap, fmt);
        int k = vsnprintf(b->s ? b->s + b->n : NULL, b->s ? b->cap - b->n : 0, fmt, ap);
        va_end(ap);
        if (b->s && (size_t)k < b->cap - b->n) {
            b->n += (size_t)k;
            return;
        }
        b->cap = (b->cap + (size_t)k + 1) * 2;
        b->s = realloc(b->s, b->cap);
        if (!b->s) abort();
        if (b->n == 0) b->s[0] = '\0';
    }
}

/* numbers separated by a blank or a comma, a line break (eol) after a
 * random number of them (rng) or after each `per` when rng is NULL */
static void sb_numbers(sbuf *b, const double *v, int n, uint64_t *rng, const char *eol)
{
    for (int i = 0; i < n; i++) {
        sb_add(b, "%.17g", v[i]);
        if (i == n - 1) {
            sb_add(b, "%s", eol);
        } else if (rng) {
            uint64_t r = splitmix_next(rng) % 8;
            sb_add(b, "%s", r == 0 ? eol : r == 1 ? "," : r == 2 ? " , " : r == 3 ? "\t" : " ");
        } else {
            sb_add(b, "%s", (i + 1) % 10 == 0 ? eol : " ");
        }
    }
}

/* ---- the distributions --------------------------------------------------- */

enum dist { D_ROT, D_QUAD, D_MIRROR0, D_MIRROR90, D_FULL };

/* intensities with exactly the symmetry of d (C, γ in degrees) */
static double dist_value(enum dist d, double c, double g)
{
    double cr = rad(c), gr = rad(g);
    double base = 100.0 + 80.0 * cos(gr) + 30.0 * sin(2.0 * gr) + 5.0 * g / 180.0;
    double az = 0.0;
    switch (d) {
    case D_ROT: az = 0; break;
    case D_QUAD: az = 0.4 * cos(2 * cr) + 0.1 * cos(4 * cr); break;
    case D_MIRROR0: az = 0.3 * cos(cr) + 0.2 * cos(2 * cr); break;
    case D_MIRROR90: az = 0.3 * sin(cr) + 0.2 * cos(2 * cr); break;
    case D_FULL: az = 0.3 * cos(cr) + 0.2 * sin(cr) + 0.15 * sin(2 * cr); break;
    }
    /* the same at γ = 0 and 180 in every plane, as a real luminaire */
    return base * (1.0 + az * sin(gr) * sin(gr));
}

typedef struct {
    const char *header;   /* NULL: LM-63-1986, no header line */
    int keywords;
    double lamps, lumens, mult, units, width, length, height, ballast, bfactor;
    int crlf;
    uint64_t seed;        /* 0: 10 numbers a line */
} ies_opts;

static ies_opts ies_default(void)
{
    ies_opts o = {"IESNA:LM-63-2002", 1, 1, -1, 1, 2, 0, 0, 0, 1, 1, 0, 0};
    return o;
}

/* An IES file of nh horizontal angles hang, nv vertical vang, the values
 * from val(d, C, γ)/scale_div; caller frees */
static char *ies_text(const ies_opts *o, int nv, const double *vang, int nh, const double *hang,
                      enum dist d, double div)
{
    sbuf b = {0};
    const char *eol = o->crlf ? "\r\n" : "\n";
    uint64_t rng = o->seed, *r = o->seed ? &rng : NULL;
    if (o->header) sb_add(&b, "%s%s", o->header, eol);
    else sb_add(&b, "a 1986 file has free text here%s", eol);
    if (o->keywords) sb_add(&b, "[TEST] test_photometry%s[MANUFAC] nobody%s[LUMINAIRE] made up%s", eol, eol, eol);
    sb_add(&b, "TILT=NONE%s", eol);
    double head[13] = {o->lamps, o->lumens, o->mult, nv, nh, 1, o->units, o->width, o->length, o->height,
                       o->ballast, o->bfactor, 42};
    sb_numbers(&b, head, 13, r, eol);
    sb_numbers(&b, vang, nv, r, eol);
    sb_numbers(&b, hang, nh, r, eol);
    double *v = malloc((size_t)nv * sizeof *v);
    for (int h = 0; h < nh; h++) {
        for (int k = 0; k < nv; k++) v[k] = dist_value(d, hang[h], vang[k]) / div;
        sb_numbers(&b, v, nv, r, eol);
    }
    free(v);
    return b.s;
}

/* An EULUMDAT file: Isym, Mc planes of step 360/Mc, Ng γ angles gang, the
 * stored planes' values dist_value/div in cd/klm, lamp sets (lamps[],
 * flux[]); caller frees */
static char *ldt_text(int isym, int mc, int ng, const double *gang, enum dist d, double div, int nsets,
                      const double *lamps, const double *flux, int crlf, double dc)
{
    sbuf b = {0};
    const char *e = crlf ? "\r\n" : "\n";
    sb_add(&b, "test_photometry%s1%s%d%s%d%s%g%s%d%s0%s", e, e, isym, e, mc, e, dc, e, ng, e, e);
    sb_add(&b, "report%sluminaire%sno 1%sfile.ldt%sdate%s", e, e, e, e, e);
    sb_add(&b, "600%s600%s50%s580%s0%s0%s0%s0%s0%s100%s100%s1%s0%s%d%s", e, e, e, e, e, e, e, e, e, e, e, e,
           e, nsets, e);
    for (int k = 0; k < nsets; k++) sb_add(&b, "%g%s", lamps[k], e);
    for (int k = 0; k < nsets; k++) sb_add(&b, "LED%s", e);
    for (int k = 0; k < nsets; k++) sb_add(&b, "%g%s", flux[k], e);
    for (int k = 0; k < nsets; k++) sb_add(&b, "3000%s", e);
    for (int k = 0; k < nsets; k++) sb_add(&b, "80%s", e);
    for (int k = 0; k < nsets; k++) sb_add(&b, "10%s", e);
    for (int k = 0; k < 10; k++) sb_add(&b, "0.5%s", e);
    for (int k = 0; k < mc; k++) sb_add(&b, "%.17g%s", 360.0 * k / mc, e);
    for (int k = 0; k < ng; k++) sb_add(&b, "%.17g%s", gang[k], e);
    int n1, start;
    switch (isym) {
    case 1: n1 = 1, start = 0; break;
    case 2: n1 = mc / 2 + 1, start = 0; break;
    case 3: n1 = mc / 2 + 1, start = 3 * mc / 4; break;
    case 4: n1 = mc / 4 + 1, start = 0; break;
    default: n1 = mc, start = 0; break;
    }
    for (int k = 0; k < n1; k++) {
        double c = 360.0 * ((start + k) % mc) / mc;
        for (int j = 0; j < ng; j++) sb_add(&b, "%.17g%s", dist_value(d, c, gang[j]) / div, e);
    }
    return b.s;
}

static int parse(const char *text, const char *name, polmc_photometry *p)
{
    char err[POLMC_PHOT_ERR];
    int rc = polmc_photometry_parse(text, strlen(text), name, p, err);
    if (rc != 0) printf("  parse %s: %s\n", name, err);
    return rc;
}

static int range_angles(double *a, double lo, double hi, double step)
{
    int n = 0;
    for (double x = lo; x <= hi + 1e-9; x += step) a[n++] = x;
    return n;
}

/* I(C,γ) of a and b at n random (C, γ), γ over [0, π]; the largest
 * relative difference */
static double compare_tables(const polmc_photometry *a, const polmc_photometry *b, int n, uint64_t seed)
{
    double worst = 0;
    for (int i = 0; i < n; i++) {
        double C = -7.0 + 21.0 * splitmix_uniform(&seed), g = PI * splitmix_uniform(&seed);
        if (i % 50 == 0) g = a->g[(i / 50) % a->ng]; /* at the table's own angles too */
        double x = polmc_photometry_intensity(a, C, g), y = polmc_photometry_intensity(b, C, g);
        double r = fabs(x - y) / fmax(fmax(fabs(x), fabs(y)), 1e-300);
        if (x == 0 && y == 0) r = 0;
        if (r > worst) worst = r;
    }
    return worst;
}

/* ---- symmetries ---------------------------------------------------------- */

static void test_symmetries(void)
{
    double vfull[19], vlow[10], vhigh[10], hfull[25], hq[7], h0[13], h90[13], hrot[1] = {0};
    range_angles(vfull, 0, 180, 10);
    range_angles(vlow, 0, 90, 10);
    range_angles(vhigh, 90, 180, 10);
    range_angles(hfull, 0, 360, 15);
    range_angles(hq, 0, 90, 15);
    range_angles(h0, 0, 180, 15);
    range_angles(h90, 90, 270, 15);
    struct {
        const char *what;
        enum dist d;
        int nh;
        const double *h;
    } sets[] = {{"rotational", D_ROT, 1, hrot},
                {"quadrant 0..90", D_QUAD, 7, hq},
                {"mirror 0..180", D_MIRROR0, 13, h0},
                {"mirror 90..270", D_MIRROR90, 13, h90},
                {"full 0..360", D_FULL, 25, hfull}};
    struct {
        const char *what;
        int nv;
        const double *v;
    } verts[] = {{"0..180", 19, vfull}, {"0..90", 10, vlow}, {"90..180", 10, vhigh}};
    uint64_t seed = 11;
    for (int s = 0; s < 5; s++)
        for (int v = 0; v < 3; v++) {
            ies_opts o = ies_default();
            o.seed = splitmix_next(&seed) | 1;
            o.crlf = (s + v) % 2;
            char *sym = ies_text(&o, verts[v].nv, verts[v].v, sets[s].nh, sets[s].h, sets[s].d, 1);
            ies_opts of = ies_default();
            char *full = ies_text(&of, verts[v].nv, verts[v].v, 25, hfull, sets[s].d, 1);
            polmc_photometry a, b;
            int ra = parse(sym, sets[s].what, &a), rb = parse(full, "full", &b);
            CHECK(ra == 0 && rb == 0, "IES %s, γ %s parses", sets[s].what, verts[v].what);
            if (ra == 0 && rb == 0) {
                double w = compare_tables(&a, &b, 2000, 100 + s * 3 + v);
                CHECK(w <= 1e-12, "IES %s, γ %s: I(C,γ) as the full-circle file (worst rel. %g)",
                      sets[s].what, verts[v].what, w);
                CHECK(check_rel(a.flux, b.flux, 1e-12, 0), "IES %s, γ %s: flux %.15g vs %.15g",
                      sets[s].what, verts[v].what, a.flux, b.flux);
                CHECK(a.nc == (sets[s].nh == 1 ? 2 : 25), "IES %s: %d C planes", sets[s].what, a.nc);
                CHECK(a.c[0] == 0 && a.c[a.nc - 1] == 2 * PI, "IES %s: C from 0 to 2π", sets[s].what);
                CHECK(!strcmp(a.format, "IES LM-63-2002"), "format %s", a.format);
                /* below/above the table's γ: nothing */
                if (v == 1) CHECK(polmc_photometry_intensity(&a, 1.0, rad(90.001)) == 0, "0 beyond 90");
                if (v == 2) CHECK(polmc_photometry_intensity(&a, 1.0, rad(89.999)) == 0, "0 before 90");
            }
            polmc_photometry_free(&a);
            polmc_photometry_free(&b);
            free(sym);
            free(full);
        }

    /* EULUMDAT Isym 0..4 (Mc 24) against the full IES file of the same
     * distribution: cd/klm × 2000 lm / 1000 over two lamp sets */
    enum dist ld[5] = {D_FULL, D_ROT, D_MIRROR0, D_MIRROR90, D_QUAD};
    for (int isym = 0; isym <= 4; isym++) {
        double lamps[2] = {2, 1}, flux[2] = {1500, 500};
        char *l = ldt_text(isym, 24, 19, vfull, ld[isym], 2.0, 2, lamps, flux, isym % 2, 15);
        ies_opts of = ies_default();
        char *full = ies_text(&of, 19, vfull, 25, hfull, ld[isym], 1);
        polmc_photometry a, b;
        int ra = parse(l, "sym.ldt", &a), rb = parse(full, "full", &b);
        CHECK(ra == 0 && rb == 0, "EULUMDAT Isym %d parses", isym);
        if (ra == 0 && rb == 0) {
            double w = compare_tables(&a, &b, 2000, 200 + isym);
            CHECK(w <= 1e-12, "EULUMDAT Isym %d: I(C,γ) as the full-circle file (worst rel. %g)", isym, w);
            CHECK(check_rel(a.flux, b.flux, 1e-12, 0), "EULUMDAT Isym %d: flux", isym);
            CHECK(a.file_lumens == 2000, "EULUMDAT lamp sets summed: %g", a.file_lumens);
            CHECK(!strcmp(a.format, "EULUMDAT"), "format %s", a.format);
            CHECK(a.opening == POLMC_OPENING_DISK && a.length == 0.58 && a.width == 0.58,
                  "EULUMDAT circular area (width 0): %d %g %g", a.opening, a.length, a.width);
        }
        polmc_photometry_free(&a);
        polmc_photometry_free(&b);
        free(l);
        free(full);
    }
    /* negative number of lamps: absolute photometry, the same formula; and
     * Isym 1 with Mc 1, Dc 0 */
    {
        double lamps[1] = {-1}, flux[1] = {1000};
        char *l = ldt_text(1, 1, 19, vfull, D_ROT, 1.0, 1, lamps, flux, 0, 0);
        ies_opts of = ies_default();
        char *full = ies_text(&of, 19, vfull, 1, hrot, D_ROT, 1);
        polmc_photometry a, b;
        int ra = parse(l, "abs.ldt", &a), rb = parse(full, "full", &b);
        CHECK(ra == 0 && rb == 0, "absolute EULUMDAT parses");
        if (ra == 0 && rb == 0)
            CHECK(compare_tables(&a, &b, 500, 9) <= 1e-12, "absolute EULUMDAT: cd/klm × 1000 lm/1000");
        polmc_photometry_free(&a);
        polmc_photometry_free(&b);
        free(l);
        free(full);
    }
}

/* ---- versions, factors, units, openings -------------------------------- */

static void test_versions(void)
{
    double v[19], h[1] = {0};
    range_angles(v, 0, 180, 10);
    struct {
        const char *header, *format;
        int bf_counts;
    } ver[] = {{NULL, "IES LM-63-1986", 1},
               {"IESNA91", "IES LM-63-1991", 1},
               {"IESNA:LM-63-1995", "IES LM-63-1995", 1},
               {"IESNA:LM-63-2002", "IES LM-63-2002", 0},
               {"IES:LM-63-2019", "IES LM-63-2019", 0}};
    ies_opts o0 = ies_default();
    char *ref = ies_text(&o0, 19, v, 1, h, D_ROT, 1);
    polmc_photometry r;
    CHECK(parse(ref, "ref", &r) == 0, "reference parses");
    for (int k = 0; k < 5; k++) {
        ies_opts o = ies_default();
        o.header = ver[k].header;
        o.keywords = k != 0;
        o.mult = 2.5;
        o.ballast = 0.9;
        o.bfactor = 0.8;
        o.lamps = 2;
        o.lumens = 1500;
        o.crlf = k % 2;
        o.seed = 77 + k;
        char *t = ies_text(&o, 19, v, 1, h, D_ROT, 1);
        polmc_photometry p;
        if (parse(t, ver[k].format, &p) == 0) {
            CHECK(!strcmp(p.format, ver[k].format), "format %s, want %s", p.format, ver[k].format);
            double want = 2.5 * 0.9 * (ver[k].bf_counts ? 0.8 : 1.0);
            CHECK(check_rel(p.flux, want * r.flux, 1e-12, 0), "%s: flux %g, want %g × %g", ver[k].format, p.flux,
                  want, r.flux);
            CHECK(p.file_lumens == 3000, "%s: file lumens %g", ver[k].format, p.file_lumens);
        } else {
            CHECK(0, "%s parses", ver[k].format);
        }
        polmc_photometry_free(&p);
        free(t);
    }
    CHECK(r.file_lumens == -1, "lumens -1: absolute, file_lumens %g", r.file_lumens);
    polmc_photometry_free(&r);
    free(ref);

    /* openings and units */
    struct {
        double units, width, length, height;
        int opening;
        double w, l, hh;
    } op[] = {{2, -0.2, -0.2, 0, POLMC_OPENING_DISK, 0.2, 0.2, 0},
              {1, -1, -1, 0.5, POLMC_OPENING_DISK, 0.3048, 0.3048, 0.1524},
              {1, -1, 0, 0, POLMC_OPENING_DISK, 0.3048, 0.3048, 0},
              {2, 0.3, 1.2, 0.05, POLMC_OPENING_RECT, 0.3, 1.2, 0.05},
              {1, 1, 4, 0, POLMC_OPENING_RECT, 0.3048, 1.2192, 0},
              {2, 0, 0, 0, POLMC_OPENING_POINT, 0, 0, 0},
              {2, -0.5, -0.5, -0.5, POLMC_OPENING_DISK, 0.5, 0.5, 0.5}};
    for (size_t k = 0; k < sizeof op / sizeof op[0]; k++) {
        ies_opts o = ies_default();
        o.units = op[k].units;
        o.width = op[k].width;
        o.length = op[k].length;
        o.height = op[k].height;
        char *t = ies_text(&o, 19, v, 1, h, D_ROT, 1);
        polmc_photometry p;
        if (parse(t, "opening.ies", &p) == 0)
            CHECK(p.opening == op[k].opening && check_rel(p.width, op[k].w, 1e-15, 1e-300) &&
                      check_rel(p.length, op[k].l, 1e-15, 1e-300) && check_rel(p.height, op[k].hh, 1e-15, 1e-300),
                  "opening %zu: %d %g %g %g", k, p.opening, p.width, p.length, p.height);
        else
            CHECK(0, "opening %zu parses", k);
        polmc_photometry_free(&p);
        free(t);
    }
}

/* ---- interpolation ------------------------------------------------------- */

static void test_interpolation(void)
{
    /* γ 0, 30, 90; C 0, 90, 180, 270, 360 */
    const char *t = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 5 1 2 0 0 0\n1 1 10\n0 30 90\n0 90 180 270 360\n"
                    "100 80 20\n100 60 0\n100 40 10\n100 70 30\n100 80 20\n";
    polmc_photometry p;
    if (parse(t, "interp.ies", &p) != 0) {
        CHECK(0, "interp.ies parses");
        return;
    }
    double C[5] = {0, 90, 180, 270, 360}, G[3] = {0, 30, 90};
    double I[5][3] = {{100, 80, 20}, {100, 60, 0}, {100, 40, 10}, {100, 70, 30}, {100, 80, 20}};
    for (int i = 0; i < 5; i++)
        for (int j = 0; j < 3; j++)
            CHECK(polmc_photometry_intensity(&p, rad(C[i]), rad(G[j])) == I[i][j] ||
                      check_rel(polmc_photometry_intensity(&p, rad(C[i]), rad(G[j])), I[i][j], 1e-14, 1e-14),
                  "table value at C %g γ %g: %.17g", C[i], G[j], polmc_photometry_intensity(&p, rad(C[i]), rad(G[j])));
    /* between: C = 30 (t = 1/3 of 0..90), γ = 45 (s = 1/4 of 30..90):
     * (2/3)(3/4)80 + (1/3)(3/4)60 + (2/3)(1/4)20 + (1/3)(1/4)0 */
    double want = (2.0 / 3) * 0.75 * 80 + (1.0 / 3) * 0.75 * 60 + (2.0 / 3) * 0.25 * 20;
    CHECK(check_rel(polmc_photometry_intensity(&p, rad(30), rad(45)), want, 1e-13, 0), "bilinear at (30, 45): %.15g, want %.15g",
          polmc_photometry_intensity(&p, rad(30), rad(45)), want);
    /* C = 225 (midway 180..270), γ = 15 (midway 0..30): (100+100+40+70)/4 */
    CHECK(check_rel(polmc_photometry_intensity(&p, rad(225), rad(15)), 77.5, 1e-13, 0), "bilinear at (225, 15)");
    /* the same C mod 2π */
    CHECK(check_rel(polmc_photometry_intensity(&p, rad(225) - 4 * PI, rad(15)), 77.5, 1e-12, 0), "C − 4π");
    CHECK(check_rel(polmc_photometry_intensity(&p, rad(225) + 2 * PI, rad(15)), 77.5, 1e-12, 0), "C + 2π");
    /* C = 315 between 270 and 360, γ 60: ((70+80)/2 + (30+20)/2)/2 */
    CHECK(check_rel(polmc_photometry_intensity(&p, rad(315), rad(60)), 50, 1e-13, 0), "bilinear at (315, 60)");
    CHECK(polmc_photometry_intensity(&p, 0.3, rad(90) + 1e-9) == 0, "0 just beyond the last γ");
    CHECK(polmc_photometry_intensity(&p, 0.3, PI) == 0, "0 at π");
    CHECK(polmc_photometry_intensity(&p, 0.3, -1e-12) == 0, "0 below γ = 0");
    CHECK(polmc_photometry_intensity(&p, 0.3, NAN) == 0, "0 at NaN γ");
    CHECK(polmc_photometry_intensity(&p, NAN, 0.3) == 0, "0 at NaN C");
    polmc_photometry_free(&p);
}

/* ---- flux and the γ integrals ------------------------------------------- */

static const double GL_X[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
                               0.1834346424956498,  0.5255324099163290,  0.7966664774136267,  0.9602898564975363};
static const double GL_W[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
                               0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

/* ∫∫ I sinγ dC dγ over [C0,C1]×[g0,g1] inside one cell: 2-point Gauss in C
 * (exact: linear), 8-point Gauss on `sub` pieces in γ, of the public
 * intensity */
static double quad_rect(const polmc_photometry *p, double C0, double C1, double g0, double g1, int sub)
{
    double s = 0, hc = 0.5 * (C1 - C0), mc = 0.5 * (C1 + C0), q = 1 / sqrt(3.0);
    for (int k = 0; k < sub; k++) {
        double a = g0 + (g1 - g0) * k / sub, b = g0 + (g1 - g0) * (k + 1) / sub;
        double hg = 0.5 * (b - a), mg = 0.5 * (a + b);
        for (int j = 0; j < 8; j++) {
            double g = mg + hg * GL_X[j];
            double v = polmc_photometry_intensity(p, mc - hc * q, g) + polmc_photometry_intensity(p, mc + hc * q, g);
            s += GL_W[j] * hg * hc * v * sin(g);
        }
    }
    return s;
}

static double quad_flux(const polmc_photometry *p)
{
    double s = 0;
    for (int i = 0; i + 1 < p->nc; i++)
        for (int j = 0; j + 1 < p->ng; j++) s += quad_rect(p, p->c[i], p->c[i + 1], p->g[j], p->g[j + 1], 4);
    return s;
}

static double quad_gamma(double g0, double g1, double m0, double m1)
{
    double s = 0;
    int sub = 8;
    for (int k_sub = 0; k_sub < sub; k_sub++) {
        double hg = 0.5 * (g1 - g0) / sub;
        for (int j = 0; j < 8; j++) {
            /* sin(g0 + k) from the offset k: nodes rounded near π would
             * lose the digits of a tiny cell */
            double k = hg * (2 * k_sub + 1 + GL_X[j]);
            s += GL_W[j] * hg * (m0 + (m1 - m0) * k / (g1 - g0)) * (sin(g0) * cos(k) + cos(g0) * sin(k));
        }
    }
    return s;
}

static void test_flux(void)
{
    /* a rough table: random values, zeros among them, unequal steps */
    uint64_t seed = 5;
    sbuf b = {0};
    sb_add(&b, "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 9 7 1 2 0 0 0\n1 1 10\n0 0.5 5 20 45 90 120 179.5 180\n"
               "0 10 45 90 200 300 360\n");
    double first[9];
    for (int h = 0; h < 7; h++) {
        for (int v = 0; v < 9; v++) {
            double x = splitmix_uniform(&seed) < 0.2 ? 0 : 1000 * splitmix_uniform(&seed);
            if (h == 0) first[v] = x;
            if (h == 6) x = first[v];
            sb_add(&b, "%.17g ", x);
        }
        sb_add(&b, "\n");
    }
    polmc_photometry p;
    if (parse(b.s, "rough.ies", &p) == 0) {
        double q = quad_flux(&p);
        CHECK(check_rel(p.flux, q, 1e-9, 0), "exact flux %.15g vs quadrature %.15g", p.flux, q);
        /* the cdf: each cell's share */
        int ng = p.ng, bad = 0;
        for (int i = 0; i + 1 < p.nc; i++)
            for (int j = 0; j + 1 < ng; j++) {
                double share = p.cell_cdf[i * (ng - 1) + j + 1] - p.cell_cdf[i * (ng - 1) + j];
                double qc = quad_rect(&p, p.c[i], p.c[i + 1], p.g[j], p.g[j + 1], 4) / q;
                bad += fabs(share - qc) > 1e-9 * fmax(qc, 1e-3);
            }
        CHECK(bad == 0, "%d cells' shares differ from quadrature", bad);
    } else {
        CHECK(0, "rough.ies parses");
    }
    polmc_photometry_free(&p);
    free(b.s);

    /* isotropic I0 = 250 over 0..180: 4π I0 */
    const char *iso = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 180\n0\n250 250 250\n";
    if (parse(iso, "iso.ies", &p) == 0) CHECK(check_rel(p.flux, 4 * PI * 250, 1e-13, 0), "isotropic: %.15g", p.flux);
    polmc_photometry_free(&p);

    /* Lambertian 1000 cosγ over 0..90 by 1°: π·1000 minus the interpolation
     * error (the chords of a concave cos lie below it: h²/12 ≈ 2.5e-5) */
    sbuf l = {0};
    sb_add(&l, "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 91 1 1 2 0 0 0\n1 1 10\n");
    for (int k = 0; k <= 90; k++) sb_add(&l, "%d ", k);
    sb_add(&l, "\n0\n");
    for (int k = 0; k <= 90; k++) sb_add(&l, "%.17g ", 1000 * cos(rad(k)));
    if (parse(l.s, "lambert.ies", &p) == 0) {
        double rel = p.flux / (PI * 1000) - 1;
        CHECK(rel < 0 && rel > -1e-4, "Lambertian: flux %.15g, π I0 %.15g (rel %g)", p.flux, PI * 1000, rel);
        CHECK(check_rel(p.flux, quad_flux(&p), 1e-9, 0), "Lambertian: exact vs quadrature");
    }
    polmc_photometry_free(&p);
    free(l.s);

    /* polmc_photometry_gamma_integral */
    CHECK(check_rel(polmc_photometry_gamma_integral(0, PI, 1, 1), 2, 1e-15, 0), "∫ sin over 0..π = 2");
    CHECK(check_rel(polmc_photometry_gamma_integral(0, PI / 2, 0, 0), 0, 1e-15, 1e-300), "zero");
    int bad = 0;
    double worst = 0;
    for (int k = 0; k < 3000; k++) {
        double H, g0;
        int kind = k % 6;
        double lh = -12 + 12.5 * splitmix_uniform(&seed); /* log10 of H */
        H = fmin(pow(10, lh), PI);
        if (kind == 0) g0 = 0;                      /* at the pole */
        else if (kind == 1) g0 = PI - H;            /* at the other */
        else g0 = (PI - H) * splitmix_uniform(&seed);
        double g1 = fmin(g0 + H, PI);
        if (!(g1 > g0)) continue;
        double m0 = splitmix_uniform(&seed) < 0.2 ? 0 : 100 * splitmix_uniform(&seed);
        double m1 = splitmix_uniform(&seed) < 0.2 ? 0 : 100 * splitmix_uniform(&seed);
        double e = polmc_photometry_gamma_integral(g0, g1, m0, m1), q = quad_gamma(g0, g1, m0, m1);
        double r = fabs(e - q) / fmax(fabs(q), 1e-300);
        if (q == 0 && e == 0) r = 0;
        if (r > worst) worst = r;
        bad += r > 1e-12;
        /* the γ sampling: in the cell, P(γ) = u·P(H) */
        double u = splitmix_uniform_open(&seed);
        double g = polmc_photometry_sample_gamma(g0, g1, m0, m1, u);
        if (e > 0) {
            double mg = m0 + (m1 - m0) * (g - g0) / (g1 - g0);
            double part = polmc_photometry_gamma_integral(g0, g, m0, mg);
            if (g == g0) part = 0;
            bad += !(g >= g0 && g <= g1);
            /* γ itself is a double: its last bit moves P by the density
             * times ulp(γ), more than 1e-12 of a cell of 1e-11 rad */
            double tol = 1e-12 * e + 2 * 2.3e-16 * fabs(g) * fmax(m0, m1) * fmax(sin(g0), sin(g1)) * 2;
            if (fabs(part - u * e) > tol) {
                if (bad < 5) printf("  sample_gamma g0 %g H %g m %g %g u %g: P %g want %g\n", g0, H, m0, m1, u, part, u * e);
                bad++;
            }
        }
    }
    CHECK(bad == 0, "gamma_integral vs quadrature and sample_gamma inversion: %d bad (worst rel %g)", bad, worst);
}

/* ---- sampling ------------------------------------------------------------ */

/* the χ² quantile at upper tail 1e-6 (Wilson–Hilferty, z = 4.753) */
static double chi2_crit(int df)
{
    double z = 4.753, a = 2.0 / (9.0 * df);
    double x = 1 - a + z * sqrt(a);
    return df * x * x * x;
}

static int cell_of(const polmc_photometry *p, double C, double g)
{
    int ic = 0, ig = 0;
    while (ic + 2 < p->nc && C >= p->c[ic + 1]) ic++;
    while (ig + 2 < p->ng && g >= p->g[ig + 1]) ig++;
    return ic * (p->ng - 1) + ig;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void test_sampling(void)
{
    /* quadrant: 0..90 by 30 (13 planes after expansion), γ 0..90 with a
     * zero column (zero cells) */
    const char *t = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 5 4 1 2 0 0 0\n1 1 10\n0 20 45 70 90\n0 30 60 90\n"
                    "500 450 300 0 0\n500 420 200 0 0\n500 400 150 40 0\n500 380 100 60 10\n";
    polmc_photometry p;
    if (parse(t, "sample.ies", &p) != 0) {
        CHECK(0, "sample.ies parses");
        return;
    }
    int ncell = (p.nc - 1) * (p.ng - 1);
    long *hist = calloc((size_t)ncell, sizeof *hist);
    uint64_t seed = 2024;
    const int N = 400000;
    int out = 0;
    for (int i = 0; i < N; i++) {
        double u1 = splitmix_uniform_open(&seed), u2 = splitmix_uniform_open(&seed), u3 = splitmix_uniform_open(&seed);
        double C, g;
        polmc_photometry_sample(&p, u1, u2, u3, &C, &g);
        out += !(C >= 0 && C <= 2 * PI && g >= p.g[0] && g <= p.g[p.ng - 1]);
        hist[cell_of(&p, C, g)]++;
    }
    CHECK(out == 0, "%d samples out of range", out);
    double chi2 = 0;
    int df = -1, zero_hit = 0;
    for (int k = 0; k < ncell; k++) {
        double pk = p.cell_cdf[k + 1] - p.cell_cdf[k];
        if (pk == 0) {
            zero_hit += hist[k] != 0;
            continue;
        }
        double e = N * pk;
        chi2 += (hist[k] - e) * (hist[k] - e) / e;
        df++;
    }
    CHECK(zero_hit == 0, "%d cells of zero flux sampled", zero_hit);
    CHECK(chi2 < chi2_crit(df), "cell histogram: χ² %g with %d df (threshold %g at p = 1e-6)", chi2, df,
          chi2_crit(df));
    free(hist);

    /* inside one cell whose corners differ strongly (C 30..60, γ 45..70:
     * 200, 150 at γ 45, 0, 40 at γ 70): γ and C marginals by KS against
     * quadrature of the intensity; each KS at p = 1e-6: √n·D < 2.69 */
    int ic = 1, ig = 2, k = ic * (p.ng - 1) + ig;
    double lo = p.cell_cdf[k], hi = p.cell_cdf[k + 1];
    double C0 = p.c[ic], C1 = p.c[ic + 1], g0 = p.g[ig], g1 = p.g[ig + 1];
    const int n = 20000;
    double *gs = malloc(n * sizeof *gs), *cs = malloc(n * sizeof *cs);
    int outside = 0;
    for (int i = 0; i < n; i++) {
        double u1 = lo + (hi - lo) * splitmix_uniform_open(&seed);
        polmc_photometry_sample(&p, u1, splitmix_uniform_open(&seed), splitmix_uniform_open(&seed), &cs[i], &gs[i]);
        outside += !(cs[i] >= C0 && cs[i] <= C1 && gs[i] >= g0 && gs[i] <= g1);
    }
    CHECK(outside == 0, "%d samples outside the chosen cell", outside);
    qsort(gs, n, sizeof *gs, cmp_d);
    qsort(cs, n, sizeof *cs, cmp_d);
    double total = quad_rect(&p, C0, C1, g0, g1, 4), dg = 0, dcmax = 0;
    for (int i = 0; i < n; i += 20) { /* the sup over every 20th point: D from below, still a valid test */
        double Fg = quad_rect(&p, C0, C1, g0, gs[i], 2) / total;
        double Fc = quad_rect(&p, C0, cs[i], g0, g1, 2) / total;
        dg = fmax(dg, fmax(fabs(Fg - (double)i / n), fabs(Fg - (double)(i + 1) / n)));
        dcmax = fmax(dcmax, fmax(fabs(Fc - (double)i / n), fabs(Fc - (double)(i + 1) / n)));
    }
    CHECK(sqrt(n) * dg < 2.69, "KS of γ in the cell: √n·D = %g", sqrt(n) * dg);
    CHECK(sqrt(n) * dcmax < 2.69, "KS of C in the cell: √n·D = %g", sqrt(n) * dcmax);
    /* and a biased sampler would be seen: against the uniform γ the same
     * statistic is large (the test can fail) */
    double du = 0;
    for (int i = 0; i < n; i += 20) du = fmax(du, fabs((gs[i] - g0) / (g1 - g0) - (double)i / n));
    CHECK(sqrt(n) * du > 2.69, "KS sees a non-uniform γ: √n·D = %g against uniform", sqrt(n) * du);
    free(gs);
    free(cs);

    /* u at the ends: still inside, never a zero cell */
    double C, g;
    polmc_photometry_sample(&p, 1.0, 0.5, 0.5, &C, &g);
    CHECK(polmc_photometry_intensity(&p, C, g) >= 0 && g <= p.g[p.ng - 1], "u_cell = 1");
    polmc_photometry_sample(&p, 0.0, 0.5, 0.5, &C, &g);
    k = cell_of(&p, C, g);
    CHECK(p.cell_cdf[k + 1] > p.cell_cdf[k], "u_cell = 0: a cell of positive flux");
    polmc_photometry_free(&p);
}

/* ---- angles -------------------------------------------------------------- */

static void test_angles(void)
{
    uint64_t seed = 99;
    int bad = 0;
    for (int i = 0; i < 5000; i++) {
        double C = 2 * PI * splitmix_uniform(&seed), g = PI * splitmix_uniform(&seed);
        double v[3] = {sin(g) * cos(C), sin(g) * sin(C), cos(g)}, C2, g2;
        polmc_photometry_angles(v, &C2, &g2);
        double dc = fabs(C2 - C);
        dc = fmin(dc, 2 * PI - dc);
        bad += !(C2 >= 0 && C2 < 2 * PI) || fabs(g2 - g) > 1e-12 || (sin(g) > 1e-6 && dc > 1e-12 / sin(g));
    }
    CHECK(bad == 0, "angles invert the direction: %d bad", bad);
    /* near the poles γ to the last bits: atan2(√(x²+y²), z), not acos(z) */
    double e = 1e-9, C, g;
    double v1[3] = {sin(e), 0, cos(e)}, v2[3] = {0, sin(e), -cos(e)};
    polmc_photometry_angles(v1, &C, &g);
    CHECK(check_rel(g, e, 1e-12, 0) && C == 0, "γ = 1e-9: %.17g", g);
    polmc_photometry_angles(v2, &C, &g);
    CHECK(check_rel(PI - g, e, 1e-6, 0) && check_rel(C, PI / 2, 1e-15, 0), "γ = π − 1e-9: π − γ = %.17g, C %g",
          PI - g, C);
    double v3[3] = {-1, -0.0, 0}, v4[3] = {1, -1e-300, 0};
    polmc_photometry_angles(v3, &C, &g);
    CHECK(check_rel(C, PI, 1e-15, 0) && check_rel(g, PI / 2, 1e-15, 0), "(−1, −0, 0): C %g", C);
    polmc_photometry_angles(v4, &C, &g);
    CHECK(C >= 0 && C < 2 * PI, "C just below 2π is kept in [0, 2π): %.17g", C);
    double v5[3] = {0, 0, 2};
    polmc_photometry_angles(v5, &C, &g);
    CHECK(g == 0 && C == 0, "+z: γ 0");
}

/* ---- bad files ----------------------------------------------------------- */

static void bad(const char *name, const char *text, size_t len, const char *word)
{
    polmc_photometry p;
    char err[POLMC_PHOT_ERR];
    memset(&p, 0x5A, sizeof p);
    int rc = polmc_photometry_parse(text, len, name, &p, err);
    CHECK(rc == -1, "%s: refused (rc %d)", name, rc);
    if (rc != -1) {
        polmc_photometry_free(&p);
        return;
    }
    CHECK(strstr(err, name) == err, "%s: the message names the file: %s", name, err);
    CHECK(strstr(err, word) != NULL, "%s: the message says '%s': %s", name, word, err);
    CHECK(!strchr(err, '\n') && !strchr(err, '\r') && strlen(err) < POLMC_PHOT_ERR, "%s: one line", name);
    CHECK(!p.c && !p.g && !p.I && !p.cell_cdf, "%s: left empty", name);
    polmc_photometry_free(&p);
}

static void bads(const char *name, const char *text, const char *word) { bad(name, text, strlen(text), word); }

static void test_bad_files(void)
{
#define H "IESNA:LM-63-2002\nTILT=NONE\n"
    bads("trunc.ies", H "1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 180\n0\n100 100\n", "ends before");
    bads("trunc2.ies", H "1 -1 1 3", "ends before");
    bads("nonnum.ies", H "1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 180\n0\n100 1OO 100\n", "not a number");
    bads("nan.ies", H "1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 180\n0\n100 nan 100\n", "not a number");
    bads("neg.ies", H "1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 180\n0\n100 -1 100\n", "negative");
    bads("vorder.ies", H "1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 80\n0\n100 1 100\n", "not ascending");
    bads("vsame.ies", H "1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 90\n0\n100 1 100\n", "not ascending");
    bads("horder.ies", H "1 -1 1 3 3 1 2 0 0 0\n1 1 10\n0 90 180\n0 45 30\n1 1 1 1 1 1 1 1 1\n", "not ascending");
    bads("typeb.ies", H "1 -1 1 3 1 2 2 0 0 0\n1 1 10\n0 90 180\n0\n1 1 1\n", "type B");
    bads("typea.ies", H "1 -1 1 3 1 3 2 0 0 0\n1 1 10\n0 90 180\n0\n1 1 1\n", "type A");
    bads("tiltinc.ies", "IESNA:LM-63-2002\nTILT=INCLUDE\n1\n2\n0 90\n1 1\n", "TILT=NONE");
    bads("tiltfile.ies", "IESNA:LM-63-2002\nTILT=lamp.tlt\n1 -1 1 3 1 1 2 0 0 0\n", "TILT=NONE");
    bads("zerov.ies", H "1 -1 1 0 1 1 2 0 0 0\n1 1 10\n", "number of vertical angles");
    bads("zeroh.ies", H "1 -1 1 3 0 1 2 0 0 0\n1 1 10\n", "number of horizontal angles");
    bads("bigv.ies", H "1 -1 1 10001 1 1 2 0 0 0\n1 1 10\n", "number of vertical angles");
    bads("huge.ies", H "1 -1 1 10000 10000 1 2 0 0 0\n1 1 10\n0 1 2\n", "ends before");
    bads("hset.ies", H "1 -1 1 3 3 1 2 0 0 0\n1 1 10\n0 90 180\n0 45 120\n1 1 1 1 1 1 1 1 1\n", "last horizontal angle");
    bads("h90.ies", H "1 -1 1 3 2 1 2 0 0 0\n1 1 10\n0 90 180\n90 270\n1 1 1 1 1 1\n", "include 180");
    bads("h360.ies", H "1 -1 1 3 3 1 2 0 0 0\n1 1 10\n0 90 180\n0 180 360\n1 1 1 2 2 2 5 5 5\n", "360 plane");
    bads("zero.ies", H "1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 180\n0\n0 0 0\n", "emits nothing");
    bads("units.ies", H "1 -1 1 3 1 1 3 0 0 0\n1 1 10\n0 90 180\n0\n1 1 1\n", "units type");
    bads("extra.ies", H "1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 90 180\n0\n1 1 1 7\n", "extra data");
    bads("version.ies", "IESNA:LM-63-2077\nTILT=NONE\n", "unknown IES version");
    bads("notilt.ies", "IESNA:LM-63-2002\n[TEST] x\n1 -1 1 3 1 1 2 0 0 0\n", "TILT");
    bads("toolarge.ies", H "1 -1 1e300 3 1 1 2 0 0 0\n1 1 10\n0 90 180\n0\n1e300 1 1\n", "intensity");
    bads("empty.ldt", "", "empty");
    bads("few.ldt", "company\n1\n2\n24\n15\n", "ends before");
    bads("isym.ldt", "company\n1\n5\n24\n15\n19\n10\n", "Isym");
    bads("isymtext.ldt", "company\n1\nfour\n24\n15\n19\n10\n", "Isym");
    static const unsigned char garbage[] = {0x7f, 'E', 'L', 'F', 2, 1, 1, 0, 0, 0, 0xff, 0xfe, '\n', 0x00, 0x01, 0x9c, 0xab};
    bad("garbage.bin", (const char *)garbage, sizeof garbage, "not a number");
    /* EULUMDAT with errors in the table */
    double v[19];
    range_angles(v, 0, 180, 10);
    double lamps[1] = {1}, flux[1] = {1000};
    char *l = ldt_text(2, 24, 19, v, D_MIRROR0, 1, 1, lamps, flux, 0, 10);
    bads("mcdc.ldt", l, "Mc 24 and Dc 10");
    free(l);
    l = ldt_text(4, 22, 19, v, D_QUAD, 1, 1, lamps, flux, 0, 0);
    bads("mc4.ldt", l, "multiple of 4");
    free(l);
    l = ldt_text(0, 24, 19, v, D_FULL, 1, 1, lamps, flux, 0, 15);
    l[strlen(l) - 40] = '\0';
    bads("short.ldt", l, "ends before");
    free(l);
    {
        sbuf b = {0};
        char *t = ldt_text(1, 1, 3, (const double[]){0, 90, 180}, D_ROT, 1, 1, lamps, flux, 0, 0);
        /* the last three lines are the intensities: replace by zeros */
        size_t n = strlen(t);
        int nl = 0;
        while (n > 0 && nl < 4) {
            if (t[n - 1] == '\n') nl++;
            if (nl < 4) n--;
        }
        t[n] = '\0';
        sb_add(&b, "%s0\n0\n0\n", t);
        bads("zero.ldt", b.s, "emits nothing");
        free(t);
        free(b.s);
    }
    {
        double lamp0[1] = {1}, flux0[1] = {0};
        char *t = ldt_text(1, 1, 3, (const double[]){0, 90, 180}, D_ROT, 1, 1, lamp0, flux0, 0, 0);
        bads("noflux.ldt", t, "0 lm");
        free(t);
    }
    {
        char *t = ldt_text(1, 1, 3, (const double[]){0, 90, 180}, D_ROT, -1, 1, lamps, flux, 0, 0);
        bads("negative.ldt", t, "negative");
        free(t);
    }
#undef H
    /* a missing file */
    polmc_photometry p;
    char err[POLMC_PHOT_ERR];
    int rc = polmc_photometry_read("/nonexistent/dir/lamp.ies", &p, err);
    CHECK(rc == -1 && strstr(err, "/nonexistent/dir/lamp.ies") && strstr(err, "cannot open") && !strchr(err, '\n'),
          "missing file: %s", err);
    CHECK(!p.c && !p.I, "missing file: empty");
    polmc_photometry_free(&p);
    /* a file name with a newline stays one line */
    rc = polmc_photometry_parse("", 0, "two\nlines.ies", &p, err);
    CHECK(rc == -1 && !strncmp(err, "two lines.ies: ", 15) && !strchr(err, '\n'), "newline in the name: %s", err);
}

/* ---- copy and free ------------------------------------------------------- */

static void test_copy(void)
{
    double v[19], h[7];
    range_angles(v, 0, 180, 10);
    range_angles(h, 0, 90, 15);
    ies_opts o = ies_default();
    char *t = ies_text(&o, 19, v, 7, h, D_QUAD, 1);
    polmc_photometry a, b;
    if (parse(t, "copy.ies", &a) != 0) {
        CHECK(0, "copy.ies parses");
        free(t);
        return;
    }
    double ref[5], flux = a.flux;
    double pts[5][2] = {{0.1, 0.2}, {1, 1}, {2, 2.5}, {4, 0.7}, {6, 1.6}};
    for (int k = 0; k < 5; k++) ref[k] = polmc_photometry_intensity(&a, pts[k][0], pts[k][1]);
    CHECK(polmc_photometry_copy(&b, &a) == 0, "copy");
    CHECK(b.c != a.c && b.I != a.I && b.cell_cdf != a.cell_cdf && b.g != a.g, "a deep copy");
    polmc_photometry_free(&a);
    CHECK(a.c == NULL && a.nc == 0, "free empties");
    int same = b.flux == flux && !strcmp(b.format, "IES LM-63-2002");
    for (int k = 0; k < 5; k++) same &= polmc_photometry_intensity(&b, pts[k][0], pts[k][1]) == ref[k];
    CHECK(same, "the copy keeps every value after the original is freed");
    double C, g;
    polmc_photometry_sample(&b, 0.3, 0.4, 0.5, &C, &g);
    CHECK(polmc_photometry_intensity(&b, C, g) > 0, "the copy samples");
    polmc_photometry_free(&b);
    polmc_photometry_free(&b); /* twice: still safe */
    polmc_photometry e;
    memset(&e, 0, sizeof e);
    polmc_photometry_free(&e);
    polmc_photometry_free(NULL);
    CHECK(polmc_photometry_copy(&b, &e) == 0 && b.c == NULL && b.I == NULL && b.nc == 0, "copy of an empty struct");
    polmc_photometry_free(&b);
    free(t);
}

/* ---- the shipped examples ------------------------------------------------ */

static void test_examples(void)
{
    const char *files[2] = {POLMC_SOURCE_DIR "/docs/examples/downlight.ies", POLMC_SOURCE_DIR "/docs/examples/batwing.ldt"};
    for (int k = 0; k < 2; k++) {
        polmc_photometry p;
        char err[POLMC_PHOT_ERR];
        int rc = polmc_photometry_read(files[k], &p, err);
        CHECK(rc == 0, "%s: %s", files[k], rc ? err : "");
        if (rc != 0) continue;
        printf("  %s: %s, %d × %d, flux %.1f lm, stated %.1f lm\n", files[k], p.format, p.nc, p.ng, p.flux,
               p.file_lumens);
        CHECK(fabs(p.flux / p.file_lumens - 1) < 0.02, "%s: flux %g within 2%% of %g", files[k], p.flux,
              p.file_lumens);
        if (k == 0) {
            CHECK(p.opening == POLMC_OPENING_DISK && check_rel(p.width, 0.2, 1e-15, 0), "downlight: 0.2 m disk");
            CHECK(polmc_photometry_intensity(&p, 0, rad(85)) == 0 && polmc_photometry_intensity(&p, 0, rad(30)) > 0,
                  "downlight: cut off before 85°");
        } else {
            CHECK(p.opening == POLMC_OPENING_RECT && check_rel(p.length, 1.18, 1e-15, 0) &&
                      check_rel(p.width, 0.28, 1e-15, 0), "batwing: 1180 × 280 mm");
            /* the batwing: C90 peaks away from the nadir, C0 does not */
            double i0 = polmc_photometry_intensity(&p, PI / 2, 0), i35 = polmc_photometry_intensity(&p, PI / 2, rad(35));
            double c0 = polmc_photometry_intensity(&p, 0, rad(35));
            CHECK(i35 > 2 * i0 && c0 < i0, "batwing: C90 %g at 35° vs %g at 0°, C0 %g at 35°", i35, i0, c0);
            CHECK(polmc_photometry_intensity(&p, 3 * PI / 2, rad(35)) == i35, "batwing: C270 = C90");
        }
        polmc_photometry_free(&p);
    }
}

int main(void)
{
    test_symmetries();
    test_versions();
    test_interpolation();
    test_flux();
    test_sampling();
    test_angles();
    test_bad_files();
    test_copy();
    test_examples();
    return check_finish("test_photometry");
}
