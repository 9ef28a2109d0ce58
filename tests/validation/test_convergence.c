/* The batch loop's stopping rules and its convergence log.
 *
 * - The log has the documented header, ≥ 20 roughly geometric checkpoints,
 *   and its RSE falls as N^−½: the least-squares slope of log RSE against
 *   log N over the checkpoints from 5000 to 2·10⁵ histories is −0.5 ± 0.1
 *   at every detector (fixed seed; measured: −0.517 … −0.494 for the paper's
 *   room at a = 0.3.  With 6·10⁴ histories the detectors next to the walls
 *   gave −0.568 and −0.431: the SE of a heavy-tailed local estimate is itself
 *   noisy at small N, hence the longer run).
 * - --target-rse stops at the first checkpoint where every detector's RSE
 *   (polarized and scalar) is at or below the target, and not before — nor
 *   before POLMC_TARGET_MIN_HISTORIES histories.
 * - --time-limit stops within one batch of the limit and still reports
 *   finite statistics.
 * The reference engine runs all of them (the OpenCL engine shares the loop).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "fixture.h"
#include "scale/runner.h"

#define HEADER "histories,seconds,detector,E_pol,E_pol_se,E_sca,E_sca_se,rel_diff,rel_diff_se\n"

typedef struct {
    unsigned long long n;
    double sec, E_pol, E_pol_se, E_sca, E_sca_se, rd, rd_se;
    char det[64];
} row;

/* Reads the log back; returns the number of rows (−1 on a malformed line). */
static int read_log(FILE *f, row *rows, int cap, int *header_ok)
{
    char line[512];
    rewind(f);
    *header_ok = fgets(line, sizeof line, f) && !strcmp(line, HEADER);
    int n = 0;
    while (fgets(line, sizeof line, f) && n < cap) {
        row *r = &rows[n];
        char *p = strchr(line, ',');
        if (!p) return -1;
        char *q = strchr(p + 1, ',');
        if (!q) return -1;
        char *name = q + 1, *rest = strchr(name, ',');
        if (!rest || (size_t)(rest - name) >= sizeof r->det) return -1;
        memcpy(r->det, name, (size_t)(rest - name));
        r->det[rest - name] = '\0';
        if (sscanf(line, "%llu,%lf", &r->n, &r->sec) != 2) return -1;
        if (sscanf(rest + 1, "%lf,%lf,%lf,%lf,%lf,%lf", &r->E_pol, &r->E_pol_se, &r->E_sca,
                   &r->E_sca_se, &r->rd, &r->rd_se) != 6)
            return -1;
        n++;
    }
    return n;
}

static void test_log_slope(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.3, 1.5, POLMC_FRESNEL, 0);
    s.image_order = 1;
    polmc_engine e = polmc_engine_reference();
    FILE *csv = tmpfile();
    CHECK(csv != NULL, "tmpfile");
    if (!csv) return;
    polmc_run_config c = { 200000, 42, 0, 0, csv, NULL, 0, 0, NULL, NULL, NULL, 0 };
    polmc_results r;
    char err[256];
    CHECK(polmc_run(&s, &e, &c, &r, err, sizeof err) == 0, "run: %s", err);
    enum { CAP = 20000 };
    row *rows = malloc(CAP * sizeof *rows);
    int header_ok;
    int n = read_log(csv, rows, CAP, &header_ok);
    CHECK(header_ok, "convergence header");
    CHECK(n > 0 && n % s.ndet == 0, "%d rows for %d detectors", n, s.ndet);
    int nck = n / s.ndet;
    CHECK(nck >= 20, "%d checkpoints (want ≥ 20)", nck);
    CHECK(rows[n - 1].n == 200000, "last checkpoint at %llu histories", rows[n - 1].n);
    /* Checkpoints grow and are roughly geometric: no step more than ×2. */
    for (int k = 1; k < nck; k++) {
        unsigned long long a = rows[(k - 1) * s.ndet].n, b = rows[k * s.ndet].n;
        CHECK(b > a && b <= 2 * a + 200, "checkpoint %d: %llu after %llu", k, b, a);
    }
    /* The last row of each detector equals the final result. */
    for (int d = 0; d < s.ndet; d++) {
        const row *last = &rows[n - s.ndet + d];
        CHECK(!strcmp(last->det, s.det[d].name), "detector name %s", last->det);
        CHECK(check_rel(last->E_pol, r.det[d].E_pol.mean, 1e-8, 0), "%s: log %g vs result %g",
              last->det, last->E_pol, r.det[d].E_pol.mean);
    }
    /* Slope of log RSE(E_pol) against log N, from 5000 histories on (the
     * first checkpoints' SEs are themselves too noisy to fit). */
    for (int d = 0; d < s.ndet; d++) {
        double sx = 0, sy = 0, sxx = 0, sxy = 0;
        int m = 0;
        for (int k = 0; k < nck; k++) {
            const row *w = &rows[k * s.ndet + d];
            if (w->n < 5000) continue;
            double x = log((double)w->n), y = log(w->E_pol_se / w->E_pol);
            sx += x, sy += y, sxx += x * x, sxy += x * y, m++;
        }
        double slope = (m * sxy - sx * sy) / (m * sxx - sx * sx);
        CHECK(m >= 10 && fabs(slope + 0.5) <= 0.1, "%s: RSE slope %.3f over %d checkpoints",
              s.det[d].name, slope, m);
    }
    free(rows);
    fclose(csv);
    polmc_results_free(&r);
    polmc_scene_free(&s);
}

