/* Rooms (sources[], photometric luminaires, obstacles) against answers the
 * test computes itself, through the public API (polmc.h) and scene files
 * with IES LM-63 files written into a temporary folder (the scenes name
 * them relative to their own folder, as a user's would).
 *
 *   1. a point luminaire over a black room: E = I(C,γ)·cos θ/d² with I
 *      interpolated bilinearly by this file's own code, to 1e-9 relative
 *      (black faces: the estimate is the deterministic direct term), and
 *      exactly 0 beyond the table's last γ; rotational, full-circle and
 *      quadrant tables, rotated (c0) and tilted (aim) luminaires;
 *   2. the flux: Φ = the table's own integral × multiplier × maintenance
 *      factors (or `flux` × them), absorbed total = Φ exactly in a black
 *      room, within 4 SE in a grey one with obstacles;
 *   3. an exact box shadow: points 1e-4 m either side of four shadow edges,
 *      grids on the box's faces;
 *   4. identities: one box ≡ two touching boxes (same histories, 1e-12),
 *      a room end filled by an obstacle ≡ the shorter room (4 SE);
 *   5. superposition: E(L1 + L2) = E(L1) + E(L2) within 4 combined SE;
 *   6. polarized luminaires: Q, U, V of the direct light in closed form on
 *      the floor, V and the degree of polarization elsewhere; Brewster's
 *      angle on a glass floor (E_pol = 0 for light polarized in the plane of
 *      incidence, Δ = −1; +1 across it), exact.
 *
 * The statistical checks (2, 4, 5) compare within NSIGMA = 4 standard
 * errors on fixed seeds: for a normal error one check fails by chance with
 * probability 6.3e-5; there are 6 + 12 + 12 = 30 of them, so a correct
 * engine fails this file by chance with probability about 2e-3 per choice
 * of seeds — with the fixed seeds here it either always passes or always
 * fails.  Everything else is exact (1e-9 relative, or == 0).
 *
 * Every run goes through run_scene() with ENGINE: the reference engine, or
 * with the argument `opencl` the OpenCL kernel (float) on the known
 * answers 1, 3 and 6 and the flux checks of 2, the exact ones then to 1e-5
 * (the float kernel's rounding of I, the angles and 1/r²; exit 77, skipped,
 * without an OpenCL device).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include "check.h"
#include "polmc/polmc.h"

#define NSIGMA 4.0
static double EXACT_TOL = 1e-9;
static const double PI = 3.14159265358979323846;
static const char *ENGINE = "reference";

static char tmpdir[256];

/* ---- files ---------------------------------------------------------------- */

static char *fmt_alloc(const char *fmt, va_list ap)
{
    va_list aq;
    va_copy(aq, ap);
    int n = vsnprintf(NULL, 0, fmt, aq);
    va_end(aq);
    char *s = malloc((size_t)n + 1);
    if (s) vsnprintf(s, (size_t)n + 1, fmt, ap);
    return s;
}

/* Writes tmpdir/name; returns its path (static: use before the next call). */
static const char *write_file(const char *name, const char *fmt, ...)
{
    static char path[512];
    va_list ap;
    va_start(ap, fmt);
    char *text = fmt_alloc(fmt, ap);
    va_end(ap);
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    FILE *f = fopen(path, "wb");
    CHECK(f && text, "cannot write %s", path);
    if (f && text) fputs(text, f);
    if (f) fclose(f);
    free(text);
    return path;
}

/* A photometric table as the test knows it: planes c[] (degrees, as the
 * file gives them: one plane 0, 0..90, or 0..360) and γ[], I[ic][ig] in cd
 * after the candela multiplier. */
#define TMAX 16
typedef struct {
    int nc, ng;
    double c[TMAX], g[TMAX];
    double I[TMAX][TMAX];
    double mult;   /* the file's candela multiplier */
} table;

/* An IES LM-63-2002 file of t, a point source (width = length = 0). */
static void write_ies(const char *name, const table *t)
{
    char buf[8192];
    size_t k = 0;
    k += (size_t)snprintf(buf + k, sizeof buf - k,
                          "IESNA:LM-63-2002\n[TEST] polmc test_rooms\nTILT=NONE\n"
                          "1 1000 %.17g %d %d 1 2 0 0 0\n1 1 10\n", t->mult, t->ng, t->nc);
    for (int i = 0; i < t->ng; i++) k += (size_t)snprintf(buf + k, sizeof buf - k, "%.17g ", t->g[i]);
    k += (size_t)snprintf(buf + k, sizeof buf - k, "\n");
    for (int i = 0; i < t->nc; i++) k += (size_t)snprintf(buf + k, sizeof buf - k, "%.17g ", t->c[i]);
    k += (size_t)snprintf(buf + k, sizeof buf - k, "\n");
    for (int c = 0; c < t->nc; c++) {
        for (int i = 0; i < t->ng; i++)
            k += (size_t)snprintf(buf + k, sizeof buf - k, "%.17g ", t->I[c][i] / t->mult);
        k += (size_t)snprintf(buf + k, sizeof buf - k, "\n");
    }
    write_file(name, "%s", buf);
}

/* ---- the test's own photometry ---------------------------------------------- */

/* C (degrees, any) folded into the table's stored range by its symmetry. */
static double fold_c(const table *t, double C)
{
    C = fmod(C, 360.0);
    if (C < 0) C += 360.0;
    double last = t->c[t->nc - 1];
    if (t->nc == 1) return 0;
    if (last == 90) {   /* quadrant: mirror about 0–180 and 90–270 */
        if (C > 180) C = 360 - C;
        if (C > 90) C = 180 - C;
    }
    return C;
}

/* Linear interpolation of row values v over the γ grid, 0 outside it. */
static double interp_g(const table *t, const double *v, double g)
{
    if (g < t->g[0] || g > t->g[t->ng - 1]) return 0;
    for (int i = 0; i + 1 < t->ng; i++)
        if (g <= t->g[i + 1]) {
            double s = (g - t->g[i]) / (t->g[i + 1] - t->g[i]);
            return (1 - s) * v[i] + s * v[i + 1];
        }
    return v[t->ng - 1];
}

/* I(C, γ) in cd (degrees), bilinear. */
static double intensity(const table *t, double C, double g)
{
    if (t->nc == 1) return interp_g(t, t->I[0], g);
    C = fold_c(t, C);
    for (int c = 0; c + 1 < t->nc; c++)
        if (C <= t->c[c + 1]) {
            double u = (C - t->c[c]) / (t->c[c + 1] - t->c[c]);
            return (1 - u) * interp_g(t, t->I[c], g) + u * interp_g(t, t->I[c + 1], g);
        }
    return interp_g(t, t->I[t->nc - 1], g);
}

/* ∫_{g0}^{g1} (linear from m0 to m1) sinγ dγ, radians, by its antiderivative
 * −a cos γ + b (sin γ − γ cos γ) of a + bγ. */
