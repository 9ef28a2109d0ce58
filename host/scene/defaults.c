/* The built-in scene (the paper's room), and the defaults written out into
 * a tree (polmc_scene_fill_defaults, _effective_ior, _fill_references), so
 * that `polmc scene` prints the scene a run uses. */
#include "scene/scene_json.h"

#include <stdio.h>
#include <string.h>

/* ---- the built-in scene (METHOD §1) ------------------------------------------------ */

#define BUILTIN_DET(x) \
    "    {\"name\": \"x" x "\", \"position\": [" x ", 0.5, 0], \"normal\": [0, 0, 1]}"

static const char builtin_json[] =
    "{\n"
    "  \"room\": {\"size\": [1, 1, 1]},\n"
    "  \"materials\": {\n"
    "    \"paper\": {\"diffuse_reflectance\": 0.5, \"specular_fraction\": 0.6,\n"
    "              \"ior\": 1.5, \"specular_model\": \"fresnel\"}\n"
    "  },\n"
    "  \"faces\": {\"wall_x0\": \"paper\", \"wall_x1\": \"paper\", \"wall_y0\": \"paper\",\n"
    "            \"wall_y1\": \"paper\", \"floor\": \"paper\", \"ceiling\": \"paper\"},\n"
    "  \"source\": {\"center\": [0.5, 0.5, 1], \"radius\": 0.05, \"flux\": 1,\n"
    "             \"absorbing\": false},\n"
    "  \"detectors\": [\n"
    BUILTIN_DET("0.1") ",\n" BUILTIN_DET("0.2") ",\n" BUILTIN_DET("0.3") ",\n"
    BUILTIN_DET("0.4") ",\n" BUILTIN_DET("0.5") ",\n" BUILTIN_DET("0.6") ",\n"
    BUILTIN_DET("0.7") ",\n" BUILTIN_DET("0.8") ",\n" BUILTIN_DET("0.9") "\n"
    "  ],\n"
    "  \"estimator\": {\"image_order\": 3, \"image_series\": \"stochastic\",\n"
    "                \"image_tail_ratio\": \"auto\", \"roulette_threshold\": 0.001,\n"
    "                \"max_events\": 100000}\n"
    "}\n";

cJSON *polmc_scene_builtin(void)
{
    return cJSON_Parse(builtin_json);
}
/* ---- the defaults, written out --------------------------------------------------- */

static void add_default(cJSON *obj, const char *key, cJSON *value)
{
    if (cJSON_IsObject(obj) && !cJSON_GetObjectItemCaseSensitive(obj, key))
        cJSON_AddItemToObject(obj, key, value);
    else
        cJSON_Delete(value);
}

/* Each grid's name, margin and normal (the face's inward normal, or +axis
 * of a plane); a null plane, face, spacing or count (absent, see given() in build.c)
 * is dropped. */
static void fill_grid_defaults(cJSON *grids)
{
    if (!cJSON_IsArray(grids)) return;
    int i = 0;
    cJSON *g;
    cJSON_ArrayForEach(g, grids) {
        i++;
        if (!cJSON_IsObject(g)) continue;
        static const char *const exclusive[] = { "plane", "face", "spacing", "count" };
        for (int k = 0; k < 4; k++) {
            cJSON *v = cJSON_GetObjectItemCaseSensitive(g, exclusive[k]);
            if (cJSON_IsNull(v)) cJSON_DeleteItemFromObjectCaseSensitive(g, exclusive[k]);
        }
        char name[16];
        snprintf(name, sizeof name, "g%d", i);
        add_default(g, "name", cJSON_CreateString(name));
        add_default(g, "margin", cJSON_CreateNumber(0));
        double nrm[3] = { 0, 0, 0 };
        const cJSON *face = cJSON_GetObjectItemCaseSensitive(g, "face");
        const cJSON *plane = cJSON_GetObjectItemCaseSensitive(g, "plane");
        const cJSON *axis = cJSON_GetObjectItemCaseSensitive(plane, "axis");
        if (cJSON_IsString(face) && face->valuestring && !plane) {
            for (int f = 0; f < POLMC_NFACES; f++)
                if (!strcmp(face->valuestring, polmc_face_names[f]))
                    nrm[polmc_face_axis(f)] = polmc_face_side(f) ? -1 : 1;
        } else if (cJSON_IsString(axis) && axis->valuestring && !face) {
            const char *a = axis->valuestring;
            if (a[0] && !a[1] && strchr("xyz", a[0])) nrm[a[0] - 'x'] = 1;
        }
        if (nrm[0] != 0 || nrm[1] != 0 || nrm[2] != 0)
            add_default(g, "normal", cJSON_CreateDoubleArray(nrm, 3));
    }
}

