/* Scene files through the scene_json API.
 *
 * Table-driven: every bad input must be rejected, with a one-line message
 * that contains a given substring (the dotted path of the field and the
 * problem).  Most cases are edits of the built-in scene:
 *   "PATH=VALUE"   through polmc_scene_set (the edit itself must succeed),
 *   "-PATH"        deletes PATH from the tree,
 *   "+PATH=VALUE"  adds PATH (the last key may be unknown to the schema),
 * so each case says only what is wrong with it.  Malformed files are written
 * to a temporary file and read with polmc_scene_read_file (line:col).  Then
 * the good cases: the built-in scene, round trips, --set.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "check.h"
#include "physics/image_tail.h"
#include "scene/scene_json.h"

/* ---- tree helpers (independent of scene_json's own walk) ------------------ */

/* The node at a dotted path ("a.b[2].c"); with parent_out, the parent and
 * the last key (or index) instead. */
static cJSON *lookup(cJSON *root, const char *path, cJSON **parent_out, char *last_key,
                     int *last_index)
{
    char key[256];
    cJSON *node = root, *parent = NULL;
    const char *p = path;
    *last_index = -1;
    last_key[0] = '\0';
    while (*p) {
        parent = node;
        if (*p == '[') {
            int idx = atoi(p + 1);
            p = strchr(p, ']');
            if (!p) return NULL;
            p++;
            *last_index = idx;
            last_key[0] = '\0';
            node = node ? cJSON_GetArrayItem(node, idx) : NULL;
        } else {
            if (*p == '.') p++;
            size_t n = strcspn(p, ".[");
            if (n >= sizeof key) return NULL;
            memcpy(key, p, n);
            key[n] = '\0';
            p += n;
            strcpy(last_key, key);
            *last_index = -1;
            node = node ? cJSON_GetObjectItemCaseSensitive(node, key) : NULL;
        }
    }
    if (parent_out) *parent_out = parent;
    return node;
}

static int delete_path(cJSON *root, const char *path)
{
    cJSON *parent;
    char key[256];
    int idx;
    cJSON *node = lookup(root, path, &parent, key, &idx);
    if (!node || !parent) return -1;
    cJSON_Delete(cJSON_DetachItemViaPointer(parent, node));
    return 0;
}

static int add_path(cJSON *root, const char *assignment)
{
    char path[256];
    const char *eq = strchr(assignment, '=');
    if (!eq || (size_t)(eq - assignment) >= sizeof path) return -1;
    memcpy(path, assignment, (size_t)(eq - assignment));
    path[eq - assignment] = '\0';
    cJSON *parent;
    char key[256];
    int idx;
    lookup(root, path, &parent, key, &idx);
    cJSON *v = cJSON_Parse(eq + 1);
    if (!parent || !v || !key[0]) {
        cJSON_Delete(v);
        return -1;
    }
    cJSON_AddItemToObject(parent, key, v);
    return 0;
}

/* Applies one edit; 0 on success. */
static int apply_edit(cJSON *root, const char *edit, char *err, size_t n)
{
    if (edit[0] == '-') return delete_path(root, edit + 1);
    if (edit[0] == '+') return add_path(root, edit + 1);
    return polmc_scene_set(root, edit, err, n);
}

static int one_line(const char *s)
{
    return s[0] != '\0' && strchr(s, '\n') == NULL;
}

/* ---- bad scenes: edits of the built-in one -------------------------------- */

typedef struct {
    const char *edits[4];
    const char *expect;   /* substring of the error */
} bad_edit;

#define LONG_NAME "\"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\""