static double lin_sin(double g0, double g1, double m0, double m1)
{
    double b = (m1 - m0) / (g1 - g0), a = m0 - b * g0;
#define F(x) (-a * cos(x) + b * (sin(x) - (x) * cos(x)))
    return F(g1) - F(g0);
#undef F
}

/* The table's flux, lm: ∫ I dΩ of the bilinear distribution over the full
 * circle (the symmetry's copies of the stored range). */
static double table_flux(const table *t)
{
    double d2r = PI / 180, sum = 0;
    if (t->nc == 1) {
        for (int i = 0; i + 1 < t->ng; i++)
            sum += 2 * PI * lin_sin(t->g[i] * d2r, t->g[i + 1] * d2r, t->I[0][i], t->I[0][i + 1]);
        return sum;
    }
    for (int c = 0; c + 1 < t->nc; c++)
        for (int i = 0; i + 1 < t->ng; i++) {
            double m0 = 0.5 * (t->I[c][i] + t->I[c + 1][i]);
            double m1 = 0.5 * (t->I[c][i + 1] + t->I[c + 1][i + 1]);
            sum += (t->c[c + 1] - t->c[c]) * d2r * lin_sin(t->g[i] * d2r, t->g[i + 1] * d2r, m0, m1);
        }
    return t->c[t->nc - 1] == 90 ? 4 * sum : sum;
}

typedef struct {
    double pos[3], aim[3], c0[3];
    double scale;   /* I_emitted / I_table: multiplier × maintenance factors [× flux/Φ_table] */
} luminaire;

static double dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* The direct illuminance from luminaire L at point x with normal n, unblocked. */
static double direct_E(const table *t, const luminaire *L, const double x[3], const double n[3])
{
    double d[3] = { x[0] - L->pos[0], x[1] - L->pos[1], x[2] - L->pos[2] };
    double r2 = dot(d, d), r = sqrt(r2);
    double c90[3] = { L->c0[1] * L->aim[2] - L->c0[2] * L->aim[1],
                      L->c0[2] * L->aim[0] - L->c0[0] * L->aim[2],
                      L->c0[0] * L->aim[1] - L->c0[1] * L->aim[0] };
    /* the luminaire-frame direction of the emitted ray: x·c0 + y·c90 + z·aim */
    double lx = dot(d, L->c0) / r, ly = dot(d, c90) / r, lz = dot(d, L->aim) / r;
    double g = acos(fmax(-1, fmin(1, lz))) * 180 / PI;
    double C = atan2(ly, lx) * 180 / PI;
    double cosn = -dot(d, n) / r;   /* the point sees the luminaire through its normal */
    if (cosn <= 0) return 0;
    return L->scale * intensity(t, C, g) * cosn / r2;
}

/* ---- runs ----------------------------------------------------------------- */

static polmc_result *run_scene(const char *path, uint64_t photons, uint64_t seed)
{
    polmc_error err;
    polmc_scene_doc *doc = polmc_scene_doc_read(path, &err);
    CHECK(doc != NULL, "%s: %s", path, err.message);
    if (!doc) return NULL;
    polmc_run_options o;
    polmc_run_options_init(&o);
    o.engine = ENGINE;
    o.photons = photons;
    o.seed = seed;
    polmc_result *r = polmc_run_scene(doc, &o, &err);
    CHECK(r != NULL, "%s: run failed: %s", path, err.message);
    polmc_scene_doc_free(doc);
    return r;
}

/* "[{"name": "p0", "position": [..], "normal": [..]}, ...]" of n points. */
static char *detectors_json(int n, const double (*pos)[3], const double (*nrm)[3])
{
    size_t cap = (size_t)n * 160 + 8, k = 0;
    char *s = malloc(cap);
    if (!s) return NULL;
    k += (size_t)snprintf(s + k, cap - k, "[");
    for (int i = 0; i < n; i++)
        k += (size_t)snprintf(s + k, cap - k,
                              "%s{\"name\": \"p%d\", \"position\": [%.17g, %.17g, %.17g], "
                              "\"normal\": [%.17g, %.17g, %.17g]}",
                              i ? ", " : "", i, pos[i][0], pos[i][1], pos[i][2], nrm[i][0],
                              nrm[i][1], nrm[i][2]);
    snprintf(s + k, cap - k, "]");
    return s;
}

/* |got − want| ≤ EXACT_TOL·|want|, and exactly 0 where want is 0. */
static void check_exact(const char *what, int i, double got, double want)
{
    if (want == 0)
        CHECK(got == 0, "%s point %d: E = %.17g, want exactly 0", what, i, got);
    else
        CHECK(fabs(got - want) <= EXACT_TOL * fabs(want), "%s point %d: E = %.17g, want %.17g "
              "(rel %.3g)", what, i, got, want, (got - want) / want);
}

/* A detector's E_pol, E_sca and E_direct all equal to want (black faces:
 * there is nothing but the direct term). */
static void check_direct_only(const char *what, const polmc_result *r, int i, double want)
{
    const polmc_detector_values *d = polmc_result_detector(r, i);
    CHECK(d != NULL, "%s: no detector %d", what, i);
    if (!d) return;
    check_exact(what, i, d->E_pol.value, want);
    check_exact(what, i, d->E_sca.value, want);
    check_exact(what, i, d->E_direct.value, want);
}

static void check_stat(const char *what, polmc_value got, double want)
{
    CHECK(got.se > 0 && isfinite(got.se), "%s: SE = %g", what, got.se);
    CHECK(fabs(got.value - want) <= NSIGMA * got.se, "%s: %.8g ± %.3g, want %.8g (%.2f SE)", what,
          got.value, got.se, want, (got.value - want) / got.se);
}

/* a and b (independent) agree within NSIGMA combined SE; exactly where both
 * SEs are 0 (a deterministic part). */
static void check_same(const char *what, polmc_value a, polmc_value b)
{
    double se = sqrt(a.se * a.se + b.se * b.se);
    if (se == 0)
        CHECK(fabs(a.value - b.value) <= EXACT_TOL * fmax(fabs(a.value), fabs(b.value)),
              "%s: %.17g vs %.17g (both SE 0)", what, a.value, b.value);
    else
        CHECK(fabs(a.value - b.value) <= NSIGMA * se, "%s: %.8g ± %.3g vs %.8g ± %.3g (%.2f SE)",
              what, a.value, a.se, b.value, b.se, (a.value - b.value) / se);
}

/* ---- the tables ------------------------------------------------------------ */

/* A: rotational, unequal γ steps, ending at 70° with light (I = 0 beyond). */
static table table_A(void)
{
    table t = { 1, 7, { 0 }, { 0, 5, 15, 30, 45, 60, 70 }, { { 0 } }, 0.5 };
    const double I[7] = { 1200, 1150, 1000, 760, 430, 150, 60 };
    for (int i = 0; i < 7; i++) t.I[0][i] = I[i] * t.mult;
    return t;
}

/* B: the full circle, 45° planes, every plane different (a mirror C → −C or
 * a turn by 90° changes every off-axis value); one value at γ = 0. */
