/* polmc_scene_build(): the tree checked against the schema (schema.c) and
 * each object's values checked by plain code, one small function per
 * object, into a polmc_scene (METHOD §1, §3).  The sources[] form, the
 * obstacles and what they exclude are in build_room.c. */
#include "scene/scene_json.h"
#include "scene/schema.h"
#include "scene/build_internal.h"
#include "polmc/image_tail.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- typed getters ------------------------------------------------------------- */

const cJSON *bld_child(const cJSON *obj, const char *key)
{
    return cJSON_GetObjectItemCaseSensitive(obj, key);
}

static int check_duplicates(errbuf *e, const cJSON *obj, const char *path)
{
    const cJSON *c;
    cJSON_ArrayForEach(c, obj) {
        for (const cJSON *p = obj->child; p != c; p = p->next)
            if (c->string && p->string && strcmp(c->string, p->string) == 0)
                return fail(e, key_path(path, c->string).s, "duplicate key");
    }
    return 0;
}

/* v must be an object whose keys all belong to sh, each once. */
int bld_check_object(errbuf *e, const cJSON *v, const char *path, const shape *sh)
{
    if (!cJSON_IsObject(v))
        return fail(e, path[0] ? path : "scene", "must be an object (got %s)", type_name(v));
    const cJSON *c;
    cJSON_ArrayForEach(c, v) {
        if (!find_field(sh, c->string))
            return fail(e, key_path(path, c->string).s, "unknown key%s",
                        hint(suggest_field(sh, c->string)).s);
    }
    return check_duplicates(e, v, path);
}

static int require(errbuf *e, const cJSON *obj, const char *path, const char *key,
                   const cJSON **out)
{
    *out = bld_child(obj, key);
    return *out ? 0 : fail(e, key_path(path, key).s, "missing");
}

static int as_number(errbuf *e, const cJSON *v, const char *path, double *out)
{
    if (!cJSON_IsNumber(v)) return fail(e, path, "must be a number (got %s)", type_name(v));
    if (!isfinite(v->valuedouble)) return fail(e, path, "must be finite");
    *out = v->valuedouble;
    return 0;
}

static int check_range(errbuf *e, const char *path, double v, range r)
{
    if (r.lo_open ? !(v > r.lo) : !(v >= r.lo))
        return fail(e, path, "must be %s %s (got %s)", r.lo_open ? ">" : ">=",
                    fmtnum(r.lo).s, fmtnum(v).s);
    if (r.hi_open ? !(v < r.hi) : !(v <= r.hi))
        return fail(e, path, "must be %s %s (got %s)", r.hi_open ? "<" : "<=",
                    fmtnum(r.hi).s, fmtnum(v).s);
    return 0;
}

/* obj.key as a number in r; def when absent and not required. */
int bld_get_number(errbuf *e, const cJSON *obj, const char *opath, const char *key,
                   int required, double def, range r, double *out)
{
    pathstr p = key_path(opath, key);
    const cJSON *v = bld_child(obj, key);
    if (!v) {
        *out = def;
        return required ? fail(e, p.s, "missing") : 0;
    }
    if (as_number(e, v, p.s, out)) return -1;
    return check_range(e, p.s, *out, r);
}

/* obj.key as an integer in [lo, hi]; def when absent. */
static int get_integer(errbuf *e, const cJSON *obj, const char *opath, const char *key,
                       long def, long lo, long hi, long *out)
{
    pathstr p = key_path(opath, key);
    const cJSON *v = bld_child(obj, key);
    double x = 0;
    *out = def;
    if (!v) return 0;
    if (as_number(e, v, p.s, &x)) return -1;
    if (floor(x) != x) return fail(e, p.s, "must be an integer (got %s)", fmtnum(x).s);
    if (check_range(e, p.s, x, (range){ (double)lo, (double)hi, 0, 0 })) return -1;
    *out = (long)x;
    return 0;
}

int bld_get_string(errbuf *e, const cJSON *obj, const char *opath, const char *key,
                   const char *def, const char **out)
{
    const cJSON *v = bld_child(obj, key);
    *out = def;
    if (!v) return 0;
    if (!cJSON_IsString(v) || !v->valuestring)
        return fail(e, key_path(opath, key).s, "must be a string (got %s)", type_name(v));
    *out = v->valuestring;
    return 0;
}

int bld_get_bool(errbuf *e, const cJSON *obj, const char *opath, const char *key,
                 int def, int *out)
{
    const cJSON *v = bld_child(obj, key);
    *out = def;
    if (!v) return 0;
    if (!cJSON_IsBool(v))
        return fail(e, key_path(opath, key).s, "must be true or false (got %s)", type_name(v));
    *out = cJSON_IsTrue(v);
    return 0;
}

/* obj.key as an array of exactly 3 finite numbers (required). */
int bld_get_vecn(errbuf *e, const cJSON *obj, const char *opath, const char *key, int n,
                 double *out)
{
    pathstr p = key_path(opath, key);
    const cJSON *v;
    if (require(e, obj, opath, key, &v)) return -1;
    if (!cJSON_IsArray(v))
        return fail(e, p.s, "must be an array of %d numbers (got %s)", n, type_name(v));
    int m = cJSON_GetArraySize(v);
    if (m != n)
        return fail(e, p.s, "must be an array of %d numbers (got %d element%s)", n, m,
                    m == 1 ? "" : "s");
    for (int k = 0; k < n; k++)
        if (as_number(e, cJSON_GetArrayItem(v, k), index_path(p.s, k).s, &out[k])) return -1;
    return 0;
}

int bld_get_vec3(errbuf *e, const cJSON *obj, const char *opath, const char *key,
                 double out[3])
{
    return bld_get_vecn(e, obj, opath, key, 3, out);
}