static const bad_edit bad_edits[] = {
    /* room */
    { { "-room" }, "room: missing" },
    { { "room=[1,1,1]" }, "room: must be an object (got an array)" },
    { { "-room.size" }, "room.size: missing" },
    { { "room.size=big" }, "room.size: must be an array of 3 numbers (got a string)" },
    { { "room.size=[1,1]" }, "room.size: must be an array of 3 numbers (got 2 elements)" },
    { { "room.size=[1,1,1,1]" }, "room.size: must be an array of 3 numbers (got 4 elements)" },
    { { "room.size=[1,0,1]" }, "room.size[1]: must be > 0 (got 0)" },
    { { "room.size=[1,-2,1]" }, "room.size[1]: must be > 0 (got -2)" },
    { { "room.size=[1,\"a\",1]" }, "room.size[1]: must be a number (got a string)" },
    { { "room.size=[1,1,1e7]" }, "room.size[2]: must be <= 1000000 (got 10000000)" },
    { { "room.size[0]=null" }, "room.size[0]: must be a number (got null)" },
    { { "+room.sizes=[1,1,1]" }, "room.sizes: unknown key (did you mean 'size'?)" },
    /* materials */
    { { "-materials" }, "materials: missing" },
    { { "materials=[]" }, "materials: must be an object (got an array)" },
    { { "materials={}" }, "materials: must define at least one material" },
    { { "materials.paper=0.5" }, "materials.paper: must be an object (got a number)" },
    { { "materials.paper.diffuse_reflectance=1.5" },
      "materials.paper.diffuse_reflectance: must be <= 1 (got 1.5)" },
    { { "materials.paper.diffuse_reflectance=-0.1" },
      "materials.paper.diffuse_reflectance: must be >= 0 (got -0.1)" },
    { { "materials.paper.diffuse_reflectance=\"0.5\"" },
      "materials.paper.diffuse_reflectance: must be a number (got a string)" },
    { { "-materials.paper.diffuse_reflectance" }, "materials.paper.diffuse_reflectance: missing" },
    { { "+materials.paper.difuse_reflectance=0.5" },
      "materials.paper.difuse_reflectance: unknown key (did you mean 'diffuse_reflectance'?)" },
    { { "materials.paper.specular_fraction=1.01" },
      "materials.paper.specular_fraction: must be <= 1 (got 1.01)" },
    { { "materials.paper.specular_fraction=-1e-9" },
      "materials.paper.specular_fraction: must be >= 0" },
    { { "materials.paper.specular_fraction=[0.5]" },
      "materials.paper.specular_fraction: must be a number (got an array)" },
    { { "materials.paper.ior=1" }, "materials.paper.ior: must be > 1 (got 1)" },
    { { "materials.paper.ior=0.9" }, "materials.paper.ior: must be > 1 (got 0.9)" },
    { { "materials.paper.ior=-1.5" }, "materials.paper.ior: must be > 1" },
    { { "materials.paper.ior=true" },
      "materials.paper.ior: must be a number, [n, k] or {\"n\": n, \"k\": k} (got a boolean)" },
    { { "materials.paper.ior=NaN" }, "materials.paper.ior: must be a number, [n, k] or" },
    { { "materials.paper.ior=1001" }, "materials.paper.ior: must be <= 1000 (got 1001)" },
    /* the complex index N = n + ik (METHOD §3.2) */
    { { "materials.paper.ior=[1.5]" }, "materials.paper.ior: must be a number or [n, k] (got 1 element)" },
    { { "materials.paper.ior=[0.96,6.69,0]" },
      "materials.paper.ior: must be a number or [n, k] (got 3 elements)" },
    { { "materials.paper.ior=[0.96,\"6.69\"]" }, "materials.paper.ior[1]: must be a number (got a string)" },
    { { "materials.paper.ior=[null,1]" }, "materials.paper.ior[0]: must be a number (got null)" },
    { { "materials.paper.ior=[0.96,-0.1]" }, "materials.paper.ior[1]: must be >= 0 (got -0.1)" },
    { { "materials.paper.ior=[0.96,1001]" }, "materials.paper.ior[1]: must be <= 1000 (got 1001)" },
    { { "materials.paper.ior=[0,3.3]" }, "materials.paper.ior[0]: must be >= 0.001 (got 0)" },
    { { "materials.paper.ior=[-0.12,3.3]" }, "materials.paper.ior[0]: must be >= 0.001 (got -0.12)" },
    { { "materials.paper.ior=[0.00099,1e-300]" }, "materials.paper.ior[0]: must be >= 0.001 (got 0.00099)" },
    { { "materials.paper.ior=[1000.5,3.3]" }, "materials.paper.ior[0]: must be <= 1000 (got 1000.5)" },
    { { "materials.paper.ior=[0.5,0]" },
      "materials.paper.ior[0]: must be > 1 when k = 0 (got 0.5; n <= 1 needs k > 0, a metal)" },
    { { "materials.paper.ior=[1,0]" }, "materials.paper.ior[0]: must be > 1 when k = 0 (got 1;" },
    { { "materials.paper.ior={\"n\": 0.12}" }, "materials.paper.ior.k: missing" },
    { { "materials.paper.ior={\"k\": 3.3}" }, "materials.paper.ior.n: missing" },
    { { "materials.paper.ior={\"n\": 0.12, \"kappa\": 3.3}" },
      "materials.paper.ior.kappa: unknown key" },
    { { "materials.paper.ior={\"n\": 0.12, \"k\": 3.3, \"k\": 3}" }, "materials.paper.ior.k: duplicate key" },
    { { "materials.paper.ior={\"n\": 0.12, \"k\": -3.3}" }, "materials.paper.ior.k: must be >= 0 (got -3.3)" },
    { { "materials.paper.ior={\"n\": 0.9, \"k\": 0}" }, "materials.paper.ior.n: must be > 1 when k = 0" },
    { { "materials.paper.ior={\"n\": true, \"k\": 1}" }, "materials.paper.ior.n: must be a number (got a boolean)" },
    /* rough and polarizing diffuse parts (METHOD §3.4–3.5) */
    { { "materials.paper.roughness=-0.1" }, "materials.paper.roughness: must be >= 0 (got -0.1)" },
    { { "materials.paper.roughness=1.5" }, "materials.paper.roughness: must be <= 1 (got 1.5)" },
    { { "materials.paper.roughness=0.0005" },
      "materials.paper.roughness: must be 0 (a smooth mirror) or at least 0.001 (got 0.0005)" },
    { { "materials.paper.roughness=\"0.1\"" }, "materials.paper.roughness: must be a number (got a string)" },
    { { "materials.paper.diffuse_model=lamberts" },
      "materials.paper.diffuse_model: must be \"lambert\" or \"fresnel\" (got \"lamberts\") (did you mean 'lambert'?)" },
    { { "materials.paper.diffuse_model=2" }, "materials.paper.diffuse_model: must be a string (got a number)" },
    { { "materials.paper.diffuse_model=fresnel", "materials.paper.ior=[0.96,6.69]" },
      "materials.paper.diffuse_model: \"fresnel\" needs a dielectric ior (k = 0, got k = 6.69)" },
    { { "materials.paper.roughness=0.2", "estimator.near_wall_radius=0.01" },
      "estimator.near_wall_radius: is for Lambertian surfaces; a rough or polarizing diffuse face" },
    { { "materials.paper.specular_model=phong" },
      "materials.paper.specular_model: must be \"fresnel\" or \"fresnel-normalized\" (got \"phong\")" },
    { { "materials.paper.specular_model=fresnel-normalised" },
      "(did you mean 'fresnel-normalized'?)" },
    { { "materials.paper.specular_model=1" },
      "materials.paper.specular_model: must be a string (got a number)" },
    { { "materials.paper.specular_model=fresnel-normalized" },
      "materials.paper.specular_reflectance: missing (required by \"specular_model\": "
      "\"fresnel-normalized\")" },
    { { "materials.paper.specular_model=fresnel-normalized",
        "materials.paper.specular_reflectance=0.6" },
      "materials.paper.specular_reflectance: must be <= 0.5 (got 0.6)" },
    { { "materials.paper.specular_model=fresnel-normalized",
        "materials.paper.specular_reflectance=0.50001" },
      "materials.paper.specular_reflectance: must be <= 0.5" },
    { { "materials.paper.specular_model=fresnel-normalized",
        "materials.paper.specular_reflectance=0" },
      "materials.paper.specular_reflectance: must be > 0 (got 0)" },
    { { "materials.paper.specular_model=fresnel-normalized",
        "materials.paper.specular_reflectance=-0.2" },
      "materials.paper.specular_reflectance: must be > 0" },
    { { "materials.paper.specular_reflectance=0.3" },
      "materials.paper.specular_reflectance: only allowed with \"specular_model\": "
      "\"fresnel-normalized\"" },
    { { "+materials.wood={\"diffuse_reflectance\": 2}" },
      "materials.wood.diffuse_reflectance: must be <= 1" },  /* unused materials are checked too */
    /* faces */
    { { "-faces" }, "faces: missing" },
    { { "faces=\"paper\"" }, "faces: must be an object (got a string)" },
    { { "-faces.floor" }, "faces.floor: missing (name all six faces, or give \"all\")" },
    { { "faces.floor=papr" }, "faces.floor: unknown material 'papr' (did you mean 'paper'?)" },
    { { "faces.floor=marble" }, "faces.floor: unknown material 'marble'" },
    { { "faces.floor=3" }, "faces.floor: must be a string naming a material (got a number)" },
    { { "faces={\"all\": \"nope\"}" }, "faces.all: unknown material 'nope'" },
    { { "+faces.roof=\"paper\"" }, "faces.roof: unknown key" },
    { { "+faces.celing=\"paper\"" }, "faces.celing: unknown key (did you mean 'ceiling'?)" },
    /* source */
    { { "-source" }, "source: missing" },
    { { "-source.center" }, "source.center: missing" },
    { { "-source.radius" }, "source.radius: missing" },
    { { "source.center=[0.5,0.5,0.9]" },
      "source.center: must lie on the ceiling plane z = 1 (got z = 0.9)" },
    { { "source.center=[0.5,0.5,1.5]" }, "source.center: must lie on the ceiling plane" },
    { { "source.center=[0.02,0.5,1]" }, "source: disk of radius 0.05 at (0.02, 0.5) does not fit "
                                        "inside the ceiling" },
    { { "source.center=[1.2,0.5,1]" }, "source: disk of radius 0.05 at (1.2, 0.5) does not fit" },
    { { "source.center=[0.5,0.99,1]" }, "does not fit inside the ceiling [0, 1] x [0, 1]" },
    { { "source.radius=0.6" }, "source: disk of radius 0.6" },
    { { "source.radius=-0.05" }, "source.radius: must be > 0 (got -0.05)" },
    { { "source.radius=0" }, "source.radius: must be > 0 (got 0)" },
    { { "source.flux=-1" }, "source.flux: must be > 0 (got -1)" },
    { { "source.flux=0" }, "source.flux: must be > 0 (got 0)" },
    { { "source.flux=\"1 lm\"" }, "source.flux: must be a number (got a string)" },
    { { "source.absorbing=yes" }, "source.absorbing: must be true or false (got a string)" },
    { { "source.absorbing=1" }, "source.absorbing: must be true or false (got a number)" },
    { { "+source.centre=[0.5,0.5,1]" }, "source.centre: unknown key (did you mean 'center'?)" },
    /* detectors */
    { { "-detectors" }, "detectors: missing" },
    { { "detectors=[]" }, "detectors: must not be empty" },
    { { "detectors={}" }, "detectors: must be an array (got an object)" },
    { { "detectors[0]=5" }, "detectors[0]: must be an object (got a number)" },
    { { "detectors[0].position=[1.1,0.5,0]" },
      "detectors[0].position: outside the room (x = 1.1 is not in [0, 1])" },
    { { "detectors[0].position=[0.5,0.5,-0.001]" },
      "detectors[0].position: outside the room (z = -0.001 is not in [0, 1])" },
    { { "detectors[3].position=[0.5,1.0001,0.5]" },
      "detectors[3].position: outside the room (y = 1.0001" },
    { { "-detectors[0].position" }, "detectors[0].position: missing" },
    { { "detectors[2].normal=[0,0,0]" }, "detectors[2].normal: must be a unit vector (|n| = 0)" },
    { { "detectors[2].normal=[0,0,2]" }, "detectors[2].normal: must be a unit vector (|n| = 2)" },
    { { "detectors[2].normal=[0.1,0,1]" }, "detectors[2].normal: must be a unit vector" },
    { { "detectors[2].normal=[0,1]" }, "detectors[2].normal: must be an array of 3 numbers" },
    { { "detectors[2].normal=[0,0,\"up\"]" }, "detectors[2].normal[2]: must be a number" },
    { { "-detectors[2].normal" }, "detectors[2].normal: missing" },
    { { "detectors[1].name=x0.1" },
      "detectors[1].name: duplicate detector name 'x0.1' (also detectors[0])" },
    { { "detectors[8].name=x0.5" },
      "detectors[8].name: duplicate detector name 'x0.5' (also detectors[4])" },
    { { "detectors[0].name=d2", "-detectors[1].name" },  /* the default name d2 clashes */
      "detectors[1].name: duplicate detector name 'd2' (also detectors[0])" },
    { { "detectors[0].name=\"\"" }, "detectors[0].name: name must not be empty" },
    { { "detectors[0].name=" LONG_NAME }, "detectors[0].name: name too long (at most 63" },
    { { "detectors[0].name=5" }, "detectors[0].name: must be a string (got a number)" },
    { { "+detectors[0].nromal=[0,0,1]" }, "detectors[0].nromal: unknown key (did you mean 'normal'?)" },
    /* the polarization frame's reference axis (METHOD §5.1) */
    { { "detectors[2].reference=[0,0,1]" },
      "detectors[2].reference: must be perpendicular to the normal (r·n = 1" },
    { { "detectors[2].reference=[0.6,0,0.8]" }, "detectors[2].reference: must be perpendicular" },
    { { "detectors[2].reference=[2,0,0]" },
      "detectors[2].reference: must be a unit vector perpendicular to the normal (|r| = 2)" },
    { { "detectors[2].reference=[0,0,0]" }, "detectors[2].reference: must be a unit vector" },
    { { "detectors[2].reference=[1,0]" }, "detectors[2].reference: must be an array of 3 numbers" },
    { { "detectors[2].reference=\"x\"" }, "detectors[2].reference: must be an array of 3 numbers" },
    { { "detectors[2].reference=[1,\"y\",0]" }, "detectors[2].reference[1]: must be a number" },
    { { "detectors[2].normal=[1,0,0]", "detectors[2].reference=[1,0,0]" },
      "detectors[2].reference: must be perpendicular to the normal" },
    { { "+detectors[0].refrence=[1,0,0]" },
      "detectors[0].refrence: unknown key (did you mean 'reference'?)" },
    /* estimator */
    { { "estimator=\"fast\"" }, "estimator: must be an object (got a string)" },
    { { "estimator.image_order=1.5" }, "estimator.image_order: must be an integer (got 1.5)" },
    { { "estimator.image_order=-1" }, "estimator.image_order: must be >= 0 (got -1)" },
    { { "estimator.image_order=65" }, "estimator.image_order: must be <= 64 (got 65)" },
    { { "estimator.image_order=1e300" }, "estimator.image_order: must be <= 64" },
    { { "estimator.image_order=\"3\"" }, "estimator.image_order: must be a number (got a string)" },
    { { "estimator.roulette_threshold=0" }, "estimator.roulette_threshold: must be > 0 (got 0)" },
    { { "estimator.roulette_threshold=2" }, "estimator.roulette_threshold: must be <= 1 (got 2)" },
    { { "estimator.max_events=0" }, "estimator.max_events: must be >= 1 (got 0)" },
    { { "estimator.max_events=1e12" }, "estimator.max_events: must be <= 1000000000" },
    { { "+estimator.image_ordr=3" }, "estimator.image_ordr: unknown key (did you mean 'image_order'?)" },
    { { "estimator.image_series=\"random\"" },
      "estimator.image_series: must be \"stochastic\" or \"deterministic\" (got \"random\")" },
    { { "estimator.image_series=\"stochastc\"" },
      "estimator.image_series: must be \"stochastic\" or \"deterministic\" (got \"stochastc\") "
      "(did you mean 'stochastic'?)" },
    { { "estimator.image_series=1" }, "estimator.image_series: must be a string (got a number)" },
    { { "estimator.image_series=\"Deterministic\"" },
      "estimator.image_series: must be \"stochastic\" or \"deterministic\" (got \"Deterministic\")" },
    { { "estimator.image_tail_ratio=0" }, "estimator.image_tail_ratio: must be > 0 (got 0)" },
    { { "estimator.image_tail_ratio=-0.5" }, "estimator.image_tail_ratio: must be > 0 (got -0.5)" },
    { { "estimator.image_tail_ratio=1" }, "estimator.image_tail_ratio: must be <= 0.99 (got 1)" },
    { { "estimator.image_tail_ratio=0.995" }, "estimator.image_tail_ratio: must be <= 0.99 (got 0.995)" },
    { { "estimator.image_tail_ratio=\"fast\"" },
      "estimator.image_tail_ratio: must be a number in (0, 0.99] or \"auto\" (got \"fast\")" },
    { { "estimator.image_tail_ratio=true" },
      "estimator.image_tail_ratio: must be a number in (0, 0.99] or \"auto\" (got a boolean)" },
    { { "estimator.image_tail_ratio=null" },
      "estimator.image_tail_ratio: must be a number in (0, 0.99] or \"auto\" (got null)" },
    { { "estimator.image_series=\"deterministic\"", "estimator.image_tail_ratio=2" },
      "estimator.image_tail_ratio: must be <= 0.99 (got 2)" },
    { { "+estimator.image_tail_rato=0.5" },
      "estimator.image_tail_rato: unknown key (did you mean 'image_tail_ratio'?)" },
    { { "estimator.near_wall_radius=-0.001" }, "estimator.near_wall_radius: must be >= 0 (got -0.001)" },
    { { "estimator.near_wall_radius=\"1cm\"" },
      "estimator.near_wall_radius: must be a number (got a string)" },
    { { "estimator.near_wall_radius=0.5" },
      "estimator.near_wall_radius: must be < half the smallest room dimension, 0.5 (got 0.5)" },
    { { "room.size=[1,1,0.1]", "source.center=[0.5,0.5,0.1]", "estimator.near_wall_radius=0.06" },
      "estimator.near_wall_radius: must be < half the smallest room dimension, 0.05 (got 0.06)" },
    { { "+estimator.near_wall_radios=0.01" },
      "estimator.near_wall_radios: unknown key (did you mean 'near_wall_radius'?)" },
    /* the root */
    { { "+detector=[]" }, "detector: unknown key (did you mean 'detectors'?)" },
    { { "+zzz_qqq_www=1" }, "zzz_qqq_www: unknown key" },
};