static table table_B(void)
{
    table t = { 9, 6, { 0, 45, 90, 135, 180, 225, 270, 315, 360 }, { 0, 20, 40, 60, 80, 90 },
                { { 0 } }, 1 };
    const double w[9] = { 1.0, 1.6, 2.2, 1.3, 0.5, 0.8, 0.3, 0.7, 1.0 };
    const double b[6] = { 500, 480, 420, 300, 120, 40 };
    for (int c = 0; c < 9; c++)
        for (int i = 0; i < 6; i++) t.I[c][i] = b[i] * (i == 0 ? 1 : w[c]);
    return t;
}

/* Q: one quadrant 0..90 (each quadrant the mirror image of the next). */
static table table_Q(void)
{
    table t = { 4, 5, { 0, 30, 60, 90 }, { 0, 22.5, 45, 67.5, 90 }, { { 0 } }, 2 };
    const double w[4] = { 1.0, 1.5, 2.5, 0.6 };
    const double b[5] = { 300, 290, 240, 130, 20 };
    for (int c = 0; c < 4; c++)
        for (int i = 0; i < 5; i++) t.I[c][i] = b[i] * (i == 0 ? 1 : w[c]) * t.mult;
    return t;
}

/* D: rotational to 90° (light everywhere below the luminaire). */
static table table_D(void)
{
    table t = { 1, 10, { 0 }, { 0, 10, 20, 30, 40, 50, 60, 70, 80, 90 }, { { 0 } }, 1 };
    const double I[10] = { 900, 880, 830, 740, 610, 460, 310, 180, 80, 25 };
    for (int i = 0; i < 10; i++) t.I[0][i] = I[i];
    return t;
}

#define BLACK_MATS "\"materials\": {\"black\": {\"diffuse_reflectance\": 0}}"
/* image chains of order 1 summed, the orders beyond sampled (unbiased): the
 * reference engine traces K = 3 ~20 times slower */
#define K1 "\"estimator\": {\"image_order\": 1}"

/* ---- 1. point luminaires over a black room ---------------------------------- */

static void test_point_rotational(void)
{
    const table tA = table_A();
    write_ies("a.ies", &tA);
    /* γ between and on the table's angles, near 0, and beyond its last (70°) */
    const double gam[] = { 0, 2.5, 5, 9.3, 15, 22.2, 30, 37.7, 44.9, 52, 60, 65.5, 69.8, 70.3, 75, 80 };
    enum { N = sizeof gam / sizeof gam[0] };
    double pos[N][3], nrm[N][3], h = 2.5;
    const luminaire L = { { 20, 20, 2.5 }, { 0, 0, -1 }, { 1, 0, 0 }, 1 };
    for (int i = 0; i < N; i++) {
        double r = h * tan(gam[i] * PI / 180), phi = 0.7 * i;   /* assorted azimuths */
        pos[i][0] = 20 + r * cos(phi), pos[i][1] = 20 + r * sin(phi), pos[i][2] = 0;
        nrm[i][0] = nrm[i][1] = 0, nrm[i][2] = 1;
    }
    char *dets = detectors_json(N, (const double (*)[3])pos, (const double (*)[3])nrm);
    const char *path = write_file(
        "point_a.json",
        "{\"room\": {\"size\": [40, 40, 3]}, " BLACK_MATS ", \"faces\": {\"all\": \"black\"}, "
        "\"sources\": [{\"name\": \"A\", \"type\": \"photometric\", \"file\": \"a.ies\", "
        "\"position\": [20, 20, 2.5]}], \"detectors\": %s}", dets);
    free(dets);
    polmc_result *r = run_scene(path, 2000, 1);
    if (!r) return;
    for (int i = 0; i < N; i++) {
        double g = gam[i], want = intensity(&tA, 0, g) * pow(cos(g * PI / 180), 3) / (h * h);
        /* the same as the general formula */
        CHECK(check_rel(want, direct_E(&tA, &L, pos[i], nrm[i]), 1e-12, 0),
              "test's own formulas disagree at γ = %g", g);
        if (g > 70) CHECK(want == 0, "γ = %g beyond the table: want 0", g);
        check_direct_only("rotational A", r, i, want);
    }
    polmc_result_free(r);
}

/* Luminaires of tables B (full circle) and Q (quadrant) turned by c0 = +y,
 * and B tilted: every detector's E against I(C, γ) of the luminaire frame. */
static void test_point_oriented(void)
{
    const table tB = table_B(), tQ = table_Q();
    write_ies("b.ies", &tB);
    write_ies("q.ies", &tQ);
    struct {
        const char *what, *file;
        const table *t;
        luminaire L;
    } c[] = {
        { "full circle, c0 = +y", "b.ies", &tB, { { 10, 10, 2.5 }, { 0, 0, -1 }, { 0, 1, 0 }, 1 } },
        { "quadrant, c0 = +y", "q.ies", &tQ, { { 10, 10, 2.5 }, { 0, 0, -1 }, { 0, 1, 0 }, 1 } },
        { "full circle, tilted", "b.ies", &tB,
          { { 10, 10, 2.5 }, { 0.6, 0, -0.8 }, { 0.8, 0, 0.6 }, 1 } },
        { "full circle, c0 = -x", "b.ies", &tB, { { 10, 10, 2.5 }, { 0, 0, -1 }, { -1, 0, 0 }, 1 } },
    };
    enum { NG = 3, NPHI = 9, N = NG * NPHI + 2 };
    const double gam[NG] = { 25, 50, 70 };
    const double phi[NPHI] = { 0, 30, 77, 100, 160, 200, 250, 290, 340 };
    double pos[N][3], nrm[N][3], h = 2.5;
    for (int i = 0; i < NG; i++)
        for (int j = 0; j < NPHI; j++) {
            double r = h * tan(gam[i] * PI / 180), p = phi[j] * PI / 180;
            double *x = pos[i * NPHI + j];
            x[0] = 10 + r * cos(p), x[1] = 10 + r * sin(p), x[2] = 0;
        }
    /* and two points on walls, facing into the room */
    pos[N - 2][0] = 0, pos[N - 2][1] = 8, pos[N - 2][2] = 1.2;
    pos[N - 1][0] = 12, pos[N - 1][1] = 20, pos[N - 1][2] = 0.7;
    for (int i = 0; i < N; i++) nrm[i][0] = nrm[i][1] = 0, nrm[i][2] = 1;
    nrm[N - 2][0] = 1, nrm[N - 2][2] = 0;
    nrm[N - 1][1] = -1, nrm[N - 1][2] = 0;
    char *dets = detectors_json(N, (const double (*)[3])pos, (const double (*)[3])nrm);
    for (size_t k = 0; k < sizeof c / sizeof c[0]; k++) {
        const luminaire *L = &c[k].L;
        char name[32];
        snprintf(name, sizeof name, "oriented%zu.json", k);
        const char *path = write_file(
            name,
            "{\"room\": {\"size\": [20, 20, 3]}, " BLACK_MATS ", \"faces\": {\"all\": \"black\"}, "
            "\"sources\": [{\"type\": \"photometric\", \"file\": \"%s\", \"position\": [%g, %g, %g], "
            "\"aim\": [%.17g, %.17g, %.17g], \"c0\": [%.17g, %.17g, %.17g]}], \"detectors\": %s}",
            c[k].file, L->pos[0], L->pos[1], L->pos[2], L->aim[0], L->aim[1], L->aim[2], L->c0[0],
            L->c0[1], L->c0[2], dets);
        polmc_result *r = run_scene(path, 2000, 2);
        if (!r) continue;
        int lit = 0;
        for (int i = 0; i < N; i++) {
            double want = direct_E(c[k].t, L, pos[i], nrm[i]);
            lit += want > 0;
            check_direct_only(c[k].what, r, i, want);
        }
        CHECK(lit >= N / 2, "%s: only %d points lit", c[k].what, lit);
        polmc_result_free(r);
    }
    /* The checks above see a mirrored or turned C: at most of the floor points
     * I(−C, γ) and I(C + 90°, γ) of table B differ from I(C, γ) by > 1%. */
    int mirror = 0, turn = 0;
    for (int i = 0; i < NG; i++)
        for (int j = 0; j < NPHI; j++) {
            double C = phi[j], v = intensity(&tB, C, gam[i]);
            mirror += fabs(intensity(&tB, -C, gam[i]) - v) > 0.01 * v;
            turn += fabs(intensity(&tB, C + 90, gam[i]) - v) > 0.01 * v;
        }
    CHECK(mirror >= NG * NPHI / 2 && turn >= NG * NPHI / 2,
          "table B tells too few mirrored (%d) or turned (%d) points apart", mirror, turn);
    free(dets);
}