/* Copies a name of at most POLMC_NAME_MAX - 1 characters. */
int bld_check_name(errbuf *e, const char *path, const char *what, const char *name)
{
    if (!name[0]) return fail(e, path, "%s must not be empty", what);
    if (strlen(name) >= POLMC_NAME_MAX)
        return fail(e, path, "%s too long (at most %d characters)", what, POLMC_NAME_MAX - 1);
    return 0;
}

/* ---- room ---------------------------------------------------------------------- */

static int build_room(errbuf *e, const cJSON *room, polmc_scene *out)
{
    if (bld_check_object(e, room, "room", &ROOM)) return -1;
    if (bld_get_vec3(e, room, "room", "size", out->size)) return -1;
    for (int k = 0; k < 3; k++)
        if (check_range(e, index_path("room.size", k).s, out->size[k],
                        (range){ 0, 1e6, 1, 0 }))
            return -1;
    return 0;
}

/* ---- materials ----------------------------------------------------------------- */

static int parse_model(errbuf *e, const cJSON *m, const char *path, int *model)
{
    static const char *const names[] = { "fresnel", "fresnel-normalized" };
    const char *s;
    if (bld_get_string(e, m, path, "specular_model", names[0], &s)) return -1;
    for (int i = 0; i < 2; i++)
        if (strcmp(s, names[i]) == 0) {
            *model = i;
            return 0;
        }
    suggester sg = { s, NULL, (size_t)-1 };
    for (int i = 0; i < 2; i++) consider(&sg, names[i]);
    return fail(e, key_path(path, "specular_model").s,
                "must be \"fresnel\" or \"fresnel-normalized\" (got \"%s\")%s", s,
                hint(sg.best).s);
}

/* specular_reflectance: required by, and only allowed with, fresnel-normalized (§3.3). */
static int parse_rho_s(errbuf *e, const cJSON *m, const char *path, polmc_material *out)
{
    pathstr p = key_path(path, "specular_reflectance");
    const cJSON *v = bld_child(m, "specular_reflectance");
    out->rho_s = 0;
    if (out->model == POLMC_FRESNEL) {
        if (v)
            return fail(e, p.s, "only allowed with \"specular_model\": \"fresnel-normalized\" "
                                "(the physical \"fresnel\" model takes its reflectance "
                                "from the ior)");
        return 0;
    }
    if (!v) return fail(e, p.s, "missing (required by \"specular_model\": \"fresnel-normalized\")");
    if (as_number(e, v, p.s, &out->rho_s)) return -1;
    if (!(out->rho_s > 0)) return fail(e, p.s, "must be > 0 (got %s)", fmtnum(out->rho_s).s);
    if (out->rho_s > 0.5)
        return fail(e, p.s,
                    "must be <= 0.5 (got %s): at the Brewster angle the fresnel-normalized "
                    "matrix would reflect more light than it receives",
                    fmtnum(out->rho_s).s);
    return 0;
}

/* ior: the number n of a dielectric (k = 0, n in (1, 1000]), or the complex
 * index N = n + ik (METHOD §3.2) as [n, k] or {"n": n, "k": k}, k in
 * [0, 1000]; with k > 0 (a metal) n may be below 1 (silver: 0.12), n in
 * [0.001, 1000].  The bounds keep |N|² inside the float kernel's range:
 * 1000 above, as for a real n, and n >= 0.001 below, where N² of a smaller
 * n and k could underflow to 0 and leave r_p = 0/0 at normal incidence. */
static int parse_ior(errbuf *e, const cJSON *m, const char *path, polmc_material *out)
{
    pathstr p = key_path(path, "ior"), pn, pk;
    const cJSON *v = bld_child(m, "ior"), *vn, *vk;
    out->n = 1.5, out->k = 0;
    if (!v) return 0;
    if (cJSON_IsNumber(v))
        return as_number(e, v, p.s, &out->n) || check_range(e, p.s, out->n, (range){ 1, 1000, 1, 0 });
    if (cJSON_IsArray(v)) {
        int cnt = cJSON_GetArraySize(v);
        if (cnt != 2)
            return fail(e, p.s, "must be a number or [n, k] (got %d element%s)", cnt,
                        cnt == 1 ? "" : "s");
        vn = cJSON_GetArrayItem(v, 0), vk = cJSON_GetArrayItem(v, 1);
        pn = index_path(p.s, 0), pk = index_path(p.s, 1);
    } else if (cJSON_IsObject(v)) {
        if (bld_check_object(e, v, p.s, &IOR) || require(e, v, p.s, "n", &vn) ||
            require(e, v, p.s, "k", &vk))
            return -1;
        pn = key_path(p.s, "n"), pk = key_path(p.s, "k");
    } else {
        return fail(e, p.s, "must be a number, [n, k] or {\"n\": n, \"k\": k} (got %s)",
                    type_name(v));
    }
    if (as_number(e, vn, pn.s, &out->n) || as_number(e, vk, pk.s, &out->k) ||
        check_range(e, pk.s, out->k, (range){ 0, 1000, 0, 0 }))
        return -1;
    if (out->k == 0 && !(out->n > 1))
        return fail(e, pn.s, "must be > 1 when k = 0 (got %s; n <= 1 needs k > 0, a metal)",
                    fmtnum(out->n).s);
    return check_range(e, pn.s, out->n, (range){ 0.001, 1000, 0, 0 });
}

/* roughness: GGX α of the specular part (METHOD §3.4), 0 (a smooth mirror)
 * or in [POLMC_ROUGHNESS_MIN, 1]: below it the lobe is a spike the float
 * kernel cannot evaluate and the local estimate's variance has no bound. */
