/* What the report's files (table.c, json.c, csv.c) share; see report.h. */
#ifndef POLMC_REPORT_INTERNAL_H
#define POLMC_REPORT_INTERNAL_H

#include "polmc/scene.h"
#include "polmc/tally.h"

/* Δ is undefined where E scalar is 0 (a detector that sees nothing). */
static inline int delta_defined(const polmc_det_result *o) { return o->E_sca.mean != 0; }

static inline const char *model_name(const polmc_material *m)
{
    return m->model == POLMC_FRESNEL_NORMALIZED ? "fresnel-normalized" : "fresnel";
}

#endif
