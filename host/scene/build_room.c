/* The scene's rooms of luminaires and furniture (METHOD §1): the sources[]
 * form (disks and photometric luminaires), the obstacles, what they may not
 * hold (detectors, sources), and per_source's copies; called from
 * build.c's build_all(). */
#include "scene/build_internal.h"
#include "photometry/photometry.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- sources[] ------------------------------------------------------------------ */

/* A unit vector given to 1e-6, made exact. */
static int get_unit(errbuf *e, const cJSON *obj, const char *opath, const char *key,
                    const double def[3], double out[3])
{
    if (!bld_child(obj, key)) {
        out[0] = def[0], out[1] = def[1], out[2] = def[2];
        return 0;
    }
    if (bld_get_vec3(e, obj, opath, key, out)) return -1;
    double len = sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
    if (!(fabs(len - 1) <= 1e-6))
        return fail(e, key_path(opath, key).s, "must be a unit vector (|v| = %.9g)", len);
    for (int k = 0; k < 3; k++) out[k] /= len;
    return 0;
}

/* A disk of the sources[] form: the keys and rules of `source`. */
static int build_disk_source(errbuf *e, const cJSON *src, const char *path, const double L[3],
                             polmc_source *out)
{
    double *c = out->center;
    if (bld_get_vec3(e, src, path, "center", c) ||
        bld_get_number(e, src, path, "radius", 1, 0, (range){ 0, HUGE_VAL, 1, 0 }, &out->radius) ||
        bld_get_number(e, src, path, "flux", 0, 1, (range){ 0, HUGE_VAL, 1, 0 }, &out->flux) ||
        bld_get_bool(e, src, path, "absorbing", 0, &out->absorbing))
        return -1;
    static const char *const photometric_only[] = { "file", "position", "aim", "multiplier" };
    for (size_t i = 0; i < sizeof photometric_only / sizeof *photometric_only; i++)
        if (bld_child(src, photometric_only[i]))
            return fail(e, key_path(path, photometric_only[i]).s,
                        "only for \"type\": \"photometric\" (a disk has center, radius, flux, "
                        "absorbing, c0, stokes)");
    /* the frame of its polarization: aim −z, c0 horizontal */
    static const double down[3] = { 0, 0, -1 }, xaxis[3] = { 1, 0, 0 };
    if (get_unit(e, src, path, "c0", xaxis, out->c0)) return -1;
    if (!(fabs(out->c0[2]) <= 1e-6))
        return fail(e, key_path(path, "c0").s,
                    "must be horizontal (c0_z = %.9g): a disk emits downwards, and c0 is the "
                    "reference axis of its stokes", out->c0[2]);
    double h = hypot(out->c0[0], out->c0[1]);
    out->c0[0] /= h, out->c0[1] /= h, out->c0[2] = 0;
    for (int k = 0; k < 3; k++) out->aim[k] = down[k];
    out->c90[0] = -out->c0[1], out->c90[1] = out->c0[0], out->c90[2] = 0;   /* c0 × aim */
    double R = out->radius;
    if (fabs(c[2] - L[2]) > 1e-9 * L[2])
        return fail(e, key_path(path, "center").s,
                    "must lie on the ceiling plane z = %s (got z = %s)", fmtnum(L[2]).s,
                    fmtnum(c[2]).s);
    c[2] = L[2];
    if (c[0] - R < 0 || c[0] + R > L[0] || c[1] - R < 0 || c[1] + R > L[1])
        return fail(e, path,
                    "disk of radius %s at (%s, %s) does not fit inside the ceiling "
                    "[0, %s] x [0, %s]",
                    fmtnum(R).s, fmtnum(c[0]).s, fmtnum(c[1]).s, fmtnum(L[0]).s,
                    fmtnum(L[1]).s);
    return 0;
}

/* The file named relative to the scene file's folder (base; NULL: the
 * working directory), unless absolute. */
static void resolve_path(const char *base, const char *file, char *out, size_t n)
{
    if (file[0] == '/' || !base || !base[0]) bprintf(out, n, "%s", file);
    else bprintf(out, n, "%s/%s", base, file);
}

