/* Test scenes built directly in C (independent of the JSON layer). */
#ifndef POLMC_TEST_FIXTURE_H
#define POLMC_TEST_FIXTURE_H

#include <stdlib.h>
#include <string.h>
#include "polmc/scene.h"
#include "polmc/tally.h"

/* The paper's room (METHOD §1): 1×1×1, R = 0.05 at the ceiling centre, nine
 * floor detectors at (x, 0.5, 0), x = 0.1 … 0.9, facing +z. */
static inline polmc_scene fixture_paper_room(double rho_d, double a, double n, int model,
                                             double rho_s)
{
    polmc_scene s;
    memset(&s, 0, sizeof s);
    s.size[0] = s.size[1] = s.size[2] = 1;
    for (int f = 0; f < POLMC_NFACES; f++) {
        strcpy(s.face[f].name, "paper");
        s.face[f].rho_d = rho_d;
        s.face[f].a = a;
        s.face[f].n = n;
        s.face[f].model = model;
        s.face[f].rho_s = rho_s;
    }
    s.source.center[0] = 0.5, s.source.center[1] = 0.5, s.source.center[2] = 1;
    s.source.radius = 0.05;
    s.source.flux = 1;
    s.ndet = 9;
    s.det = calloc(9, sizeof *s.det);
    for (int i = 0; i < 9; i++) {
        polmc_detector *d = &s.det[i];
        snprintf(d->name, sizeof d->name, "x0.%d", i + 1);
        d->pos[0] = 0.1 * (i + 1), d->pos[1] = 0.5, d->pos[2] = 0;
        d->normal[2] = 1;
    }
    s.image_order = 3;
    s.roulette_threshold = 1e-3;
    s.max_events = 100000;
    return s;
}

/* Replaces the detectors by n given ones (positions, normals). */
static inline void fixture_set_detectors(polmc_scene *s, int n, const double (*pos)[3],
                                         const double (*nrm)[3])
{
    free(s->det);
    s->ndet = n;
    s->det = calloc((size_t)n, sizeof *s->det);
    for (int i = 0; i < n; i++) {
        snprintf(s->det[i].name, sizeof s->det[i].name, "d%d", i + 1);
        memcpy(s->det[i].pos, pos[i], sizeof pos[i]);
        memcpy(s->det[i].normal, nrm[i], sizeof nrm[i]);
    }
}

/* The high-score tail's counts and thresholds of two tallies are the same
 * (the bitwise tests compare them with the sums: METHOD §8.4). */
static inline int fixture_same_tail(const polmc_tally *a, const polmc_tally *b)
{
    return a->ndet == b->ndet &&
           !memcmp(a->tail_exp, b->tail_exp, (size_t)a->ndet * sizeof *a->tail_exp) &&
           !memcmp(a->tail, b->tail, (size_t)a->ndet * POLMC_TAIL_ROWS * POLMC_TAIL_BINS * sizeof *a->tail);
}

/* The histories counted in the tail of detector d, row 0 (TOT_POL) or 1. */
static inline uint64_t fixture_tail_total(const polmc_tally *t, int d, int row)
{
    uint64_t n = 0;
    for (int j = 0; j < POLMC_TAIL_BINS; j++) n += t->tail[((size_t)d * POLMC_TAIL_ROWS + (size_t)row) * POLMC_TAIL_BINS + (size_t)j];
    return n;
}

#endif