/* ---- bad scenes: whole texts ----------------------------------------------- */

typedef struct {
    const char *text;     /* NULL-free text */
    const char *expect;   /* substring of the error (file texts: after the file name) */
    int parse_error;      /* 1: polmc_scene_parse must fail, 0: polmc_scene_build */
} bad_text;

#define ROOM "\"room\": {\"size\": [1, 1, 1]}"
#define MATS "\"materials\": {\"p\": {\"diffuse_reflectance\": 0.5}}"
#define FACES "\"faces\": {\"all\": \"p\"}"
#define SRC "\"source\": {\"center\": [0.5, 0.5, 1], \"radius\": 0.05}"
#define DETS "\"detectors\": [{\"position\": [0.5, 0.5, 0], \"normal\": [0, 0, 1]}]"
#define MINIMAL "{" ROOM ", " MATS ", " FACES ", " SRC ", " DETS "}"

static const bad_text bad_texts[] = {
    /* malformed JSON: line and column of the first bad byte */
    { "", ":1:1: malformed JSON: unexpected end of file", 1 },
    { "   \n\n", ":3:1: malformed JSON: unexpected end of file", 1 },
    { "{\"room\": {\"size\": [1, 1, 1],}}",
      ":1:29: malformed JSON: expected a key in double quotes near '}}'", 1 },
    { "{\n  \"room\": {\"size\": [1, 1, 1]}\n  \"materials\": {}\n}",
      ":3:3: malformed JSON: expected ',' or '}' near '\"materials\": {}'", 1 },
    { "{\"room\": {\"size\": [1, 1, 1]}", ":1:29: malformed JSON: unexpected end of file", 1 },
    { "{\"room\":\n \"unterminated}", ":2:16: malformed JSON: unterminated string", 1 },
    { "{\"a\": \"tab\there\"}", ":1:11: malformed JSON: control character in a string", 1 },
    { "{\"a\": \"\\q\"}", ":1:9: malformed JSON: bad escape in a string near 'q\"}'", 1 },
    { "{\"a\": \"\\u12G4\"}", ":1:12: malformed JSON: bad \\u escape near 'G4\"}'", 1 },
    { "{'room': 1}", ":1:2: malformed JSON: expected a key in double quotes near ''room': 1}'", 1 },
    { "{\"a\": 1} x", ":1:10: malformed JSON: text after the end of the JSON value near 'x'", 1 },
    { "{\"a\" 1}", ":1:6: malformed JSON: expected ':' near '1}'", 1 },
    { "[1 2]", ":1:4: malformed JSON: expected ',' or ']' near '2]'", 1 },
    { "// comment\n{}", ":1:1: malformed JSON: expected a value near '// comment'", 1 },
    { "{\"room\": NaN}", ":1:10: malformed JSON: expected a value near 'NaN}'", 1 },
    { "{\"room\": tru}", ":1:10: malformed JSON: expected a value near 'tru}'", 1 },
    { "{\"s\": {\"radius\": .5}}", ":1:18: malformed JSON: expected a value near '.5}}'", 1 },
    { "{\"s\": {\"radius\": 1.}}", ":1:20: malformed JSON: bad number near '}}'", 1 },
    { "{\"s\": {\"radius\": -}}", ":1:19: malformed JSON: bad number near '}}'", 1 },
    { "\xEF\xBB\xBF{\"a\": }", ":1:10: malformed JSON: expected a value near '}'", 1 },
    /* valid JSON, bad scene */
    { "[1, 2]", "scene: must be an object (got an array)", 0 },
    { "42", "scene: must be an object (got a number)", 0 },
    { "null", "scene: must be an object (got null)", 0 },
    { "{}", "room: missing", 0 },
    { "{" ROOM ", " ROOM "}", "room: duplicate key", 0 },
    { "{" ROOM ", " MATS ", \"materials\": {}}", "materials: duplicate key", 0 },
    { "{\"room\": {\"size\": [1, 1, 1], \"size\": [2, 2, 2]}}", "room.size: duplicate key", 0 },
    { "{\"room\": {\"size\": [1e999, 1, 1]}}", "room.size[0]: must be finite", 0 },
    { "{\"room\": {\"size\": [-1e999, 1, 1]}}", "room.size[0]: must be finite", 0 },
    { "{" ROOM ", \"materials\": {\"p\": {\"diffuse_reflectance\": 0.5, \"ior\": 1e400}}}",
      "materials.p.ior: must be finite", 0 },
    { "{" ROOM ", \"materials\": {\"p\": {\"diffuse_reflectance\": 1e-400}}, " FACES ", " SRC
      ", \"detectors\": [{\"position\": [0.5, 0.5, 0], \"normal\": [0, 0, 1e999]}]}",
      "detectors[0].normal[2]: must be finite", 0 },
    { "{" ROOM ", \"materials\": {\"\": {\"diffuse_reflectance\": 0.5}}}",
      "materials.: material name must not be empty", 0 },
    { "{" ROOM ", \"materials\": {\"p\": {\"diffuse_reflectance\": 0.5}, "
      "\"p\": {\"diffuse_reflectance\": 0.4}}}", "materials.p: duplicate key", 0 },
    { "{" ROOM ", " MATS ", \"faces\": {\"all\": \"p\", \"floor\": \"p\", \"floor\": \"p\"}}",
      "faces.floor: duplicate key", 0 },
    { "{" ROOM ", " MATS ", " FACES ", " SRC ", " DETS ", \"estimator\": {\"image_order\": 2, "
      "\"image_order\": 3}}", "estimator.image_order: duplicate key", 0 },
    { "{" ROOM ", " MATS ", " FACES ", " SRC ", \"detectors\": [{\"name\": \"a\", "
      "\"position\": [0.5, 0.5, 0], \"name\": \"b\", \"normal\": [0, 0, 1]}]}",
      "detectors[0].name: duplicate key", 0 },
};

/* ---- bad --set assignments (the edit itself fails) ------------------------ */

typedef struct {
    const char *assignment;
    const char *expect;
} bad_set;

