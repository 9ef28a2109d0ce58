/* The results as CSV (--csv, --faces-csv); see report.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "stats/checks.h"
#include "output/report.h"
#include "stats/grid.h"
#include "output/report_internal.h"

/* The run's metadata as '#' comment lines (CSV readers: skip lines that start with '#'). */
static size_t csv_meta(char *buf, size_t cap, const polmc_scene *s, const polmc_results *r)
{
    return (size_t)snprintf(
        buf, cap,
        "# polmc %s (commit %s); engine %s; device %s; precision %s; kernel %s; scene %s\n"
        "# photons %llu; seed %llu; seconds %.6g; stop_reason %s; partial %s; image_series %s, "
        "image_order %d\n"
        "# units: E lx (source.flux %.6g, in lm), absorbed flux lm, position m; rel_diff = "
        "E_pol/E_sca - 1 as a fraction (not %%), empty where E_sca = 0\n",
        POLMC_VERSION, POLMC_COMMIT, r->engine, r->device, r->precision, r->kernel, r->scene_hash,
        (unsigned long long)r->photons,
        (unsigned long long)r->seed, r->seconds, r->stop_reason, r->partial ? "true" : "false",
        s->image_series == POLMC_SERIES_STOCHASTIC ? "stochastic" : "deterministic",
        s->image_order, s->source.flux);
}

void polmc_csv_field(char *out, size_t n, const char *name)
{
    if (!strpbrk(name, ",\"\r\n")) {
        snprintf(out, n, "%s", name);
        return;
    }
    size_t k = 0;
    if (n < 3) {
        if (n) out[0] = '\0';
        return;
    }
    out[k++] = '"';
    for (const char *c = name; *c && k + 3 < n; c++) {
        if (*c == '"') out[k++] = '"';
        out[k++] = *c;
    }
    out[k++] = '"';
    out[k] = '\0';
}

/* A CSV field: empty where the value is undefined or missing (NaN). */
static int csv_num(char *b, size_t n, const char *fmt, double v)
{
    return isfinite(v) ? snprintf(b, n, fmt, v) : snprintf(b, n, "%s", "");
}

/* The polarization columns near the end of a detector row. */
static size_t csv_stokes(char *b, size_t n, const polmc_det_result *o)
{
    double v[10] = { o->S_Q.mean, o->S_Q.se, o->S_U.mean, o->S_U.se, o->S_V.mean, o->S_V.se,
                     o->dop.mean, o->dop.se, o->aop_deg.mean, o->aop_deg.se };
    size_t len = 0;
    for (int i = 0; i < 10 && len < n; i++) {
        len += (size_t)csv_num(b + len, n - len, i % 2 ? "%.4g" : "%.10g", v[i]);
        if (len < n) len += (size_t)snprintf(b + len, n - len, ",");
    }
    return len;
}

/* The checks column: ok, n/a, or FAIL: and the failed checks' names joined
 * by ';' (no comma, no quoting needed); empty without checks.  Ends the row. */
static size_t csv_checks(char *b, size_t n, const polmc_det_checks *c)
{
    size_t len = 0;
    if (c) {
        int applied = 0, failed = 0;
        for (int k = 0; k < POLMC_CK_N; k++) {
            int st0 = c->q[0].status[k], st1 = c->q[1].status[k];
            applied += st0 != POLMC_CK_NA || st1 != POLMC_CK_NA;
            if ((st0 == POLMC_CK_FAIL || st1 == POLMC_CK_FAIL) && len < n)
                len += (size_t)snprintf(b + len, n - len, "%s%s", failed++ ? ";" : "FAIL:",
                                        polmc_check_names[k]);
        }
        if (!failed && len < n) len += (size_t)snprintf(b + len, n - len, applied ? "ok" : "n/a");
    }
    if (len < n) len += (size_t)snprintf(b + len, n - len, "\n");
    return len;
}

/* The grids' summaries (METHOD §8.2), after the detectors' rows as lines
 * that start "#grid," — comments to a CSV reader (the detectors' table
 * stays one table), a table of their own for `grep '^#grid,' | cut -c2-`. */