/* The world direction of luminaire-frame (x, y, z): x·c0 + y·c90 + z·aim. */
static void lum_to_world(const polmc_source *s, const double v[3], double w[3])
{
    for (int k = 0; k < 3; k++) w[k] = v[0] * s->c0[k] + v[1] * s->c90[k] + v[2] * s->aim[k];
}

/* A luminaire on a face of the room must not emit into it: every table
 * direction of a cell with light (a corner with I > 0) must point into the
 * room (N·d >= −1e-9).  Checking the cells' corners is exact for the usual
 * case, a table ending at γ = 90° aimed along the face's normal. */
static int check_not_into_face(errbuf *e, const char *path, const polmc_source *s,
                               const double L[3])
{
    const polmc_photometry *p = s->phot;
    for (int f = 0; f < POLMC_NFACES; f++) {
        int k = polmc_face_axis(f);
        double plane = polmc_face_side(f) ? L[k] : 0;
        if (fabs(s->pos[k] - plane) > 1e-9 * L[k]) continue;
        double N = polmc_face_side(f) ? -1 : 1;   /* the inward normal's component on k */
        for (int ic = 0; ic + 1 < p->nc; ic++)
            for (int ig = 0; ig + 1 < p->ng; ig++) {
                int lit = 0;
                for (int q = 0; q < 4; q++) lit |= p->I[(ic + q / 2) * p->ng + ig + q % 2] > 0;
                if (!lit) continue;
                for (int q = 0; q < 4; q++) {
                    double C = p->c[ic + q / 2], g = p->g[ig + q % 2];
                    double v[3] = { sin(g) * cos(C), sin(g) * sin(C), cos(g) }, w[3];
                    lum_to_world(s, v, w);
                    if (N * w[k] < -1e-9)
                        return fail(e, key_path(path, "position").s,
                                    "on the %s, but the luminaire emits into it (I > 0 near "
                                    "C = %.4g°, γ = %.4g°): move it into the room or aim it away",
                                    polmc_face_names[f], C * 180 / 3.14159265358979323846,
                                    g * 180 / 3.14159265358979323846);
                }
            }
    }
    return 0;
}