/* ---- 2. the flux ------------------------------------------------------------ */

static void test_flux(void)
{
    const table tA = table_A(), tB = table_B();
    double fa = table_flux(&tA), fb = table_flux(&tB);
    /* A × multiplier 2 × mf 0.8, B rescaled to 3000 lm × mf 0.9; the root's mf 0.75 */
    const char *srcA = "{\"name\": \"A\", \"type\": \"photometric\", \"file\": \"a.ies\", "
                       "\"position\": [1.5, 1.5, 2.4], \"multiplier\": 2, \"maintenance_factor\": 0.8}";
    const char *srcB = "{\"name\": \"B\", \"type\": \"photometric\", \"file\": \"b.ies\", "
                       "\"position\": [3, 1.5, 2.4], \"c0\": [0, 1, 0], \"flux\": 3000, "
                       "\"maintenance_factor\": 0.9}";
    const luminaire LA = { { 1.5, 1.5, 2.4 }, { 0, 0, -1 }, { 1, 0, 0 }, 2 * 0.8 * 0.75 };
    const luminaire LB = { { 3, 1.5, 2.4 }, { 0, 0, -1 }, { 0, 1, 0 }, 3000 / fb * 0.9 * 0.75 };
    const double phiA = fa * 2 * 0.8 * 0.75, phiB = 3000 * 0.9 * 0.75;
    enum { N = 4 };
    const double pos[N][3] = { { 2, 1.5, 0 }, { 3.1, 0.7, 0 }, { 1.0, 2.2, 0.8 }, { 0, 1.5, 1.2 } };
    const double nrm[N][3] = { { 0, 0, 1 }, { 0, 0, 1 }, { 0, 0, 1 }, { 1, 0, 0 } };
    char *dets = detectors_json(N, pos, nrm);
    const char *black = "{\"room\": {\"size\": [4, 3, 2.5]}, " BLACK_MATS ", \"faces\": {\"all\": "
                        "\"black\"}, \"sources\": [%s%s%s], \"maintenance_factor\": 0.75, "
                        "\"detectors\": %s}";
    struct { const char *name, *s1, *sep, *s2; double phi; } c[] = {
        { "flux_a.json", srcA, "", "", phiA },
        { "flux_b.json", srcB, "", "", phiB },
        { "flux_ab.json", srcA, ", ", srcB, phiA + phiB },
    };
    for (int k = 0; k < 3; k++) {
        polmc_result *r = run_scene(write_file(c[k].name, black, c[k].s1, c[k].sep, c[k].s2, dets),
                                    k < 2 ? 2000 : 40000, 3);
        if (!r) continue;
        /* the flux: the table's integral (or `flux`) × multiplier × maintenance factors */
        const polmc_run_summary *s = polmc_result_summary(r);
        CHECK(check_rel(s->flux, c[k].phi, 1e-9, 0), "%s: flux %.17g, want %.17g", c[k].name,
              s->flux, c[k].phi);
        char *json = polmc_result_json(r);
        /* the top-level key (one tab in: "units" has a "flux" too) */
        const char *f = json ? strstr(json, "\n\t\"flux\":") : NULL;
        CHECK(f && check_rel(strtod(f + 9, NULL), s->flux, 1e-12, 0), "%s: the JSON's flux",
              c[k].name);
        polmc_free(json);
        /* black room: every history ends at its first hit, the absorbed total is Φ exactly */
        CHECK(check_rel(s->absorbed_total.value, s->flux, 1e-12, 0) &&
                  s->absorbed_total.se <= 1e-12 * s->flux &&
                  check_rel(s->absorbed_total_sca.value, s->flux, 1e-12, 0),
              "%s: absorbed %.17g ± %g (scalar %.17g), flux %.17g", c[k].name,
              s->absorbed_total.value, s->absorbed_total.se, s->absorbed_total_sca.value, s->flux);
        double faces = 0;
        for (int i = 0; i < s->faces; i++) faces += polmc_result_face(r, i)->absorbed_pol.value;
        CHECK(check_rel(faces, s->absorbed_total.value, 1e-9, 0),
              "%s, no obstacles: Σ faces' absorbed %.17g, total %.17g", c[k].name, faces,
              s->absorbed_total.value);
        CHECK(s->absorbed_obstacles.value == 0 && s->absorbed_obstacles_sca.value == 0,
              "%s, no obstacles: the obstacles absorb %g", c[k].name, s->absorbed_obstacles.value);
        /* E follows the intensities' scale, exactly: every history scores every
         * source's direct light (METHOD §5), so two point sources in a black
         * room give Σ I·cos θ/d² with no noise at all */
        for (int i = 0; i < N; i++) {
            double eA = direct_E(&tA, &LA, pos[i], nrm[i]), eB = direct_E(&tB, &LB, pos[i], nrm[i]);
            if (k == 0) check_direct_only("flux A", r, i, eA);
            if (k == 1) check_direct_only("flux B", r, i, eB);
            if (k == 2) {
                char w[64];
                snprintf(w, sizeof w, "flux A + B: E_pol at point %d", i);
                check_direct_only(w, r, i, eA + eB);
            }
        }
        polmc_result_free(r);
    }

    /* grey room with a desk and a partition, specular walls: the enclosure
     * absorbs Φ in expectation */
    polmc_result *r = run_scene(write_file(
        "flux_grey.json",
        "{\"room\": {\"size\": [4, 3, 2.5]}, \"materials\": {\"grey\": {\"diffuse_reflectance\": 0.5}, "
        "\"wall\": {\"diffuse_reflectance\": 0.5, \"specular_fraction\": 0.3}}, "
        "\"faces\": {\"all\": \"wall\", \"floor\": \"grey\"}, \"sources\": [%s, %s], "
        "\"maintenance_factor\": 0.75, "
        "\"obstacles\": [{\"name\": \"desk\", \"min\": [0.5, 0.5, 0], \"max\": [1.7, 1.3, 0.75], "
        "\"material\": \"grey\"}, {\"name\": \"wall\", \"min\": [2.6, 1.8, 0], \"max\": [2.6, 3, 1.6], "
        "\"material\": \"grey\"}], \"detectors\": %s, " K1 "}", srcA, srcB, dets), 60000, 4);
    if (r) {
        const polmc_run_summary *s = polmc_result_summary(r);
        check_stat("grey room: absorbed total = flux", s->absorbed_total, s->flux);
        check_stat("grey room: absorbed total (scalar) = flux", s->absorbed_total_sca, s->flux);
        CHECK(check_rel(s->flux, phiA + phiB, 1e-9, 0), "grey: flux %.17g", s->flux);
        /* the faces' and the obstacles' absorption add up to the total,
         * history by history (the summary's absorbed_obstacles), to the
         * rounding of each channel's sum (the float kernel's: 1e-5) */
        double faces = 0;
        for (int i = 0; i < s->faces; i++) faces += polmc_result_face(r, i)->absorbed_pol.value;
        CHECK(s->absorbed_obstacles.value > 0.05 * s->flux && s->absorbed_obstacles.se > 0,
              "grey room: the obstacles absorb %g ± %g of %g", s->absorbed_obstacles.value,
              s->absorbed_obstacles.se, s->flux);
        CHECK(check_rel(faces + s->absorbed_obstacles.value, s->absorbed_total.value, EXACT_TOL, 0),
              "grey room: faces %.17g + obstacles %.17g, total %.17g", faces,
              s->absorbed_obstacles.value, s->absorbed_total.value);
        polmc_result_free(r);
    }
    free(dets);
}

