/* Scene geometry helpers (METHOD §1). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "polmc/scene.h"
#include "photometry/photometry.h"

const char *const polmc_face_names[POLMC_NFACES] = {
    "wall_x0", "wall_x1", "wall_y0", "wall_y1", "floor", "ceiling"
};

const char *const polmc_obstacle_face_names[POLMC_NFACES] = { "x0", "x1", "y0", "y1", "z0", "z1" };

const polmc_material *polmc_surface_material(const polmc_scene *s, int h)
{
    if (h < POLMC_NFACES) return &s->face[h];
    h -= POLMC_NFACES;
    return &s->obstacles[h / POLMC_NFACES].face[h % POLMC_NFACES];
}

/* The slab test of a closed box against the segment a + t·(b − a), t in
 * [0, 1]: the parameter interval [t0, t1] inside the box, clipped to [0, 1].
 * A zero-thickness box (a panel) has a one-point slab on its thin axis, which
 * the closed test keeps. */
static int segment_box(const double a[3], const double b[3], const double lo[3],
                       const double hi[3], double *t0, double *t1)
{
    double u = 0, v = 1;
    for (int k = 0; k < 3; k++) {
        double d = b[k] - a[k];
        if (d == 0) {
            if (a[k] < lo[k] || a[k] > hi[k]) return 0;
            continue;
        }
        double ta = (lo[k] - a[k]) / d, tb = (hi[k] - a[k]) / d;
        if (ta > tb) { double t = ta; ta = tb; tb = t; }
        if (ta > u) u = ta;
        if (tb < v) v = tb;
        if (u > v) return 0;
    }
    *t0 = u, *t1 = v;
    return 1;
}

int polmc_segment_blocked(const polmc_scene *s, const double a[3], const double b[3])
{
    for (int o = 0; o < s->nobstacles; o++) {
        double t0, t1;
        if (segment_box(a, b, s->obstacles[o].lo, s->obstacles[o].hi, &t0, &t1) &&
            t1 > POLMC_VIS_EPS && t0 < 1 - POLMC_VIS_EPS)
            return 1;
    }
    return 0;
}

int polmc_in_absorbing_disk(const polmc_scene *s, const double x[3])
{
    if (s->nsources == 0) {
        if (!s->source.absorbing) return 0;
        double dx = x[0] - s->source.center[0], dy = x[1] - s->source.center[1];
        return dx * dx + dy * dy <= s->source.radius * s->source.radius;
    }
    for (int i = 0; i < s->nsources; i++) {
        const polmc_source *src = &s->sources[i];
        if (src->type != POLMC_SOURCE_DISK || !src->absorbing) continue;
        double dx = x[0] - src->center[0], dy = x[1] - src->center[1];
        if (dx * dx + dy * dy <= src->radius * src->radius) return 1;
    }
    return 0;
}

int polmc_source_face(const polmc_scene *s, const polmc_source *src)
{
    if (src->type == POLMC_SOURCE_DISK) return POLMC_CEILING;
    for (int f = 0; f < POLMC_NFACES; f++) {
        int k = polmc_face_axis(f);
        if (src->pos[k] == (polmc_face_side(f) ? s->size[k] : 0)) return f;
    }
    return -1;
}

int polmc_detector_in_obstacle(const polmc_scene *s, int d)
{
    const polmc_detector *det = &s->det[d];
    double step = 1e-9 * fmax(s->size[0], fmax(s->size[1], s->size[2]));
    for (int o = 0; o < s->nobstacles; o++) {
        const polmc_obstacle *ob = &s->obstacles[o];
        int in = 1;
        for (int a = 0; a < 3; a++) {
            double x = det->pos[a] + step * det->normal[a];   /* just in front of it */
            in &= x > ob->lo[a] && x < ob->hi[a];
        }
        if (in) return o + 1;
    }
    return 0;
}

int polmc_scene_is_room(const polmc_scene *s) { return s->nsources > 0 || s->nobstacles > 0; }

int polmc_scene_has_absorbing(const polmc_scene *s)
{
    if (s->nsources == 0) return s->source.absorbing != 0;
    for (int i = 0; i < s->nsources; i++)
        if (s->sources[i].type == POLMC_SOURCE_DISK && s->sources[i].absorbing) return 1;
    return 0;
}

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

int polmc_scene_has_mirror(const polmc_scene *s)
{
    for (int f = 0; f < POLMC_NFACES; f++)
        if (s->face[f].a > 0 && s->face[f].roughness == 0) return 1;
    return 0;
}