static int parse_roughness(errbuf *e, const cJSON *m, const char *path, polmc_material *out)
{
    pathstr p = key_path(path, "roughness");
    if (bld_get_number(e, m, path, "roughness", 0, 0, (range){ 0, 1, 0, 0 }, &out->roughness)) return -1;
    if (out->roughness > 0 && out->roughness < POLMC_ROUGHNESS_MIN)
        return fail(e, p.s, "must be 0 (a smooth mirror) or at least %g (got %s): a narrower lobe is a "
                            "mirror to every detector, and its local estimate has no useful variance",
                    POLMC_ROUGHNESS_MIN, fmtnum(out->roughness).s);
    return 0;
}

/* diffuse_model: "lambert" (depolarizing, METHOD §3.1) or "fresnel" (refracted
 * in and out through the surface, §3.5), which needs a dielectric: light does
 * not come back out from below a metal's surface. */
static int parse_diffuse_model(errbuf *e, const cJSON *m, const char *path, polmc_material *out)
{
    static const char *const names[] = { "lambert", "fresnel" };
    const char *s;
    pathstr p = key_path(path, "diffuse_model");
    if (bld_get_string(e, m, path, "diffuse_model", names[0], &s)) return -1;
    out->diffuse_model = -1;
    for (int i = 0; i < 2; i++)
        if (strcmp(s, names[i]) == 0) out->diffuse_model = i;
    if (out->diffuse_model < 0) {
        suggester sg = { s, NULL, (size_t)-1 };
        for (int i = 0; i < 2; i++) consider(&sg, names[i]);
        return fail(e, p.s, "must be \"lambert\" or \"fresnel\" (got \"%s\")%s", s, hint(sg.best).s);
    }
    if (out->diffuse_model == POLMC_DIFFUSE_FRESNEL && out->k > 0)
        return fail(e, p.s, "\"fresnel\" needs a dielectric ior (k = 0, got k = %s): light does not "
                            "come back out from below a metal's surface",
                    fmtnum(out->k).s);
    return 0;
}

int bld_parse_material(errbuf *e, const cJSON *m, const char *path, polmc_material *out)
{
    memset(out, 0, sizeof *out);
    if (bld_check_object(e, m, path, &MATERIAL)) return -1;
    if (bld_get_number(e, m, path, "diffuse_reflectance", 1, 0, (range){ 0, 1, 0, 0 }, &out->rho_d) ||
        bld_get_number(e, m, path, "specular_fraction", 0, 0, (range){ 0, 1, 0, 0 }, &out->a) ||
        parse_ior(e, m, path, out) ||
        parse_model(e, m, path, &out->model) || parse_rho_s(e, m, path, out) ||
        parse_roughness(e, m, path, out) || parse_diffuse_model(e, m, path, out))
        return -1;
    return 0;
}

/* Every material is checked, used or not. */
static int check_materials(errbuf *e, const cJSON *mats)
{
    if (!cJSON_IsObject(mats))
        return fail(e, "materials", "must be an object (got %s)", type_name(mats));
    if (!mats->child) return fail(e, "materials", "must define at least one material");
    if (check_duplicates(e, mats, "materials")) return -1;
    const cJSON *m;
    cJSON_ArrayForEach(m, mats) {
        polmc_material tmp;
        pathstr p = key_path("materials", m->string);
        if (bld_check_name(e, p.s, "material name", m->string) || bld_parse_material(e, m, p.s, &tmp))
            return -1;
    }
    return 0;
}

/* ---- faces --------------------------------------------------------------------- */

/* v (at path) names a material of mats; *m gets it. */
int bld_face_material(errbuf *e, const cJSON *v, const char *path, const cJSON *mats,
                      const cJSON **m)
{
    if (!cJSON_IsString(v) || !v->valuestring)
        return fail(e, path, "must be a string naming a material (got %s)", type_name(v));
    *m = bld_child(mats, v->valuestring);
    if (!*m)
        return fail(e, path, "unknown material '%s'%s", v->valuestring,
                    hint(suggest_key(mats, v->valuestring)).s);
    return 0;
}

static int build_faces(errbuf *e, const cJSON *faces, const cJSON *mats, polmc_scene *out)
{
    if (bld_check_object(e, faces, "faces", &FACES)) return -1;
    const cJSON *all = bld_child(faces, "all"), *m;
    if (all && bld_face_material(e, all, "faces.all", mats, &m)) return -1;
    for (int f = 0; f < POLMC_NFACES; f++) {
        const char *name = face_fields[f].name;
        pathstr p = key_path("faces", name);
        const cJSON *v = bld_child(faces, name);
        if (!v && !all) return fail(e, p.s, "missing (name all six faces, or give \"all\")");
        if (!v) {
            v = all;
            bprintf(p.s, sizeof p.s, "faces.all");
        }
        if (bld_face_material(e, v, p.s, mats, &m)) return -1;
        if (bld_parse_material(e, m, key_path("materials", m->string).s, &out->face[f])) return -1;
        bprintf(out->face[f].name, sizeof out->face[f].name, "%s", m->string);
    }
    return 0;
}

/* ---- source -------------------------------------------------------------------- */