static void test_target_rse(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.0, 1.5, POLMC_FRESNEL, 0);
    s.image_order = 0;
    polmc_engine e = polmc_engine_reference();
    FILE *csv = tmpfile();
    const double target = 0.004;
    polmc_run_config c = { 100000000, 7, 0, target, csv, NULL, 0, 0, NULL, NULL, NULL, 0 };
    polmc_results r;
    char err[256];
    CHECK(polmc_run(&s, &e, &c, &r, err, sizeof err) == 0, "run: %s", err);
    CHECK(r.photons < 100000000, "stopped by the target after %llu histories",
          (unsigned long long)r.photons);
    for (int d = 0; d < r.ndet; d++) {
        double rp = r.det[d].E_pol.se / r.det[d].E_pol.mean;
        double rs = r.det[d].E_sca.se / r.det[d].E_sca.mean;
        CHECK(rp <= target && rs <= target, "%s: RSE %.5f / %.5f above target %.4f",
              s.det[d].name, rp, rs, target);
    }
    /* ... and not later than needed: at the previous checkpoint some
     * detector was still above the target. */
    enum { CAP = 20000 };
    row *rows = malloc(CAP * sizeof *rows);
    int header_ok, n = read_log(csv, rows, CAP, &header_ok);
    CHECK(n >= 2 * s.ndet, "%d log rows", n);
    double worst_prev = 0;
    for (int d = 0; n >= 2 * s.ndet && d < s.ndet; d++) {
        const row *w = &rows[n - 2 * s.ndet + d];
        worst_prev = fmax(worst_prev, fmax(w->E_pol_se / w->E_pol, w->E_sca_se / w->E_sca));
    }
    CHECK(worst_prev > target, "previous checkpoint already at RSE %.5f ≤ target", worst_prev);
    free(rows);
    fclose(csv);
    polmc_results_free(&r);
    polmc_scene_free(&s);
}

/* A loose target is met almost at once, but a handful of histories is no
 * basis for an error bar: the rule waits for POLMC_TARGET_MIN_HISTORIES. */
static void test_target_minimum(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.0, 1.5, POLMC_FRESNEL, 0);
    s.image_order = 0;
    polmc_engine e = polmc_engine_reference();
    polmc_run_config c = { 100000000, 7, 0, 0.5, NULL, NULL, 0, 0, NULL, NULL, NULL, 0 };
    polmc_results r;
    char err[256];
    CHECK(polmc_run(&s, &e, &c, &r, err, sizeof err) == 0, "run: %s", err);
    CHECK(r.photons >= POLMC_TARGET_MIN_HISTORIES && r.photons < 100000000,
          "loose target stopped after %llu histories", (unsigned long long)r.photons);
    polmc_results_free(&r);
    polmc_scene_free(&s);
}

static void test_time_limit(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    polmc_engine e = polmc_engine_reference();
    FILE *csv = tmpfile();
    const double limit = 1.5;
    polmc_run_config c = { 100000000000ULL, 3, limit, 0, csv, NULL, 0, 0, NULL, NULL, NULL, 0 };
    polmc_results r;
    char err[256];
    CHECK(polmc_run(&s, &e, &c, &r, err, sizeof err) == 0, "run: %s", err);
    /* The runner sizes batches to ~0.25 s of work and cuts the last one to
     * the time left, so it overshoots by a fraction of a batch; 1 s of slack
     * covers a loaded machine. */
    CHECK(r.seconds >= limit && r.seconds < limit + 1.0, "stopped after %.3f s (limit %.1f)",
          r.seconds, limit);
    CHECK(r.photons > 0 && !r.partial, "%llu histories, partial %d", (unsigned long long)r.photons,
          r.partial);
    for (int d = 0; d < r.ndet; d++)
        CHECK(isfinite(r.det[d].E_pol.mean) && r.det[d].E_pol.se > 0 && isfinite(r.det[d].E_pol.se) &&
                  isfinite(r.det[d].rel_diff.se),
              "%s: E_pol %g ± %g", s.det[d].name, r.det[d].E_pol.mean, r.det[d].E_pol.se);
    fclose(csv);
    polmc_results_free(&r);
    polmc_scene_free(&s);
}

int main(void)
{
    test_log_slope();
    test_target_rse();
    test_target_minimum();
    test_time_limit();
    return check_finish("test_convergence");
}