static const bad_set bad_sets[] = {
    { "room.sise=[1,1,1]", "--set room.sise: no such key (did you mean 'size'?)" },
    { "nosuch=1", "--set nosuch: no such key 'nosuch' (there: room, materials, faces, source, "
                  "sources, obstacles, maintenance_factor, per_source, detectors, grids, estimator)" },
    { "materials.wood.ior=2", "--set materials.wood.ior: no such key 'wood' (there: paper)" },
    { "materials.papr.ior=2", "--set materials.papr.ior: no such key (did you mean 'paper'?)" },
    { "materials.paper.iorr=2", "(did you mean 'ior'?)" },
    { "detectors[9].name=x", "--set detectors[9].name: index 9 out of range (detectors has 9 "
                             "elements)" },
    { "detectors[99999999999].name=x", "malformed path" },
    { "detectors[-1].name=x", "--set detectors[-1].name: malformed path" },
    { "detectors[x].name=x", "malformed path" },
    { "room.size[0=1", "--set room.size[0: malformed path" },
    { "room..size=1", "--set room..size: malformed path" },
    { "room.=1", "malformed path" },
    { "=1", "malformed path" },
    { "[0]=1", "malformed path" },
    { "room.size", "--set room.size: missing '=' (expected PATH=VALUE)" },
    /* found by the fuzzer: user text with a newline made a two-line error */
    { "detecto}\n", "--set detecto}?: missing '='" },
    { "detectors[0].na\nme=1", "--set detectors[0].na?me: no such key" },
    { "room.size=[1,1", "--set room.size: the value is not valid JSON: [1,1" },
    { "room.size={", "the value is not valid JSON" },
    { "detectors[0].name=\"abc", "the value is not valid JSON" },
    { "room.size[0].x=1", "--set room.size[0].x: room.size[0] is not an object" },
    { "source.radius[0]=1", "--set source.radius[0]: source.radius is not an array" },
    { "detectors.name=x", "--set detectors.name: detectors is not an object" },
    { "room[0]=1", "--set room[0]: room is not an array" },
    { "materials.paper.ior.x=1", "materials.paper.ior is not an object" },
    { "source.center.x=1", "source.center is not an object" },
    { "a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q.r.s.t.u.v.w.x.y.z.A.B.C.D.E.F.G=1", "path too deep" },
};

/* ---- running the tables ------------------------------------------------------ */

static char tmpdir[256];

static const char *write_temp(const char *name, const char *text, size_t len)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    FILE *f = fopen(path, "wb");
    if (!f) return NULL;
    fwrite(text, 1, len, f);
    fclose(f);
    return path;
}

static int nbad;  /* bad inputs checked */

static void run_bad_edits(void)
{
    for (size_t i = 0; i < sizeof bad_edits / sizeof bad_edits[0]; i++) {
        const bad_edit *c = &bad_edits[i];
        char err[512] = "";
        cJSON *root = polmc_scene_builtin();
        int edits_ok = 1;
        for (int k = 0; k < 4 && c->edits[k]; k++)
            if (apply_edit(root, c->edits[k], err, sizeof err) != 0) {
                CHECK(0, "edit '%s' failed: %s", c->edits[k], err);
                edits_ok = 0;
            }
        if (!edits_ok) {
            cJSON_Delete(root);
            continue;
        }
        polmc_scene s;
        memset(&s, 0x5a, sizeof s);
        strcpy(err, "stale");
        int rc = polmc_scene_build(root, &s, err, sizeof err);
        nbad++;
        CHECK(rc != 0, "'%s' was accepted", c->edits[0]);
        CHECK(strstr(err, c->expect) != NULL, "'%s': expected '%s', got '%s'", c->edits[0],
              c->expect, err);
        CHECK(one_line(err), "'%s': error is not one line: '%s'", c->edits[0], err);
        CHECK(rc == 0 || (s.det == NULL && s.ndet == 0), "'%s': failed build left detectors",
              c->edits[0]);
        if (rc == 0) polmc_scene_free(&s);
        cJSON_Delete(root);
    }
}

static void run_bad_texts(void)
{
    for (size_t i = 0; i < sizeof bad_texts / sizeof bad_texts[0]; i++) {
        const bad_text *c = &bad_texts[i];
        char err[512] = "stale";
        size_t len = strlen(c->text);
        /* through a file: errors are "path:line:col: ..." */
        const char *path = write_temp("bad.json", c->text, len);
        CHECK(path != NULL, "cannot write a temporary file");
        if (!path) return;
        cJSON *root = polmc_scene_read_file(path, err, sizeof err);
        nbad++;
        if (c->parse_error) {
            CHECK(root == NULL, "text %zu parsed: %s", i, c->text);
            CHECK(strncmp(err, path, strlen(path)) == 0 && strstr(err, c->expect),
                  "text %zu: expected '%s%s', got '%s'", i, path, c->expect, err);
            /* the same through polmc_scene_parse, with a name and without a NUL */
            cJSON *r2 = polmc_scene_parse(c->text, len, "in", err, sizeof err);
            CHECK(r2 == NULL && strncmp(err, "in:", 3) == 0 && strstr(err, c->expect),
                  "text %zu via parse: got '%s'", i, err);
            cJSON_Delete(r2);
        } else {
            CHECK(root != NULL, "text %zu did not parse: %s", i, err);
            polmc_scene s;
            int rc = polmc_scene_build(root, &s, err, sizeof err);
            CHECK(rc != 0, "text %zu was accepted: %s", i, c->text);
            CHECK(strstr(err, c->expect) != NULL, "text %zu: expected '%s', got '%s'", i,
                  c->expect, err);
            if (rc == 0) polmc_scene_free(&s);
        }
        CHECK(one_line(err), "text %zu: error is not one line: '%s'", i, err);
        cJSON_Delete(root);
    }
}

static void run_bad_sets(void)
{
    for (size_t i = 0; i < sizeof bad_sets / sizeof bad_sets[0]; i++) {
        const bad_set *c = &bad_sets[i];
        char err[512] = "stale";
        cJSON *root = polmc_scene_builtin();
        char *before = cJSON_PrintUnformatted(root);
        int rc = polmc_scene_set(root, c->assignment, err, sizeof err);
        nbad++;
        CHECK(rc != 0, "--set %s was accepted", c->assignment);
        CHECK(strstr(err, c->expect) != NULL, "--set %s: expected '%s', got '%s'", c->assignment,
              c->expect, err);
        CHECK(one_line(err), "--set %s: error is not one line", c->assignment);
        char *after = cJSON_PrintUnformatted(root);
        CHECK(strcmp(before, after) == 0, "--set %s: a failed edit changed the tree",
              c->assignment);
        free(before);
        free(after);
        cJSON_Delete(root);
    }
}

/* ---- bad rooms: sources[], obstacles, grids on obstacles ------------------ */

/* Edits (as bad_edits) of a valid room, ROOM_BASE: a photometric luminaire
 * from lamp.ies (written into tmpdir, named by its absolute path: %s), a
 * disk, a desk (one material) and a cabinet (per-face materials), a grid
 * on the desk's top.  The room itself must build (checked first). */
static const char ROOM_BASE[] =
    "{\"room\": {\"size\": [4, 3, 2.5]}, "
    "\"materials\": {\"grey\": {\"diffuse_reflectance\": 0.5}, "
    "\"shiny\": {\"diffuse_reflectance\": 0.5, \"specular_fraction\": 0.3}}, "
    "\"faces\": {\"all\": \"grey\"}, "
    "\"sources\": [{\"name\": \"L1\", \"type\": \"photometric\", \"file\": \"%s/lamp.ies\", "
    "\"position\": [2, 1.5, 2.4], \"aim\": [0, 0, -1], \"c0\": [1, 0, 0]}, "
    "{\"name\": \"D\", \"type\": \"disk\", \"center\": [1, 2.5, 2.5], \"radius\": 0.1, \"flux\": 100}], "
    "\"obstacles\": [{\"name\": \"desk\", \"min\": [0.5, 0.5, 0], \"max\": [1.5, 1.2, 0.75], "
    "\"material\": \"grey\"}, {\"name\": \"cab\", \"min\": [3, 2, 0], \"max\": [3.8, 2.8, 1.8], "
    "\"materials\": {\"all\": \"grey\", \"z1\": \"grey\"}}], "
    "\"detectors\": [{\"name\": \"a\", \"position\": [2, 1.5, 0], \"normal\": [0, 0, 1]}], "
    "\"grids\": [{\"name\": \"top\", \"obstacle\": \"desk\", \"face\": \"z1\", \"count\": [2, 2]}]}";