/* ---- 3. an exact box shadow ------------------------------------------------- */

/* Whether the segment a → b meets the closed box [lo, hi] (slabs). */
static int seg_box(const double a[3], const double b[3], const double lo[3], const double hi[3])
{
    double t0 = 0, t1 = 1;
    for (int k = 0; k < 3; k++) {
        double d = b[k] - a[k];
        if (d == 0) {
            if (a[k] < lo[k] || a[k] > hi[k]) return 0;
            continue;
        }
        double u = (lo[k] - a[k]) / d, v = (hi[k] - a[k]) / d;
        if (u > v) { double w = u; u = v; v = w; }
        t0 = fmax(t0, u), t1 = fmin(t1, v);
        if (t0 > t1) return 0;
    }
    return 1;
}

static void test_shadow(void)
{
    const table tD = table_D();
    write_ies("d.ies", &tD);
    /* luminaire S = (2, 4, 2.5) over the box [2.5, 3.5] × [3, 5] × [1, 1.5]: on the
     * row y = 4 the floor shadow is x in [2 + 0.5/0.6, 2 + 1.5/0.4] = [2.8333, 5.75]
     * (the bottom face's near edge, the top face's far edge); on the row x = 4,
     * y in [4 − 1/0.4, 4 + 1/0.4] = [1.5, 6.5] (the top face's y edges) */
    const double lo[3] = { 2.5, 3, 1 }, hi[3] = { 3.5, 5, 1.5 }, S[3] = { 2, 4, 2.5 };
    const double e = 1e-4, xa = 2 + 0.5 / 0.6, xb = 5.75, ya = 1.5, yb = 6.5;
    const double row_x[] = { 2.2, 2.6, xa - e, xa + e, 3.5, 4.5, xb - e, xb + e, 6.5, 7.5 };
    const double row_y[] = { 0.5, ya - e, ya + e, 3, 4.2, 5, yb - e, yb + e, 7.5 };
    enum { NX = sizeof row_x / sizeof row_x[0], NY = sizeof row_y / sizeof row_y[0], N = NX + NY };
    double pos[N][3], nrm[N][3];
    for (int i = 0; i < NX; i++) pos[i][0] = row_x[i], pos[i][1] = 4, pos[i][2] = 0;
    for (int i = 0; i < NY; i++) pos[NX + i][0] = 4, pos[NX + i][1] = row_y[i], pos[NX + i][2] = 0;
    for (int i = 0; i < N; i++) nrm[i][0] = nrm[i][1] = 0, nrm[i][2] = 1;
    char *dets = detectors_json(N, (const double (*)[3])pos, (const double (*)[3])nrm);
    const char *path = write_file(
        "shadow.json",
        "{\"room\": {\"size\": [8, 8, 3]}, " BLACK_MATS ", \"faces\": {\"all\": \"black\"}, "
        "\"sources\": [{\"type\": \"photometric\", \"file\": \"d.ies\", \"position\": [2, 4, 2.5]}], "
        "\"obstacles\": [{\"name\": \"box\", \"min\": [2.5, 3, 1], \"max\": [3.5, 5, 1.5], "
        "\"material\": \"black\"}], \"detectors\": %s, \"grids\": ["
        "{\"name\": \"top\", \"obstacle\": \"box\", \"face\": \"z1\", \"count\": [3, 2]}, "
        "{\"name\": \"bottom\", \"obstacle\": \"box\", \"face\": \"z0\", \"count\": [2, 2]}, "
        "{\"name\": \"side\", \"obstacle\": \"box\", \"face\": \"x0\", \"count\": [3, 2]}]}", dets);
    free(dets);
    polmc_result *r = run_scene(path, 2000, 5);
    if (!r) return;
    luminaire L = { { 2, 4, 2.5 }, { 0, 0, -1 }, { 1, 0, 0 }, 1 };
    int shadowed = 0;
    for (int i = 0; i < N; i++) {
        int blocked = seg_box(S, pos[i], lo, hi);
        int want_blocked = i < NX ? (row_x[i] > xa && row_x[i] < xb)
                                  : (row_y[i - NX] > ya && row_y[i - NX] < yb);
        CHECK(blocked == want_blocked, "the test's geometry: point %d blocked %d", i, blocked);
        shadowed += blocked;
        check_direct_only("shadow", r, i, blocked ? 0 : direct_E(&tD, &L, pos[i], nrm[i]));
    }
    CHECK(shadowed == 4 + 5, "%d points in the shadow", shadowed);
    /* the grids on the box: the top and the side facing the luminaire see it whole,
     * the bottom (normal −z) nothing */
    const polmc_run_summary *s = polmc_result_summary(r);
    CHECK(s->grids == 3, "%d grids", s->grids);
    for (int g = 0; g < s->grids && g < 3; g++) {
        const polmc_grid_values *gv = polmc_result_grid(r, g);
        int npts = gv->nu * gv->nv;
        CHECK(npts == (g == 1 ? 4 : 6), "grid %s: %d points", gv->name, npts);
        for (int k = 0; k < npts; k++) {
            const polmc_detector_values *d = polmc_result_detector(r, gv->first_detector + k);
            double want = g == 1 ? 0 : direct_E(&tD, &L, d->position, d->normal);
            CHECK(g == 1 || want > 0, "grid %s point %d should be lit", gv->name, k);
            check_direct_only(gv->name, r, gv->first_detector + k, want);
        }
    }
    polmc_result_free(r);
}

