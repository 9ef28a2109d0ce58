/* The human table for values of any magnitude (issue: columns ran into each
 * other for a room in millimetres or a flux of 1e-7 lm).  The paper room
 * with a listed 3 × 3 grid, run with the reference engine at source fluxes
 * 1e-12 … 1e12 lm (E scales with the flux) and as a room in millimetres:
 *
 *   1. every "± " after a number is followed by one number (digits and a
 *      point, a %g exponent, "x)e±NN" of the shared-exponent form, or
 *      "n/a") and then a space, a comma or the end of the line: a cell
 *      never runs into the next;
 *   2. the detector, grid and face blocks line up: every row's cells start
 *      at the columns of the block's header;
 *   3. the printed E ± SE of the centre detector is the run's, to the
 *      printed precision (the SE's second digit);
 *   4. in a metal room the polarization block's V/I column is the run's
 *      100·S_V/E_pol.
 *
 * Deterministic (fixed seed, the reference engine); it fails only when the
 * table is formatted otherwise. */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "polmc/polmc.h"

/* Whether the token at t (up to a space or the end of the line) is one
 * number of the table: [0-9]+(.[0-9]+)?, optionally ")e" [+-] [0-9]+, or
 * "n/a". */
static int number_token(const char *t, int *len)
{
    const char *p = t;
    if (strncmp(p, "n/a", 3) == 0) {
        p += 3;
    } else {
        if (!isdigit((unsigned char)*p)) return 0;
        while (isdigit((unsigned char)*p)) p++;
        if (*p == '.') {
            p++;
            if (!isdigit((unsigned char)*p)) return 0;
            while (isdigit((unsigned char)*p)) p++;
        }
        if (*p == 'e' && (p[1] == '+' || p[1] == '-') && isdigit((unsigned char)p[2])) {
            p += 2;   /* a %g exponent */
            while (isdigit((unsigned char)*p)) p++;
        }
        if (*p == ')') {
            if (p[1] != 'e' || (p[2] != '+' && p[2] != '-') || !isdigit((unsigned char)p[3])) return 0;
            p += 3;
            while (isdigit((unsigned char)*p)) p++;
        }
    }
    *len = (int)(p - t);
    return *p == ' ' || *p == '\n' || *p == '\0' || *p == ',' || *p == ';';
}

/* Display column of byte offset k of a line (± is two bytes, one column). */
static int column_of(const char *line, int k)
{
    int c = 0;
    for (int i = 0; i < k; i++) c += ((unsigned char)line[i] & 0xC0) != 0x80;
    return c;
}

/* The byte offset of display column col in line, or −1 past its end. */
static int byte_at_column(const char *line, int col)
{
    int c = 0;
    for (int i = 0; line[i] && line[i] != '\n'; i++) {
        if (((unsigned char)line[i] & 0xC0) == 0x80) continue;
        if (c == col) return i;
        c++;
    }
    return -1;
}

/* The rows below the header line h (up to a blank line or a line that does
 * not start with a name) start their cells at the header's columns of the
 * given header words (a row: a line with an estimate). */
static void check_aligned(const char *label, const char *table, const char *header,
                          const char *const *words, int nwords, int first_col)
{
    const char *h = strstr(table, header);
    CHECK(h != NULL, "%s: no header \"%s\"", label, header);
    if (!h) return;
    const char *eol = strchr(h, '\n');
    int cols[8];
    for (int i = 0; i < nwords; i++) {
        const char *w = strstr(h, words[i]);
        CHECK(w && w < eol, "%s: header word \"%s\"", label, words[i]);
        if (!w || w >= eol) return;
        cols[i] = column_of(h, (int)(w - h));
    }
    int rows = 0;
    for (const char *line = eol + 1; *line && *line != '\n'; line = strchr(line, '\n') + 1) {
        const char *end = strchr(line, '\n'), *pm = strstr(line, "±");
        if (isspace((unsigned char)line[0]) || !pm || (end && pm > end)) break;   /* the block's end */
        rows++;
        for (int i = 0; i < nwords; i++) {
            int k = byte_at_column(line, cols[i]);
            if (k < 0) continue;   /* an empty last cell */
            CHECK(line[k - 1] == ' ' && line[k] != ' ', "%s: a cell of \"%.*s\" does not start at column %d "
                  "of \"%s\"", label, (int)(strchr(line, '\n') - line), line, cols[i], words[i]);
        }
        if (!strchr(line, '\n')) break;
    }
    CHECK(rows >= first_col, "%s: only %d rows under \"%s\"", label, rows, header);
}