static const bad_edit bad_rooms[] = {
    /* sources */
    { { "+source={\"center\": [2, 1.5, 2.5], \"radius\": 0.05}" },
      "sources: not allowed together with \"source\" (one disk, or a list)" },
    { { "sources=[]" }, "sources: must not be empty" },
    { { "sources={}" }, "sources: must be an array (got an object)" },
    { { "sources[0].type=spot" }, "sources[0].type: must be \"disk\" or \"photometric\" (got \"spot\")" },
    { { "-sources[0].type" }, "sources[0].type: missing (\"disk\" or \"photometric\")" },
    { { "-sources[0].file" }, "sources[0].file: missing (an IES LM-63 or EULUMDAT file)" },
    { { "sources[0].file=\"\"" }, "sources[0].file: must not be empty" },
    { { "sources[0].file=/nonexistent/lamp.ies" },
      "sources[0].file: /nonexistent/lamp.ies: cannot open: No such file or directory" },
    { { "sources[0].file=lamp_that_is_not_there.ies" },
      "sources[0].file: lamp_that_is_not_there.ies: cannot open" },
    { { "-sources[0].position" }, "sources[0].position: missing" },
    { { "sources[0].position=[2,1.5,2.6]" },
      "sources[0].position: outside the room (z = 2.6 is not in [0, 2.5])" },
    { { "sources[0].position=[-0.1,1.5,2]" },
      "sources[0].position: outside the room (x = -0.1 is not in [0, 4])" },
    { { "sources[0].aim=[0,0,0]" }, "sources[0].aim: must be a unit vector (|v| = 0)" },
    { { "sources[0].aim=[0,0,-2]" }, "sources[0].aim: must be a unit vector (|v| = 2)" },
    { { "sources[0].c0=[0,0,1]" },
      "sources[0].c0: must be perpendicular to aim (c0·aim = -1): c0 is the direction of the "
      "C = 0 half-plane, aim that of γ = 0" },
    { { "sources[0].c0=[0.6,0,0.8]" }, "sources[0].c0: must be perpendicular to aim" },
    { { "sources[0].multiplier=0" }, "sources[0].multiplier: must be > 0 (got 0)" },
    { { "+sources[0].multiplier=-2" }, "sources[0].multiplier: must be > 0 (got -2)" },
    { { "+sources[0].flux=0" }, "sources[0].flux: must be > 0 (got 0)" },
    { { "+sources[0].maintenance_factor=0" }, "sources[0].maintenance_factor: must be > 0 (got 0)" },
    { { "+sources[0].maintenance_factor=1.01" },
      "sources[0].maintenance_factor: must be <= 1 (got 1.01)" },
    { { "+maintenance_factor=0" }, "maintenance_factor: must be > 0 (got 0)" },
    { { "+maintenance_factor=1.5" }, "maintenance_factor: must be <= 1 (got 1.5)" },
    { { "+maintenance_factor=\"0.8\"" }, "maintenance_factor: must be a number (got a string)" },
    { { "sources[1].name=L1" }, "sources[1].name: duplicate source name 'L1' (also sources[0])" },
    { { "+sources[0].radius=0.1" }, "sources[0].radius: only for \"type\": \"disk\"" },
    { { "+sources[1].file=\"x.ies\"" }, "sources[1].file: only for \"type\": \"photometric\"" },
    { { "+sources[1].multiplier=2" }, "sources[1].multiplier: only for \"type\": \"photometric\"" },
    { { "+sources[0].colour=1" }, "sources[0].colour: unknown key" },
    { { "+sources[0].stokes=[1,0.5]" }, "sources[0].stokes: must be an array of 4 numbers (got 2 elements)" },
    { { "+sources[0].stokes=0.5" }, "sources[0].stokes: must be an array of 4 numbers (got a number)" },
    { { "+sources[0].stokes=[2,1,0,0]" }, "sources[0].stokes: the first element must be 1 (got 2)" },
    { { "+sources[0].stokes=[1,\"a\",0,0]" }, "sources[0].stokes[1]: must be a number" },
    { { "+sources[0].stokes=[1,0.8,0.6,0.1]" },
      "sources[0].stokes: not a physical Stokes vector: its degree of polarization "
      "sqrt(Q² + U² + V²)/I = 1.00498756 exceeds 1" },
    { { "+sources[1].stokes=[1,0,0,1.5]" }, "sources[1].stokes: not a physical Stokes vector" },
    { { "+sources[1].c0=[0,0.6,0.8]" },
      "sources[1].c0: must be horizontal (c0_z = 0.8): a disk emits downwards" },
    { { "+sources[1].c0=[0,2,0]" }, "sources[1].c0: must be a unit vector (|v| = 2)" },
    { { "+sources[1].aim=[0,0,-1]" }, "sources[1].aim: only for \"type\": \"photometric\"" },
    { { "sources[0].position=[2,1.5,2.5]", "sources[0].aim=[0,0,1]" },
      "sources[0].position: on the ceiling, but the luminaire emits into it" },
    { { "sources[1].center=[1,2.5,2.4]" }, "sources[1].center: must lie on the ceiling plane z = 2.5" },
    { { "sources[0]={\"type\": \"disk\", \"center\": [1.2, 2.5, 2.5], \"radius\": 0.2}" },
      "sources[1]: overlaps the disk of sources[0]" },
    /* obstacles */
    { { "obstacles=[]" }, "obstacles: must not be empty (leave it out)" },
    { { "obstacles[0].max=[1.5,1.2,3]" }, "obstacles[0].max: outside the room (z = 3 is not in [0, 2.5])" },
    { { "obstacles[0].min=[-1,0.5,0]" }, "obstacles[0].min: outside the room (x = -1 is not in [0, 4])" },
    { { "obstacles[0].min=[1.6,0.5,0]" }, "obstacles[0].max: x = 1.5 is below min's 1.6" },
    { { "obstacles[0].min=[0.5,0.5,1]" }, "obstacles[0].max: z = 0.75 is below min's 1" },
    { { "obstacles[0].max=[0.5,0.5,0.75]" }, "obstacles[0]: has zero size along 2 axes" },
    { { "-obstacles[0].max" }, "obstacles[0].max: missing" },
    { { "obstacles[1].min=[1,1,0]" }, "obstacles[1]: 'cab' overlaps obstacles[0] 'desk' (boxes may "
                                      "touch, not overlap)" },
    { { "obstacles[1].min=[0.7,0.7,0.2]", "obstacles[1].max=[1,1,0.5]" },
      "obstacles[1]: 'cab' overlaps obstacles[0] 'desk'" },   /* inside it */
    { { "obstacles[1].min=[1,1,0.3]", "obstacles[1].max=[1,2,1]" },
      "obstacles[1]: 'cab' overlaps obstacles[0] 'desk'" },   /* a panel through it */
    { { "obstacles[0].material=shiny" },
      "obstacles[0].material: material 'shiny' has a specular part (specular_fraction 0.3); "
      "obstacles reflect diffusely only" },
    { { "obstacles[1].materials.z1=shiny" },
      "obstacles[1].materials.z1: material 'shiny' has a specular part" },
    { { "obstacles[1].materials.all=shiny" }, "obstacles[1].materials.all: material 'shiny' has a specular" },
    { { "obstacles[0].material=wood" }, "obstacles[0].material: unknown material 'wood'" },
    { { "-obstacles[0].material" }, "obstacles[0].material: missing (a material name, or \"materials\"" },
    { { "+obstacles[0].materials={\"all\": \"grey\"}" },
      "obstacles[0].materials: not allowed together with \"material\"" },
    { { "obstacles[1].materials={\"z1\": \"grey\"}" },
      "obstacles[1].materials.x0: missing (name all six faces x0 … z1, or give \"all\")" },
    { { "+obstacles[1].materials.top=\"grey\"" }, "obstacles[1].materials.top: unknown key" },
    { { "obstacles[1].name=desk" }, "obstacles[1].name: duplicate obstacle name 'desk' (also obstacles[0])" },
    { { "+obstacles[0].colour=1" }, "obstacles[0].colour: unknown key" },
    /* against the obstacles */
    { { "detectors[0].position=[1,1,0.5]" },
      "detectors[0].position: inside obstacles[0] 'desk' (a detector may lie on its faces, not in it)" },
    { { "sources[0].position=[1,1,0.5]" }, "sources[0]: lies in or on obstacles[0] 'desk'" },
    { { "sources[0].position=[1,1,0.75]" }, "sources[0]: lies in or on obstacles[0] 'desk'" },  /* on it */
    { { "obstacles[1].max=[3.8,2.8,2.5]", "sources[1].center=[3.4,2.4,2.5]" },
      "sources[1]: lies in or on obstacles[1] 'cab'" },
    /* the luminous opening's edge, not its centre, inside the desk */
    { { "sources[0].position=[1.55,1,0.7]" },
      "sources[0]: its luminous opening (from the file) reaches into or onto obstacles[0] 'desk'" },
    /* the disk's edge, not its centre, on the top of a box that reaches the ceiling */
    { { "obstacles[1].max=[3.8,2.8,2.5]", "sources[1].center=[2.95,2.4,2.5]" },
      "sources[1]: its disk reaches into or onto obstacles[1] 'cab'" },
    /* grids on obstacles */
    { { "grids[0].obstacle=table" }, "grids[0].obstacle: no obstacle named 'table'" },
    { { "grids[0].obstacle=dsk" }, "grids[0].obstacle: no obstacle named 'dsk' (did you mean 'desk'?)" },
    { { "grids[0].obstacle=3" }, "grids[0].obstacle: must be a string naming an obstacle (got a number)" },
    { { "grids[0].face=top" }, "grids[0].face: unknown obstacle face 'top' (one of x0, x1, y0, y1, z0, z1)" },
    { { "grids[0].face=floor" }, "grids[0].face: unknown obstacle face 'floor'" },
    { { "-grids[0].face" }, "grids[0].face: missing (the obstacle's face: x0, x1, y0, y1, z0 or z1)" },
    { { "+grids[0].plane={\"axis\": \"z\", \"offset\": 0.75}" },
      "grids[0].plane: not allowed together with \"obstacle\"" },
    { { "grids[0].margin=0.35" }, "grids[0].margin: leaves no area: the plane is 1 x 0.7 m" },
};

static int build_ok(cJSON *root, polmc_scene *s, const char *what);