static int build_photometric_source(errbuf *e, const cJSON *src, const char *path,
                                    const char *base, const double L[3], polmc_source *out)
{
    const char *file;
    if (bld_get_string(e, src, path, "file", NULL, &file)) return -1;
    if (!file) return fail(e, key_path(path, "file").s, "missing (an IES LM-63 or EULUMDAT file)");
    if (!file[0]) return fail(e, key_path(path, "file").s, "must not be empty");
    static const char *const disk_only[] = { "center", "radius", "absorbing" };
    for (size_t i = 0; i < sizeof disk_only / sizeof *disk_only; i++)
        if (bld_child(src, disk_only[i]))
            return fail(e, key_path(path, disk_only[i]).s,
                        "only for \"type\": \"disk\" (a photometric source has file, position, "
                        "aim, c0, flux, multiplier, stokes)");
    bprintf(out->file, sizeof out->file, "%s", file);
    static const double down[3] = { 0, 0, -1 }, xaxis[3] = { 1, 0, 0 };
    double flux = 0, mult;
    if (bld_get_vec3(e, src, path, "position", out->pos) ||
        get_unit(e, src, path, "aim", down, out->aim) ||
        get_unit(e, src, path, "c0", xaxis, out->c0) ||
        bld_get_number(e, src, path, "flux", 0, 0, (range){ 0, HUGE_VAL, 1, 0 }, &flux) ||
        bld_get_number(e, src, path, "multiplier", 0, 1, (range){ 0, HUGE_VAL, 1, 0 }, &mult))
        return -1;
    double ca = (out->c0[0] * out->aim[0] + out->c0[1] * out->aim[1] + out->c0[2] * out->aim[2]);
    if (!(fabs(ca) <= 1e-6))
        return fail(e, key_path(path, "c0").s,
                    "must be perpendicular to aim (c0·aim = %.9g): c0 is the direction of the "
                    "C = 0 half-plane, aim that of γ = 0", ca);
    double len2 = 0;
    for (int k = 0; k < 3; k++) {
        out->c0[k] -= ca * out->aim[k];
        len2 += out->c0[k] * out->c0[k];
    }
    for (int k = 0; k < 3; k++) out->c0[k] /= sqrt(len2);
    const double *c0 = out->c0, *a = out->aim;   /* c90 = c0 × aim */
    out->c90[0] = c0[1] * a[2] - c0[2] * a[1];
    out->c90[1] = c0[2] * a[0] - c0[0] * a[2];
    out->c90[2] = c0[0] * a[1] - c0[1] * a[0];
    for (int k = 0; k < 3; k++) {
        double tol = 1e-12 * L[k];
        if (out->pos[k] < -tol || out->pos[k] > L[k] + tol)
            return fail(e, key_path(path, "position").s,
                        "outside the room (%c = %s is not in [0, %s])", "xyz"[k],
                        fmtnum(out->pos[k]).s, fmtnum(L[k]).s);
        out->pos[k] = out->pos[k] < 0 ? 0 : out->pos[k] > L[k] ? L[k] : out->pos[k];
        /* on a face to 1e-9: exactly on it (the emission then lights the room only) */
        if (fabs(out->pos[k]) <= 1e-9 * L[k]) out->pos[k] = 0;
        if (fabs(out->pos[k] - L[k]) <= 1e-9 * L[k]) out->pos[k] = L[k];
    }
    char full[2 * POLMC_PATH_MAX + 2], perr[POLMC_PHOT_ERR];
    resolve_path(base, file, full, sizeof full);
    out->phot = calloc(1, sizeof *out->phot);
    if (!out->phot) return fail(e, path, "out of memory");
    if (polmc_photometry_read(full, out->phot, perr) != 0) {
        free(out->phot);
        out->phot = NULL;
        return fail(e, key_path(path, "file").s, "%s", perr);
    }
    if (!(out->phot->flux > 0))
        return fail(e, key_path(path, "file").s, "%s: the luminaire emits no light (all intensities 0)",
                    file);
    /* the opening's corners (rectangle, or the disk's bounding square) in the room */
    const polmc_photometry *p = out->phot;
    if (p->opening != POLMC_OPENING_POINT)
        for (int q = 0; q < 4; q++) {
            double hl = 0.5 * p->length * (q & 1 ? 1 : -1), hw = 0.5 * p->width * (q & 2 ? 1 : -1);
            for (int k = 0; k < 3; k++) {
                double x = out->pos[k] + hl * out->c0[k] + hw * out->c90[k];
                if (x < -1e-9 * L[k] || x > L[k] * (1 + 1e-9))
                    return fail(e, key_path(path, "position").s,
                                "the luminous opening (%s x %s m, from the file) reaches outside "
                                "the room along %c",
                                fmtnum(p->length).s, fmtnum(p->width).s, "xyz"[k]);
            }
        }
    out->flux = (flux > 0 ? flux : p->flux) * mult;
    return check_not_into_face(e, path, out, L);
}

/* stokes: the emitted light's state as (1, q, u, v), q² + u² + v² <= 1;
 * absent: unpolarized. */
static int get_stokes(errbuf *e, const cJSON *src, const char *path, polmc_source *out)
{
    out->stokes[0] = 1, out->stokes[1] = out->stokes[2] = out->stokes[3] = 0;
    if (!bld_child(src, "stokes")) return 0;
    double S[4];
    if (bld_get_vecn(e, src, path, "stokes", 4, S)) return -1;
    pathstr p = key_path(path, "stokes");
    if (S[0] != 1)
        return fail(e, p.s,
                    "the first element must be 1 (got %s): the source's own intensity is I, and "
                    "Q, U, V are given as fractions of it", fmtnum(S[0]).s);
    double dop = sqrt(S[1] * S[1] + S[2] * S[2] + S[3] * S[3]);
    if (!(dop <= 1 + 1e-9))
        return fail(e, p.s,
                    "not a physical Stokes vector: its degree of polarization "
                    "sqrt(Q² + U² + V²)/I = %.9g exceeds 1", dop);
    for (int k = 1; k < 4; k++) out->stokes[k] = dop > 1 ? S[k] / dop : S[k];
    return 0;
}