/* "m ± s" or "(m ± s)eX" at p → value and SE; 0 on a parse failure. */
static int parse_est(const char *p, double *m, double *se)
{
    double e = 0;
    int paren = *p == '(';
    if (paren) p++;
    char *q;
    *m = strtod(p, &q);
    if (q == p || strncmp(q, " ± ", strlen(" ± ")) != 0) return 0;
    p = q + strlen(" ± ");
    *se = strtod(p, &q);
    if (q == p) return 0;
    if (paren) {
        if (q[0] != ')' || q[1] != 'e') return 0;
        e = strtod(q + 2, NULL);
    }
    *m *= pow(10, e), *se *= pow(10, e);
    return 1;
}

/* doc run by the reference engine for photons histories of stream seed;
 * NULL (and a failed check naming what) when the run fails. */
static polmc_result *run_reference(const polmc_scene_doc *doc, uint64_t photons, uint64_t seed,
                                   const char *what)
{
    polmc_error err;
    polmc_run_options o;
    polmc_run_options_init(&o);
    o.engine = "reference";
    o.photons = photons;
    o.seed = seed;
    polmc_result *r = polmc_run_scene(doc, &o, &err);
    CHECK(r != NULL, "%s: %s", what, err.message);
    return r;
}

static void check_table(const char *label, polmc_scene_doc *doc)
{
    polmc_result *r = run_reference(doc, 400, 5, label);
    if (!r) return;
    char *t = polmc_result_table(r, 1);
    CHECK(t != NULL, "%s: no table", label);
    if (!t) {
        polmc_result_free(r);
        return;
    }
    /* 1. every ± has one number after it */
    int n = 0;
    for (const char *p = strstr(t, "± "); p; p = strstr(p + 1, "± ")) {
        int len = 0;
        const char *tok = p + strlen("± ");
        if (p == t || !isdigit((unsigned char)p[-2])) continue;   /* prose: "± one standard error" */
        n++;
        CHECK(number_token(tok, &len), "%s: after \"±\": \"%.30s\"", label, tok);
    }
    CHECK(n > 60, "%s: only %d estimates in the table", label, n);
    /* 2. the blocks line up (the components' columns too) */
    const char *const dw[] = { "E polarized", "E scalar", "delta [%]", "direct", "image chains",
                               "diffuse coll.", "FOM", "checks" };
    check_aligned(label, t, "detector E polarized", dw, 8, 9);
    const char *const gw[] = { "polarized", "scalar", "at (polarized)" };
    check_aligned(label, t, "                   polarized", gw, 3, 6);
    const char *const fw[] = { "E_avg polarized", "E_avg scalar", "absorbed flux" };
    check_aligned(label, t, "face ", fw, 3, 6);
    /* 3. the centre detector's E ± SE as the run has them */
    const polmc_detector_values *d = polmc_result_detector(r, 4);
    const char *row = strstr(t, "\nx0.5 ");
    double m = 0, se = 0;
    CHECK(row && d, "%s: no row x0.5", label);
    if (row && d) {
        const char *c = row + strlen("\nx0.5 ");
        while (*c == ' ') c++;
        CHECK(parse_est(c, &m, &se), "%s: x0.5's E: \"%.40s\"", label, c);
        CHECK(fabs(m - d->E_pol.value) <= 0.06 * se && fabs(se - d->E_pol.se) <= 0.06 * se,
              "%s: x0.5 printed %.6g ± %.3g, the run's %.9g ± %.4g", label, m, se, d->E_pol.value,
              d->E_pol.se);
    }
    polmc_free(t);
    polmc_result_free(r);
}

/* The polarization block's V/I column: 100·S_V/E_pol of the run at x0.1 of
 * a metal room (V ≠ 0), to the printed precision. */