static int build_source(errbuf *e, const cJSON *src, polmc_scene *out)
{
    double *c = out->source.center, R;
    const double *L = out->size;
    if (bld_check_object(e, src, "source", &SOURCE) || bld_get_vec3(e, src, "source", "center", c) ||
        bld_get_number(e, src, "source", "radius", 1, 0, (range){ 0, HUGE_VAL, 1, 0 }, &R) ||
        bld_get_number(e, src, "source", "flux", 0, 1, (range){ 0, HUGE_VAL, 1, 0 },
                   &out->source.flux) ||
        bld_get_bool(e, src, "source", "absorbing", 0, &out->source.absorbing))
        return -1;
    out->source.radius = R;
    if (fabs(c[2] - L[2]) > 1e-9 * L[2])
        return fail(e, "source.center", "must lie on the ceiling plane z = %s (got z = %s)",
                    fmtnum(L[2]).s, fmtnum(c[2]).s);
    c[2] = L[2];
    if (c[0] - R < 0 || c[0] + R > L[0] || c[1] - R < 0 || c[1] + R > L[1])
        return fail(e, "source",
                    "disk of radius %s at (%s, %s) does not fit inside the ceiling "
                    "[0, %s] x [0, %s]",
                    fmtnum(R).s, fmtnum(c[0]).s, fmtnum(c[1]).s, fmtnum(L[0]).s,
                    fmtnum(L[1]).s);
    return 0;
}

/* ---- detectors ----------------------------------------------------------------- */

static int parse_position(errbuf *e, const cJSON *d, const char *path, const double L[3],
                          double pos[3])
{
    if (bld_get_vec3(e, d, path, "position", pos)) return -1;
    for (int k = 0; k < 3; k++) {
        double tol = 1e-12 * L[k];
        if (pos[k] < -tol || pos[k] > L[k] + tol)
            return fail(e, key_path(path, "position").s,
                        "outside the room (%c = %s is not in [0, %s])", "xyz"[k],
                        fmtnum(pos[k]).s, fmtnum(L[k]).s);
        pos[k] = pos[k] < 0 ? 0 : pos[k] > L[k] ? L[k] : pos[k];
    }
    return 0;
}

static int parse_normal(errbuf *e, const cJSON *d, const char *path, double nrm[3])
{
    if (bld_get_vec3(e, d, path, "normal", nrm)) return -1;
    double len = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    if (!(fabs(len - 1) <= 1e-6))
        return fail(e, key_path(path, "normal").s, "must be a unit vector (|n| = %.9g)", len);
    for (int k = 0; k < 3; k++) nrm[k] /= len;
    return 0;
}

/* The detector frame's reference axis (METHOD §5.1): optional (absent or
 * null: the default of polmc_detector_reference(), left as zeros here so that
 * it follows the normal); else a unit vector ⊥ the normal, both to 1e-6, made
 * exactly perpendicular and unit so that the engines' frames are too. */
static int parse_reference(errbuf *e, const cJSON *d, const char *path, const double nrm[3],
                           double ref[3])
{
    ref[0] = ref[1] = ref[2] = 0;
    const cJSON *v = bld_child(d, "reference");
    if (!v || cJSON_IsNull(v)) return 0;
    pathstr p = key_path(path, "reference");
    if (bld_get_vec3(e, d, path, "reference", ref)) return -1;
    double len = sqrt(ref[0] * ref[0] + ref[1] * ref[1] + ref[2] * ref[2]);
    if (!(fabs(len - 1) <= 1e-6))
        return fail(e, p.s, "must be a unit vector perpendicular to the normal (|r| = %.9g)", len);
    double rn = (ref[0] * nrm[0] + ref[1] * nrm[1] + ref[2] * nrm[2]) / len;
    if (!(fabs(rn) <= 1e-6))
        return fail(e, p.s, "must be perpendicular to the normal (r·n = %.9g; leave it out for "
                            "the default, which follows the normal)", rn);
    double len2 = 0;
    for (int k = 0; k < 3; k++) {
        ref[k] = ref[k] / len - rn * nrm[k];
        len2 += ref[k] * ref[k];
    }
    for (int k = 0; k < 3; k++) ref[k] /= sqrt(len2);
    return 0;
}

static int parse_detector(errbuf *e, const cJSON *d, int i, const double L[3],
                          polmc_detector *out)
{
    pathstr p = index_path("detectors", i);
    const char *name;
    if (bld_check_object(e, d, p.s, &DETECTOR) || bld_get_string(e, d, p.s, "name", NULL, &name))
        return -1;
    if (name && bld_check_name(e, key_path(p.s, "name").s, "name", name)) return -1;
    if (name) bprintf(out->name, sizeof out->name, "%s", name);
    else bprintf(out->name, sizeof out->name, "d%d", i + 1);
    return parse_position(e, d, p.s, L, out->pos) || parse_normal(e, d, p.s, out->normal) ||
                   parse_reference(e, d, p.s, out->normal, out->reference)
               ? -1
               : 0;
}

/* may_be_empty: the scene has grids, whose points are detectors too. */
static int build_detectors(errbuf *e, const cJSON *arr, int may_be_empty, polmc_scene *out)
{
    if (!cJSON_IsArray(arr))
        return fail(e, "detectors", "must be an array (got %s)", type_name(arr));
    int n = cJSON_GetArraySize(arr);
    if (n == 0 && may_be_empty) return 0;
    if (n == 0) return fail(e, "detectors", "must not be empty");
    if (n > POLMC_MAX_DETECTORS)
        return fail(e, "detectors", "too many detectors (%d; at most %d)", n, POLMC_MAX_DETECTORS);
    out->det = calloc((size_t)n, sizeof *out->det);
    if (!out->det) return fail(e, "detectors", "out of memory");
    int i = 0;
    const cJSON *d;
    cJSON_ArrayForEach(d, arr) {
        if (parse_detector(e, d, i, out->size, &out->det[i])) return -1;
        for (int j = 0; j < i; j++)
            if (strcmp(out->det[j].name, out->det[i].name) == 0)
                return fail(e, key_path(index_path("detectors", i).s, "name").s,
                            "duplicate detector name '%s' (also detectors[%d])",
                            out->det[i].name, j);
        i++;
    }
    out->ndet = n;
    return 0;
}

