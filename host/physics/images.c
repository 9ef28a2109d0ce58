/* Specular image chains (METHOD §5).  See images.h. */
#include <math.h>
#include <stdlib.h>
#include "physics/images.h"
#include "polmc/image_tail.h"
#include "physics/microfacet.h"
#include "physics/mueller.h"
#include "physics/stokes.h"
#include "physics/vec3.h"
#include "photometry/photometry.h"

static const double PI = 3.14159265358979323846;

double polmc_source_pi_intensity(const polmc_source *src, const double u[3])
{
    double v[3] = { v3_dot(u, src->c0), v3_dot(u, src->c90), v3_dot(u, src->aim) }, C, g;
    polmc_photometry_angles(v, &C, &g);
    return PI * polmc_photometry_intensity(src->phot, C, g) / src->phot->flux;
}

double polmc_image_coord(int i, double L, double r)
{
    return (i % 2 == 0) ? i * L + r : (i + 1) * L - r;
}

double polmc_fold_coord(double x, double L)
{
    double m = fmod(x, 2 * L);
    if (m < 0) m += 2 * L;
    return m > L ? 2 * L - m : m;
}

/* A plane crossing of the unfolded segment: its distance from p and axis. */
typedef struct { double t; int axis; } crossing;

/* Crossings of the planes x_axis = m·L strictly between p and q, in the order
 * of distance; returns their number (at most cap, or cap+1 if there are more). */
static int find_crossings(const double p[3], const double q[3], const double u[3],
                          const double L[3], crossing *out, int cap)
{
    int n = 0;
    for (int a = 0; a < 3; a++) {
        if (u[a] == 0) continue;
        double lo = fmin(p[a], q[a]), hi = fmax(p[a], q[a]);
        for (double m = floor(lo / L[a]) + 1; m * L[a] < hi; m++) {
            double x = m * L[a];
            if (x <= lo) continue;
            if (n == cap) return cap + 1;
            out[n].t = (x - p[a]) / u[a];
            out[n].axis = a;
            n++;
        }
    }
    for (int i = 1; i < n; i++) {      /* insertion sort: n ≤ K is small */
        crossing c = out[i];
        int j = i - 1;
        while (j >= 0 && out[j].t > c.t) { out[j + 1] = out[j]; j--; }
        out[j + 1] = c;
    }
    return n;
}

/* Follows the folded path of one image to the detector at r; returns 0 if
 * the chain is blocked (an absorbing disk, or an obstacle across a leg) or
 * has zero weight, else fills the polarized chain's Stokes vector S with its
 * reference vector e (that of the last reflection), the scalar chain weight
 * and the final folded direction. */
static int follow_chain(const polmc_scene *s, const double p[3], const double u[3],
                        const crossing *cr, int n, const double r[3], const polmc_emitter *em,
                        double S[4], double e[3], double *chain_sca, double v[3])
{
    double w = 1, prev[3];
    v3_copy(v, u);
    v3_copy(prev, p);
    if (em->ev) {
        const polmc_event_emitter *ev = em->ev;
        polmc_event_pbrdf(ev->m, em->N, ev->l, ev->e, ev->S, ev->w, v, S, e, &w);
        if (S[0] == 0 && w == 0) return 0;
    } else if (em->pol) {
        for (int k = 0; k < 4; k++) S[k] = em->pol->stokes[k];
        polmc_source_frame_axis(em->pol, v, e);
    } else {
        S[0] = 1, S[1] = S[2] = S[3] = 0;
        polmc_any_perpendicular(v, e);
    }
    int absorbing = polmc_scene_has_absorbing(s), obstacles = s->nobstacles > 0;
    for (int i = 0; i < n; i++) {
        int a = cr[i].axis;
        int f = 2 * a + (v[a] > 0);          /* the face the folded direction points at */
        const polmc_material *m = &s->face[f];
        if (m->a == 0 || m->roughness > 0) return 0;   /* not a mirror (METHOD §5) */
        if ((f == POLMC_CEILING && absorbing) || obstacles) {
            double x[3];   /* the reflection point */
            for (int k = 0; k < 3; k++) x[k] = polmc_fold_coord(p[k] + cr[i].t * u[k], s->size[k]);
            x[a] = f % 2 ? s->size[a] : 0;
            if (f == POLMC_CEILING && absorbing && polmc_in_absorbing_disk(s, x)) return 0;
            if (obstacles && polmc_segment_blocked(s, prev, x)) return 0;
            v3_copy(prev, x);
        }
        double N[3];
        v3_face_normal(f, N);
        double A = polmc_reflect_specular(m, N, v, e, S);   /* flips v[a] */
        for (int k = 0; k < 4; k++) S[k] *= m->a;
        w *= m->a * A;
    }
    if (obstacles && polmc_segment_blocked(s, prev, r)) return 0;
    *chain_sca = w;
    return 1;
}