int polmc_material_is_extended(const polmc_material *m)
{
    return (m->a > 0 && m->roughness > 0) || (m->a < 1 && m->diffuse_model == POLMC_DIFFUSE_FRESNEL);
}

int polmc_scene_has_extended(const polmc_scene *s)
{
    for (int f = 0; f < POLMC_NFACES; f++)
        if (polmc_material_is_extended(&s->face[f])) return 1;
    return 0;
}

int polmc_scene_grid_of(const polmc_scene *s, int d)
{
    for (int g = 0; g < s->ngrid; g++)
        if (d >= s->grid[g].first && d < s->grid[g].first + s->grid[g].nx * s->grid[g].ny)
            return g;
    return -1;
}

int polmc_source_polarized(const polmc_source *src)
{
    return src->stokes[1] != 0 || src->stokes[2] != 0 || src->stokes[3] != 0;
}

int polmc_scene_polarized_sources(const polmc_scene *s)
{
    int r = 0;
    for (int i = 0; i < s->nsources; i++)
        if (polmc_source_polarized(&s->sources[i])) r = s->sources[i].stokes[3] != 0 ? 2 : (r ? r : 1);
    return r;
}

/* A source with a linear part (q or u ≠ 0) changes I at the first specular
 * reflection (I' = A·I + B·Q): Δ ≠ 0 with one specular face.  A circular
 * part alone does not (Q = 0 in every plane of incidence). */
int polmc_scene_delta_zero(const polmc_scene *s)
{
    /* the faces that polarize: a specular part, or a polarizing diffuse one */
    int n = 0;
    for (int f = 0; f < POLMC_NFACES; f++)
        n += s->face[f].a > 0 ||
             (s->face[f].diffuse_model == POLMC_DIFFUSE_FRESNEL && s->face[f].a < 1 && s->face[f].rho_d > 0);
    for (int i = 0; i < s->nsources; i++)
        if (s->sources[i].stokes[1] != 0 || s->sources[i].stokes[2] != 0) return n == 0;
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

/* Two photometric tables with the same values (or both absent). */
static int same_table(const polmc_photometry *a, const polmc_photometry *b)
{
    if (!a || !b) return a == b;
    if (a->nc != b->nc || a->ng != b->ng || a->flux != b->flux || a->opening != b->opening ||
        a->length != b->length || a->width != b->width)
        return 0;
    for (int i = 0; i < a->nc; i++)
        if (a->c[i] != b->c[i]) return 0;
    for (int i = 0; i < a->ng; i++)
        if (a->g[i] != b->g[i]) return 0;
    for (int i = 0; i < a->nc * a->ng; i++)
        if (a->I[i] != b->I[i]) return 0;
    return 1;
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
    if (a->nsources != b->nsources || a->nobstacles != b->nobstacles) return 0;
    for (int i = 0; i < a->nsources; i++) {
        const polmc_source *x = &a->sources[i], *y = &b->sources[i];
        if (strcmp(x->name, y->name) || x->type != y->type || x->flux != y->flux ||
            !eq3(x->center, y->center) || x->radius != y->radius || x->absorbing != y->absorbing ||
            !eq3(x->pos, y->pos) || !eq3(x->aim, y->aim) || !eq3(x->c0, y->c0) ||
            x->iscale != y->iscale || strcmp(x->file, y->file) || x->stokes[1] != y->stokes[1] ||
            x->stokes[2] != y->stokes[2] || x->stokes[3] != y->stokes[3] ||
            !same_table(x->phot, y->phot))
            return 0;
    }
    for (int o = 0; o < a->nobstacles; o++) {
        const polmc_obstacle *x = &a->obstacles[o], *y = &b->obstacles[o];
        if (strcmp(x->name, y->name) || !eq3(x->lo, y->lo) || !eq3(x->hi, y->hi)) return 0;
        for (int f = 0; f < POLMC_NFACES; f++)
            if (strcmp(x->face[f].name, y->face[f].name) || x->face[f].rho_d != y->face[f].rho_d)
                return 0;
    }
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
    for (int i = 0; i < s->nsources; i++)
        if (s->sources[i].phot) {
            polmc_photometry_free(s->sources[i].phot);
            free(s->sources[i].phot);
        }
    free(s->sources);
    s->sources = NULL;
    s->nsources = 0;
    free(s->obstacles);
    s->obstacles = NULL;
    s->nobstacles = 0;
}