static cJSON *vec3(double x, double y, double z)
{
    const double v[3] = { x, y, z };
    return cJSON_CreateDoubleArray(v, 3);
}

/* The sources[] form's and the obstacles' defaults (by each source's type:
 * a disk takes no aim, a luminaire no radius); the root's maintenance
 * factor and per_source only in that form, so that scenes of one `source`
 * print as before. */
static void fill_room_defaults(cJSON *root)
{
    cJSON *srcs = cJSON_GetObjectItemCaseSensitive(root, "sources"), *x;
    if (cJSON_IsArray(srcs)) {
        int i = 0;
        cJSON_ArrayForEach(x, srcs) {
            char name[16];
            snprintf(name, sizeof name, "L%d", ++i);
            if (!cJSON_IsObject(x)) continue;
            add_default(x, "name", cJSON_CreateString(name));
            const cJSON *t = cJSON_GetObjectItemCaseSensitive(x, "type");
            const char *type = cJSON_IsString(t) ? t->valuestring : "";
            if (strcmp(type, "photometric") == 0) {
                add_default(x, "aim", vec3(0, 0, -1));
                add_default(x, "c0", vec3(1, 0, 0));
                add_default(x, "multiplier", cJSON_CreateNumber(1));
            } else if (strcmp(type, "disk") == 0) {
                add_default(x, "flux", cJSON_CreateNumber(1));
                add_default(x, "absorbing", cJSON_CreateFalse());
                add_default(x, "c0", vec3(1, 0, 0));
            }
            if (strcmp(type, "photometric") == 0 || strcmp(type, "disk") == 0) {
                const double unpolarized[4] = { 1, 0, 0, 0 };
                add_default(x, "stokes", cJSON_CreateDoubleArray(unpolarized, 4));
            }
            add_default(x, "maintenance_factor", cJSON_CreateNumber(1));
        }
        add_default(root, "maintenance_factor", cJSON_CreateNumber(1));
        add_default(root, "per_source", cJSON_CreateFalse());
    }
    cJSON *obs = cJSON_GetObjectItemCaseSensitive(root, "obstacles");
    if (cJSON_IsArray(obs)) {
        int i = 0;
        cJSON_ArrayForEach(x, obs) {
            char name[16];
            snprintf(name, sizeof name, "o%d", ++i);
            add_default(x, "name", cJSON_CreateString(name));
        }
    }
}

void polmc_scene_fill_defaults(cJSON *root)
{
    if (!cJSON_IsObject(root)) return;
    cJSON *m, *d;
    cJSON *mats = cJSON_GetObjectItemCaseSensitive(root, "materials");
    if (cJSON_IsObject(mats))
        cJSON_ArrayForEach(m, mats) {
            add_default(m, "specular_fraction", cJSON_CreateNumber(0));
            add_default(m, "ior", cJSON_CreateNumber(1.5));
            add_default(m, "specular_model", cJSON_CreateString("fresnel"));
            add_default(m, "roughness", cJSON_CreateNumber(0));
            add_default(m, "diffuse_model", cJSON_CreateString("lambert"));
        }
    cJSON *src = cJSON_GetObjectItemCaseSensitive(root, "source");
    add_default(src, "flux", cJSON_CreateNumber(1));
    add_default(src, "absorbing", cJSON_CreateFalse());
    cJSON *dets = cJSON_GetObjectItemCaseSensitive(root, "detectors");
    if (cJSON_IsArray(dets)) {
        int i = 0;
        cJSON_ArrayForEach(d, dets) {
            char name[16];
            snprintf(name, sizeof name, "d%d", ++i);
            if (cJSON_IsObject(d) && !cJSON_GetObjectItemCaseSensitive(d, "name"))
                cJSON_AddItemToObject(d, "name", cJSON_CreateString(name));
        }
    }
    fill_room_defaults(root);
    fill_grid_defaults(cJSON_GetObjectItemCaseSensitive(root, "grids"));
    add_default(root, "estimator", cJSON_CreateObject());
    cJSON *est = cJSON_GetObjectItemCaseSensitive(root, "estimator");
    add_default(est, "image_order", cJSON_CreateNumber(3));
    add_default(est, "image_series", cJSON_CreateString("stochastic"));
    add_default(est, "image_tail_ratio", cJSON_CreateString("auto"));
    add_default(est, "roulette_threshold", cJSON_CreateNumber(1e-3));
    add_default(est, "max_events", cJSON_CreateNumber(100000));
    add_default(est, "near_wall_radius", cJSON_CreateNumber(0));
}

