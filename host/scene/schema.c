/* The scene parser's shared vocabulary (see schema.h): errors, dotted
 * paths, the schema table, and the "did you mean" suggester. */
#include "scene/schema.h"

#include <ctype.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- errors ------------------------------------------------------------------ */

int fail(errbuf *e, const char *path, const char *fmt, ...)
{
    if (!e->buf || e->len == 0) return -1;
    int k = path ? snprintf(e->buf, e->len, "%s: ", path) : 0;
    if (k < 0) k = 0;
    if ((size_t)k < e->len) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(e->buf + k, e->len - (size_t)k, fmt, ap);
        va_end(ap);
    }
    for (char *c = e->buf; *c; c++)
        if ((unsigned char)*c < 0x20 || *c == 0x7f) *c = '?';
    return -1;
}

void bprintf(char *buf, size_t n, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, n, fmt, ap);
    va_end(ap);
}

numstr fmtnum(double v)
{
    numstr r;
    bprintf(r.s, sizeof r.s, "%.15g", v);
    if (strtod(r.s, NULL) != v) bprintf(r.s, sizeof r.s, "%.17g", v);
    return r;
}

pathstr key_path(const char *parent, const char *key)
{
    pathstr p;
    if (parent[0]) bprintf(p.s, sizeof p.s, "%s.%s", parent, key);
    else bprintf(p.s, sizeof p.s, "%s", key);
    return p;
}

pathstr index_path(const char *parent, int i)
{
    pathstr p;
    bprintf(p.s, sizeof p.s, "%s[%d]", parent, i);
    return p;
}

const char *type_name(const cJSON *v)
{
    if (cJSON_IsNumber(v)) return "a number";
    if (cJSON_IsString(v)) return "a string";
    if (cJSON_IsBool(v)) return "a boolean";
    if (cJSON_IsNull(v)) return "null";
    if (cJSON_IsArray(v)) return "an array";
    if (cJSON_IsObject(v)) return "an object";
    return "an invalid value";
}

/* ---- the schema ---------------------------------------------------------------- */

static const shape LEAF = { SH_LEAF, NULL, NULL };
static const shape VEC3 = { SH_ARRAY, NULL, &LEAF };
static const shape VEC4 = { SH_ARRAY, NULL, &LEAF };

static const struct field room_fields[] = { { "size", &VEC3 }, { NULL, NULL } };
const shape ROOM = { SH_OBJECT, room_fields, NULL };

/* ior: a number, [n, k] or {"n": n, "k": k}; an object to the schema, so
 * that --set can reach ior.k where the tree holds the object form. */
static const struct field ior_fields[] = { { "n", &LEAF }, { "k", &LEAF }, { NULL, NULL } };
const shape IOR = { SH_OBJECT, ior_fields, NULL };

static const struct field material_fields[] = {
    { "diffuse_reflectance", &LEAF }, { "specular_fraction", &LEAF }, { "ior", &IOR },
    { "specular_model", &LEAF }, { "specular_reflectance", &LEAF }, { "roughness", &LEAF },
    { "diffuse_model", &LEAF }, { NULL, NULL }
};
const shape MATERIAL = { SH_OBJECT, material_fields, NULL };
static const shape MATERIALS = { SH_MAP, NULL, &MATERIAL };

/* The six faces in enum polmc_face order, then "all". */
const struct field face_fields[] = {
    { "wall_x0", &LEAF }, { "wall_x1", &LEAF }, { "wall_y0", &LEAF }, { "wall_y1", &LEAF },
    { "floor", &LEAF }, { "ceiling", &LEAF }, { "all", &LEAF }, { NULL, NULL }
};
const shape FACES = { SH_OBJECT, face_fields, NULL };

static const struct field source_fields[] = {
    { "center", &VEC3 }, { "radius", &LEAF }, { "flux", &LEAF }, { "absorbing", &LEAF },
    { NULL, NULL }
};
const shape SOURCE = { SH_OBJECT, source_fields, NULL };

/* sources[] (METHOD §1 "Sources"): a disk (the keys of source) or a luminaire
 * from a photometric file */
static const struct field source_item_fields[] = {
    { "name", &LEAF }, { "type", &LEAF }, { "center", &VEC3 }, { "radius", &LEAF },
    { "flux", &LEAF }, { "absorbing", &LEAF }, { "file", &LEAF }, { "position", &VEC3 },
    { "aim", &VEC3 }, { "c0", &VEC3 }, { "multiplier", &LEAF }, { "maintenance_factor", &LEAF },
    { "stokes", &VEC4 }, { NULL, NULL }
};
const shape SOURCE_ITEM = { SH_OBJECT, source_item_fields, NULL };
static const shape SOURCES = { SH_ARRAY, NULL, &SOURCE_ITEM };