int build_sources(errbuf *e, const cJSON *arr, const char *base, polmc_scene *out)
{
    if (!cJSON_IsArray(arr)) return fail(e, "sources", "must be an array (got %s)", type_name(arr));
    int n = cJSON_GetArraySize(arr);
    if (n == 0) return fail(e, "sources", "must not be empty");
    if (n > POLMC_MAX_SOURCES)
        return fail(e, "sources", "too many sources (%d; at most %d)", n, POLMC_MAX_SOURCES);
    out->sources = calloc((size_t)n, sizeof *out->sources);
    if (!out->sources) return fail(e, "sources", "out of memory");
    int i = 0;
    const cJSON *src;
    double total = 0;
    cJSON_ArrayForEach(src, arr) {
        pathstr p = index_path("sources", i);
        polmc_source *s = &out->sources[i];
        out->nsources = i + 1;   /* freed with the scene from here on */
        const char *name, *type;
        double mf;
        if (bld_check_object(e, src, p.s, &SOURCE_ITEM) || bld_get_string(e, src, p.s, "name", NULL, &name) ||
            bld_get_string(e, src, p.s, "type", NULL, &type) ||
            bld_get_number(e, src, p.s, "maintenance_factor", 0, 1, (range){ 0, 1, 1, 0 }, &mf))
            return -1;
        if (name && bld_check_name(e, key_path(p.s, "name").s, "name", name)) return -1;
        if (name) bprintf(s->name, sizeof s->name, "%s", name);
        else bprintf(s->name, sizeof s->name, "L%d", i + 1);
        for (int j = 0; j < i; j++)
            if (strcmp(out->sources[j].name, s->name) == 0)
                return fail(e, key_path(p.s, "name").s, "duplicate source name '%s' (also sources[%d])",
                            s->name, j);
        if (!type) return fail(e, key_path(p.s, "type").s, "missing (\"disk\" or \"photometric\")");
        if (strcmp(type, "disk") == 0) {
            s->type = POLMC_SOURCE_DISK;
            if (build_disk_source(e, src, p.s, out->size, s)) return -1;
            for (int j = 0; j < i; j++) {
                const polmc_source *t = &out->sources[j];
                if (t->type != POLMC_SOURCE_DISK) continue;
                double dx = t->center[0] - s->center[0], dy = t->center[1] - s->center[1];
                if (sqrt(dx * dx + dy * dy) < t->radius + s->radius)
                    return fail(e, p.s, "overlaps the disk of sources[%d]", j);
            }
        } else if (strcmp(type, "photometric") == 0) {
            s->type = POLMC_SOURCE_PHOTOMETRIC;
            if (build_photometric_source(e, src, p.s, base, out->size, s)) return -1;
        } else {
            return fail(e, key_path(p.s, "type").s, "must be \"disk\" or \"photometric\" (got \"%s\")",
                        type);
        }
        if (get_stokes(e, src, p.s, s)) return -1;
        s->flux *= mf;
        if (s->type == POLMC_SOURCE_PHOTOMETRIC) s->iscale = s->flux / s->phot->flux;
        total += s->flux;
        i++;
    }
    out->source.flux = total;
    return 0;
}

/* ---- obstacles[] ---------------------------------------------------------------- */

/* Whether closed intervals [a0, a1] and [b0, b1] share interior: an open
 * overlap, or a zero-width one (a panel) strictly inside the other. */
static int axis_overlap(double a0, double a1, double b0, double b1)
{
    if (a0 == a1 && b0 == b1) return a0 == b0;
    if (a0 == a1) return b0 < a0 && a0 < b1;
    if (b0 == b1) return a0 < b0 && b0 < a1;
    return fmax(a0, b0) < fmin(a1, b1);
}