/* ---- 4. identities ----------------------------------------------------------- */

/* Two identities of geometry, in a grey room with specular walls (image
 * chains) and two sources:
 *   a desk as one box ≡ the same desk as two boxes that touch (the shared
 *     face is inside the union, no light reaches it): the same histories,
 *     E equal to 1e-12 (same seed);
 *   a room 5 m long whose last metre is filled by an obstacle (touching
 *     both walls, floor and ceiling) whose x0 face has the material of the
 *     4 m room's wall_x1 ≡ that 4 m room (what lies behind the obstacle,
 *     its wall_x1 specular, is out of every path): within 4 combined SE of
 *     independent seeds. */
static void test_identities(void)
{
    enum { N = 6 };
    const double pos[N][3] = { { 0.4, 0.4, 0 }, { 3.5, 2.5, 0 }, { 1.2, 1.0, 0.75 } /* desk top */,
                               { 2.0, 1.5, 0.8 }, { 0, 1.0, 1.0 }, { 2.5, 3, 1.5 } };
    const double nrm[N][3] = { { 0, 0, 1 }, { 0, 0, 1 }, { 0, 0, 1 },
                               { 0, 0, 1 }, { 1, 0, 0 }, { 0, -1, 0 } };
    char *dets = detectors_json(N, pos, nrm);
    const char *fmt =
        "{\"room\": {\"size\": [%s, 3, 2.5]}, \"materials\": {\"grey\": {\"diffuse_reflectance\": 0.5}, "
        "\"wall\": {\"diffuse_reflectance\": 0.5, \"specular_fraction\": 0.4}, "
        "\"end\": {\"diffuse_reflectance\": 0.7}}, "
        "\"faces\": {\"all\": \"wall\", \"floor\": \"grey\"%s}, "
        "\"sources\": [{\"type\": \"photometric\", \"file\": \"a.ies\", \"position\": [2, 1.5, 2.4]}, "
        "{\"type\": \"disk\", \"center\": [1, 1, 2.5], \"radius\": 0.2, \"flux\": 500}], "
        "\"obstacles\": [%s], \"detectors\": %s, " K1 "}";
    const char *desk = "{\"name\": \"desk\", \"min\": [0.5, 0.5, 0], \"max\": [1.7, 1.3, 0.75], "
                       "\"material\": \"grey\"}";
    const char *halves = "{\"name\": \"d1\", \"min\": [0.5, 0.5, 0], \"max\": [1.1, 1.3, 0.75], "
                         "\"material\": \"grey\"}, {\"name\": \"d2\", \"min\": [1.1, 0.5, 0], "
                         "\"max\": [1.7, 1.3, 0.75], \"material\": \"grey\"}";
    char end[512];
    snprintf(end, sizeof end, "%s, {\"name\": \"end\", \"min\": [4, 0, 0], \"max\": [5, 3, 2.5], "
                              "\"materials\": {\"all\": \"grey\", \"x0\": \"end\"}}", desk);
    struct { const char *what, *name[2], *len[2], *faces[2], *obst[2]; int bitwise, photons; } c[] = {
        { "one box = two touching boxes", { "ident_one.json", "ident_two.json" }, { "4", "4" },
          { "", "" }, { desk, halves }, 1, 20000 },
        { "room end filled by an obstacle = shorter room", { "ident_long.json", "ident_short.json" },
          { "5", "4" }, { "", ", \"wall_x1\": \"end\"" }, { end, desk }, 0, 50000 },
    };
    for (size_t k = 0; k < sizeof c / sizeof c[0]; k++) {
        polmc_result *r[2];
        for (int j = 0; j < 2; j++)
            r[j] = run_scene(write_file(c[k].name[j], fmt, c[k].len[j], c[k].faces[j], c[k].obst[j], dets),
                             (uint64_t)c[k].photons, c[k].bitwise ? 6 : 6 + (uint64_t)j);
        if (r[0] && r[1]) {
            for (int i = 0; i < N; i++) {
                const polmc_detector_values *a = polmc_result_detector(r[0], i);
                const polmc_detector_values *b = polmc_result_detector(r[1], i);
                char w[128];
                if (c[k].bitwise) {
                    CHECK(check_rel(a->E_pol.value, b->E_pol.value, 1e-12, 1e-300) &&
                              check_rel(a->E_sca.value, b->E_sca.value, 1e-12, 1e-300),
                          "%s, point %d: E_pol %.17g vs %.17g, E_sca %.17g vs %.17g", c[k].what,
                          i, a->E_pol.value, b->E_pol.value, a->E_sca.value, b->E_sca.value);
                } else {
                    snprintf(w, sizeof w, "%s, point %d, E_pol", c[k].what, i);
                    check_same(w, a->E_pol, b->E_pol);
                    snprintf(w, sizeof w, "%s, point %d, E_sca", c[k].what, i);
                    check_same(w, a->E_sca, b->E_sca);
                }
            }
            CHECK(check_rel(polmc_result_summary(r[0])->flux, polmc_result_summary(r[1])->flux,
                            1e-15, 0), "%s: flux", c[k].what);
        }
        polmc_result_free(r[0]);
        polmc_result_free(r[1]);
    }
    free(dets);
}

/* Known bug, registered DISABLED (tests/validation/validation.cmake): a
 * zero-thickness black panel lying on a grey floor (a rug) must darken the
 * ceiling above it; the reference engine at 22b5e5d ignores such a panel (the
 * room's face wins the tie at z = 0), giving results identical to the room
 * without it.  Run: test_rooms panel_on_face. */
static void test_panel_on_face(void)
{
    const double pos[1][3] = { { 2, 1.5, 2.5 } }, nrm[1][3] = { { 0, 0, -1 } };
    char *dets = detectors_json(1, pos, nrm);
    const char *fmt =
        "{\"room\": {\"size\": [4, 3, 2.5]}, \"materials\": {\"black\": {\"diffuse_reflectance\": 0}, "
        "\"grey\": {\"diffuse_reflectance\": 0.5}}, \"faces\": {\"all\": \"black\", \"floor\": \"grey\"}, "
        "\"sources\": [{\"type\": \"photometric\", \"file\": \"a.ies\", \"position\": [2, 1.5, 2.4]}]%s, "
        "\"detectors\": %s}";
    polmc_result *rug = run_scene(write_file("rug.json", fmt,
        ", \"obstacles\": [{\"name\": \"rug\", \"min\": [1, 0.5, 0], \"max\": [3, 2.5, 0], "
        "\"material\": \"black\"}]", dets), 20000, 12);
    polmc_result *bare = run_scene(write_file("bare.json", fmt, "", dets), 20000, 13);
    if (rug && bare) {
        polmc_value a = polmc_result_detector(rug, 0)->E_pol, b = polmc_result_detector(bare, 0)->E_pol;
        /* the rug covers the floor's brightest 4 m² of 12: well over half the light */
        CHECK(a.value < 0.6 * b.value, "a black rug on the floor: ceiling E %.6g ± %.2g, bare floor "
              "%.6g ± %.2g", a.value, a.se, b.value, b.se);
    }
    polmc_result_free(rug);
    polmc_result_free(bare);
    free(dets);
}

