/* Calculation grids (docs/USER_GUIDE.md "Work-plane grids", METHOD §8.2).
 *
 * 1. Generation, exactly: point counts and coordinates for the spacing and
 *    the count forms, margins, a spacing that divides the width only up to
 *    rounding, grids on all six faces (points on the face, inward normals),
 *    planes along x and y, several grids (their first detectors), names
 *    NAME[i,j] in the order j·nx + i after the scene's own detectors, the
 *    effective scene (defaults written out, null dropped) and --set.
 * 2. Bad grids: one case per rule, each rejected with a one-line message
 *    naming the field.
 * 3. Summaries of a run (reference engine, fixed seeds):
 *    - E_avg is the mean of its points' E (the same histories: to rounding);
 *    - the SEs of E_avg, U0, U1 and Δ(E_avg) equal a two-pass batch-means
 *      computation made here from the batch sums (to 1e-9);
 *    - uniform grid: four floor points symmetric about the source's axis in
 *      a square room have the same E in expectation, so U0 = 1; E_min is the
 *      least of four noisy values, biased low by about one SE(U0), so the
 *      test asks 1 − U0 ≤ 4 SE(U0).  Each point's deviation from the mean
 *      has the SE that SE(U0) estimates (from ≥ 32 batches: a t variable
 *      with ≥ 31 degrees of freedom), so by the union bound over the four
 *      points it fails by chance with probability ≤ 4 · P(t31 > 4) ≈ 7e-4;
 *    - and the same criterion fails on a grid that is not uniform (it can fail).
 * 4. --target-delta-se (polmc_run): stops with stop_reason target_delta_se,
 *    after ≥ 1000 histories, with every defined SE(Δ) ≤ S, though a detector
 *    that sees nothing (Δ undefined) is in the scene; with --target-rse as
 *    well, both hold at the stop.  Deterministic given the seed.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "stats/batch.h"
#include "check.h"
#include "stats/grid.h"
#include "scale/runner.h"
#include "scene/scene_json.h"

/* A 6 × 4 × 3 m room; EXTRA is spliced in after "source" (detectors, grids). */
#define ROOM(EXTRA)                                                                       \
    "{\"room\": {\"size\": [6, 4, 3]},"                                                   \
    " \"materials\": {\"w\": {\"diffuse_reflectance\": 0.5, \"specular_fraction\": 0.3}}," \
    " \"faces\": {\"all\": \"w\"},"                                                       \
    " \"source\": {\"center\": [3, 2, 3], \"radius\": 0.3}, " EXTRA "}"

static cJSON *parse(const char *text)
{
    char err[512];
    cJSON *root = polmc_scene_parse(text, strlen(text), "test", err, sizeof err);
    if (!root) printf("parse: %s\n", err);
    return root;
}

/* Builds text; 0 on success (else prints why). */
static int build(const char *text, polmc_scene *s)
{
    char err[512];
    cJSON *root = parse(text);
    int rc = root ? polmc_scene_build(root, s, err, sizeof err) : -1;
    if (root && rc) printf("build: %s\n", err);
    cJSON_Delete(root);
    return rc;
}

static int near(double a, double b) { return fabs(a - b) <= 1e-12 * fmax(1, fabs(b)); }

/* Every point of grid g against its closed form: u_i = lo_u + (i + ½)·w_u/nx. */
static void check_points(const polmc_scene *s, int g, const char *name, int nx, int ny, int axis,
                         double offset, double ulo, double uhi, double vlo, double vhi,
                         const double normal[3], int first)
{
    const polmc_grid *gr = &s->grid[g];
    CHECK(!strcmp(gr->name, name), "grid %d name '%s', expected '%s'", g, gr->name, name);
    CHECK(gr->nx == nx && gr->ny == ny, "%s: %d x %d points, expected %d x %d", name, gr->nx,
          gr->ny, nx, ny);
    CHECK(gr->first == first, "%s: first detector %d, expected %d", name, gr->first, first);
    CHECK(gr->axis == axis, "%s: axis %d, expected %d", name, gr->axis, axis);
    if (gr->nx != nx || gr->ny != ny || gr->first != first) return;
    int u = axis == 0 ? 1 : 0, v = axis == 2 ? 1 : 2, bad = 0;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            const polmc_detector *d = &s->det[first + j * nx + i];
            char want[80];
            snprintf(want, sizeof want, "%s[%d,%d]", name, i, j);
            double pu = ulo + (i + 0.5) * (uhi - ulo) / nx, pv = vlo + (j + 0.5) * (vhi - vlo) / ny;
            if (strcmp(d->name, want) || !near(d->pos[axis], offset) || !near(d->pos[u], pu) ||
                !near(d->pos[v], pv) || d->normal[0] != normal[0] || d->normal[1] != normal[1] ||
                d->normal[2] != normal[2] || polmc_scene_grid_of(s, first + j * nx + i) != g) {
                if (bad++ < 3)
                    printf("  %s point (%d,%d): '%s' at (%.17g, %.17g, %.17g) n (%g, %g, %g); "
                           "expected '%s' with %c = %.17g, %c = %.17g\n",
                           name, i, j, d->name, d->pos[0], d->pos[1], d->pos[2], d->normal[0],
                           d->normal[1], d->normal[2], want, "xyz"[u], pu, "xyz"[v], pv);
            }
        }
    CHECK(bad == 0, "%s: %d points misplaced or misnamed", name, bad);
}