static void run_bad_rooms(void)
{
    /* a 0.2 m disk opening (negative width, metres) */
    const char *ies = "IESNA:LM-63-2002\nTILT=NONE\n1 1000 1 4 1 1 2 -0.2 0 0\n1 1 10\n"
                      "0 30 60 90\n0\n100 80 40 0\n";
    CHECK(write_temp("lamp.ies", ies, strlen(ies)) != NULL, "cannot write lamp.ies");
    char text[sizeof ROOM_BASE + 512], err[512];
    snprintf(text, sizeof text, ROOM_BASE, tmpdir);
    cJSON *base = polmc_scene_parse(text, strlen(text), "room", err, sizeof err);
    CHECK(base != NULL, "the base room does not parse: %s", err);
    if (!base) return;
    polmc_scene s;
    if (build_ok(base, &s, "the base room") == 0) {
        CHECK(s.nsources == 2 && s.nobstacles == 2 && s.ngrid == 1, "the base room: %d sources, "
              "%d obstacles, %d grids", s.nsources, s.nobstacles, s.ngrid);
        polmc_scene_free(&s);
    }
    for (size_t i = 0; i < sizeof bad_rooms / sizeof bad_rooms[0]; i++) {
        const bad_edit *c = &bad_rooms[i];
        cJSON *root = cJSON_Duplicate(base, 1);
        int edits_ok = 1;
        for (int k = 0; k < 4 && c->edits[k]; k++)
            if (apply_edit(root, c->edits[k], err, sizeof err) != 0) {
                CHECK(0, "room edit '%s' failed: %s", c->edits[k], err);
                edits_ok = 0;
            }
        if (edits_ok) {
            strcpy(err, "stale");
            int rc = polmc_scene_build(root, &s, err, sizeof err);
            nbad++;
            CHECK(rc != 0, "room: '%s' was accepted", c->edits[0]);
            CHECK(strstr(err, c->expect) != NULL, "room: '%s': expected '%s', got '%s'",
                  c->edits[0], c->expect, err);
            CHECK(one_line(err), "room: '%s': error is not one line: '%s'", c->edits[0], err);
            CHECK(rc == 0 || (s.sources == NULL && s.obstacles == NULL && s.det == NULL),
                  "room: '%s': a failed build left memory", c->edits[0]);
            if (rc == 0) polmc_scene_free(&s);
        }
        cJSON_Delete(root);
    }
    cJSON_Delete(base);
}

/* Files that cannot be read, a NUL byte, enormous inputs. */
static void run_bad_misc(void)
{
    char err[512];
    char path[512];
    cJSON *root;

    snprintf(path, sizeof path, "%s/does-not-exist.json", tmpdir);
    root = polmc_scene_read_file(path, err, sizeof err);
    nbad++;
    CHECK(!root && strstr(err, "does-not-exist.json: cannot read: No such file or directory"),
          "missing file: '%s'", err);

    root = polmc_scene_read_file(tmpdir, err, sizeof err);
    nbad++;
    CHECK(!root && strstr(err, ": cannot read: "), "a directory: '%s'", err);

    static const char with_nul[] = "{\"room\":\n {\"si\0ze\": [1,1,1]}}";
    const char *p = write_temp("nul.json", with_nul, sizeof with_nul - 1);
    root = polmc_scene_read_file(p, err, sizeof err);
    nbad++;
    CHECK(!root && strstr(err, ":2:6: malformed JSON: NUL byte in the text"),
          "NUL byte: '%s'", err);
    cJSON_Delete(root);

    /* nesting deeper than cJSON's limit (1000): an error, not a stack overflow */
    size_t depth = 100000;
    char *deep = malloc(2 * depth + 1);
    memset(deep, '[', depth);
    memset(deep + depth, ']', depth);
    deep[2 * depth] = '\0';
    root = polmc_scene_parse(deep, 2 * depth, "deep", err, sizeof err);
    nbad++;
    CHECK(!root && strstr(err, "deep:1:1001: malformed JSON: nested too deeply near '[[["),
          "deep: '%s'", err);
    cJSON_Delete(root);
    free(deep);

    /* too many detectors: a clear error, not an allocation of any size */
    root = polmc_scene_builtin();
    cJSON *dets = cJSON_GetObjectItem(root, "detectors");
    cJSON *d0 = cJSON_GetArrayItem(dets, 0);
    cJSON *many = cJSON_CreateArray();
    for (int i = 0; i < POLMC_MAX_DETECTORS + 1; i++) {
        cJSON *d = cJSON_Duplicate(d0, 1);
        char name[32];
        snprintf(name, sizeof name, "d%d", i);
        cJSON_ReplaceItemInObject(d, "name", cJSON_CreateString(name));
        cJSON_AddItemToArray(many, d);
    }
    cJSON_ReplaceItemInObject(root, "detectors", many);
    polmc_scene s;
    nbad++;
    CHECK(polmc_scene_build(root, &s, err, sizeof err) != 0 &&
              strstr(err, "detectors: too many detectors (4097; at most 4096)"),
          "4097 detectors: '%s'", err);
    /* exactly the limit is fine */
    cJSON_DeleteItemFromArray(many, 0);
    int rc = polmc_scene_build(root, &s, err, sizeof err);
    CHECK(rc == 0 && s.ndet == POLMC_MAX_DETECTORS, "4096 detectors: '%s'", err);
    if (rc == 0) polmc_scene_free(&s);
    cJSON_Delete(root);

    /* a NULL tree */
    nbad++;
    CHECK(polmc_scene_build(NULL, &s, err, sizeof err) != 0 && strstr(err, "scene: must be an object"),
          "NULL tree: '%s'", err);
    CHECK(polmc_scene_set(NULL, "room.size=[1,1,1]", err, sizeof err) != 0, "set on NULL tree");
}

/* Error buffers of any size, even none, are safe (ASan would notice). */
static void run_small_buffers(void)
{
    cJSON *root = polmc_scene_builtin();
    polmc_scene_set(root, "materials.paper.ior=0.5", NULL, 0);
    polmc_scene s;
    char tiny[8];
    for (size_t n = 0; n <= sizeof tiny; n++) {
        memset(tiny, 'x', sizeof tiny);
        CHECK(polmc_scene_build(root, &s, n ? tiny : NULL, n) != 0, "build with errlen %zu", n);
        if (n) CHECK(memchr(tiny, '\0', n) != NULL, "errlen %zu: not terminated", n);
        CHECK(polmc_scene_set(root, "nosuch=1", n ? tiny : NULL, n) != 0, "set with errlen %zu", n);
        CHECK(polmc_scene_parse("{", 1, "x", n ? tiny : NULL, n) == NULL, "parse with errlen %zu", n);
    }
    cJSON_Delete(root);
}

/* ---- good scenes ------------------------------------------------------------- */

static int build_ok(cJSON *root, polmc_scene *s, const char *what)
{
    char err[512] = "";
    int rc = polmc_scene_build(root, s, err, sizeof err);
    CHECK(rc == 0, "%s: %s", what, err);
    return rc;
}

static int set_ok(cJSON *root, const char *assignment)
{
    char err[512] = "";
    int rc = polmc_scene_set(root, assignment, err, sizeof err);
    CHECK(rc == 0, "--set %s: %s", assignment, err);
    return rc;
}

static void test_builtin(void)
{
    cJSON *root = polmc_scene_builtin();
    CHECK(root != NULL, "builtin parses");
    polmc_scene s;
    if (build_ok(root, &s, "builtin")) return;
    CHECK(s.size[0] == 1 && s.size[1] == 1 && s.size[2] == 1, "room 1x1x1");
    CHECK(s.ndet == 9, "nine detectors (%d)", s.ndet);
    for (int d = 0; d < s.ndet && d < 9; d++) {
        char name[16];
        snprintf(name, sizeof name, "x0.%d", d + 1);
        CHECK(!strcmp(s.det[d].name, name), "detector %d is %s", d, s.det[d].name);
        CHECK(fabs(s.det[d].pos[0] - 0.1 * (d + 1)) < 1e-15 && s.det[d].pos[1] == 0.5 &&
                  s.det[d].pos[2] == 0 && s.det[d].normal[2] == 1,
              "detector %d geometry", d);
    }
    for (int f = 0; f < POLMC_NFACES; f++)
        CHECK(s.face[f].rho_d == 0.5 && s.face[f].a == 0.6 && s.face[f].n == 1.5 &&
                  s.face[f].model == POLMC_FRESNEL && !strcmp(s.face[f].name, "paper"),
              "face %d material", f);
    CHECK(s.source.center[0] == 0.5 && s.source.center[1] == 0.5 && s.source.center[2] == 1 &&
              s.source.radius == 0.05 && s.source.flux == 1 && !s.source.absorbing,
          "source");
    CHECK(s.image_order == 3 && s.roulette_threshold == 1e-3 && s.max_events == 100000,
          "estimator");
    /* the stochastic series by default, q "auto" (0), which chooses 0.5
     * here (fresnel at a = 0.6 decays ~0.05 per order: the clamp's lower
     * end) */
    CHECK(s.image_series == POLMC_SERIES_STOCHASTIC && s.image_tail_ratio == 0 &&
              polmc_scene_tail_ratio(&s) == 0.5,
          "builtin series %d, q %g", s.image_series, s.image_tail_ratio);

    /* round trip: print (formatted and not), parse, build: the same tree and scene */
    for (int fmt = 0; fmt < 2; fmt++) {
        char *text = fmt ? cJSON_Print(root) : cJSON_PrintUnformatted(root);
        char err[512];
        cJSON *back = polmc_scene_parse(text, strlen(text), "printed", err, sizeof err);
        CHECK(back != NULL, "printed scene parses: %s", err);
        CHECK(back && cJSON_Compare(root, back, 1), "round trip keeps the tree");
        polmc_scene s2;
        if (back && build_ok(back, &s2, "round trip") == 0) {
            CHECK(polmc_scene_equal(&s, &s2), "round trip keeps the scene");
            polmc_scene_free(&s2);
        }
        /* and through a file */
        const char *path = write_temp("printed.json", text, strlen(text));
        cJSON *fromfile = polmc_scene_read_file(path, err, sizeof err);
        CHECK(fromfile && cJSON_Compare(root, fromfile, 1), "round trip through a file: %s", err);
        cJSON_Delete(fromfile);
        cJSON_Delete(back);
        free(text);
    }
    polmc_scene_free(&s);
    cJSON_Delete(root);
}