/* ---- 5. superposition -------------------------------------------------------- */

static void test_superposition(void)
{
    const double pos[6][3] = { { 0.6, 0.5, 0 }, { 3.3, 2.4, 0 }, { 2.0, 1.5, 0.8 },
                               { 0, 1.0, 1.0 }, { 2.5, 3, 1.5 }, { 1.1, 0.9, 0.75 } /* on the desk */ };
    const double nrm[6][3] = { { 0, 0, 1 }, { 0, 0, 1 }, { 0, 0, 1 },
                               { 1, 0, 0 }, { 0, -1, 0 }, { 0, 0, 1 } };
    enum { N = 6 };
    char *dets = detectors_json(N, pos, nrm);
    const char *L1 = "{\"name\": \"L1\", \"type\": \"photometric\", \"file\": \"b.ies\", "
                     "\"position\": [2.8, 1.2, 2.3], \"c0\": [0, 1, 0], \"multiplier\": 1.5}";
    const char *L2 = "{\"name\": \"L2\", \"type\": \"disk\", \"center\": [1, 2, 2.5], "
                     "\"radius\": 0.25, \"flux\": 900}";
    const char *fmt =
        "{\"room\": {\"size\": [4, 3, 2.5]}, \"materials\": {\"grey\": {\"diffuse_reflectance\": 0.5}, "
        "\"wall\": {\"diffuse_reflectance\": 0.6, \"specular_fraction\": 0.3}}, "
        "\"faces\": {\"all\": \"wall\", \"floor\": \"grey\"}, \"sources\": [%s%s%s], "
        "\"obstacles\": [{\"name\": \"desk\", \"min\": [0.5, 0.5, 0], \"max\": [1.7, 1.3, 0.75], "
        "\"material\": \"grey\"}], \"detectors\": %s, " K1 "}";
    polmc_result *both = run_scene(write_file("sum12.json", fmt, L1, ", ", L2, dets), 80000, 8);
    polmc_result *one = run_scene(write_file("sum1.json", fmt, L1, "", "", dets), 50000, 9);
    polmc_result *two = run_scene(write_file("sum2.json", fmt, L2, "", "", dets), 50000, 10);
    if (both && one && two) {
        CHECK(check_rel(polmc_result_summary(both)->flux,
                        polmc_result_summary(one)->flux + polmc_result_summary(two)->flux, 1e-12, 0),
              "flux of L1 + L2");
        for (int i = 0; i < N; i++) {
            const polmc_detector_values *a = polmc_result_detector(both, i);
            const polmc_detector_values *b = polmc_result_detector(one, i);
            const polmc_detector_values *d = polmc_result_detector(two, i);
            char w[96];
            polmc_value sum = { b->E_pol.value + d->E_pol.value, hypot(b->E_pol.se, d->E_pol.se) };
            snprintf(w, sizeof w, "E_pol(L1 + L2) = E_pol(L1) + E_pol(L2), point %d", i);
            check_same(w, a->E_pol, sum);
            polmc_value sums = { b->E_sca.value + d->E_sca.value, hypot(b->E_sca.se, d->E_sca.se) };
            snprintf(w, sizeof w, "E_sca(L1 + L2) = E_sca(L1) + E_sca(L2), point %d", i);
            check_same(w, a->E_sca, sums);
        }
    }
    polmc_result_free(both);
    polmc_result_free(one);
    polmc_result_free(two);
    free(dets);
}

/* ---- 6. polarized luminaires ------------------------------------------------ */

/* |got − want| <= EXACT_TOL·scale (Q, U, V may be 0 where E is not). */
static void check_on_scale(const char *what, int i, double got, double want, double scale)
{
    CHECK(fabs(got - want) <= EXACT_TOL * scale, "%s point %d: %.17g, want %.17g (scale %.6g)", what,
          i, got, want, scale);
}

/* Fresnel reflectances R_s, R_p of a dielectric of index n at incidence cos c. */
static void fresnel_R(double c, double n, double *Rs, double *Rp)
{
    double ct = sqrt(1 - (1 - c * c) / (n * n));
    double rs = (c - n * ct) / (c + n * ct), rp = (n * c - ct) / (n * c + ct);
    *Rs = rs * rs, *Rp = rp * rp;
}

/* A luminaire with stokes (1, q, u, v) about c0 = (cos β, sin β, 0), aimed
 * down, over a black room.  The source frame and a floor detector's frame
 * (reference +x) are the same transport (the smallest rotation taking the
 * nadir to the ray) of c0 and of x, so between them lies the angle from c0
 * to x about −z, +β, for every ray: Q = E(cos 2β·q + sin 2β·u),
 * U = E(−sin 2β·q + cos 2β·u), V = E·v exactly, at every floor point.  On
 * the walls and a tilted detector: V = E·v and Q² + U² = E²(q² + u²) (a
 * turn keeps the degree of polarization).  Then a smooth glass floor
 * (n = 1.5), the rest black, the luminaire fully polarized along c0 = x:
 * a ray reflected at azimuth φ from c0 meets the floor with the polarization
 * at φ to its plane of incidence (the frame's co-polar axis is
 * cos φ·θ̂ − sin φ·φ̂), so it reflects R = A + B·cos 2φ: at Brewster's angle
 * R_p = 0 along c0 (E_pol = 0, Δ = −1), R_s across it (Δ = +1), and between.
 * The scalar twin sees (R_s + R_p)/2. */