static void test_generation(void)
{
    polmc_scene s;
    const double up[3] = { 0, 0, 1 };
    /* spacing: 5 × 3 m after the margin, 0.5 m cells: 10 × 6, at 0.75, 1.25, …
     * after the scene's own detector */
    if (build(ROOM("\"detectors\": [{\"name\": \"p\", \"position\": [1, 1, 0], \"normal\": [0, 0, 1]}],"
                   "\"grids\": [{\"name\": \"wp\", \"plane\": {\"axis\": \"z\", \"offset\": 0.8},"
                   " \"spacing\": [0.5, 0.5], \"margin\": 0.5}]"), &s) == 0) {
        CHECK(s.ndet == 61 && s.ngrid == 1, "ndet %d ngrid %d", s.ndet, s.ngrid);
        check_points(&s, 0, "wp", 10, 6, 2, 0.8, 0.5, 5.5, 0.5, 3.5, up, 1);
        CHECK(near(s.det[1].pos[0], 0.75) && near(s.det[1].pos[1], 0.75) &&
              near(s.det[60].pos[0], 5.25) && near(s.det[60].pos[1], 3.25),
              "corners (%g, %g), (%g, %g)", s.det[1].pos[0], s.det[1].pos[1], s.det[60].pos[0],
              s.det[60].pos[1]);
        CHECK(!strcmp(s.det[0].name, "p") && polmc_scene_grid_of(&s, 0) == -1,
              "the scene's own detector comes first");
        polmc_scene_free(&s);
    } else CHECK(0, "spacing form");
    /* a spacing that does not divide: 5/0.7 → 8 cells of 0.625 m; 3/0.7 → 5 of 0.6 */
    if (build(ROOM("\"grids\": [{\"plane\": {\"axis\": \"z\", \"offset\": 0},"
                   " \"spacing\": [0.7, 0.7], \"margin\": 0.5}]"), &s) == 0) {
        check_points(&s, 0, "g1", 8, 5, 2, 0, 0.5, 5.5, 0.5, 3.5, up, 0);
        CHECK(near(s.det[0].pos[0], 0.8125) && near(s.det[1].pos[0], 1.4375), "x %.17g %.17g",
              s.det[0].pos[0], s.det[1].pos[0]);
        polmc_scene_free(&s);
    } else CHECK(0, "uneven spacing");
    /* rounding: 6/0.3 and 4/0.2 are 20.000000000000004 and 20 in floating point:
     * 20 cells each, not 21 */
    if (build(ROOM("\"grids\": [{\"name\": \"r\", \"plane\": {\"axis\": \"z\", \"offset\": 1},"
                   " \"spacing\": [0.3, 0.2]}]"), &s) == 0) {
        check_points(&s, 0, "r", 20, 20, 2, 1, 0, 6, 0, 4, up, 0);
        polmc_scene_free(&s);
    } else CHECK(0, "spacing with rounding");
    /* count: 12 × 8, no margin: 0.25, 0.75, … */
    if (build(ROOM("\"grids\": [{\"name\": \"c\", \"plane\": {\"axis\": \"z\", \"offset\": 0.8},"
                   " \"count\": [12, 8]}]"), &s) == 0) {
        check_points(&s, 0, "c", 12, 8, 2, 0.8, 0, 6, 0, 4, up, 0);
        CHECK(near(s.det[13].pos[0], 0.75) && near(s.det[13].pos[1], 0.75), "c[1,1] at (%g, %g)",
              s.det[13].pos[0], s.det[13].pos[1]);
        polmc_scene_free(&s);
    } else CHECK(0, "count form");
    /* the six faces, count [2, 3], margin 0.5, in one scene (first detectors 0, 6, …) */
    if (build(ROOM("\"grids\": ["
                   "{\"name\": \"x0\", \"face\": \"wall_x0\", \"count\": [2, 3], \"margin\": 0.5},"
                   "{\"name\": \"x1\", \"face\": \"wall_x1\", \"count\": [2, 3], \"margin\": 0.5},"
                   "{\"name\": \"y0\", \"face\": \"wall_y0\", \"count\": [2, 3], \"margin\": 0.5},"
                   "{\"name\": \"y1\", \"face\": \"wall_y1\", \"count\": [2, 3], \"margin\": 0.5},"
                   "{\"name\": \"fl\", \"face\": \"floor\", \"count\": [2, 3], \"margin\": 0.5},"
                   "{\"name\": \"ce\", \"face\": \"ceiling\", \"count\": [2, 3], \"margin\": 0.5}]"),
              &s) == 0) {
        static const double n[6][3] = { { 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 },
                                        { 0, -1, 0 }, { 0, 0, 1 }, { 0, 0, -1 } };
        static const char *const nm[6] = { "x0", "x1", "y0", "y1", "fl", "ce" };
        const double L[3] = { 6, 4, 3 };
        CHECK(s.ngrid == 6 && s.ndet == 36, "ngrid %d ndet %d", s.ngrid, s.ndet);
        for (int f = 0; f < 6 && s.ngrid == 6; f++) {
            int k = f / 2, u = k == 0 ? 1 : 0, v = k == 2 ? 1 : 2;
            check_points(&s, f, nm[f], 2, 3, k, f % 2 ? L[k] : 0, 0.5, L[u] - 0.5, 0.5,
                         L[v] - 0.5, n[f], 6 * f);
            CHECK(s.grid[f].face == f, "%s: face %d", nm[f], s.grid[f].face);
        }
        /* wall_x0, exactly: y = 0.5 + 1.5 (i + ½), z = 0.5 + (2/3)(j + ½) */
        CHECK(near(s.det[5].pos[0], 0) && near(s.det[5].pos[1], 2.75) &&
              near(s.det[5].pos[2], 0.5 + 2.5 * 2 / 3.0), "x0[1,2] at (%g, %g, %g)",
              s.det[5].pos[0], s.det[5].pos[1], s.det[5].pos[2]);
        polmc_scene_free(&s);
    } else CHECK(0, "six faces");
    /* planes along x and y, a normal given; detectors: [] is allowed with grids */
    if (build(ROOM("\"detectors\": [], \"grids\": ["
                   "{\"name\": \"px\", \"plane\": {\"axis\": \"x\", \"offset\": 2}, \"count\": [4, 3],"
                   " \"normal\": [-1, 0, 0]},"
                   "{\"name\": \"py\", \"plane\": {\"axis\": \"y\", \"offset\": 4}, \"count\": [3, 1],"
                   " \"margin\": 1}]"), &s) == 0) {
        const double mx[3] = { -1, 0, 0 }, py[3] = { 0, 1, 0 };
        check_points(&s, 0, "px", 4, 3, 0, 2, 0, 4, 0, 3, mx, 0);
        check_points(&s, 1, "py", 3, 1, 1, 4, 1, 5, 1, 2, py, 12);
        polmc_scene_free(&s);
    } else CHECK(0, "planes along x and y");
}