static size_t csv_grids(char *buf, size_t cap, const polmc_scene *s, const polmc_results *r)
{
    if (s->ngrid == 0) return 0;
    size_t len = (size_t)snprintf(buf, cap,
                                  "# grid summaries (batch-means SEs; E_min and E_max with their point's SE; "
                                  "empty: undefined or too few batches)\n"
                                  "#grid,name,points,E_avg,E_avg_se,E_min,E_min_se,E_max,E_max_se,U0,U0_se,"
                                  "U1,U1_se,rel_diff_avg,rel_diff_avg_se,E_min_at,E_max_at\n");
    for (int g = 0; g < s->ngrid && len < cap; g++) {
        polmc_grid_summary m;
        polmc_grid_summarize(s, r, g, &m);
        const polmc_estimate e[6] = { m.pol.avg, m.pol.min, m.pol.max, m.pol.u0, m.pol.u1, m.delta };
        char v[12][40], name[2 * POLMC_NAME_MAX + 3], at[2][2 * POLMC_NAME_MAX + 3];
        for (int k = 0; k < 6; k++) {
            csv_num(v[2 * k], sizeof v[0], "%.10g", e[k].mean);
            csv_num(v[2 * k + 1], sizeof v[0], "%.4g", e[k].se);
        }
        polmc_csv_field(name, sizeof name, s->grid[g].name);
        polmc_csv_field(at[0], sizeof at[0], s->det[m.pol.min_at].name);
        polmc_csv_field(at[1], sizeof at[1], s->det[m.pol.max_at].name);
        len += (size_t)snprintf(buf + len, cap - len, "#grid,%s,%d,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s\n",
                                name, m.pol.points, v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8],
                                v[9], v[10], v[11], at[0], at[1]);
    }
    return len < cap ? len : cap - 1;
}

char *polmc_report_csv(const polmc_scene *s, const polmc_results *r)
{
    size_t cap = 2048 + (size_t)s->ndet * 1536 + (size_t)s->ngrid * 1024, len = 0; /* a row is < 1000 chars: names ≤ 63 */
    char *buf = malloc(cap);
    if (!buf) return NULL;
    len += csv_meta(buf, cap, s, r);
    len += (size_t)snprintf(buf + len, cap - len,
                            "detector,x,y,z,nx,ny,nz,E_pol,E_pol_se,E_sca,E_sca_se,rel_diff,rel_diff_se,"
                            "E_direct,E_direct_se,E_images,E_images_se,E_diffuse,E_diffuse_se,"
                            "S_Q,S_Q_se,S_U,S_U_se,S_V,S_V_se,dop,dop_se,aop_deg,aop_deg_se,checks\n");
    for (int d = 0; d < s->ndet; d++) {
        const polmc_det_result *o = &r->det[d];
        const double *p = s->det[d].pos, *nv = s->det[d].normal;
        char delta[64] = ",", name[2 * POLMC_NAME_MAX + 3];
        polmc_csv_field(name, sizeof name, s->det[d].name);
        if (delta_defined(o))
            snprintf(delta, sizeof delta, "%.8g,%.4g", o->rel_diff.mean, o->rel_diff.se);
        len += (size_t)snprintf(buf + len, cap - len,
                                "%s,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.10g,%.4g,%.10g,%.4g,%s,%.10g,%.4g,"
                                "%.10g,%.4g,%.10g,%.4g,",
                                name, p[0], p[1], p[2], nv[0], nv[1], nv[2], o->E_pol.mean,
                                o->E_pol.se, o->E_sca.mean, o->E_sca.se, delta, o->direct.mean,
                                o->direct.se, o->images_pol.mean, o->images_pol.se,
                                o->diffuse_pol.mean, o->diffuse_pol.se);
        len += csv_stokes(buf + len, cap - len, o);
        len += csv_checks(buf + len, cap - len, r->checks ? &r->checks[d] : NULL);
    }
    len += csv_grids(buf + len, cap - len, s, r);
    return buf;
}

char *polmc_report_faces_csv(const polmc_scene *s, const polmc_results *r)
{
    size_t cap = 4096, len = 0;
    char *buf = malloc(cap);
    if (!buf) return NULL;
    len += csv_meta(buf, cap, s, r);
    len += (size_t)snprintf(buf + len, cap - len,
                            "face,material,E_avg,E_avg_se,E_avg_sca,E_avg_sca_se,absorbed,"
                            "absorbed_se,absorbed_sca,absorbed_sca_se\n");
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_face_result *o = &r->face[f];
        len += (size_t)snprintf(buf + len, cap - len,
                                "%s,%s,%.10g,%.4g,%.10g,%.4g,%.10g,%.4g,%.10g,%.4g\n",
                                polmc_face_names[f], s->face[f].name, o->E_avg_pol.mean,
                                o->E_avg_pol.se, o->E_avg_sca.mean, o->E_avg_sca.se,
                                o->absorbed_pol.mean, o->absorbed_pol.se, o->absorbed_sca.mean,
                                o->absorbed_sca.se);
    }
    if (s->nobstacles > 0)   /* what the obstacles absorb: a part of the total, no face */
        len += (size_t)snprintf(buf + len, cap - len, "obstacles,,,,,,%.10g,%.4g,%.10g,%.4g\n",
                                r->absorbed_obstacles.mean, r->absorbed_obstacles.se,
                                r->absorbed_obstacles_sca.mean, r->absorbed_obstacles_sca.se);
    return buf;
}