static void test_polarized(void)
{
    const table tD = table_D();
    write_ies("d.ies", &tD);
    const double beta = 30 * PI / 180, q = 0.6, u = 0.3, v = 0.5, h = 2.5;
    enum { NF = 8, N = NF + 3 };
    double pos[N][3], nrm[N][3];
    const double gam[NF] = { 0, 7, 18, 33.3, 45, 61, 75, 80 };
    for (int i = 0; i < NF; i++) {
        double r = h * tan(gam[i] * PI / 180), phi = 0.9 * i + 0.2;
        pos[i][0] = 20 + r * cos(phi), pos[i][1] = 20 + r * sin(phi), pos[i][2] = 0;
        nrm[i][0] = nrm[i][1] = 0, nrm[i][2] = 1;
    }
    const double others[3][2][3] = { { { 0, 23, 1.2 }, { 1, 0, 0 } },
                                     { { 26, 40, 0.5 }, { 0, -1, 0 } },
                                     { { 17, 22, 1.0 }, { 0.48, -0.6, 0.64 } } };
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) pos[NF + i][k] = others[i][0][k], nrm[NF + i][k] = others[i][1][k];
    char *dets = detectors_json(N, (const double (*)[3])pos, (const double (*)[3])nrm);
    const char *path = write_file(
        "polarized.json",
        "{\"room\": {\"size\": [40, 40, 3]}, " BLACK_MATS ", \"faces\": {\"all\": \"black\"}, "
        "\"sources\": [{\"name\": \"P\", \"type\": \"photometric\", \"file\": \"d.ies\", "
        "\"position\": [20, 20, 2.5], \"c0\": [%.17g, %.17g, 0], \"stokes\": [1, %g, %g, %g]}], "
        "\"detectors\": %s}", cos(beta), sin(beta), q, u, v, dets);
    free(dets);
    const luminaire L = { { 20, 20, 2.5 }, { 0, 0, -1 }, { cos(beta), sin(beta), 0 }, 1 };
    polmc_result *r = run_scene(path, 2000, 11);
    if (r) {
        double c2 = cos(2 * beta), s2 = sin(2 * beta);
        for (int i = 0; i < N; i++) {
            const polmc_detector_values *d = polmc_result_detector(r, i);
            double E = direct_E(&tD, &L, pos[i], nrm[i]);
            CHECK(E > 0, "point %d: the test wants light there", i);
            check_direct_only("polarized luminaire", r, i, E);
            check_on_scale("polarized luminaire, V", i, d->S_V.value, E * v, E);
            if (i < NF) {
                check_on_scale("polarized luminaire, Q on the floor", i, d->S_Q.value, E * (c2 * q + s2 * u), E);
                check_on_scale("polarized luminaire, U on the floor", i, d->S_U.value, E * (c2 * u - s2 * q), E);
            } else {
                double lin = hypot(d->S_Q.value, d->S_U.value);
                check_on_scale("polarized luminaire, |Q + iU| off the floor", i, lin, E * hypot(q, u), E);
            }
        }
        polmc_result_free(r);
    }

    /* Brewster's angle on a glass floor */
    const double n = 1.5, tb = atan(n), zd = 1.0, X = (h + zd) * n;
    const double az[3] = { 0, 90, 45 };
    for (int i = 0; i < 3; i++) {
        double a = az[i] * PI / 180;
        pos[i][0] = 10 + X * cos(a), pos[i][1] = 20 + X * sin(a), pos[i][2] = zd;
        nrm[i][0] = nrm[i][1] = 0, nrm[i][2] = -1;
    }
    dets = detectors_json(3, (const double (*)[3])pos, (const double (*)[3])nrm);
    path = write_file(
        "brewster.json",
        "{\"room\": {\"size\": [40, 40, 3]}, \"materials\": {\"black\": {\"diffuse_reflectance\": 0}, "
        "\"glass\": {\"diffuse_reflectance\": 0, \"specular_fraction\": 1, \"ior\": 1.5}}, "
        "\"faces\": {\"all\": \"black\", \"floor\": \"glass\"}, "
        "\"sources\": [{\"name\": \"P\", \"type\": \"photometric\", \"file\": \"d.ies\", "
        "\"position\": [10, 20, 2.5], \"stokes\": [1, 1, 0, 0]}], \"detectors\": %s, " K1 "}", dets);
    free(dets);
    r = run_scene(path, 2000, 12);
    if (r) {
        double Rs, Rp, D2 = X * X + (h + zd) * (h + zd), cosd = (h + zd) / sqrt(D2);
        fresnel_R(cos(tb), n, &Rs, &Rp);
        CHECK(Rp < 1e-30 && Rs > 0.1, "the test's Brewster angle: R_p = %g, R_s = %g", Rp, Rs);
        double G = intensity(&tD, 0, tb * 180 / PI) * cosd / D2;
        for (int i = 0; i < 3; i++) {
            const polmc_detector_values *d = polmc_result_detector(r, i);
            double c2p = cos(2 * az[i] * PI / 180);
            double want = G * (0.5 * (Rs + Rp) + 0.5 * (Rp - Rs) * c2p), want_sca = G * 0.5 * (Rs + Rp);
            check_on_scale("Brewster, E_pol", i, d->E_pol.value, want, want_sca);
            check_exact("Brewster, E_sca", i, d->E_sca.value, want_sca);
            check_on_scale("Brewster, delta", i, d->delta.value, want / want_sca - 1, 1);
        }
        polmc_result_free(r);
    }
}

/* ---- main ------------------------------------------------------------------- */

static void remove_tmpdir(void)
{
    static const char *const files[] = {
        "a.ies", "b.ies", "q.ies", "d.ies", "point_a.json", "oriented0.json", "oriented1.json",
        "oriented2.json", "oriented3.json", "flux_a.json", "flux_b.json", "flux_ab.json", "flux_grey.json", "shadow.json",
        "ident_one.json", "ident_two.json", "ident_long.json", "ident_short.json", "rug.json",
        "bare.json",
        "sum12.json", "sum1.json", "sum2.json",
    };
    char p[512];
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        snprintf(p, sizeof p, "%s/%s", tmpdir, files[i]);
        unlink(p);
    }
    rmdir(tmpdir);
}

int main(int argc, char **argv)
{
    const char *base = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/polmc_rooms_XXXXXX", base && base[0] ? base : "/tmp");
    if (!mkdtemp(tmpdir)) {
        perror("mkdtemp");
        return 1;
    }
    static const struct { const char *name; void (*fn)(void); } tests[] = {
        { "point, rotational", test_point_rotational }, { "point, oriented", test_point_oriented },
        { "flux", test_flux }, { "shadow", test_shadow }, { "identities", test_identities },
        { "superposition", test_superposition }, { "polarized", test_polarized },
    };
    int known_bug = argc > 1 && strcmp(argv[1], "panel_on_face") == 0;
    int opencl = argc > 1 && strcmp(argv[1], "opencl") == 0;
    if (opencl) {
        int ndev = 0;
        polmc_free(polmc_devices_text(&ndev));
        if (ndev <= 0) {
            printf("SKIP: no OpenCL device\n");
            rmdir(tmpdir);
            return 77;
        }
        ENGINE = "opencl";
        EXACT_TOL = 1e-5;
    }
    if (known_bug) {
        const table tA = table_A();
        write_ies("a.ies", &tA);
        test_panel_on_face();
    }
    for (size_t i = 0; !known_bug && i < sizeof tests / sizeof tests[0]; i++) {
        if (opencl && (tests[i].fn == test_identities || tests[i].fn == test_superposition)) continue;
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        tests[i].fn();
        clock_gettime(CLOCK_MONOTONIC, &t1);
        printf("%-20s %.2f s\n", tests[i].name,
               (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec));
    }
    if (!getenv("POLMC_TEST_KEEP")) remove_tmpdir();
    return check_finish("test_rooms");
}