static int obstacle_material(errbuf *e, const cJSON *v, const char *path, const cJSON *mats,
                             polmc_material *out)
{
    const cJSON *m;
    if (bld_face_material(e, v, path, mats, &m)) return -1;
    pathstr mp = key_path("materials", m->string);
    if (bld_parse_material(e, m, mp.s, out)) return -1;
    bprintf(out->name, sizeof out->name, "%s", m->string);
    if (out->a > 0)
        return fail(e, path,
                    "material '%s' has a specular part (specular_fraction %s); obstacles reflect "
                    "diffusely only: the image chains mirror the room's faces, not the boxes in it",
                    m->string, fmtnum(out->a).s);
    if (out->diffuse_model != POLMC_DIFFUSE_LAMBERT)
        return fail(e, path,
                    "material '%s' has \"diffuse_model\": \"fresnel\"; obstacles reflect with a "
                    "Lambertian diffuse part only (for now)",
                    m->string);
    return 0;
}

int build_obstacles(errbuf *e, const cJSON *arr, const cJSON *mats, polmc_scene *out)
{
    if (!cJSON_IsArray(arr))
        return fail(e, "obstacles", "must be an array (got %s)", type_name(arr));
    int n = cJSON_GetArraySize(arr);
    if (n == 0) return fail(e, "obstacles", "must not be empty (leave it out)");
    if (n > POLMC_MAX_OBSTACLES)
        return fail(e, "obstacles", "too many obstacles (%d; at most %d)", n, POLMC_MAX_OBSTACLES);
    out->obstacles = calloc((size_t)n, sizeof *out->obstacles);
    if (!out->obstacles) return fail(e, "obstacles", "out of memory");
    const double *L = out->size;
    int i = 0;
    const cJSON *ob;
    cJSON_ArrayForEach(ob, arr) {
        pathstr p = index_path("obstacles", i);
        polmc_obstacle *o = &out->obstacles[i];
        out->nobstacles = i + 1;
        const char *name;
        if (bld_check_object(e, ob, p.s, &OBSTACLE) || bld_get_string(e, ob, p.s, "name", NULL, &name))
            return -1;
        if (name && bld_check_name(e, key_path(p.s, "name").s, "name", name)) return -1;
        if (name) bprintf(o->name, sizeof o->name, "%s", name);
        else bprintf(o->name, sizeof o->name, "o%d", i + 1);
        for (int j = 0; j < i; j++)
            if (strcmp(out->obstacles[j].name, o->name) == 0)
                return fail(e, key_path(p.s, "name").s,
                            "duplicate obstacle name '%s' (also obstacles[%d])", o->name, j);
        if (bld_get_vec3(e, ob, p.s, "min", o->lo) || bld_get_vec3(e, ob, p.s, "max", o->hi)) return -1;
        int thin = 0;
        for (int k = 0; k < 3; k++) {
            double tol = 1e-12 * L[k];
            for (int w = 0; w < 2; w++) {
                double *x = w ? &o->hi[k] : &o->lo[k];
                if (*x < -tol || *x > L[k] + tol)
                    return fail(e, key_path(p.s, w ? "max" : "min").s,
                                "outside the room (%c = %s is not in [0, %s])", "xyz"[k],
                                fmtnum(*x).s, fmtnum(L[k]).s);
                *x = *x < 0 ? 0 : *x > L[k] ? L[k] : *x;
            }
            if (o->hi[k] < o->lo[k])
                return fail(e, key_path(p.s, "max").s, "%c = %s is below min's %s", "xyz"[k],
                            fmtnum(o->hi[k]).s, fmtnum(o->lo[k]).s);
            thin += o->hi[k] == o->lo[k];
        }
        if (thin > 1)
            return fail(e, p.s, "has zero size along %d axes (a box, or a panel: zero along one)",
                        thin);
        const cJSON *mat = bld_given(ob, "material"), *fm = bld_given(ob, "materials");
        if (mat && fm)
            return fail(e, key_path(p.s, "materials").s, "not allowed together with \"material\"");
        if (!mat && !fm)
            return fail(e, key_path(p.s, "material").s,
                        "missing (a material name, or \"materials\" per face x0 … z1)");
        if (mat) {
            polmc_material m;
            if (obstacle_material(e, mat, key_path(p.s, "material").s, mats, &m)) return -1;
            for (int f = 0; f < POLMC_NFACES; f++) o->face[f] = m;
        } else {
            pathstr pf = key_path(p.s, "materials");
            if (bld_check_object(e, fm, pf.s, &(shape){ SH_OBJECT, obstacle_face_fields, NULL }))
                return -1;
            const cJSON *all = bld_child(fm, "all");
            for (int f = 0; f < POLMC_NFACES; f++) {
                const char *fname = obstacle_face_fields[f].name;
                const cJSON *v = bld_child(fm, fname);
                pathstr q = key_path(pf.s, v ? fname : "all");
                if (!v && !all)
                    return fail(e, key_path(pf.s, fname).s,
                                "missing (name all six faces x0 … z1, or give \"all\")");
                if (obstacle_material(e, v ? v : all, q.s, mats, &o->face[f])) return -1;
            }
        }
        for (int j = 0; j < i; j++) {
            const polmc_obstacle *q = &out->obstacles[j];
            int over = 1;
            for (int k = 0; k < 3; k++) over &= axis_overlap(o->lo[k], o->hi[k], q->lo[k], q->hi[k]);
            if (over)
                return fail(e, p.s, "'%s' overlaps obstacles[%d] '%s' (boxes may touch, not "
                                    "overlap)", o->name, j, q->name);
        }
        i++;
    }
    return 0;
}