/* polmc scene: defaults written out, null dropped, --set, the round trip. */
static void test_tree(void)
{
    char err[512];
    cJSON *root = parse(ROOM("\"grids\": [{\"plane\": {\"axis\": \"z\", \"offset\": 0.8},"
                             " \"spacing\": [0.5, 0.5]}, {\"face\": \"ceiling\", \"count\": [2, 2]}]"));
    if (!root) {
        CHECK(0, "parse");
        return;
    }
    polmc_scene_fill_defaults(root);
    char *text = cJSON_PrintUnformatted(root);
    CHECK(strstr(text, "\"name\":\"g1\"") && strstr(text, "\"name\":\"g2\"") &&
          strstr(text, "\"margin\":0") && strstr(text, "\"normal\":[0,0,1]") &&
          strstr(text, "\"normal\":[0,0,-1]"),
          "defaults not written out: %s", text);
    free(text);
    polmc_scene a, b;
    CHECK(polmc_scene_set(root, "grids[0].spacing=[0.25,0.25]", err, sizeof err) == 0, "%s", err);
    CHECK(polmc_scene_build(root, &a, err, sizeof err) == 0, "%s", err);
    CHECK(a.grid[0].nx == 24 && a.grid[0].ny == 16 && a.ndet == 24 * 16 + 4, "--set spacing: %d x %d",
          a.grid[0].nx, a.grid[0].ny);
    /* the round trip that `polmc scene` promises */
    text = cJSON_PrintUnformatted(root);
    cJSON *back = parse(text);
    CHECK(back && polmc_scene_build(back, &b, err, sizeof err) == 0 && polmc_scene_equal(&a, &b),
          "the printed scene builds to another scene: %s", text);
    polmc_scene_free(&b);
    free(text);
    cJSON_Delete(back);
    polmc_scene_free(&a);
    /* switching forms: null stands for absent, and the effective scene drops it */
    CHECK(polmc_scene_set(root, "grids[0].spacing=null", err, sizeof err) == 0 &&
          polmc_scene_set(root, "grids[0].count=[3,2]", err, sizeof err) == 0, "%s", err);
    CHECK(polmc_scene_build(root, &a, err, sizeof err) == 0 && a.grid[0].nx == 3 && a.grid[0].ny == 2,
          "count after spacing=null: %s", err);
    polmc_scene_free(&a);
    polmc_scene_fill_defaults(root);
    text = cJSON_PrintUnformatted(root);
    CHECK(!strstr(text, "\"spacing\""), "null spacing left in the effective scene: %s", text);
    free(text);
    /* a changed grid is a different scene */
    polmc_scene_build(root, &a, err, sizeof err);
    polmc_scene_set(root, "grids[1].margin=0.1", err, sizeof err);
    polmc_scene_build(root, &b, err, sizeof err);
    CHECK(!polmc_scene_equal(&a, &b), "scene_equal ignores the grids");
    polmc_scene_free(&a);
    polmc_scene_free(&b);
    cJSON_Delete(root);
}