static void test_minimal_and_defaults(void)
{
    char err[512];
    cJSON *root = polmc_scene_parse(MINIMAL, strlen(MINIMAL), "minimal", err, sizeof err);
    CHECK(root != NULL, "minimal parses: %s", err);
    polmc_scene s;
    if (!root || build_ok(root, &s, "minimal")) return;
    CHECK(s.ndet == 1 && !strcmp(s.det[0].name, "d1"), "default detector name d1 (%s)",
          s.ndet ? s.det[0].name : "");
    {
        /* no reference key: zeros, the default of polmc_detector_reference */
        double r[3];
        polmc_detector_reference(&s.det[0], r);
        CHECK(s.det[0].reference[0] == 0 && s.det[0].reference[1] == 0 && s.det[0].reference[2] == 0 &&
                  r[0] == 1 && r[1] == 0 && r[2] == 0,
              "default reference (%g, %g, %g)", r[0], r[1], r[2]);
        /* the effective one written into the tree, only where it is missing */
        cJSON *copy = cJSON_Duplicate(root, 1);
        polmc_scene_fill_references(copy, &s);
        char *t = cJSON_PrintUnformatted(cJSON_GetArrayItem(cJSON_GetObjectItem(copy, "detectors"), 0));
        CHECK(t && strstr(t, "\"reference\":[1,0,0]"), "fill_references: %s", t ? t : "");
        free(t);
        cJSON_Delete(copy);
    }
    CHECK(s.face[POLMC_FLOOR].a == 0 && s.face[POLMC_FLOOR].n == 1.5 &&
              s.face[POLMC_FLOOR].model == POLMC_FRESNEL && !strcmp(s.face[POLMC_CEILING].name, "p"),
          "material defaults");
    CHECK(s.source.flux == 1 && !s.source.absorbing, "source defaults");
    CHECK(s.image_order == 3 && s.roulette_threshold == 1e-3 && s.max_events == 100000 &&
              s.near_wall_radius == 0,
          "estimator defaults");
    /* no specular face: the tail is never drawn, and auto gives 0.5 */
    CHECK(s.image_series == POLMC_SERIES_STOCHASTIC && s.image_tail_ratio == 0 &&
              polmc_scene_tail_ratio(&s) == 0.5,
          "series defaults (%d, %g)", s.image_series, s.image_tail_ratio);
    polmc_scene_free(&s);

    /* optional keys created by --set where the schema allows them */
    set_ok(root, "estimator.image_order=5");       /* creates "estimator" */
    set_ok(root, "source.flux=1000");
    set_ok(root, "source.absorbing=true");
    set_ok(root, "materials.p.specular_model=fresnel-normalized");
    set_ok(root, "materials.p.specular_reflectance=0.5");
    set_ok(root, "materials.p.specular_fraction=1");
    set_ok(root, "faces.floor=p");
    set_ok(root, "detectors[0].name=centre");
    set_ok(root, "detectors[0].reference=[0.6,0.8,1e-7]");   /* ⊥ n = +z to 1e-6 */
    if (build_ok(root, &s, "created keys") == 0) {
        const double *r = s.det[0].reference;
        CHECK(r[2] == 0 && fabs(r[0] - 0.6) < 1e-15 && fabs(r[1] - 0.8) < 1e-15,
              "the reference is made exactly perpendicular: (%.17g, %.17g, %.17g)", r[0], r[1], r[2]);
        CHECK(s.image_order == 5 && s.source.flux == 1000 && s.source.absorbing, "created values");
        CHECK(s.face[POLMC_FLOOR].model == POLMC_FRESNEL_NORMALIZED &&
                  s.face[POLMC_FLOOR].rho_s == 0.5 && s.face[POLMC_WALL_X0].a == 1,
              "created material values");
        CHECK(!strcmp(s.det[0].name, "centre"), "created name");
        polmc_scene_free(&s);
    }
    cJSON_Delete(root);

    /* edge values that are allowed */
    root = polmc_scene_builtin();
    set_ok(root, "materials.paper.diffuse_reflectance=0");
    set_ok(root, "materials.paper.specular_fraction=0");
    set_ok(root, "materials.paper.ior=1.0001");
    set_ok(root, "detectors[0].position=[0,0,0]");          /* a corner */
    set_ok(root, "detectors[1].position=[1,1,1]");
    set_ok(root, "detectors[2].position=[1.0000000000001,0.5,0]");  /* clamped */
    set_ok(root, "detectors[3].normal=[0.6,0,0.8]");
    set_ok(root, "detectors[4].normal=[0,0,1.0000001]");    /* normalised */
    set_ok(root, "source.center=[0.05,0.95,1]");            /* touches two walls */
    set_ok(root, "estimator.image_order=0");
    set_ok(root, "estimator.near_wall_radius=0.4999");
    set_ok(root, "estimator.image_tail_ratio=0.99");
    if (build_ok(root, &s, "edge values") == 0) {
        CHECK(s.image_tail_ratio == 0.99 && s.image_series == POLMC_SERIES_STOCHASTIC,
              "image_tail_ratio read");
        CHECK(s.near_wall_radius == 0.4999, "near_wall_radius read");
        CHECK(s.det[2].pos[0] == 1, "position clamped into the room");
        CHECK(s.det[4].normal[2] == 1, "normal normalised");
        CHECK(s.image_order == 0, "image_order 0");
        polmc_scene_free(&s);
    }
    cJSON_Delete(root);
}

/* estimator.image_series and image_tail_ratio: defaults, "auto", a q kept
 * (and ignored) with the deterministic series, and polmc_scene_equal. */
static void test_series(void)
{
    polmc_scene s, t;
    cJSON *root = polmc_scene_builtin();
    set_ok(root, "estimator.image_series=deterministic");
    if (build_ok(root, &s, "deterministic") == 0) {
        CHECK(s.image_series == POLMC_SERIES_DETERMINISTIC && s.image_tail_ratio == 0,
              "deterministic, auto: q stays 0 (%g)", s.image_tail_ratio);
        polmc_scene_resolve_tail_ratio(&s);
        CHECK(s.image_tail_ratio == 0, "deterministic: resolving leaves q 0 (%g)", s.image_tail_ratio);
        polmc_scene_free(&s);
    }
    set_ok(root, "estimator.image_tail_ratio=0.7");
    if (build_ok(root, &s, "deterministic with q") == 0) {
        CHECK(s.image_series == POLMC_SERIES_DETERMINISTIC && s.image_tail_ratio == 0.7,
              "deterministic keeps a given q (%g)", s.image_tail_ratio);
        polmc_scene_free(&s);
    }
    set_ok(root, "estimator.image_series=stochastic");
    if (build_ok(root, &s, "stochastic with q") == 0) {
        CHECK(s.image_series == POLMC_SERIES_STOCHASTIC && s.image_tail_ratio == 0.7, "q = 0.7 read");
        set_ok(root, "estimator.image_tail_ratio=0.71");
        if (build_ok(root, &t, "q 0.71") == 0) {
            CHECK(!polmc_scene_equal(&s, &t), "scenes differing in q are equal");
            polmc_scene_free(&t);
        }
        set_ok(root, "estimator.image_tail_ratio=0.7");
        set_ok(root, "estimator.image_series=deterministic");
        if (build_ok(root, &t, "series differs") == 0) {
            CHECK(!polmc_scene_equal(&s, &t), "scenes differing in the series are equal");
            polmc_scene_free(&t);
        }
        polmc_scene_free(&s);
    }
    /* auto, spelt out, for the normalized model at a = 1: the decay 0.80
     * of orders 6–12 gives q = sqrt(0.80) */
    set_ok(root, "estimator.image_series=stochastic");
    set_ok(root, "estimator.image_tail_ratio=auto");
    set_ok(root, "materials.paper.specular_model=fresnel-normalized");
    set_ok(root, "materials.paper.specular_reflectance=0.5");
    set_ok(root, "materials.paper.specular_fraction=1");
    if (build_ok(root, &s, "auto normalized") == 0) {
        CHECK(s.image_tail_ratio == 0, "auto builds to 0 (%g)", s.image_tail_ratio);
        polmc_scene_resolve_tail_ratio(&s);
        CHECK(s.image_tail_ratio > 0.88 && s.image_tail_ratio < 0.9, "auto q = %.4f at a = 1 normalized",
              s.image_tail_ratio);
        polmc_scene_free(&s);
    }
    cJSON_Delete(root);
}

/* The complex index (METHOD §3.2): both forms, k = 0 as a real ior, metals
 * with n < 1 and fresnel-normalized, equality, the effective ior printed back. */