/* Whether x lies strictly inside obstacle o (on its faces is outside). */
static int inside_obstacle(const polmc_obstacle *o, const double x[3])
{
    for (int k = 0; k < 3; k++)
        if (!(x[k] > o->lo[k] && x[k] < o->hi[k])) return 0;
    return 1;
}

/* Whether x lies in the closed box o. */
static int in_closed_obstacle(const polmc_obstacle *o, const double x[3])
{
    for (int k = 0; k < 3; k++)
        if (x[k] < o->lo[k] || x[k] > o->hi[k]) return 0;
    return 1;
}

/* "per_source": a copy of every detector (grid points included) and of
 * every grid per source, named SOURCE:NAME, after all the others; copy s
 * scores the histories that source s emitted and nothing else, so that its
 * E is that source's contribution and the copies of one detector add up to
 * it (METHOD §4). */
int per_source_copies(errbuf *e, polmc_scene *s)
{
    if (s->nsources == 0)
        return fail(e, "per_source", "needs \"sources\" (one \"source\" is the whole light)");
    int n = s->ndet, ng = s->ngrid, ns = s->nsources;
    if ((long)n * (1 + ns) > POLMC_MAX_DETECTORS)
        return fail(e, "per_source", "%d detectors (grid points included) x (1 + %d sources) = %ld, "
                                     "more than %d; fewer points or sources", n, ns, (long)n * (1 + ns),
                    POLMC_MAX_DETECTORS);
    polmc_detector *det = realloc(s->det, (size_t)n * (size_t)(1 + ns) * sizeof *det);
    if (!det) return fail(e, "per_source", "out of memory");
    s->det = det;
    polmc_grid *gr = realloc(s->grid, (size_t)(ng ? ng : 1) * (size_t)(1 + ns) * sizeof *gr);
    if (!gr) return fail(e, "per_source", "out of memory");
    s->grid = gr;
    for (int k = 0; k < ns; k++) {
        const char *sn = s->sources[k].name;
        for (int d = 0; d < n; d++) {
            polmc_detector *c = &det[(size_t)(k + 1) * (size_t)n + (size_t)d];
            *c = det[d];
            if (strlen(sn) + 1 + strlen(det[d].name) >= POLMC_NAME_MAX)
                return fail(e, "per_source", "the name '%s:%s' of a contribution would be longer than "
                                             "%d characters; shorter names", sn, det[d].name, POLMC_NAME_MAX - 1);
            bprintf(c->name, sizeof c->name, "%s:%s", sn, det[d].name);
            c->source = k + 1;
        }
        for (int g = 0; g < ng; g++) {
            polmc_grid *c = &gr[(size_t)(k + 1) * (size_t)ng + (size_t)g];
            *c = gr[g];
            if (strlen(sn) + 1 + strlen(gr[g].name) >= POLMC_NAME_MAX)
                return fail(e, "per_source", "the name '%s:%s' of a contribution would be longer than "
                                             "%d characters; shorter names", sn, gr[g].name, POLMC_NAME_MAX - 1);
            bprintf(c->name, sizeof c->name, "%s:%s", sn, gr[g].name);
            c->first = gr[g].first + (k + 1) * n;
            c->source = k + 1;
        }
    }
    s->ndet = n * (1 + ns);
    s->ngrid = ng * (1 + ns);
    return 0;
}