typedef struct {
    const char *extra;   /* after "source" */
    const char *want;    /* a substring of the message */
} bad_case;

#define WP "\"plane\": {\"axis\": \"z\", \"offset\": 0.8}"
#define DET "\"detectors\": [{\"name\": \"p\", \"position\": [1, 1, 0], \"normal\": [0, 0, 1]}]"

static const bad_case bad[] = {
    { "\"grids\": [{" WP ", \"spacing\": [0.5, 0.5], \"margin\": 2}]",
      "grids[0].margin: leaves no area: the plane is 6 x 4 m, a margin must be < 2 (got 2)" },
    { "\"grids\": [{" WP ", \"spacing\": [0.5, 0.5], \"margin\": -0.1}]",
      "grids[0].margin: must be >= 0 (got -0.1)" },
    { "\"grids\": [{\"plane\": {\"axis\": \"z\", \"offset\": 3.5}, \"count\": [2, 2]}]",
      "grids[0].plane.offset: outside the room (z = 3.5 is not in [0, 3])" },
    { "\"grids\": [{\"plane\": {\"axis\": \"x\", \"offset\": -1}, \"count\": [2, 2]}]",
      "grids[0].plane.offset: outside the room (x = -1 is not in [0, 6])" },
    { "\"grids\": [{\"plane\": {\"axis\": \"w\", \"offset\": 1}, \"count\": [2, 2]}]",
      "grids[0].plane.axis: must be \"x\", \"y\" or \"z\" (got \"w\")" },
    { "\"grids\": [{\"plane\": {\"offset\": 1}, \"count\": [2, 2]}]", "grids[0].plane.axis: missing" },
    { "\"grids\": [{\"plane\": {\"axis\": \"z\"}, \"count\": [2, 2]}]", "grids[0].plane.offset: missing" },
    { "\"grids\": [{\"plane\": 0.8, \"count\": [2, 2]}]", "grids[0].plane: must be an object" },
    { "\"grids\": [{" WP ", \"count\": [0, 2]}]", "grids[0].count[0]: must be >= 1 (got 0)" },
    { "\"grids\": [{" WP ", \"count\": [2, -3]}]", "grids[0].count[1]: must be >= 1 (got -3)" },
    { "\"grids\": [{" WP ", \"count\": [2.5, 2]}]", "grids[0].count[0]: must be an integer (got 2.5)" },
    { "\"grids\": [{" WP ", \"spacing\": [0, 0.5]}]", "grids[0].spacing[0]: must be > 0 (got 0)" },
    { "\"grids\": [{" WP ", \"spacing\": [0.5, -1]}]", "grids[0].spacing[1]: must be > 0 (got -1)" },
    { "\"grids\": [{" WP ", \"spacing\": [0.5]}]",
      "grids[0].spacing: must be an array of 2 numbers, [dx, dy] in m (got 1 element)" },
    { "\"grids\": [{" WP ", \"spacing\": 0.5}]",
      "grids[0].spacing: must be an array of 2 numbers, [dx, dy] in m (got a number)" },
    { "\"grids\": [{" WP ", \"count\": [\"3\", 2]}]", "grids[0].count[0]: must be a number (got a string)" },
    { "\"grids\": [{" WP ", \"spacing\": [0.5, 0.5], \"count\": [2, 2]}]",
      "grids[0].count: not allowed together with \"spacing\"" },
    { "\"grids\": [{" WP "}]", "grids[0].spacing: missing (give \"spacing\": [dx, dy] in m, or \"count\"" },
    { "\"grids\": [{" WP ", \"face\": \"floor\", \"count\": [2, 2]}]",
      "grids[0].plane: not allowed together with \"face\"" },
    { "\"grids\": [{\"count\": [2, 2]}]", "grids[0].plane: missing (give \"plane\"" },
    { "\"grids\": [{\"face\": \"flor\", \"count\": [2, 2]}]",
      "grids[0].face: unknown face 'flor' (did you mean 'floor'?)" },
    { "\"grids\": [{\"face\": 4, \"count\": [2, 2]}]", "grids[0].face: must be a string naming a face" },
    { "\"grids\": [{" WP ", \"count\": [2, 2], \"spacng\": [1, 1]}]",
      "grids[0].spacng: unknown key (did you mean 'spacing'?)" },
    { "\"grids\": [{\"plane\": {\"axis\": \"z\", \"ofset\": 1}, \"count\": [2, 2]}]",
      "grids[0].plane.ofset: unknown key (did you mean 'offset'?)" },
    { "\"grids\": [{" WP ", \"count\": [2, 2], \"normal\": [0, 0, 2]}]",
      "grids[0].normal: must be a unit vector" },
    { "\"grids\": [{" WP ", \"count\": [64, 65]}]",
      "grids[0].count: 64 x 65 = 4160 points make 4160 detectors with the 0 before (at most 4096)" },
    { DET ", \"grids\": [{" WP ", \"count\": [64, 32]}, {\"face\": \"floor\", \"count\": [64, 32]}]",
      "grids[1].count: 64 x 32 = 2048 points make 4097 detectors with the 2049 before (at most 4096)" },
    { "\"grids\": [{" WP ", \"spacing\": [0.001, 0.5]}]",
      "grids[0].spacing: 0.001 m cells over 6 m make 6000 points along x (at most 4096 in all)" },
    { "\"grids\": [{" WP ", \"count\": [5000, 1]}]", "grids[0].count[0]: must be <= 4096 (got 5000)" },
    { "\"grids\": [{\"name\": \"a\", " WP ", \"count\": [2, 2]}, {\"name\": \"a\", \"face\": \"floor\","
      " \"count\": [2, 2]}]",
      "grids[1].name: duplicate grid name 'a' (also grids[0])" },
    { DET ", \"grids\": [{\"name\": \"p\", " WP ", \"count\": [2, 2]}]",
      "grids[0].name: 'p' is also the name of detectors[0]" },
    { "\"detectors\": [{\"name\": \"wp[1,0]\", \"position\": [1, 1, 0], \"normal\": [0, 0, 1]}],"
      " \"grids\": [{\"name\": \"wp\", " WP ", \"count\": [2, 2]}]",
      "detectors[0].name: 'wp[1,0]' is also the name of a point of grids[0]" },
    { "\"grids\": [{\"name\": \"work plane\", " WP ", \"count\": [2, 2]}]",
      "grids[0].name: 'work plane': only letters, digits, '_', '-' and '.'" },
    { "\"grids\": [{\"name\": \"\", " WP ", \"count\": [2, 2]}]", "grids[0].name: name must not be empty" },
    { "\"grids\": [{\"name\": \"abcdefghijabcdefghijabcdefghijabcdefghijabcdefghijabcdefgh\", " WP
      ", \"count\": [20, 20]}]",
      "grids[0].name: too long for its point names" },
    { "\"grids\": [{\"name\": 7, " WP ", \"count\": [2, 2]}]", "grids[0].name: must be a string" },
    { "\"grids\": []", "grids: must not be empty" },
    { "\"grids\": {\"name\": \"a\"}", "grids: must be an array (got an object)" },
    { "\"grids\": [3]", "grids[0]: must be an object (got a number)" },
    { "\"estimator\": {}", "detectors: missing (give detectors, grids or both)" },
    { "\"detectors\": []", "detectors: must not be empty" },
};