/* obstacles[] (METHOD §1 "Obstacles"): boxes with a material, or one per face */
const struct field obstacle_face_fields[] = {
    { "x0", &LEAF }, { "x1", &LEAF }, { "y0", &LEAF }, { "y1", &LEAF },
    { "z0", &LEAF }, { "z1", &LEAF }, { "all", &LEAF }, { NULL, NULL }
};
static const shape OBSTACLE_FACES = { SH_OBJECT, obstacle_face_fields, NULL };
static const struct field obstacle_fields[] = {
    { "name", &LEAF }, { "min", &VEC3 }, { "max", &VEC3 }, { "material", &LEAF },
    { "materials", &OBSTACLE_FACES }, { NULL, NULL }
};
const shape OBSTACLE = { SH_OBJECT, obstacle_fields, NULL };
static const shape OBSTACLES = { SH_ARRAY, NULL, &OBSTACLE };

static const struct field detector_fields[] = {
    { "name", &LEAF }, { "position", &VEC3 }, { "normal", &VEC3 }, { "reference", &VEC3 },
    { NULL, NULL }
};
const shape DETECTOR = { SH_OBJECT, detector_fields, NULL };
static const shape DETECTORS = { SH_ARRAY, NULL, &DETECTOR };

/* grids[] (docs/USER_GUIDE.md "Work-plane grids"): points on a plane or a face */
static const shape PAIR = { SH_ARRAY, NULL, &LEAF };
static const struct field plane_fields[] = { { "axis", &LEAF }, { "offset", &LEAF }, { NULL, NULL } };
const shape PLANE = { SH_OBJECT, plane_fields, NULL };
static const struct field grid_fields[] = {
    { "name", &LEAF }, { "plane", &PLANE }, { "face", &LEAF }, { "normal", &VEC3 },
    { "spacing", &PAIR }, { "count", &PAIR }, { "margin", &LEAF }, { "obstacle", &LEAF },
    { NULL, NULL }
};
const shape GRID = { SH_OBJECT, grid_fields, NULL };
static const shape GRIDS = { SH_ARRAY, NULL, &GRID };

static const struct field estimator_fields[] = {
    { "image_order", &LEAF }, { "roulette_threshold", &LEAF }, { "max_events", &LEAF },
    { "near_wall_radius", &LEAF }, { "image_series", &LEAF }, { "image_tail_ratio", &LEAF },
    { NULL, NULL }
};
const shape ESTIMATOR = { SH_OBJECT, estimator_fields, NULL };

static const struct field root_fields[] = {
    { "room", &ROOM }, { "materials", &MATERIALS }, { "faces", &FACES },
    { "source", &SOURCE }, { "sources", &SOURCES }, { "obstacles", &OBSTACLES },
    { "maintenance_factor", &LEAF }, { "per_source", &LEAF }, { "detectors", &DETECTORS }, { "grids", &GRIDS },
    { "estimator", &ESTIMATOR }, { NULL, NULL }
};
const shape ROOT = { SH_OBJECT, root_fields, NULL };

const struct field *find_field(const shape *sh, const char *name)
{
    for (const struct field *f = sh->fields; f && f->name; f++)
        if (strcmp(f->name, name) == 0) return f;
    return NULL;
}

/* ---- "did you mean" ------------------------------------------------------------- */

/* Optimal-string-alignment distance, case-insensitive; large for long words. */
static size_t edit_distance(const char *a, const char *b)
{
    size_t n = strlen(a), m = strlen(b);
    if (n > SUGGEST_MAXLEN || m > SUGGEST_MAXLEN) return (size_t)-1;
    size_t d[SUGGEST_MAXLEN + 1][SUGGEST_MAXLEN + 1];
    for (size_t i = 0; i <= n; i++) d[i][0] = i;
    for (size_t j = 0; j <= m; j++) d[0][j] = j;
    for (size_t i = 1; i <= n; i++) {
        for (size_t j = 1; j <= m; j++) {
            int ca = tolower((unsigned char)a[i - 1]), cb = tolower((unsigned char)b[j - 1]);
            size_t best = d[i - 1][j - 1] + (ca != cb);
            if (d[i - 1][j] + 1 < best) best = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < best) best = d[i][j - 1] + 1;
            if (i > 1 && j > 1 && ca == tolower((unsigned char)b[j - 2]) &&
                tolower((unsigned char)a[i - 2]) == cb && d[i - 2][j - 2] + 1 < best)
                best = d[i - 2][j - 2] + 1;
            d[i][j] = best;
        }
    }
    return d[n][m];
}

void consider(suggester *s, const char *cand)
{
    size_t len = strlen(cand);
    size_t limit = len <= 4 ? 1 : len <= 8 ? 2 : 3;
    size_t d = edit_distance(s->word, cand);
    if (d <= limit && d < s->dist) {
        s->best = cand;
        s->dist = d;
    }
}

const char *suggest_field(const shape *sh, const char *word)
{
    suggester s = { word, NULL, (size_t)-1 };
    for (const struct field *f = sh->fields; f && f->name; f++) consider(&s, f->name);
    return s.best;
}

const char *suggest_key(const cJSON *obj, const char *word)
{
    suggester s = { word, NULL, (size_t)-1 };
    const cJSON *c;
    if (obj) cJSON_ArrayForEach(c, obj) if (c->string) consider(&s, c->string);
    return s.best;
}

hintstr hint(const char *best)
{
    hintstr h;
    h.s[0] = '\0';
    if (best) bprintf(h.s, sizeof h.s, " (did you mean '%s'?)", best);
    return h;
}