/* ---- grids --------------------------------------------------------------------- */

/* A key that is there and not null: null stands for "absent" in the keys that
 * exclude each other (plane/face, spacing/count), so that --set can switch
 * a grid from one form to the other. */
const cJSON *bld_given(const cJSON *obj, const char *key)
{
    const cJSON *v = bld_child(obj, key);
    return v && !cJSON_IsNull(v) ? v : NULL;
}

/* obj.key as [a, b]: positive numbers, or (integer) whole numbers in
 * [1, POLMC_MAX_DETECTORS]. */
static int get_pair(errbuf *e, const cJSON *v, const char *path, int integer, double out[2])
{
    const char *form = integer ? "[nx, ny]" : "[dx, dy] in m";
    if (!cJSON_IsArray(v))
        return fail(e, path, "must be an array of 2 numbers, %s (got %s)", form, type_name(v));
    int n = cJSON_GetArraySize(v);
    if (n != 2)
        return fail(e, path, "must be an array of 2 numbers, %s (got %d element%s)", form, n,
                    n == 1 ? "" : "s");
    for (int k = 0; k < 2; k++) {
        pathstr p = index_path(path, k);
        if (as_number(e, cJSON_GetArrayItem(v, k), p.s, &out[k])) return -1;
        if (!integer && check_range(e, p.s, out[k], (range){ 0, HUGE_VAL, 1, 0 })) return -1;
        if (integer && floor(out[k]) != out[k])
            return fail(e, p.s, "must be an integer (got %s)", fmtnum(out[k]).s);
        if (integer && check_range(e, p.s, out[k], (range){ 1, POLMC_MAX_DETECTORS, 0, 0 }))
            return -1;
    }
    return 0;
}

static int grid_face(errbuf *e, const cJSON *v, const char *path, const polmc_scene *sc,
                     polmc_grid *out)
{
    if (!cJSON_IsString(v) || !v->valuestring)
        return fail(e, path, "must be a string naming a face (got %s)", type_name(v));
    suggester sg = { v->valuestring, NULL, (size_t)-1 };
    for (int f = 0; f < POLMC_NFACES; f++) {
        if (strcmp(v->valuestring, polmc_face_names[f]) == 0) {
            out->face = f;
            out->axis = polmc_face_axis(f);
            out->offset = polmc_face_side(f) ? sc->size[out->axis] : 0;
            out->normal[out->axis] = polmc_face_side(f) ? -1 : 1;   /* inward */
            return 0;
        }
        consider(&sg, polmc_face_names[f]);
    }
    return fail(e, path, "unknown face '%s'%s (one of wall_x0, wall_x1, wall_y0, wall_y1, floor, "
                         "ceiling)", v->valuestring, hint(sg.best).s);
}

static int grid_plane(errbuf *e, const cJSON *v, const char *path, const polmc_scene *sc,
                      polmc_grid *out)
{
    const char *axis;
    if (bld_check_object(e, v, path, &PLANE)) return -1;
    pathstr pa = key_path(path, "axis"), po = key_path(path, "offset");
    const cJSON *a = bld_child(v, "axis");
    if (!a) return fail(e, pa.s, "missing (\"x\", \"y\" or \"z\": the plane's normal axis)");
    if (bld_get_string(e, v, path, "axis", NULL, &axis)) return -1;
    if (!axis[0] || axis[1] || !strchr("xyz", axis[0]))
        return fail(e, pa.s, "must be \"x\", \"y\" or \"z\" (got \"%s\")", axis);
    out->face = -1;
    out->axis = axis[0] - 'x';
    out->normal[out->axis] = 1;
    if (bld_get_number(e, v, path, "offset", 1, 0, (range){ -HUGE_VAL, HUGE_VAL, 0, 0 }, &out->offset))
        return -1;
    double L = sc->size[out->axis], tol = 1e-12 * L;
    if (out->offset < -tol || out->offset > L + tol)
        return fail(e, po.s, "outside the room (%c = %s is not in [0, %s])", axis[0],
                    fmtnum(out->offset).s, fmtnum(L).s);
    out->offset = out->offset < 0 ? 0 : out->offset > L ? L : out->offset;
    return 0;
}

/* A grid on a face of an obstacle: "obstacle": NAME and "face": x0 … z1;
 * the normal is the face's outward one. */
static int grid_obstacle(errbuf *e, const cJSON *g, const cJSON *obst, const char *path,
                         const polmc_scene *sc, polmc_grid *out)
{
    pathstr po = key_path(path, "obstacle"), pf = key_path(path, "face");
    if (bld_given(g, "plane"))
        return fail(e, key_path(path, "plane").s,
                    "not allowed together with \"obstacle\" (a grid on an obstacle lies on one of "
                    "its faces: \"face\": \"z1\" is its top)");
    if (!cJSON_IsString(obst) || !obst->valuestring)
        return fail(e, po.s, "must be a string naming an obstacle (got %s)", type_name(obst));
    int o = -1;
    suggester sg = { obst->valuestring, NULL, (size_t)-1 };
    for (int i = 0; i < sc->nobstacles; i++) {
        if (strcmp(sc->obstacles[i].name, obst->valuestring) == 0) o = i;
        consider(&sg, sc->obstacles[i].name);
    }
    if (o < 0)
        return fail(e, po.s, "no obstacle named '%s'%s", obst->valuestring, hint(sg.best).s);
    const cJSON *face = bld_given(g, "face");
    if (!face) return fail(e, pf.s, "missing (the obstacle's face: x0, x1, y0, y1, z0 or z1)");
    if (!cJSON_IsString(face) || !face->valuestring)
        return fail(e, pf.s, "must be a string naming a face (got %s)", type_name(face));
    int lf = -1;
    for (int f = 0; f < POLMC_NFACES; f++)
        if (strcmp(face->valuestring, polmc_obstacle_face_names[f]) == 0) lf = f;
    if (lf < 0)
        return fail(e, pf.s, "unknown obstacle face '%s' (one of x0, x1, y0, y1, z0, z1)",
                    face->valuestring);
    const polmc_obstacle *ob = &sc->obstacles[o];
    out->face = -1;
    out->obstacle = o + 1;
    out->axis = lf / 2;
    out->offset = lf % 2 ? ob->hi[out->axis] : ob->lo[out->axis];
    out->normal[out->axis] = lf % 2 ? 1 : -1;   /* outward */
    return 0;
}