static void test_bad(void)
{
    int n = (int)(sizeof bad / sizeof bad[0]);
    for (int i = 0; i < n; i++) {
        char text[4096], err[512] = "";
        snprintf(text, sizeof text, ROOM("%s"), bad[i].extra);
        cJSON *root = parse(text);
        if (!root) {
            CHECK(0, "case %d does not parse", i);
            continue;
        }
        polmc_scene s;
        int rc = polmc_scene_build(root, &s, err, sizeof err);
        CHECK(rc != 0 && strstr(err, bad[i].want) && !strchr(err, '\n') && s.det == NULL &&
                  s.grid == NULL,
              "case %d: %s\n  expected '%s'\n  got      '%s'", i, bad[i].extra, bad[i].want,
              rc ? err : "(accepted)");
        if (rc == 0) polmc_scene_free(&s);
        cJSON_Delete(root);
    }
    printf("%d bad grids checked\n", n);
}

/* ---- summaries ------------------------------------------------------------ */

/* θ_b of the grid's channels over batch b, written out here independently of
 * host/stats/grid.c: what ∈ {avg, u0, u1, delta}. */
static double theta(const double *sum, double n, const polmc_grid *g, int chan, int min_at,
                    int max_at, int what)
{
    double a = 0, sp = 0, ss = 0;
    int npts = g->nx * g->ny;
    for (int k = 0; k < npts; k++) {
        a += sum[polmc_chan_det(g->first + k, chan)];
        sp += sum[polmc_chan_det(g->first + k, POLMC_D_TOT_POL)];
        ss += sum[polmc_chan_det(g->first + k, POLMC_D_TOT_SCA)];
    }
    double emin = sum[polmc_chan_det(min_at, chan)], emax = sum[polmc_chan_det(max_at, chan)];
    switch (what) {
    case 0: return a / (n * npts);
    case 1: return emin / (a / npts);
    case 2: return emin / emax;
    default: return sp / ss - 1;
    }
}