static void check_circular(void)
{
    polmc_error err;
    polmc_scene_doc *doc = polmc_scene_doc_builtin(&err);
    CHECK(doc != NULL, "builtin: %s", err.message);
    if (!doc) return;
    CHECK(polmc_scene_doc_set(doc, "materials.paper.specular_fraction=0.6", &err) == 0 &&
              polmc_scene_doc_set(doc, "materials.paper.ior=[0.96, 6.69]", &err) == 0,
          "metal: %s", err.message);
    polmc_result *r = run_reference(doc, 2000, 3, "metal");
    polmc_scene_doc_free(doc);
    if (!r) return;
    char *t = polmc_result_table(r, 0);
    const char *h = t ? strstr(t, "detector DoP [%]") : NULL;
    CHECK(h && strstr(h, "V/I [%] (circular)"), "metal: no V/I column in the polarization block");
    const char *row = h ? strstr(h, "\nx0.1 ") : NULL;
    const polmc_detector_values *d = polmc_result_detector(r, 0);
    CHECK(row && d, "metal: no polarization row x0.1");
    if (row && d) {
        const char *c = row + 1;
        for (int k = 0; k < 3; k++) {   /* past the name, DoP and AoP */
            c = k == 0 ? strchr(c, ' ') : strstr(c, "± ") + strlen("± ");
            if (k > 0) c = strchr(c, ' ');
            while (*c == ' ') c++;
        }
        double m = 0, se = 0, want = 100 * d->S_V.value / d->E_pol.value;
        CHECK(parse_est(c, &m, &se) && se > 0, "metal: x0.1's V/I cell: \"%.40s\"", c);
        CHECK(fabs(m - want) <= 0.06 * se && want != 0, "metal: V/I printed %.6g ± %.3g, the run's %.9g", m,
              se, want);
    }
    polmc_free(t);
    polmc_result_free(r);
}

/* AoP is printed in (−90°, 90°]: the paper room's x0.8 (seed 1, 2000
 * histories) has AoP −89.9996°, which printed as "-90.000"; every AoP cell
 * must read above −90 and at most 90. */
static void check_aop_range(void)
{
    polmc_error err;
    polmc_scene_doc *doc = polmc_scene_doc_builtin(&err);
    if (!doc) return;
    CHECK(polmc_scene_doc_set(doc, "grids=[{\"name\": \"g\", \"plane\": {\"axis\": \"z\", \"offset\": 0.5}, "
                                   "\"count\": [3, 3]}]", &err) == 0, "grid: %s", err.message);
    polmc_result *r = run_reference(doc, 2000, 1, "AoP run");
    polmc_scene_doc_free(doc);
    if (!r) return;
    char *t = polmc_result_table(r, 0);
    const char *h = t ? strstr(t, "detector DoP [%]") : NULL;
    int rows = 0, low = 0;
    for (const char *line = h ? strchr(h, '\n') + 1 : NULL; line && *line && *line != '\n';
         line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL) {
        const char *c = strstr(line, "± ");   /* DoP's; the AoP cell follows */
        if (!c) break;
        c = strchr(c + strlen("± "), ' ');
        while (c && *c == ' ') c++;
        double a = c ? strtod(c, NULL) : NAN;
        rows++;
        CHECK(a > -90 && a <= 90, "AoP cell \"%.20s\" is outside (-90, 90]", c ? c : "");
        low += a < -89.9 || a > 89.9;
    }
    CHECK(rows == 18 && low >= 2, "AoP: %d rows, %d near ±90 (the case this checks)", rows, low);
    polmc_free(t);
    polmc_result_free(r);
}

int main(void)
{
    check_circular();
    check_aop_range();
    polmc_error err;
    for (int k = -12; k <= 12; k += 3) {
        polmc_scene_doc *doc = polmc_scene_doc_builtin(&err);
        CHECK(doc != NULL, "builtin: %s", err.message);
        if (!doc) continue;
        char set[64], label[64];
        snprintf(set, sizeof set, "source.flux=1e%d", k);
        snprintf(label, sizeof label, "flux 1e%d lm", k);
        CHECK(polmc_scene_doc_set(doc, set, &err) == 0, "%s: %s", set, err.message);
        CHECK(polmc_scene_doc_set(doc, "grids=[{\"name\": \"g\", \"plane\": {\"axis\": \"z\", \"offset\": 0.5}, "
                                       "\"count\": [3, 2]}]", &err) == 0, "grids: %s", err.message);
        check_table(label, doc);
        polmc_scene_doc_free(doc);
    }
    /* the paper's room in millimetres (E in lx per lm of 1e-6 of its size) */
    polmc_scene_doc *doc = polmc_scene_doc_builtin(&err);
    if (doc) {
        const char *const sets[] = { "room.size=[1000, 1000, 1000]", "source.center=[500, 500, 1000]",
                                     "source.radius=50",
                                     "grids=[{\"name\": \"g\", \"plane\": {\"axis\": \"z\", \"offset\": 500}, "
                                     "\"count\": [3, 2]}]" };
        for (size_t i = 0; i < sizeof sets / sizeof *sets; i++)
            CHECK(polmc_scene_doc_set(doc, sets[i], &err) == 0, "%s: %s", sets[i], err.message);
        check_table("room in millimetres", doc);
        polmc_scene_doc_free(doc);
    }
    return check_finish("test_table");
}
