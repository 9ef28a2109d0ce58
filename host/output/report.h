/* Reports of a run: the human table (table.c), its warnings (warnings.c),
 * JSON (json.c) and CSV (csv.c).  Every number comes with its standard
 * error.  Files are written to a temporary name and renamed, so no
 * half-written file is ever left behind. */
#ifndef POLMC_REPORT_H
#define POLMC_REPORT_H

#include <stdio.h>
#include <cjson/cJSON.h>
#include "polmc/scene.h"
#include "polmc/tally.h"

/* The human table, ≤ 100 columns for detector names of ≤ 8 characters
 * (aligned on the longest); components: also the direct, image-chain and
 * diffuse-collision parts of E polarized (--components). */
void polmc_report_table(FILE *out, const polmc_scene *s, const polmc_results *r, int components);

/* The truncation warnings of a run with the deterministic series (E: order
 * K's share above POLMC_E_TRUNCATION_WARN; Δ: order K's part above
 * POLMC_DELTA_TRUNCATION_WARN of SE(Δ)), one line each, "polmc: warning: …";
 * nothing for the stochastic series, which is not truncated. */
void polmc_report_warnings(FILE *err, const polmc_scene *s, const polmc_results *r);

/* The results as a JSON tree (scene_tree, if given, is embedded as "scene"). */
cJSON *polmc_report_json(const polmc_scene *s, const polmc_results *r, const cJSON *scene_tree);

/* name as a CSV field: quoted (RFC 4180) when it holds a comma, a quote or
 * a line break, as grid points' NAME[i,j] do. */
void polmc_csv_field(char *out, size_t n, const char *name);

/* One CSV row per detector (with its normal), after '#' comment lines with the
 * run's metadata and units; rel_diff is empty where it is undefined (E_sca = 0). */
char *polmc_report_csv(const polmc_scene *s, const polmc_results *r);

/* One CSV row per face (E_avg, absorbed flux, polarized and scalar), after the same comments. */
char *polmc_report_faces_csv(const polmc_scene *s, const polmc_results *r);


/* 1/(RSE²·T) of E_pol at detector d; 0 when undefined. */
double polmc_figure_of_merit(const polmc_det_result *d, double seconds);

#endif