/* Two passes over the batches: the totals, then Σ (n_b/N)² (θ_b − θ)². */
static double two_pass_se(const polmc_batches *b, const polmc_grid *g, int chan, int min_at,
                          int max_at, int what)
{
    double *tot = calloc((size_t)b->nchan, sizeof *tot), N = 0;
    for (int k = 0; k < b->nbatch; k++) {
        for (int c = 0; c < b->nchan; c++) tot[c] += b->sum[(size_t)k * (size_t)b->nchan + c];
        N += (double)b->n[k];
    }
    double th = theta(tot, N, g, chan, min_at, max_at, what), acc = 0;
    for (int k = 0; k < b->nbatch; k++) {
        double d = (double)b->n[k] / N *
                   (theta(b->sum + (size_t)k * (size_t)b->nchan, (double)b->n[k], g, chan, min_at,
                          max_at, what) - th);
        acc += d * d;
    }
    free(tot);
    return sqrt(acc * b->nbatch / (b->nbatch - 1));
}

static int run_ref(const polmc_scene *s, uint64_t n, uint64_t seed, double target_rse,
                   double target_dse, polmc_results *r)
{
    polmc_engine e = polmc_engine_reference();
    /* the time limit: a target rule that never stops the run fails the test, not hangs it */
    polmc_run_config c = { n, seed, 120, target_rse, NULL, NULL, 0, target_dse, NULL, NULL, NULL, 0 };
    char err[256];
    int rc = polmc_run(s, &e, &c, r, err, sizeof err);
    if (rc) printf("run: %s\n", err);
    return rc;
}

static void test_summaries(void)
{
    polmc_scene s;
    if (build(ROOM("\"detectors\": [{\"name\": \"p\", \"position\": [1, 1, 0], \"normal\": [0, 0, 1]}],"
                   "\"grids\": [{\"name\": \"wp\", " WP ", \"count\": [6, 4], \"margin\": 0.5},"
                   " {\"name\": \"w\", \"face\": \"wall_y0\", \"count\": [3, 2]}],"
                   "\"estimator\": {\"image_order\": 1}"), &s)) {
        CHECK(0, "summary scene");
        return;
    }
    polmc_results r;
    if (run_ref(&s, 6400, 11, 0, 0, &r)) {
        CHECK(0, "run");
        polmc_scene_free(&s);
        return;
    }
    CHECK(r.nbatch >= POLMC_BATCH_MIN && r.batches, "%d batches", r.nbatch);
    for (int g = 0; g < s.ngrid && r.batches; g++) {
        const polmc_grid *gr = &s.grid[g];
        polmc_grid_summary m;
        polmc_grid_summarize(&s, &r, g, &m);
        int npts = gr->nx * gr->ny;
        for (int pol = 1; pol >= 0; pol--) {
            const polmc_grid_stats *o = pol ? &m.pol : &m.sca;
            int chan = pol ? POLMC_D_TOT_POL : POLMC_D_TOT_SCA;
            double mean = 0, lo = INFINITY, hi = -INFINITY;
            for (int k = 0; k < npts; k++) {
                const polmc_det_result *d = &r.det[gr->first + k];
                double E = pol ? d->E_pol.mean : d->E_sca.mean;
                mean += E / npts;
                lo = fmin(lo, E);
                hi = fmax(hi, E);
            }
            const polmc_det_result *dmin = &r.det[o->min_at], *dmax = &r.det[o->max_at];
            CHECK(check_rel(o->avg.mean, mean, 1e-12, 0), "%s %s: E_avg %.17g, mean of points %.17g",
                  gr->name, pol ? "pol" : "sca", o->avg.mean, mean);
            CHECK(o->min.mean == lo && o->max.mean == hi &&
                      o->min.se == (pol ? dmin->E_pol.se : dmin->E_sca.se) &&
                      o->max.se == (pol ? dmax->E_pol.se : dmax->E_sca.se) &&
                      polmc_scene_grid_of(&s, o->min_at) == g && polmc_scene_grid_of(&s, o->max_at) == g,
                  "%s: E_min/E_max wrong", gr->name);
            CHECK(check_rel(o->u0.mean, lo / o->avg.mean, 1e-12, 0) &&
                      check_rel(o->u1.mean, lo / hi, 1e-12, 0),
                  "%s: U0 %.17g U1 %.17g", gr->name, o->u0.mean, o->u1.mean);
            double se[3] = { two_pass_se(r.batches, gr, chan, o->min_at, o->max_at, 0),
                             two_pass_se(r.batches, gr, chan, o->min_at, o->max_at, 1),
                             two_pass_se(r.batches, gr, chan, o->min_at, o->max_at, 2) };
            CHECK(check_rel(o->avg.se, se[0], 1e-9, 0) && check_rel(o->u0.se, se[1], 1e-9, 0) &&
                      check_rel(o->u1.se, se[2], 1e-9, 0) && se[1] > 0,
                  "%s %s: SEs E_avg %.10g/%.10g U0 %.10g/%.10g U1 %.10g/%.10g", gr->name,
                  pol ? "pol" : "sca", o->avg.se, se[0], o->u0.se, se[1], o->u1.se, se[2]);
            if (g == 0 && pol)
                printf("wp: E_avg %.5g ± %.2g, U0 %.4f ± %.4f, U1 %.4f ± %.4f\n", o->avg.mean,
                       o->avg.se, o->u0.mean, o->u0.se, o->u1.mean, o->u1.se);
        }
        double dse = two_pass_se(r.batches, gr, 0, gr->first, gr->first, 3);
        CHECK(check_rel(m.delta.mean, m.pol.avg.mean / m.sca.avg.mean - 1, 1e-9, 1e-15) &&
                  check_rel(m.delta.se, dse, 1e-9, 0) && dse > 0,
              "%s: delta %.10g ± %.10g, two-pass SE %.10g", gr->name, m.delta.mean, m.delta.se, dse);
    }
    polmc_results_free(&r);
    /* without batches (polmc check's results, or a run's first few
     * thousand histories): the SEs are the upper bounds of grid.h from the
     * points' own SEs, the means stand */
    polmc_results q;
    if (run_ref(&s, 10, 11, 0, 0, &q) == 0) {
        polmc_grid_summary m;
        polmc_grid_summarize(&s, &q, 0, &m);
        const polmc_grid *gr = &s.grid[0];
        double sum = 0;
        int np = gr->nx * gr->ny;
        for (int k = 0; k < np; k++) sum += q.det[gr->first + k].E_pol.se;
        double b_avg = sum / np;
        double b_u0 = m.pol.u0.mean * (m.pol.min.se / m.pol.min.mean + b_avg / m.pol.avg.mean);
        CHECK(m.se_bound == 1 && check_rel(m.pol.avg.se, b_avg, 1e-12, 0) &&
                  check_rel(m.pol.u0.se, b_u0, 1e-12, 0) && isfinite(m.pol.u0.mean) && m.pol.u0.se > 0,
              "10 histories: E_avg ± %g (bound %g), U0 %g ± %g (bound %g)", m.pol.avg.se, b_avg,
              m.pol.u0.mean, m.pol.u0.se, b_u0);
        polmc_results_free(&q);
    }
    polmc_scene_free(&s);
}

