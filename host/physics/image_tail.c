/* The stochastic image tail, host side.  See image_tail.h and
 * include/polmc/image_tail.h. */
#include <math.h>
#include <string.h>
#include "physics/draw_threshold.h"
#include "physics/image_tail.h"
#include "physics/images.h"

int polmc_tail_table(double q, uint32_t *T, int cap)
{
    if (!(q > 0 && q <= POLMC_TAIL_Q_MAX)) return -1;
    for (int m = 0; m < cap; m++) {
        T[m] = polmc_draw_threshold(pow(q, (double)m));
        if (T[m] == 0) return m + 1;
    }
    return -1;
}

double polmc_tail_weight(const uint32_t *T, int M, uint32_t kt)
{
    return (16777216.0 / (double)(T[M] - T[M + 1])) * (16777216.0 / (double)kt);
}

/* Σ over the images of order n of p's terms at detector d (emitter on the
 * side sigma of axis 2, i.e. the ceiling when sigma = −1). */
static polmc_image_term order_sum(const polmc_scene *s, const double p[3], const double Np[3],
                                  const polmc_detector *d, int n)
{
    polmc_image_term sum = { 0, 0, 0, 0, 0 };
    uint32_t C = polmc_tail_count((uint32_t)n);
    for (uint32_t t = 0; t < C; t++) {
        int idx[3];
        polmc_tail_image((uint32_t)n, t, 2, -1, idx);
        polmc_image_term x = polmc_image_chain_one(s, p, Np, d, idx[0], idx[1], idx[2]);
        sum.pol += x.pol;
        sum.sca += x.sca;
    }
    return sum;
}

/* (b/a)^(1/k), or 0 when either sum is not positive. */
static double decay(double a, double b, int k)
{
    return a > 0 && b > 0 ? pow(b / a, 1.0 / k) : 0;
}

double polmc_tail_ratio_auto(const polmc_scene *s)
{
    if (!polmc_scene_has_mirror(s)) return 0.5;
    const double Np[3] = { 0, 0, -1 };
    /* the source's centre (of the first source of the sources[] form) on the ceiling */
    const double *c = s->nsources == 0 ? s->source.center
                      : s->sources[0].type == POLMC_SOURCE_DISK ? s->sources[0].center
                                                                 : s->sources[0].pos;
    double p[3] = { c[0], c[1], s->size[2] };
    polmc_detector d;
    memset(&d, 0, sizeof d);
    d.pos[0] = 0.37 * s->size[0];
    d.pos[1] = 0.41 * s->size[1];
    d.normal[2] = 1;
    polmc_image_term a6 = order_sum(s, p, Np, &d, 6), a12 = order_sum(s, p, Np, &d, 12);
    double r = fmax(decay(a6.pol, a12.pol, 6), decay(a6.sca, a12.sca, 6));
    double q = sqrt(r);
    return q < 0.5 ? 0.5 : q > 0.95 ? 0.95 : q;
}

double polmc_scene_tail_ratio(const polmc_scene *s)
{
    return s->image_tail_ratio > 0 ? s->image_tail_ratio : polmc_tail_ratio_auto(s);
}

void polmc_scene_resolve_tail_ratio(polmc_scene *s)
{
    if (s->image_series == POLMC_SERIES_STOCHASTIC && s->image_tail_ratio == 0)
        s->image_tail_ratio = polmc_tail_ratio_auto(s);
}

int polmc_tail_init(polmc_tail *t, const polmc_scene *s)
{
    memset(t, 0, sizeof *t);
    t->on = s->image_series == POLMC_SERIES_STOCHASTIC && polmc_scene_has_mirror(s);
    if (!t->on) return 0;
    t->q = polmc_scene_tail_ratio(s);
    t->len = polmc_tail_table(t->q, t->T, POLMC_TAIL_TABLE_MAX);
    if (t->len < 0) {
        t->on = 0;
        return -1;
    }
    return 0;
}

polmc_tail_sample polmc_tail_draw(const polmc_tail *t, int K, uint64_t seed, uint64_t history,
                                  uint32_t event, int axis, int side)
{
    polmc_tail_sample r;
    philox4x32_ctr_t v = polmc_rng_block(seed, history, POLMC_TAIL_BLOCK + event);
    r.M = polmc_tail_order(polmc_tail_m(v.v[POLMC_TAIL_WORD_ORDER]), t->T);
    r.n = K + 1 + r.M;
    uint32_t C = polmc_tail_count((uint32_t)r.n);
    r.t = polmc_tail_pick(polmc_tail_m(v.v[POLMC_TAIL_WORD_IMAGE]), C);
    r.kt = polmc_tail_kt(r.t, C);
    int sigma = side == 0 ? 1 : -1;
    if (side == POLMC_TAIL_BOTH_SIDES)
        sigma = polmc_tail_m(v.v[POLMC_TAIL_WORD_SIDE]) < POLMC_TAIL_ONE / 2 ? 1 : -1;
    polmc_tail_image((uint32_t)r.n, r.t, axis, sigma, r.idx);
    r.W = polmc_tail_weight(t->T, r.M, r.kt);
    if (side == POLMC_TAIL_BOTH_SIDES && r.idx[axis] != 0) r.W *= 2;
    return r;
}