static void test_complex_ior(void)
{
    polmc_scene a, b;
    char err[512];
    /* [1.5, 0] and {"n": 1.5, "k": 0} are the ior 1.5: the same scene */
    cJSON *r0 = polmc_scene_builtin();
    if (build_ok(r0, &a, "builtin") != 0) return;
    const char *k0[] = { "materials.paper.ior=[1.5, 0]", "materials.paper.ior={\"n\": 1.5, \"k\": 0}",
                         "materials.paper.ior={\"k\": 0, \"n\": 1.5}", "materials.paper.ior=[1.5, -0.0]" };
    for (int i = 0; i < 4; i++) {
        cJSON *r = polmc_scene_builtin();
        set_ok(r, k0[i]);
        if (build_ok(r, &b, k0[i]) == 0) {
            CHECK(polmc_scene_equal(&a, &b) && b.face[0].k == 0 && b.face[0].n == 1.5,
                  "%s: not the scene of ior 1.5", k0[i]);
            polmc_scene_free(&b);
        }
        /* printed back as the number, so the printed tree is the built-in one */
        polmc_scene_fill_defaults(r);
        polmc_scene_effective_ior(r);
        cJSON *r1 = polmc_scene_builtin();
        polmc_scene_fill_defaults(r1);
        CHECK(cJSON_Compare(r, r1, 1), "%s: printed back differently", k0[i]);
        cJSON_Delete(r1);
        cJSON_Delete(r);
    }
    /* metals: both forms, n < 1, fresnel-normalized allowed (ρ_s ≤ 0.5 stays sufficient) */
    const struct { const char *set; double n, k; int model; } m[] = {
        { "materials.paper.ior=[0.96, 6.69]", 0.96, 6.69, POLMC_FRESNEL },
        { "materials.paper.ior={\"n\": 0.12, \"k\": 3.3}", 0.12, 3.3, POLMC_FRESNEL },
        { "materials.paper.ior=[1000, 1000]", 1000, 1000, POLMC_FRESNEL },
        { "materials.paper.ior=[0.001, 1e-300]", 0.001, 1e-300, POLMC_FRESNEL },
        { "materials.paper.ior=[2.5, 0.001]", 2.5, 0.001, POLMC_FRESNEL_NORMALIZED },
    };
    for (size_t i = 0; i < sizeof m / sizeof *m; i++) {
        cJSON *r = polmc_scene_builtin();
        set_ok(r, m[i].set);
        if (m[i].model == POLMC_FRESNEL_NORMALIZED) {
            set_ok(r, "materials.paper.specular_model=fresnel-normalized");
            cJSON_AddNumberToObject(cJSON_GetObjectItem(cJSON_GetObjectItem(r, "materials"), "paper"),
                                    "specular_reflectance", 0.5);
        }
        if (build_ok(r, &b, m[i].set) == 0) {
            CHECK(b.face[3].n == m[i].n && b.face[3].k == m[i].k && b.face[3].model == m[i].model,
                  "%s: n %g k %g", m[i].set, b.face[3].n, b.face[3].k);
            /* scene equality sees k */
            polmc_scene c;
            cJSON *r2 = cJSON_Duplicate(r, 1);
            char kset[96];
            snprintf(kset, sizeof kset, "materials.paper.ior=[%.17g, %.17g]", m[i].n, m[i].k * 0.5);
            set_ok(r2, kset);
            if (build_ok(r2, &c, kset) == 0) {
                CHECK(!polmc_scene_equal(&b, &c), "%s: k ignored by polmc_scene_equal", m[i].set);
                polmc_scene_free(&c);
            }
            cJSON_Delete(r2);
            /* printed back as [n, k], and that reads back to the same scene */
            polmc_scene_effective_ior(r);
            cJSON *ior = cJSON_GetObjectItem(cJSON_GetObjectItem(cJSON_GetObjectItem(r, "materials"), "paper"), "ior");
            CHECK(cJSON_IsArray(ior) && cJSON_GetArraySize(ior) == 2 &&
                      cJSON_GetArrayItem(ior, 0)->valuedouble == m[i].n &&
                      cJSON_GetArrayItem(ior, 1)->valuedouble == m[i].k,
                  "%s: printed back as [n, k]", m[i].set);
            char *text = cJSON_Print(r);
            cJSON *back = polmc_scene_parse(text, strlen(text), "printed", err, sizeof err);
            if (back && build_ok(back, &c, "printed metal") == 0) {
                CHECK(polmc_scene_equal(&b, &c), "%s: the printed scene builds differently", m[i].set);
                polmc_scene_free(&c);
            }
            cJSON_Delete(back);
            free(text);
            polmc_scene_free(&b);
        }
        cJSON_Delete(r);
    }
    /* --set reaches ior.k where the tree holds the object form */
    cJSON *r = polmc_scene_builtin();
    set_ok(r, "materials.paper.ior={\"n\": 0.12, \"k\": 3.3}");
    set_ok(r, "materials.paper.ior.k=4");
    if (build_ok(r, &b, "ior.k") == 0) {
        CHECK(b.face[0].n == 0.12 && b.face[0].k == 4, "ior.k=4: n %g k %g", b.face[0].n, b.face[0].k);
        polmc_scene_free(&b);
    }
    CHECK(polmc_scene_set(r, "materials.paper.ior.x=1", err, sizeof err) != 0 &&
              strstr(err, "no such key (did you mean 'n'?)") != NULL,
          "ior.x: '%s'", err);
    cJSON_Delete(r);
    polmc_scene_free(&a);
    cJSON_Delete(r0);
}

static void test_set(void)
{
    cJSON *root = polmc_scene_builtin();
    polmc_scene s;
    /* a number */
    set_ok(root, "materials.paper.specular_fraction=0.3");
    if (build_ok(root, &s, "number") == 0) {
        for (int f = 0; f < POLMC_NFACES; f++) CHECK(s.face[f].a == 0.3, "a = 0.3 on face %d", f);
        polmc_scene_free(&s);
    }
    /* spaces around path and value */
    set_ok(root, "  materials.paper.ior =  2.5 ");
    /* a bare word and a quoted string */
    set_ok(root, "detectors[0].name=left");
    set_ok(root, "detectors[1].name=\"with space\"");
    /* a whole array, an array element */
    set_ok(root, "room.size=[2,1,1]");
    set_ok(root, "source.center=[1,0.5,1]");
    set_ok(root, "room.size[2]=3");
    set_ok(root, "source.center[2]=3");
    set_ok(root, "detectors[8].position=[1.9,0.5,0]");
    /* a whole object; a new material by its name alone (a map takes new
     * keys as the last segment of the path) */
    set_ok(root, "materials.glass={\"diffuse_reflectance\": 0.1, \"specular_fraction\": 0.9, \"ior\": 1.7}");
    set_ok(root, "faces.floor=glass");
    if (build_ok(root, &s, "edits") == 0) {
        CHECK(s.face[POLMC_WALL_X0].n == 2.5, "ior 2.5");
        CHECK(!strcmp(s.det[0].name, "left") && !strcmp(s.det[1].name, "with space"), "names");
        CHECK(s.size[0] == 2 && s.size[2] == 3 && s.source.center[2] == 3, "room and source");
        CHECK(s.det[8].pos[0] == 1.9, "detector moved");
        CHECK(s.face[POLMC_FLOOR].n == 1.7 && !strcmp(s.face[POLMC_FLOOR].name, "glass") &&
                  s.face[POLMC_CEILING].n == 2.5,
              "new material on the floor");
        polmc_scene_free(&s);
    }
    /* the tree is validated again: an edit that is fine as JSON but not as a scene */
    set_ok(root, "room.size[2]=1");          /* leaves the source above the ceiling */
    char err[512];
    CHECK(polmc_scene_build(root, &s, err, sizeof err) != 0 &&
              strstr(err, "source.center: must lie on the ceiling plane z = 1 (got z = 3)"),
          "re-validation: '%s'", err);
    set_ok(root, "source.center[2]=1");
    set_ok(root, "materials.glass.specular_fraction=2");  /* an unused value is checked too */
    set_ok(root, "faces.floor=paper");
    CHECK(polmc_scene_build(root, &s, err, sizeof err) != 0 &&
              strstr(err, "materials.glass.specular_fraction: must be <= 1 (got 2)"),
          "re-validation of an unused material: '%s'", err);
    set_ok(root, "materials.glass.specular_fraction=0.2");
    if (build_ok(root, &s, "repaired") == 0) polmc_scene_free(&s);
    /* a failed edit leaves the tree unchanged (checked in run_bad_sets), and a
     * value replaced twice is freed once (ASan would notice) */
    for (int i = 0; i < 100; i++) set_ok(root, "estimator={\"image_order\": 1}");
    cJSON_Delete(root);
}

int main(void)
{
    snprintf(tmpdir, sizeof tmpdir, "/tmp/test_scene_json.XXXXXX");
    if (!mkdtemp(tmpdir)) {
        printf("mkdtemp: %s\n", strerror(errno));
        return 1;
    }
    run_bad_edits();
    run_bad_texts();
    run_bad_sets();
    run_bad_misc();
    run_bad_rooms();
    run_small_buffers();
    printf("%d bad inputs checked\n", nbad);
    CHECK(nbad >= 40, "at least 40 bad inputs (%d)", nbad);
    test_builtin();
    test_minimal_and_defaults();
    test_series();
    test_set();
    test_complex_ior();
    char path[512];
    const char *names[] = { "bad.json", "nul.json", "printed.json", "lamp.ies" };
    for (int i = 0; i < 4; i++) {
        snprintf(path, sizeof path, "%s/%s", tmpdir, names[i]);
        remove(path);
    }
    rmdir(tmpdir);
    return check_finish("test_scene_json");
}
