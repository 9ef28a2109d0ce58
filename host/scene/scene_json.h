/* Scene files: JSON text <-> cJSON tree <-> validated polmc_scene.
 *
 * The tree is the user's view (what `polmc scene` prints and `--set` edits);
 * polmc_scene_build() is the only way to a polmc_scene and validates strictly.
 * Every error is one line naming the field by its dotted path, e.g.
 *   "materials.paper.ior: must be > 1 (got 0.9)".
 *
 * In host/scene/: read.c (text to tree), build.c (tree to scene),
 * defaults.c (the built-in scene, the defaults written out), set.c
 * (--set), warnings.c, and schema.c, what they share (schema.h).
 */
#ifndef POLMC_SCENE_JSON_H
#define POLMC_SCENE_JSON_H

#include <stddef.h>
#include <stdio.h>
#include <cjson/cJSON.h>
#include "polmc/scene.h"

/* The paper's room (METHOD §1) with specular_fraction 0.6 and nine floor detectors. */
cJSON *polmc_scene_builtin(void);

/* Reads and parses a file; NULL and a message with line and column on error. */
cJSON *polmc_scene_read_file(const char *path, char *err, size_t errlen);

/* Parses text[0, len) (NUL-terminated or not; a NUL inside is an error);
 * name labels the "name:line:col" of a malformed text. */
cJSON *polmc_scene_parse(const char *text, size_t len, const char *name, char *err,
                         size_t errlen);

/* Applies "dotted.path=VALUE" (VALUE parsed as JSON; a bare word is a string).
 * The path must already exist in the tree; 0 on success. */
int polmc_scene_set(cJSON *root, const char *assignment, char *err, size_t errlen);

/* Warnings about a valid scene, one line each on err ("polmc: warning:
 * detectors[i].normal: …"): a detector on a face whose normal points out of
 * the room through that face (for a grid's points, one warning for the
 * grid: "grids[g].normal: …").  Returns their number. */
int polmc_scene_warn(FILE *err, const polmc_scene *s);

/* Adds every key the tree leaves out with its default value (the
 * materials' specular_fraction, ior, specular_model; source.flux and
 * .absorbing; detector names; grid names, margins and normals; the whole
 * estimator block), so that what
 * `polmc scene` prints is the scene a run uses, and --set can reach a key
 * the file omits.  Keys present are left alone; parts of the wrong type are
 * skipped (polmc_scene_build reports them). */
void polmc_scene_fill_defaults(cJSON *root);

/* Writes every material's ior as the value it takes (METHOD §3.2): the
 * number n when k = 0 (so [1.5, 0] prints as 1.5, as a real ior always
 * did), [n, k] for a metal, whichever of [n, k] and {"n": n, "k": k} the
 * tree held.  For a tree that polmc_scene_build accepted (other values are
 * left alone); called before the scene is printed, after any --set. */
void polmc_scene_effective_ior(cJSON *root);

/* Writes each detector's effective polarization reference axis (METHOD
 * §5.1) where the tree leaves it out (or null), from the built scene s: the
 * default follows the normal, so it is filled in after the --set edits. */
void polmc_scene_fill_references(cJSON *root, const polmc_scene *s);

/* Validates the tree and fills *out (caller frees with polmc_scene_free); 0 on success. */
int polmc_scene_build(const cJSON *root, polmc_scene *out, char *err, size_t errlen);
/* The same, with the files a scene names (photometric sources' "file")
 * relative to the folder base (NULL: the working directory). */
int polmc_scene_build_at(const cJSON *root, const char *base, polmc_scene *out, char *err,
                         size_t errlen);

#endif