/* Detectors (not grid points, which may lie in furniture: they then see
 * nothing, see polmc_scene_warn) and sources against the obstacles. */
/* A ceiling disk whose area meets the top of a box that reaches the ceiling. */
static int disk_on_obstacle(const polmc_scene *s, const polmc_obstacle *ob, const double c[3], double r)
{
    if (ob->hi[2] < s->size[2]) return 0;
    double dx = fmax(fmax(ob->lo[0] - c[0], c[0] - ob->hi[0]), 0);
    double dy = fmax(fmax(ob->lo[1] - c[1], c[1] - ob->hi[1]), 0);
    return dx * dx + dy * dy < r * r;
}

/* A luminous opening (its bounding box: the rectangle's corners, a disk's
 * square) that shares interior with a box, or lies in it along a flat axis. */
static int opening_in_obstacle(const polmc_obstacle *ob, const polmc_source *src)
{
    const polmc_photometry *p = src->phot;
    if (p->opening == POLMC_OPENING_POINT) return 0;   /* the centre, checked */
    double lo[3], hi[3];
    for (int k = 0; k < 3; k++) lo[k] = hi[k] = src->pos[k];
    for (int q = 0; q < 4; q++) {
        double hl = 0.5 * p->length * (q & 1 ? 1 : -1), hw = 0.5 * p->width * (q & 2 ? 1 : -1);
        for (int k = 0; k < 3; k++) {
            double x = src->pos[k] + hl * src->c0[k] + hw * src->c90[k];
            lo[k] = fmin(lo[k], x), hi[k] = fmax(hi[k], x);
        }
    }
    for (int k = 0; k < 3; k++) {
        double tol = 1e-12 * fmax(1, fabs(src->pos[k]));
        if (hi[k] - lo[k] <= tol) {
            if (!(lo[k] >= ob->lo[k] && lo[k] <= ob->hi[k])) return 0;
        } else if (!(hi[k] > ob->lo[k] && lo[k] < ob->hi[k])) {
            return 0;
        }
    }
    return 1;
}

int check_in_obstacles(errbuf *e, const polmc_scene *s, int nexplicit)
{
    for (int o = 0; o < s->nobstacles; o++) {
        const polmc_obstacle *ob = &s->obstacles[o];
        for (int d = 0; d < nexplicit; d++)
            if (inside_obstacle(ob, s->det[d].pos))
                return fail(e, key_path(index_path("detectors", d).s, "position").s,
                            "inside obstacles[%d] '%s' (a detector may lie on its faces, not in it)",
                            o, ob->name);
        for (int i = 0; i < s->nsources; i++) {
            const polmc_source *src = &s->sources[i];
            const double *x = src->type == POLMC_SOURCE_DISK ? src->center : src->pos;
            if (in_closed_obstacle(ob, x))
                return fail(e, index_path("sources", i).s, "lies in or on obstacles[%d] '%s'", o,
                            ob->name);
            if (src->type == POLMC_SOURCE_DISK ? disk_on_obstacle(s, ob, src->center, src->radius)
                                               : opening_in_obstacle(ob, src))
                return fail(e, index_path("sources", i).s,
                            "its %s reaches into or onto obstacles[%d] '%s'",
                            src->type == POLMC_SOURCE_DISK ? "disk" : "luminous opening (from the file)",
                            o, ob->name);
        }
        if (s->nsources == 0 && (in_closed_obstacle(ob, s->source.center) ||
                                 disk_on_obstacle(s, ob, s->source.center, s->source.radius)))
            return fail(e, "source.center", "the disk lies in or on obstacles[%d] '%s'", o, ob->name);
    }
    return 0;
}

