/* Scene geometry helpers (METHOD §1). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "polmc/scene.h"

const char *const polmc_face_names[POLMC_NFACES] = {
    "wall_x0", "wall_x1", "wall_y0", "wall_y1", "floor", "ceiling"
};

double polmc_face_area(const polmc_scene *s, int f)
{
    int k = polmc_face_axis(f);
    return s->size[(k + 1) % 3] * s->size[(k + 2) % 3];
}

int polmc_scene_has_specular(const polmc_scene *s)
{
    for (int f = 0; f < POLMC_NFACES; f++)
        if (s->face[f].a > 0) return 1;
    return 0;
}

int polmc_scene_grid_of(const polmc_scene *s, int d)
{
    for (int g = 0; g < s->ngrid; g++)
        if (d >= s->grid[g].first && d < s->grid[g].first + s->grid[g].nx * s->grid[g].ny)
            return g;
    return -1;
}

int polmc_scene_delta_zero(const polmc_scene *s)
{
    int n = 0;
    for (int f = 0; f < POLMC_NFACES; f++) n += s->face[f].a > 0;
    return n < 2;
}

void polmc_detector_reference(const polmc_detector *d, double r[3])
{
    const double *r0 = d->reference, *n = d->normal;
    if (r0[0] != 0 || r0[1] != 0 || r0[2] != 0) {
        r[0] = r0[0], r[1] = r0[1], r[2] = r0[2];
        return;
    }
    int k = fabs(n[0]) > sqrt(0.5);   /* project +y instead of +x */
    double len2 = 0;
    for (int i = 0; i < 3; i++) {
        r[i] = (i == k ? 1.0 : 0.0) - n[k] * n[i];
        len2 += r[i] * r[i];
    }
    double len = sqrt(len2);   /* >= 1/sqrt(2) for a unit normal */
    for (int i = 0; i < 3; i++) r[i] /= len;
}

static int eq3(const double a[3], const double b[3])
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

int polmc_scene_equal(const polmc_scene *a, const polmc_scene *b)
{
    if (!eq3(a->size, b->size) || a->ndet != b->ndet || a->image_order != b->image_order ||
        a->image_series != b->image_series || a->image_tail_ratio != b->image_tail_ratio ||
        a->roulette_threshold != b->roulette_threshold || a->max_events != b->max_events ||
        a->near_wall_radius != b->near_wall_radius || !eq3(a->source.center, b->source.center) ||
        a->source.radius != b->source.radius || a->source.flux != b->source.flux ||
        a->source.absorbing != b->source.absorbing)
        return 0;
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_material *x = &a->face[f], *y = &b->face[f];
        if (strcmp(x->name, y->name) || x->rho_d != y->rho_d || x->a != y->a || x->n != y->n ||
            x->model != y->model || x->rho_s != y->rho_s || x->k != y->k)
            return 0;
    }
    for (int d = 0; d < a->ndet; d++)
        if (strcmp(a->det[d].name, b->det[d].name) || !eq3(a->det[d].pos, b->det[d].pos) ||
            !eq3(a->det[d].normal, b->det[d].normal) || !eq3(a->det[d].reference, b->det[d].reference))
            return 0;
    if (a->ngrid != b->ngrid) return 0;
    for (int g = 0; g < a->ngrid; g++) {
        const polmc_grid *x = &a->grid[g], *y = &b->grid[g];
        if (strcmp(x->name, y->name) || x->axis != y->axis || x->u != y->u || x->v != y->v ||
            x->offset != y->offset || x->face != y->face || x->margin != y->margin ||
            x->lo[0] != y->lo[0] || x->lo[1] != y->lo[1] || x->hi[0] != y->hi[0] ||
            x->hi[1] != y->hi[1] || x->nx != y->nx || x->ny != y->ny ||
            !eq3(x->normal, y->normal) || x->first != y->first)
            return 0;
    }
    return 1;
}

void polmc_scene_free(polmc_scene *s)
{
    free(s->det);
    s->det = NULL;
    s->ndet = 0;
    free(s->grid);
    s->grid = NULL;
    s->ngrid = 0;
}
