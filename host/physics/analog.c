/* The analog estimator and the disk-averaged local estimate; see analog.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "physics/analog.h"
#include "engines/reference/engine_reference.h"
#include "polmc/rng_layout.h"

static const double PI = 3.14159265358979323846;

void polmc_acc_add(polmc_acc *a, double x)
{
    a->s += x;
    a->ss += x * x;
    a->n++;
}

polmc_estimate polmc_acc_estimate(const polmc_acc *a)
{
    polmc_estimate e = { 0, 0 };
    if (a->n == 0) return e;
    double N = (double)a->n;
    e.mean = a->s / N;
    double v = a->ss / N - e.mean * e.mean;
    e.se = sqrt(fmax(v, 0) / N);
    return e;
}

int polmc_analog_init(polmc_analog *a, const polmc_scene *s, double r_v, char *err, size_t errlen)
{
    memset(a, 0, sizeof *a);
    if (!(r_v > 0) || !isfinite(r_v)) {
        snprintf(err, errlen, "analog disk radius must be a positive number");
        return -1;
    }
    if (s->max_events >= (long)POLMC_JITTER_BLOCK) {
        snprintf(err, errlen, "max_events %ld collides with the jitter's random blocks", s->max_events);
        return -1;
    }
    a->r_v = r_v;
    a->idx = calloc((size_t)(s->ndet > 0 ? s->ndet : 1), sizeof *a->idx);
    if (!a->idx) goto nomem;
    for (int d = 0; d < s->ndet; d++) {
        const polmc_detector *q = &s->det[d];
        if (q->pos[2] != 0 || q->normal[0] != 0 || q->normal[1] != 0 || q->normal[2] != 1) continue;
        if (q->pos[0] - r_v < 0 || q->pos[0] + r_v > s->size[0] || q->pos[1] - r_v < 0 ||
            q->pos[1] + r_v > s->size[1]) {
            snprintf(err, errlen,
                     "detector %s: the analog disk of radius %g about (%g, %g) crosses a wall",
                     q->name, r_v, q->pos[0], q->pos[1]);
            polmc_analog_free(a);
            return -1;
        }
        a->idx[a->n++] = d;
    }
    if (a->n == 0) {
        snprintf(err, errlen, "no floor detector (position z = 0, normal +z) for the analog estimator");
        polmc_analog_free(a);
        return -1;
    }
    size_t n = (size_t)a->n;
    a->analog_pol = calloc(n, sizeof(polmc_acc));
    a->analog_sca = calloc(n, sizeof(polmc_acc));
    a->local_pol = calloc(n, sizeof(polmc_acc));
    a->local_sca = calloc(n, sizeof(polmc_acc));
    if (!a->analog_pol || !a->analog_sca || !a->local_pol || !a->local_sca) goto nomem;
    return 0;
nomem:
    snprintf(err, errlen, "out of memory");
    polmc_analog_free(a);
    return -1;
}

void polmc_analog_free(polmc_analog *a)
{
    free(a->idx);
    free(a->analog_pol);
    free(a->analog_sca);
    free(a->local_pol);
    free(a->local_sca);
    memset(a, 0, sizeof *a);
}

void polmc_analog_jitter(uint64_t seed, uint64_t index, int i, double r_v, double out[2])
{
    philox4x32_ctr_t r = polmc_rng_block(seed, index, POLMC_JITTER_BLOCK + (polmc_u32)(i / 2));
    double u0 = polmc_u01(r.v[2 * (i % 2)]), u1 = polmc_u01(r.v[2 * (i % 2) + 1]);
    double rr = r_v * sqrt(u0), ang = 2 * PI * u1;
    out[0] = rr * cos(ang);
    out[1] = rr * sin(ang);
}

/* The hook of the analog pass: floor hits inside a disk score I_in/(π r_v²). */
typedef struct {
    const polmc_analog *a;
    const polmc_scene *s;
    double *pol, *sca;
} analog_ctx;

static void analog_hit(void *ctx, const polmc_hit *h)
{
    analog_ctx *c = ctx;
    if (h->face != POLMC_FLOOR) return;
    double r2 = c->a->r_v * c->a->r_v, k = 1.0 / (PI * r2);
    for (int i = 0; i < c->a->n; i++) {
        const double *p = c->s->det[c->a->idx[i]].pos;
        double dx = h->x[0] - p[0], dy = h->x[1] - p[1];
        if (dx * dx + dy * dy <= r2) {
            c->pol[i] += k * h->S[0];
            c->sca[i] += k * h->w;
        }
    }
}

int polmc_analog_run_analog(polmc_analog *a, const polmc_scene *s, uint64_t seed, uint64_t first,
                            uint64_t count)
{
    polmc_scene walk = *s;   /* the same scene without detectors: only the walk is traced */
    walk.ndet = 0;
    walk.det = NULL;
    double *x = malloc((size_t)polmc_nchan(0) * sizeof *x);
    double *buf = malloc(2 * (size_t)a->n * sizeof *buf);
    if (!x || !buf) {
        free(x), free(buf);
        return -1;
    }
    analog_ctx c = { a, s, buf, buf + a->n };
    for (uint64_t h = first; h < first + count; h++) {
        memset(buf, 0, 2 * (size_t)a->n * sizeof *buf);
        a->analog_truncated += (uint64_t)polmc_reference_history_hook(&walk, seed, h, x, analog_hit, &c);
        for (int i = 0; i < a->n; i++) {
            polmc_acc_add(&a->analog_pol[i], c.pol[i]);
            polmc_acc_add(&a->analog_sca[i], c.sca[i]);
        }
    }
    free(x);
    free(buf);
    return 0;
}

int polmc_analog_run_local(polmc_analog *a, const polmc_scene *s, uint64_t seed, uint64_t first,
                           uint64_t count)
{
    polmc_scene work = *s;   /* only the floor detectors, moved every history */
    work.ndet = a->n;
    work.det = calloc((size_t)a->n, sizeof *work.det);
    double *x = malloc((size_t)polmc_nchan(a->n) * sizeof *x);
    if (!work.det || !x) {
        free(work.det), free(x);
        return -1;
    }
    for (int i = 0; i < a->n; i++) work.det[i] = s->det[a->idx[i]];
    for (uint64_t h = first; h < first + count; h++) {
        for (int i = 0; i < a->n; i++) {
            double j[2];
            polmc_analog_jitter(seed, h, i, a->r_v, j);
            const double *p = s->det[a->idx[i]].pos;
            work.det[i].pos[0] = p[0] + j[0];
            work.det[i].pos[1] = p[1] + j[1];
        }
        a->local_truncated += (uint64_t)polmc_reference_history(&work, seed, h, x);
        for (int i = 0; i < a->n; i++) {
            polmc_acc_add(&a->local_pol[i], x[polmc_chan_det(i, POLMC_D_TOT_POL)]);
            polmc_acc_add(&a->local_sca[i], x[polmc_chan_det(i, POLMC_D_TOT_SCA)]);
        }
    }
    free(work.det);
    free(x);
    return 0;
}