/* A floor grid under a box: the 4 points the box covers (on its bottom face,
 * looking into it) read 0 and are left out of E_avg, E_min, U0; the others
 * make them. */
static void test_points_in_obstacles(void)
{
    polmc_scene s;
    if (build("{\"room\": {\"size\": [2, 2, 2]},"
              " \"materials\": {\"w\": {\"diffuse_reflectance\": 0.5}},"
              " \"faces\": {\"all\": \"w\"}, \"source\": {\"center\": [1, 1, 2], \"radius\": 0.2},"
              " \"obstacles\": [{\"name\": \"box\", \"min\": [0, 0, 0], \"max\": [0.9, 0.9, 0.5], \"material\": \"w\"}],"
              " \"grids\": [{\"name\": \"f\", \"face\": \"floor\", \"count\": [4, 4]}],"
              " \"estimator\": {\"image_order\": 1}}", &s)) {
        CHECK(0, "the scene with a box on the floor");
        return;
    }
    polmc_results r;
    if (run_ref(&s, 3200, 7, 0, 0, &r) == 0) {
        polmc_grid_summary m;
        polmc_grid_summarize(&s, &r, 0, &m);
        double mean = 0, lo = INFINITY;
        int n = 0, covered = 0;
        for (int k = 0; k < 16; k++) {
            const polmc_detector *d = &s.det[s.grid[0].first + k];
            int under = d->pos[0] < 0.9 && d->pos[1] < 0.9;
            CHECK(under == polmc_detector_in_obstacle(&s, s.grid[0].first + k), "%s: under the box %d",
                  d->name, under);
            if (under) {
                covered++;
                CHECK(r.det[s.grid[0].first + k].E_pol.mean == 0, "%s under the box reads %g", d->name,
                      r.det[s.grid[0].first + k].E_pol.mean);
                continue;
            }
            double E = r.det[s.grid[0].first + k].E_pol.mean;
            mean += E, n++;
            lo = fmin(lo, E);
        }
        mean /= n;
        CHECK(covered == 4 && m.pol.points == 12, "%d covered, %d points counted", covered, m.pol.points);
        CHECK(check_rel(m.pol.avg.mean, mean, 1e-12, 0) && m.pol.min.mean == lo && lo > 0 &&
                  check_rel(m.pol.u0.mean, lo / mean, 1e-12, 0),
              "E_avg %.10g (want %.10g), E_min %.10g (want %.10g)", m.pol.avg.mean, mean,
              m.pol.min.mean, lo);
        polmc_results_free(&r);
    }
    polmc_scene_free(&s);
}

