/* What build.c and build_room.c share: the typed getters of the scene
 * tree, each checking one key and failing with one line that names it. */
#ifndef POLMC_SCENE_BUILD_INTERNAL_H
#define POLMC_SCENE_BUILD_INTERNAL_H

#include <cjson/cJSON.h>
#include "polmc/scene.h"
#include "scene/schema.h"

/* an interval of allowed values, each end open or closed */
typedef struct {
    double lo, hi;
    int lo_open, hi_open;
} range;

const cJSON *bld_child(const cJSON *obj, const char *key);
/* a key that is there and not null */
const cJSON *bld_given(const cJSON *obj, const char *key);
int bld_check_object(errbuf *e, const cJSON *v, const char *path, const shape *sh);
/* obj.key as a number in r; def when absent and not required */
int bld_get_number(errbuf *e, const cJSON *obj, const char *opath, const char *key, int required,
                   double def, range r, double *out);
int bld_get_string(errbuf *e, const cJSON *obj, const char *opath, const char *key, const char *def,
                   const char **out);
int bld_get_bool(errbuf *e, const cJSON *obj, const char *opath, const char *key, int def, int *out);
int bld_get_vec3(errbuf *e, const cJSON *obj, const char *opath, const char *key, double out[3]);
/* obj.key as an array of n numbers (required) */
int bld_get_vecn(errbuf *e, const cJSON *obj, const char *opath, const char *key, int n,
                 double *out);
int bld_check_name(errbuf *e, const char *path, const char *what, const char *name);
/* materials.NAME checked into out; the material that faces.X's value v names */
int bld_parse_material(errbuf *e, const cJSON *m, const char *path, polmc_material *out);
int bld_face_material(errbuf *e, const cJSON *v, const char *path, const cJSON *mats,
                      const cJSON **m);

/* build_room.c: `sources` (base: the scene file's folder for photometric
 * files), `obstacles`, the detectors and sources against the obstacles
 * (nexplicit: the detectors before the grids' points), per_source's copies */
int build_sources(errbuf *e, const cJSON *arr, const char *base, polmc_scene *out);
int build_obstacles(errbuf *e, const cJSON *arr, const cJSON *mats, polmc_scene *out);
int check_in_obstacles(errbuf *e, const polmc_scene *s, int nexplicit);
int per_source_copies(errbuf *e, polmc_scene *s);

#endif