polmc_image_term polmc_image_chain_one(const polmc_scene *s, const double p[3], const double Np[3],
                                       const polmc_detector *d, int i, int j, int k)
{
    polmc_emitter em = { Np, NULL, NULL, NULL };
    return polmc_image_chain_one_from(s, p, &em, d, i, j, k);
}

polmc_image_term polmc_image_chain_one_from(const polmc_scene *s, const double p[3],
                                            const polmc_emitter *em, const polmc_detector *d,
                                            int i, int j, int k)
{
    polmc_image_term r = { 0, 0, 0, 0, 0 };
    int order = abs(i) + abs(j) + abs(k);
    if (order == 0 || order > POLMC_IMAGE_CHAIN_MAX) return r;
    crossing cr[POLMC_IMAGE_CHAIN_MAX];
    double q[3] = { polmc_image_coord(i, s->size[0], d->pos[0]),
                    polmc_image_coord(j, s->size[1], d->pos[1]),
                    polmc_image_coord(k, s->size[2], d->pos[2]) };
    double u[3] = { q[0] - p[0], q[1] - p[1], q[2] - p[2] };
    double D2 = v3_dot(u, u), D = sqrt(D2);
    v3_scale(u, 1.0 / D);
    double cos_p = em->src ? polmc_source_pi_intensity(em->src, u) : v3_dot(em->N, u);
    if (cos_p <= 0) return r;
    /* A detector on a reflecting plane makes some images coincide; those
     * show the wrong number of crossings and are skipped. */
    if (find_crossings(p, q, u, s->size, cr, order) != order) return r;
    double S[4], e[3], cs, v[3];
    if (!follow_chain(s, p, u, cr, order, d->pos, em, S, e, &cs, v)) return r;
    double cos_d = -v3_dot(d->normal, v);
    if (cos_d <= 0) return r;
    double g = cos_p * cos_d / D2;
    r.pol = S[0] * g;
    r.sca = cs * g;
    /* the chain's polarization, from its last reflection's frame into the
     * detector's (cos_d > 0: the frame is defined) */
    double ed[3];
    polmc_detector_frame_axis(d, v, ed);
    polmc_rotate_stokes(S, e, ed, v);
    r.q = S[1] * g;
    r.u = S[2] * g;
    r.v = S[3] * g;
    return r;
}

polmc_image_sum polmc_image_chains(const polmc_scene *s, const double p[3], const double Np[3],
                                   const polmc_detector *d)
{
    polmc_emitter em = { Np, NULL, NULL, NULL };
    return polmc_image_chains_from(s, p, &em, d);
}

polmc_image_sum polmc_image_chains_from(const polmc_scene *s, const double p[3],
                                        const polmc_emitter *em, const polmc_detector *d)
{
    polmc_image_sum sum = { 0, 0, 0, 0, 0, 0, 0 };
    int K = s->image_order;
    for (int i = -K; i <= K; i++)
        for (int j = -K + abs(i); j <= K - abs(i); j++)
            for (int k = -K + abs(i) + abs(j); k <= K - abs(i) - abs(j); k++) {
                int order = abs(i) + abs(j) + abs(k);
                if (order == 0) continue;
                polmc_image_term t = polmc_image_chain_one_from(s, p, em, d, i, j, k);
                sum.pol += t.pol;
                sum.sca += t.sca;
                sum.q += t.q;
                sum.u += t.u;
                sum.v += t.v;
                if (order == K) {
                    sum.pol_K += t.pol;
                    sum.sca_K += t.sca;
                }
            }
    return sum;
}