/* One grid's geometry and point counts (not its points). */
static int parse_grid(errbuf *e, const cJSON *g, int gi, const polmc_scene *sc, polmc_grid *out)
{
    pathstr p = index_path("grids", gi);
    pathstr pn = key_path(p.s, "name"), pm = key_path(p.s, "margin");
    pathstr psp = key_path(p.s, "spacing"), pc = key_path(p.s, "count");
    const char *name;
    memset(out, 0, sizeof *out);
    if (bld_check_object(e, g, p.s, &GRID) || bld_get_string(e, g, p.s, "name", NULL, &name)) return -1;
    if (name) {
        if (bld_check_name(e, pn.s, "name", name)) return -1;
        /* it names the points, NAME[i,j], and the files of --plot */
        if (strspn(name, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-") !=
            strlen(name))
            return fail(e, pn.s, "'%s': only letters, digits, '_', '-' and '.' (it names the "
                                 "points NAME[i,j] and the files of --plot)", name);
        bprintf(out->name, sizeof out->name, "%s", name);
    } else {
        bprintf(out->name, sizeof out->name, "g%d", gi + 1);
    }
    const cJSON *face = bld_given(g, "face"), *plane = bld_given(g, "plane"), *obst = bld_given(g, "obstacle");
    double ext_lo[2], ext_hi[2];   /* the plane's extent: the room's, or the obstacle face's */
    if (obst) {
        if (grid_obstacle(e, g, obst, p.s, sc, out)) return -1;
    } else if (face && plane)
        return fail(e, key_path(p.s, "plane").s,
                    "not allowed together with \"face\" (a grid lies on a face or on a plane)");
    if (!face && !plane)
        return fail(e, key_path(p.s, "plane").s,
                    "missing (give \"plane\": {\"axis\": \"z\", \"offset\": H} or \"face\": FACE)");
    if (!obst && (face ? grid_face(e, face, key_path(p.s, "face").s, sc, out)
                       : grid_plane(e, plane, key_path(p.s, "plane").s, sc, out)))
        return -1;
    out->u = out->axis == 0 ? 1 : 0;
    out->v = out->axis == 2 ? 1 : 2;
    for (int k = 0; k < 2; k++) {
        int ax = k ? out->v : out->u;
        const polmc_obstacle *ob = out->obstacle ? &sc->obstacles[out->obstacle - 1] : NULL;
        ext_lo[k] = ob ? ob->lo[ax] : 0;
        ext_hi[k] = ob ? ob->hi[ax] : sc->size[ax];
    }
    if (bld_child(g, "normal") && parse_normal(e, g, p.s, out->normal)) return -1;
    if (bld_get_number(e, g, p.s, "margin", 0, 0, (range){ 0, HUGE_VAL, 0, 0 }, &out->margin))
        return -1;
    double Lu = ext_hi[0] - ext_lo[0], Lv = ext_hi[1] - ext_lo[1], w[2];
    w[0] = Lu - 2 * out->margin;
    w[1] = Lv - 2 * out->margin;
    if (!(w[0] > 0 && w[1] > 0))
        return fail(e, pm.s, "leaves no area: the plane is %s x %s m, a margin must be < %s "
                             "(got %s)",
                    fmtnum(Lu).s, fmtnum(Lv).s, fmtnum(0.5 * fmin(Lu, Lv)).s,
                    fmtnum(out->margin).s);
    out->lo[0] = ext_lo[0] + out->margin;
    out->lo[1] = ext_lo[1] + out->margin;
    out->hi[0] = ext_hi[0] - out->margin;
    out->hi[1] = ext_hi[1] - out->margin;
    const cJSON *sp = bld_given(g, "spacing"), *ct = bld_given(g, "count");
    if (sp && ct) return fail(e, pc.s, "not allowed together with \"spacing\" (give one of them)");
    if (!sp && !ct)
        return fail(e, psp.s, "missing (give \"spacing\": [dx, dy] in m, or \"count\": [nx, ny])");
    double q[2];
    if (get_pair(e, sp ? sp : ct, sp ? psp.s : pc.s, !sp, q)) return -1;
    int n[2];
    for (int k = 0; k < 2; k++) {
        /* EN 12464-1: cells of at most the spacing; 1e-9 so that 5 m at 0.5 m
         * is 10 cells whatever the rounding of 5/0.5 */
        double c = sp ? ceil(w[k] / q[k] - 1e-9) : q[k];
        if (c < 1) c = 1;
        if (c > POLMC_MAX_DETECTORS)
            return fail(e, psp.s, "%s m cells over %s m make %.0f points along %c (at most %d "
                                  "in all)",
                        fmtnum(q[k]).s, fmtnum(w[k]).s, c, "xyz"[k ? out->v : out->u],
                        POLMC_MAX_DETECTORS);
        n[k] = (int)c;
    }
    out->nx = n[0];
    out->ny = n[1];
    char last[POLMC_NAME_MAX + 32];
    int len = snprintf(last, sizeof last, "%s[%d,%d]", out->name, n[0] - 1, n[1] - 1);
    if (len >= POLMC_NAME_MAX)
        return fail(e, name ? pn.s : p.s, "too long for its point names ('%s' has %d characters; "
                                          "at most %d)",
                    last, len, POLMC_NAME_MAX - 1);
    return 0;
}

/* 1 when name is "GRID[i,j]" of a point of g. */
static int names_point_of(const char *name, const polmc_grid *g)
{
    size_t L = strlen(g->name);
    int i, j, used = 0;
    if (strncmp(name, g->name, L) != 0 || name[L] != '[') return 0;
    if (sscanf(name + L, "[%d,%d]%n", &i, &j, &used) != 2 || used == 0) return 0;
    char again[POLMC_NAME_MAX + 32];
    snprintf(again, sizeof again, "%s[%d,%d]", g->name, i, j);
    return strcmp(again, name) == 0 && i >= 0 && i < g->nx && j >= 0 && j < g->ny;
}

/* The grids, and their points appended to the detectors. */
static int build_grids(errbuf *e, const cJSON *arr, polmc_scene *out)
{
    if (!cJSON_IsArray(arr)) return fail(e, "grids", "must be an array (got %s)", type_name(arr));
    int n = cJSON_GetArraySize(arr);
    if (n == 0) return fail(e, "grids", "must not be empty (leave it out)");
    if (n > POLMC_MAX_DETECTORS)
        return fail(e, "grids", "too many grids (%d; at most %d points in all)", n,
                    POLMC_MAX_DETECTORS);
    out->grid = calloc((size_t)n, sizeof *out->grid);
    if (!out->grid) return fail(e, "grids", "out of memory");
    int total = out->ndet, gi = 0;
    const cJSON *g;
    cJSON_ArrayForEach(g, arr) {
        polmc_grid *gr = &out->grid[gi];
        pathstr p = index_path("grids", gi);
        if (parse_grid(e, g, gi, out, gr)) return -1;
        out->ngrid = gi + 1;   /* freed with the scene from here on */
        int points = gr->nx * gr->ny;
        if (points > POLMC_MAX_DETECTORS - total)
            return fail(e, key_path(p.s, bld_given(g, "spacing") ? "spacing" : "count").s,
                        "%d x %d = %d points make %d detectors with the %d before (at most %d)",
                        gr->nx, gr->ny, points, total + points, total, POLMC_MAX_DETECTORS);
        gr->first = total;
        total += points;
        for (int k = 0; k < gi; k++)
            if (strcmp(out->grid[k].name, gr->name) == 0)
                return fail(e, key_path(p.s, "name").s, "duplicate grid name '%s' (also grids[%d])",
                            gr->name, k);
        for (int d = 0; d < out->ndet; d++) {
            if (strcmp(out->det[d].name, gr->name) == 0)
                return fail(e, key_path(p.s, "name").s, "'%s' is also the name of detectors[%d]",
                            gr->name, d);
            if (names_point_of(out->det[d].name, gr))
                return fail(e, key_path(index_path("detectors", d).s, "name").s,
                            "'%s' is also the name of a point of grids[%d]", out->det[d].name,
                            gi);
        }
        gi++;
    }
    polmc_detector *det = realloc(out->det, (size_t)total * sizeof *det);
    if (!det) return fail(e, "grids", "out of memory");
    out->det = det;
    for (gi = 0; gi < out->ngrid; gi++) {
        const polmc_grid *gr = &out->grid[gi];
        for (int j = 0; j < gr->ny; j++)
            for (int i = 0; i < gr->nx; i++) {
                polmc_detector *d = &det[gr->first + j * gr->nx + i];
                memset(d, 0, sizeof *d);
                bprintf(d->name, sizeof d->name, "%s[%d,%d]", gr->name, i, j);
                d->pos[gr->axis] = gr->offset;
                d->pos[gr->u] = gr->lo[0] + (i + 0.5) * ((gr->hi[0] - gr->lo[0]) / gr->nx);
                d->pos[gr->v] = gr->lo[1] + (j + 0.5) * ((gr->hi[1] - gr->lo[1]) / gr->ny);
                memcpy(d->normal, gr->normal, sizeof d->normal);
            }
    }
    out->ndet = total;
    return 0;
}

/* ---- estimator ----------------------------------------------------------------- */

/* estimator.image_series: "stochastic" (the default) or "deterministic". */
static int parse_series(errbuf *e, const cJSON *est, int *series)
{
    static const char *const names[] = { "deterministic", "stochastic" };
    const char *s;
    if (bld_get_string(e, est, "estimator", "image_series", names[1], &s)) return -1;
    for (int i = 0; i < 2; i++)
        if (strcmp(s, names[i]) == 0) {
            *series = i;   /* enum polmc_image_series order */
            return 0;
        }
    suggester sg = { s, NULL, (size_t)-1 };
    for (int i = 0; i < 2; i++) consider(&sg, names[i]);
    return fail(e, "estimator.image_series",
                "must be \"stochastic\" or \"deterministic\" (got \"%s\")%s", s, hint(sg.best).s);
}

/* estimator.image_tail_ratio: q in (0, 0.99], or "auto" (the default: 0
 * here; a run chooses it once, polmc_scene_resolve_tail_ratio in
 * host/physics/image_tail.h, which is physics and sums every image chain
 * of two orders: not the parser's job, and it would cut the fuzzer's rate
 * many times over).  Allowed, and
 * ignored, with the deterministic series, so that switching the series by
 * --set needs no other edit.  Why not up to 1: the threshold table grows
 * like 17/(1 − q) entries (include/polmc/image_tail.h). */
static int parse_tail_ratio(errbuf *e, const cJSON *est, double *q)
{
    const char *path = "estimator.image_tail_ratio";
    const cJSON *v = bld_child(est, "image_tail_ratio");
    *q = 0;
    if (!v) return 0;
    if (cJSON_IsString(v) && v->valuestring && strcmp(v->valuestring, "auto") == 0) return 0;
    if (cJSON_IsString(v))
        return fail(e, path, "must be a number in (0, 0.99] or \"auto\" (got \"%s\")",
                    v->valuestring ? v->valuestring : "");
    if (!cJSON_IsNumber(v))
        return fail(e, path, "must be a number in (0, 0.99] or \"auto\" (got %s)", type_name(v));
    if (as_number(e, v, path, q)) return -1;
    return check_range(e, path, *q, (range){ 0, POLMC_TAIL_Q_MAX, 1, 0 });
}

static int build_estimator(errbuf *e, const cJSON *est, polmc_scene *out)
{
    long order;
    out->image_order = 3;
    out->image_series = POLMC_SERIES_STOCHASTIC;
    out->image_tail_ratio = 0;
    out->roulette_threshold = 1e-3;
    out->max_events = 100000;
    if (est) {
        if (bld_check_object(e, est, "estimator", &ESTIMATOR) ||
            get_integer(e, est, "estimator", "image_order", 3, 0, POLMC_MAX_IMAGE_ORDER, &order) ||
            parse_series(e, est, &out->image_series) ||
            parse_tail_ratio(e, est, &out->image_tail_ratio) ||
            bld_get_number(e, est, "estimator", "roulette_threshold", 0, 1e-3, (range){ 0, 1, 1, 0 },
                       &out->roulette_threshold) ||
            get_integer(e, est, "estimator", "max_events", 100000, 1, 1000000000L,
                        &out->max_events) ||
            bld_get_number(e, est, "estimator", "near_wall_radius", 0, 0,
                       (range){ 0, INFINITY, 0, 0 }, &out->near_wall_radius))
            return -1;
        out->image_order = (int)order;
    }
    /* ε of the bounded local estimate (host/physics/near_wall.h) is a local repair:
     * below half the smallest room dimension, so that the near region of a
     * face is a neighbourhood of the detector and not a face-wide average
     * (the bias bound grows like ε) */
    double half = 0.5 * fmin(out->size[0], fmin(out->size[1], out->size[2]));
    if (!(out->near_wall_radius < half))
        return fail(e, "estimator.near_wall_radius",
                    "must be < half the smallest room dimension, %s (got %s)", fmtnum(half).s,
                    fmtnum(out->near_wall_radius).s);
    /* the bounded estimate replaces G by its near-region mean for a
     * Lambertian part; a lobe that depends on the direction has no such mean */
    if (out->near_wall_radius > 0 && polmc_scene_has_extended(out))
        return fail(e, "estimator.near_wall_radius",
                    "is for Lambertian surfaces; a rough or polarizing diffuse face (roughness > 0, "
                    "diffuse_model \"fresnel\") needs 0 here");
    return 0;
}

/* ---- build --------------------------------------------------------------------- */

static int build_all(errbuf *e, const cJSON *root, const char *base, polmc_scene *out)
{
    const cJSON *room, *mats, *faces;
    if (bld_check_object(e, root, "", &ROOT)) return -1;
    if (require(e, root, "", "room", &room) || build_room(e, room, out)) return -1;
    if (require(e, root, "", "materials", &mats) || check_materials(e, mats)) return -1;
    if (require(e, root, "", "faces", &faces) || build_faces(e, faces, mats, out)) return -1;
    const cJSON *src = bld_given(root, "source"), *srcs = bld_given(root, "sources");
    if (src && srcs)
        return fail(e, "sources", "not allowed together with \"source\" (one disk, or a list)");
    if (!src && !srcs) return fail(e, "source", "missing (give \"source\" or \"sources\")");
    if (src ? build_source(e, src, out) : build_sources(e, srcs, base, out)) return -1;
    double mf;
    if (bld_get_number(e, root, "", "maintenance_factor", 0, 1, (range){ 0, 1, 1, 0 }, &mf)) return -1;
    out->source.flux *= mf;
    for (int i = 0; i < out->nsources; i++) {
        out->sources[i].flux *= mf;
        out->sources[i].iscale *= mf;
    }
    const cJSON *obs = bld_given(root, "obstacles");
    if (obs && build_obstacles(e, obs, mats, out)) return -1;
    const cJSON *dets = bld_child(root, "detectors"), *grids = bld_child(root, "grids");
    if (!dets && !grids) return fail(e, "detectors", "missing (give detectors, grids or both)");
    if (dets && build_detectors(e, dets, grids != NULL, out)) return -1;
    int nexplicit = out->ndet;
    if (grids && build_grids(e, grids, out)) return -1;
    if (check_in_obstacles(e, out, nexplicit)) return -1;
    if (bld_get_bool(e, root, "", "per_source", 0, &out->per_source)) return -1;
    if (out->per_source && per_source_copies(e, out)) return -1;
    return build_estimator(e, bld_child(root, "estimator"), out);
}

int polmc_scene_build_at(const cJSON *root, const char *base, polmc_scene *out, char *err,
                         size_t errlen)
{
    errbuf e = { err, errlen };
    if (err && errlen) err[0] = '\0';
    memset(out, 0, sizeof *out);
    if (build_all(&e, root, base, out) == 0) return 0;
    polmc_scene_free(out);
    memset(out, 0, sizeof *out);
    return -1;
}

int polmc_scene_build(const cJSON *root, polmc_scene *out, char *err, size_t errlen)
{
    return polmc_scene_build_at(root, NULL, out, err, errlen);
}