void polmc_scene_effective_ior(cJSON *root)
{
    cJSON *mats = cJSON_IsObject(root) ? cJSON_GetObjectItemCaseSensitive(root, "materials") : NULL;
    cJSON *m;
    if (!cJSON_IsObject(mats)) return;
    cJSON_ArrayForEach(m, mats) {
        cJSON *v = cJSON_IsObject(m) ? cJSON_GetObjectItemCaseSensitive(m, "ior") : NULL;
        const cJSON *vn = NULL, *vk = NULL;
        if (cJSON_IsArray(v) && cJSON_GetArraySize(v) == 2)
            vn = cJSON_GetArrayItem(v, 0), vk = cJSON_GetArrayItem(v, 1);
        else if (cJSON_IsObject(v))
            vn = cJSON_GetObjectItemCaseSensitive(v, "n"), vk = cJSON_GetObjectItemCaseSensitive(v, "k");
        if (!cJSON_IsNumber(vn) || !cJSON_IsNumber(vk)) continue;
        double n = vn->valuedouble, k = vk->valuedouble;
        cJSON *w;
        if (k == 0) {
            w = cJSON_CreateNumber(n);
        } else {
            const double nk[2] = { n, k };
            w = cJSON_CreateDoubleArray(nk, 2);
        }
        if (w && !cJSON_ReplaceItemInObjectCaseSensitive(m, "ior", w)) cJSON_Delete(w);
    }
}

/* The detectors' effective reference axes written into the tree where it
 * leaves them out or null (after polmc_scene_build: the default follows the
 * normal, so polmc_scene_fill_defaults, which runs before the --set edits,
 * cannot write it).  Tree detectors are matched to s's by index, or by name
 * where the names at that index differ. */
void polmc_scene_fill_references(cJSON *root, const polmc_scene *s)
{
    cJSON *dets = cJSON_IsObject(root) ? cJSON_GetObjectItemCaseSensitive(root, "detectors") : NULL;
    if (!cJSON_IsArray(dets)) return;
    int i = 0;
    cJSON *d;
    cJSON_ArrayForEach(d, dets) {
        const cJSON *name = cJSON_GetObjectItemCaseSensitive(d, "name");
        cJSON *ref = cJSON_GetObjectItemCaseSensitive(d, "reference");
        if (!cJSON_IsObject(d) || (ref && !cJSON_IsNull(ref))) {
            i++;
            continue;
        }
        /* by index where the name agrees or is left out, else by name */
        const char *nm = cJSON_IsString(name) ? name->valuestring : NULL;
        int k = i < s->ndet && (!nm || !strcmp(s->det[i].name, nm)) ? i : -1;
        for (int j = 0; k < 0 && nm && j < s->ndet; j++)
            if (!strcmp(s->det[j].name, nm)) k = j;
        i++;
        if (k < 0) continue;
        double r[3];
        polmc_detector_reference(&s->det[k], r);
        cJSON *v = cJSON_CreateDoubleArray(r, 3);
        if (!v) continue;
        if (ref) cJSON_ReplaceItemInObjectCaseSensitive(d, "reference", v);
        else cJSON_AddItemToObject(d, "reference", v);
    }
}
