/* What the files of the scene parser share, and nothing outside host/scene/
 * sees (the rest of the host includes scene_json.h): the one-line errors
 * and dotted paths, the schema table, and the "did you mean" suggester.
 *
 * One schema table lists the keys allowed in every object; it drives the
 * unknown-key checks of polmc_scene_build() (build.c), their "did you mean"
 * suggestions, and the path walk of polmc_scene_set() (set.c).  The value
 * checks are plain code, one small function per object (build.c).  Every
 * error is one line, "<dotted.path>: <problem>", with no trailing newline.
 */
#ifndef POLMC_SCENE_SCHEMA_H
#define POLMC_SCENE_SCHEMA_H

#include <stddef.h>
#include <cjson/cJSON.h>

/* The code calls these by their short names; the symbols carry the
 * library's polmc_ prefix, since libpolmc.a is installed and a client's own
 * fail() or hint() must not clash with them. */
#define fail polmc_scene_json_fail
#define bprintf polmc_scene_json_bprintf
#define fmtnum polmc_scene_json_fmtnum
#define key_path polmc_scene_json_key_path
#define index_path polmc_scene_json_index_path
#define type_name polmc_scene_json_type_name
#define find_field polmc_scene_json_find_field
#define consider polmc_scene_json_consider
#define suggest_field polmc_scene_json_suggest_field
#define suggest_key polmc_scene_json_suggest_key
#define hint polmc_scene_json_hint
#define ROOM polmc_scene_json_room
#define IOR polmc_scene_json_ior
#define MATERIAL polmc_scene_json_material
#define face_fields polmc_scene_json_face_fields
#define FACES polmc_scene_json_faces
#define SOURCE polmc_scene_json_source
#define SOURCE_ITEM polmc_scene_json_source_item
#define OBSTACLE polmc_scene_json_obstacle
#define obstacle_face_fields polmc_scene_json_obstacle_face_fields
#define DETECTOR polmc_scene_json_detector
#define PLANE polmc_scene_json_plane
#define GRID polmc_scene_json_grid
#define ESTIMATOR polmc_scene_json_estimator
#define ROOT polmc_scene_json_root

/* ---- errors ------------------------------------------------------------------ */

typedef struct {
    char *buf;
    size_t len;
} errbuf;

#if defined(__GNUC__)
#define PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define PRINTF_LIKE(f, a)
#endif

/* Writes "path: message" (or just the message when path is NULL); returns -1.
 * Control characters (from names, paths and values the user wrote) become
 * '?', so that the message stays one line. */
PRINTF_LIKE(3, 4)
int fail(errbuf *e, const char *path, const char *fmt, ...);

/* snprintf that may truncate, on purpose (paths and names are bounded). */
PRINTF_LIKE(3, 4)
void bprintf(char *buf, size_t n, const char *fmt, ...);

/* The shortest of %.15g / %.17g that reads back as v. */
typedef struct { char s[32]; } numstr;

numstr fmtnum(double v);

/* Dotted paths: "room.size", "detectors[3].normal". */
typedef struct { char s[320]; } pathstr;

pathstr key_path(const char *parent, const char *key);
pathstr index_path(const char *parent, int i);

/* "a number", "a string", ... for "must be X (got Y)". */
const char *type_name(const cJSON *v);

/* ---- the schema ---------------------------------------------------------------- */

enum shape_kind { SH_LEAF, SH_OBJECT, SH_MAP, SH_ARRAY };

struct field;
typedef struct shape {
    enum shape_kind kind;
    const struct field *fields;  /* SH_OBJECT: the allowed keys, NULL-terminated */
    const struct shape *elem;    /* SH_MAP, SH_ARRAY: the shape of each entry */
} shape;

struct field {
    const char *name;
    const shape *sh;
};

/* The objects that build.c checks, and the root that set.c walks from. */
extern const shape ROOM, IOR, MATERIAL, FACES, SOURCE, SOURCE_ITEM, OBSTACLE, DETECTOR, PLANE, GRID,
    ESTIMATOR, ROOT;
/* An obstacle's six faces in lf order, then "all". */
extern const struct field obstacle_face_fields[];

/* The six faces in enum polmc_face order, then "all". */
extern const struct field face_fields[];

const struct field *find_field(const shape *sh, const char *name);

/* ---- "did you mean" ------------------------------------------------------------- */

#define SUGGEST_MAXLEN 64

/* The closest candidate so far to word; start with { word, NULL, (size_t)-1 }. */
typedef struct {
    const char *word;
    const char *best;
    size_t dist;
} suggester;

void consider(suggester *s, const char *cand);
const char *suggest_field(const shape *sh, const char *word);
const char *suggest_key(const cJSON *obj, const char *word);

/* " (did you mean 'x'?)" or "". */
typedef struct { char s[SUGGEST_MAXLEN + 32]; } hintstr;

hintstr hint(const char *best);

#endif