/* U0 of grid 0 of text, and its SE, after n histories. */
static int u0_of(const char *text, uint64_t n, double *u0, double *se)
{
    polmc_scene s;
    polmc_results r;
    if (build(text, &s)) return -1;
    int rc = run_ref(&s, n, 5, 0, 0, &r);
    if (rc == 0) {
        polmc_grid_summary m;
        polmc_grid_summarize(&s, &r, 0, &m);
        *u0 = m.pol.u0.mean, *se = m.pol.u0.se;
        polmc_results_free(&r);
    }
    polmc_scene_free(&s);
    return rc;
}

#define CUBE(GRID)                                                                             \
    "{\"room\": {\"size\": [2, 2, 2]},"                                                        \
    " \"materials\": {\"w\": {\"diffuse_reflectance\": 0.5, \"specular_fraction\": 0.3}},"      \
    " \"faces\": {\"all\": \"w\"}, \"source\": {\"center\": [1, 1, 2], \"radius\": 0.2},"       \
    " \"grids\": [" GRID "], \"estimator\": {\"image_order\": 1}}"

static void test_uniform(void)
{
    double u0, se;
    /* (0.5, 0.5), (1.5, 0.5), (0.5, 1.5), (1.5, 1.5): one orbit of the square's symmetries */
    if (u0_of(CUBE("{\"face\": \"floor\", \"count\": [2, 2]}"), 20000, &u0, &se) == 0) {
        printf("uniform 2 x 2: U0 = %.5f ± %.5f, 1 - U0 = %.2f SE\n", u0, se, (1 - u0) / se);
        CHECK(u0 <= 1 && 1 - u0 <= 4 * se && se > 0 && se < 0.05,
              "symmetric grid: U0 = %.5f ± %.5f (1 - U0 = %.2f SE, allowed 4)", u0, se,
              (1 - u0) / se);
    } else CHECK(0, "uniform run");
    /* the control, which must fail the same criterion: 3 x 1 points across the
     * floor, the middle one under the source */
    if (u0_of(CUBE("{\"face\": \"floor\", \"count\": [3, 1], \"margin\": 0.2}"), 20000, &u0, &se) == 0) {
        printf("control 3 x 1: U0 = %.5f ± %.5f, 1 - U0 = %.1f SE\n", u0, se, (1 - u0) / se);
        CHECK(1 - u0 > 4 * se, "the control grid passes as uniform: U0 = %.5f ± %.5f", u0, se);
    } else CHECK(0, "control run");
}

static void test_target_delta_se(void)
{
    polmc_scene s;
    /* "dark" faces down on the floor: it sees nothing, Δ is undefined there */
    if (build(ROOM("\"detectors\": [{\"name\": \"dark\", \"position\": [3, 2, 0], \"normal\": [0, 0, -1]}],"
                   "\"grids\": [{\"name\": \"wp\", " WP ", \"count\": [3, 2], \"margin\": 1}],"
                   "\"estimator\": {\"image_order\": 1}"), &s)) {
        CHECK(0, "scene");
        return;
    }
    const double S = 1.5e-6;
    polmc_results r;
    if (run_ref(&s, POLMC_MAX_PHOTONS, 3, 0, S, &r) == 0) {
        double worst = 0;
        for (int d = 1; d < s.ndet; d++) worst = fmax(worst, r.det[d].rel_diff.se);
        printf("--target-delta-se %g: %llu histories, worst SE(delta) %.3g\n", S,
               (unsigned long long)r.photons, worst);
        CHECK(!strcmp(r.stop_reason, "target_delta_se"), "stop_reason %s", r.stop_reason);
        CHECK(worst <= S && r.photons >= POLMC_TARGET_MIN_HISTORIES && r.photons < 1000000,
              "stopped at %llu histories with SE(delta) %g", (unsigned long long)r.photons, worst);
        CHECK(r.det[0].E_sca.mean == 0, "the dark detector reads %g", r.det[0].E_sca.mean);
        polmc_results_free(&r);
    } else CHECK(0, "target run");
    /* both rules: both hold at the stop */
    const double R = 0.002;
    if (run_ref(&s, POLMC_MAX_PHOTONS, 3, R, S, &r) == 0) {
        double worst = 0, rse = 0;
        for (int d = 1; d < s.ndet; d++) {
            worst = fmax(worst, r.det[d].rel_diff.se);
            rse = fmax(rse, fmax(r.det[d].E_pol.se / r.det[d].E_pol.mean,
                                 r.det[d].E_sca.se / r.det[d].E_sca.mean));
        }
        printf("with --target-rse %g: %llu histories, worst RSE %.3g, worst SE(delta) %.3g\n", R,
               (unsigned long long)r.photons, rse, worst);
        CHECK(!strcmp(r.stop_reason, "target_delta_se") && worst <= S && rse <= R,
              "both targets: %s, SE(delta) %g, RSE %g", r.stop_reason, worst, rse);
        polmc_results_free(&r);
    } else CHECK(0, "two-target run");
    polmc_scene_free(&s);
}

int main(void)
{
    test_generation();
    test_tree();
    test_bad();
    test_summaries();
    test_points_in_obstacles();
    test_uniform();
    test_target_delta_se();
    return check_finish("test_grids");
}
