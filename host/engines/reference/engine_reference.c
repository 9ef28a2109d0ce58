/* The serial reference engine: METHOD §4 (photon history), §5 (estimators),
 * §6 (scalar companion), §7 (random numbers), in double precision.
 *
 * It is the yardstick for the OpenCL engine, so it is written from the method
 * document (docs/METHOD.md), in its order, and kept plain: no
 * specialisation, no tricks.
 */
#include <math.h>
#include <string.h>
#include <stdlib.h>
#include "engines/reference/engine_reference.h"
#include "physics/image_tail.h"
#include "physics/images.h"
#include "physics/microfacet.h"
#include "physics/mueller.h"
#include "physics/stokes.h"
#include "physics/near_wall.h"
#include "polmc/rng_layout.h"
#include "physics/vec3.h"
#include "photometry/photometry.h"

static const double PI = 3.14159265358979323846;

/* A photon: position, direction l, reference vector e, Stokes S (polarized
 * weight) and the scalar weight w riding on the same path (METHOD §6). */
typedef struct {
    double x[3], l[3], e[3];
    double S[4];
    double w;
} photon;

/* Four uniforms of block `block` of history `index` (METHOD §7). */
static void draw(uint64_t seed, uint64_t index, uint32_t block, double u[4])
{
    philox4x32_ctr_t r = polmc_rng_block(seed, index, block);
    for (int i = 0; i < 4; i++) u[i] = polmc_u01(r.v[i]);
}

/* Cosine-distributed direction about the unit normal N = ±e_k (METHOD §7):
 * cosθ = √u_cos, azimuth 2π·u_az in the frame t1 = e_{(k+1)%3}, t2 = e_{(k+2)%3}. */
static void cosine_direction(int k, double sign, double u_cos, double u_az, double l[3])
{
    double ct = sqrt(u_cos), st = sqrt(1.0 - u_cos), psi = 2 * PI * u_az;
    l[k] = sign * ct;
    l[(k + 1) % 3] = st * cos(psi);
    l[(k + 2) % 3] = st * sin(psi);
}

/* G(p→d) = cos_p·cos_d/|r_d − p|², zero unless both cosines are positive (METHOD §5). */
static double geometry_factor_open(const double p[3], const double Np[3], const polmc_detector *d)
{
    double u[3] = { d->pos[0] - p[0], d->pos[1] - p[1], d->pos[2] - p[2] };
    double r2 = v3_dot(u, u);
    if (r2 == 0) return 0;
    double r = sqrt(r2);
    double cos_p = v3_dot(Np, u) / r, cos_d = -v3_dot(d->normal, u) / r;
    if (cos_p <= 0 || cos_d <= 0) return 0;
    return cos_p * cos_d / r2;
}

/* ... and zero where an obstacle hides d from p (METHOD §5). */
static double geometry_factor_in(const polmc_scene *s, const double p[3], const double Np[3],
                                 const polmc_detector *d)
{
    double g = geometry_factor_open(p, Np, d);
    if (g > 0 && s->nobstacles > 0 && polmc_segment_blocked(s, p, d->pos)) return 0;
    return g;
}

/* The kernel of the local estimate at a collision at p on face f: G(p→d),
 * or, with the bounded estimate on (estimator.near_wall_radius ε > 0) and p
 * inside the near region R_f of d (|p − r_d| < ε on a face whose plane d is
 * not on), the region's mean kernel Ω_f/A_f (host/physics/near_wall.h: the
 * convention, its bias bound, why the image chains keep theirs).  Ω_f/A_f is
 * computed where it is needed: only collisions within ε of a detector need
 * it (a fraction ~ε² of them), so the reference keeps no per-scene table and
 * cannot hold a stale one; the OpenCL host tabulates the same function once
 * per scene.  With ε = 0 this is geometry_factor(), operation for operation. */
static double local_kernel(const polmc_scene *s, int f, const double p[3], const double Np[3],
                           const polmc_detector *d)
{
    double eps = s->near_wall_radius;
    if (s->nobstacles > 0 && polmc_segment_blocked(s, p, d->pos)) return 0;
    if (eps > 0 && f < POLMC_NFACES) {
        double u[3] = { d->pos[0] - p[0], d->pos[1] - p[1], d->pos[2] - p[2] };
        if (v3_dot(u, u) < eps * eps) {
            polmc_near_region r = polmc_near_region_of(s, d, f, eps);
            if (r.area > 0) return r.omega / r.area;
        }
    }
    return geometry_factor_open(p, Np, d);
}

double polmc_reference_geometry_factor(const double p[3], const double Np[3], const polmc_detector *d)
{
    return geometry_factor_open(p, Np, d);
}

double polmc_reference_local_kernel(const polmc_scene *s, int f, const double p[3],
                                    const polmc_detector *d)
{
    double N[3];
    v3_face_normal(f, N);
    return local_kernel(s, f, p, N, d);
}

/* What a history needs besides the scene: the stochastic tail's table (its
 * `on` is 0 for the deterministic series) and the history's stream. */
typedef struct {
    const polmc_tail *tail;
    uint64_t seed, index;
    int src;   /* the history's source once drawn (sources[] form), else −1 */
} history_ctx;

/* Whether detector d scores the history: not a per_source copy of another
 * source (whose score is 0, engine's history() end; skipped for speed). */
static int scores_history(const polmc_scene *s, const history_ctx *h, int d)
{
    return s->det[d].source == 0 || h->src < 0 || s->det[d].source == h->src + 1;
}

/* Adds the image chains from p (emitted by em, at scoring event `event`;
 * tail_face the room face whose side the emitter lights, or −1 for a
 * luminaire that lights both sides of every axis), scaled by the emitter
 * factors of the polarized and the scalar weight (and their Q, U, V in the
 * detector frames, METHOD §5.1, by the polarized one): orders 1..K exactly,
 * and with the stochastic series one sampled image of order n > K with its
 * weight W (include/polmc/image_tail.h), the same image for every detector.
 * The IMGK channels get order K (deterministic series) or the sampled tail
 * (stochastic). */
static void score_images(const polmc_scene *s, const history_ctx *h, int tail_face, uint32_t event,
                         const double p[3], const polmc_emitter *em, double f_pol, double f_sca,
                         double *x)
{
    /* Without a specular face every chain has weight exactly 0: skipping
     * them changes no sum (x + 0 = x) and saves the whole image walk.  The
     * tail's draw has no side effect on the other draws, so skipping it
     * changes nothing else either. */
    if ((f_pol == 0 && f_sca == 0) || !polmc_scene_has_mirror(s)) return;
    int tail = h->tail->on;
    if (s->image_order > 0)
        for (int d = 0; d < s->ndet; d++) {
            if (!scores_history(s, h, d)) continue;
            polmc_image_sum is = polmc_image_chains_from(s, p, em, &s->det[d]);
            x[polmc_chan_det(d, POLMC_D_IMG_POL)] += f_pol * is.pol;
            x[polmc_chan_det(d, POLMC_D_IMG_SCA)] += f_sca * is.sca;
            x[polmc_chan_det(d, POLMC_D_Q)] += f_pol * is.q;
            x[polmc_chan_det(d, POLMC_D_U)] += f_pol * is.u;
            x[polmc_chan_det(d, POLMC_D_V)] += f_pol * is.v;
            if (!tail) {
                x[polmc_chan_det(d, POLMC_D_IMGK_POL)] += f_pol * is.pol_K;
                x[polmc_chan_det(d, POLMC_D_IMGK_SCA)] += f_sca * is.sca_K;
            }
        }
    if (!tail || s->ndet == 0) return;
    int axis = tail_face >= 0 ? polmc_face_axis(tail_face) : POLMC_FLOOR / 2;
    int side = tail_face >= 0 ? polmc_face_side(tail_face) : POLMC_TAIL_BOTH_SIDES;
    polmc_tail_sample t = polmc_tail_draw(h->tail, s->image_order, h->seed, h->index, event, axis, side);
    for (int d = 0; d < s->ndet; d++) {
        if (!scores_history(s, h, d)) continue;
        polmc_image_term c = polmc_image_chain_one_from(s, p, em, &s->det[d], t.idx[0], t.idx[1], t.idx[2]);
        double sp = f_pol * (t.W * c.pol), ss = f_sca * (t.W * c.sca);
        x[polmc_chan_det(d, POLMC_D_IMG_POL)] += sp;
        x[polmc_chan_det(d, POLMC_D_IMG_SCA)] += ss;
        x[polmc_chan_det(d, POLMC_D_IMGK_POL)] += sp;
        x[polmc_chan_det(d, POLMC_D_IMGK_SCA)] += ss;
        x[polmc_chan_det(d, POLMC_D_Q)] += f_pol * (t.W * c.q);
        x[polmc_chan_det(d, POLMC_D_U)] += f_pol * (t.W * c.u);
        x[polmc_chan_det(d, POLMC_D_V)] += f_pol * (t.W * c.v);
    }
}

/* Step 1 of METHOD §4 with the direct (n = 0) estimate and the image chains
 * from the emission point: the disk of `source`, whose normal is −z. */
static void emit_disk(const polmc_scene *s, const history_ctx *h, photon *ph, double *x)
{
    double u[4];
    draw(h->seed, h->index, 0, u);
    double rr = s->source.radius * sqrt(u[POLMC_EMIT_RADIUS]);
    double ang = 2 * PI * u[POLMC_EMIT_ANGLE];
    ph->x[0] = s->source.center[0] + rr * cos(ang);
    ph->x[1] = s->source.center[1] + rr * sin(ang);
    ph->x[2] = s->size[2];
    cosine_direction(2, -1.0, u[POLMC_EMIT_COS], u[POLMC_EMIT_AZIMUTH], ph->l);
    polmc_any_perpendicular(ph->l, ph->e);
    double w0 = s->source.flux;
    ph->S[0] = w0, ph->S[1] = ph->S[2] = ph->S[3] = 0;
    ph->w = w0;

    const double Ns[3] = { 0, 0, -1 };
    for (int d = 0; d < s->ndet; d++)
        x[polmc_chan_det(d, POLMC_D_DIRECT)] += w0 / PI * geometry_factor_in(s, ph->x, Ns, &s->det[d]);
    polmc_emitter em = { Ns, NULL, NULL, NULL };
    score_images(s, h, POLMC_CEILING, 0, ph->x, &em, w0 / PI, w0 / PI, x);
}

/* The source of a history of the sources[] form: the first s with
 * u < Σ_{j<=s} Φ_j/Φ (METHOD §7). */
static int choose_source(const polmc_scene *s, double u)
{
    double F = 0;
    for (int i = 0; i + 1 < s->nsources; i++) {
        F += s->sources[i].flux / s->source.flux;
        if (u < F) return i;
    }
    return s->nsources - 1;
}

/* The luminaire-frame unit vector (sinγ cosC, sinγ sinC, cosγ) in the world:
 * x·c0 + y·c90 + z·aim. */
static void luminaire_direction(const polmc_source *src, double C, double g, double l[3])
{
    double v[3] = { sin(g) * cos(C), sin(g) * sin(C), cos(g) };
    for (int k = 0; k < 3; k++) l[k] = v[0] * src->c0[k] + v[1] * src->c90[k] + v[2] * src->aim[k];
}

/* The point of source src's disk or luminous opening for the draws up, vp
 * (METHOD §7), kept in the room. */
static void source_point(const polmc_scene *s, const polmc_source *src, double up, double vp,
                         double x[3])
{
    if (src->type == POLMC_SOURCE_DISK) {
        double rr = src->radius * sqrt(up), ang = 2 * PI * vp;
        x[0] = src->center[0] + rr * cos(ang);
        x[1] = src->center[1] + rr * sin(ang);
        x[2] = s->size[2];
        return;
    }
    const polmc_photometry *pt = src->phot;
    double a = 0, b = 0;   /* along c0 and c90 */
    if (pt->opening == POLMC_OPENING_RECT) {
        a = (up - 0.5) * pt->length;
        b = (vp - 0.5) * pt->width;
    } else if (pt->opening == POLMC_OPENING_DISK) {
        double rr = 0.5 * pt->width * sqrt(up), ang = 2 * PI * vp;
        a = rr * cos(ang);
        b = rr * sin(ang);
    }
    for (int k = 0; k < 3; k++) {
        double y = src->pos[k] + a * src->c0[k] + b * src->c90[k];
        x[k] = y < 0 ? 0 : y > s->size[k] ? s->size[k] : y;
    }
}

/* π × the direct light of source src, emitting from x, at detector det per
 * unit of its flux: G(x→d) for a disk, π·Î(u)·cos_d/r² for a luminaire;
 * 0 where an obstacle hides d. */
static double source_direct(const polmc_scene *s, const polmc_source *src, const double x[3],
                            const polmc_detector *det)
{
    static const double Ns[3] = { 0, 0, -1 };
    if (src->type == POLMC_SOURCE_DISK) return geometry_factor_in(s, x, Ns, det);
    double r[3] = { det->pos[0] - x[0], det->pos[1] - x[1], det->pos[2] - x[2] };
    double r2 = v3_dot(r, r);
    if (!(r2 > 0)) return 0;
    double rl = sqrt(r2), ur[3] = { r[0] / rl, r[1] / rl, r[2] / rl };
    double cos_d = -v3_dot(det->normal, ur);
    if (!(cos_d > 0)) return 0;
    double pi_i = polmc_source_pi_intensity(src, ur);
    if (!(pi_i > 0) || (s->nobstacles > 0 && polmc_segment_blocked(s, x, det->pos))) return 0;
    return pi_i * cos_d / r2;
}

/* The polarization of the direct light f·source_direct of a polarized
 * source src emitting from x, at detector det (METHOD §5.1): its stokes,
 * from the source's frame about the direction of flight into the
 * detector's, times the same factor, into the detector's Q, U, V. */
static void direct_polarization(const polmc_scene *s, const polmc_source *src, const double x[3],
                                int d, double f, double *out)
{
    const polmc_detector *det = &s->det[d];
    double c = f * source_direct(s, src, x, det);
    if (c == 0) return;
    double v[3] = { det->pos[0] - x[0], det->pos[1] - x[1], det->pos[2] - x[2] };
    v3_scale(v, 1 / v3_norm(v));
    double S[4] = { 1, src->stokes[1], src->stokes[2], src->stokes[3] }, es[3], ed[3];
    polmc_source_frame_axis(src, v, es);
    polmc_detector_frame_axis(det, v, ed);
    polmc_rotate_stokes(S, es, ed, v);
    out[polmc_chan_det(d, POLMC_D_Q)] += c * S[1];
    out[polmc_chan_det(d, POLMC_D_U)] += c * S[2];
    out[polmc_chan_det(d, POLMC_D_V)] += c * S[3];
}

/* Step 1 for the sources[] form (METHOD §4, §7): the source s with
 * probability Φ_s/Φ, a point on its disk or luminous opening, a direction
 * from its emission law, and the images from the emission point.  The
 * direct term is every source's, in every history: Σ_j w₀·(Φ_j/Φ)·Î_j(u)·
 * cos_d/r² (Î = cos_p/π for a disk), source j emitting from its own point
 * for the same draws — exact for point sources, whichever was drawn.  A
 * per_source copy takes its own source's term only. */
static int emit_sources(const polmc_scene *s, history_ctx *h, photon *ph, double *x)
{
    double u[4], v[4];
    draw(h->seed, h->index, 0, u);
    draw(h->seed, h->index, POLMC_EMIT_DIR_BLOCK, v);
    const int which = choose_source(s, u[POLMC_SRC_CHOICE]);
    h->src = which;
    const polmc_source *src = &s->sources[which];
    double w0 = s->source.flux;
    for (int k = 0; k < 4; k++) ph->S[k] = w0 * src->stokes[k];
    ph->w = w0;
    double up = u[POLMC_SRC_POINT_U], vp = u[POLMC_SRC_POINT_V];
    static const double Ns[3] = { 0, 0, -1 };
    polmc_emitter em = { Ns, NULL, NULL, NULL };
    source_point(s, src, up, vp, ph->x);
    if (src->type == POLMC_SOURCE_DISK) {
        cosine_direction(2, -1.0, v[POLMC_DIR_COS], v[POLMC_DIR_AZIMUTH], ph->l);
    } else {
        double C, g;
        polmc_photometry_sample(src->phot, v[POLMC_DIR_CELL], v[POLMC_DIR_GAMMA], v[POLMC_DIR_C], &C, &g);
        luminaire_direction(src, C, g, ph->l);
        em.N = NULL;
        em.src = src;
    }
    if (polmc_source_polarized(src)) {
        polmc_source_frame_axis(src, ph->l, ph->e);
        em.pol = src;
    } else {
        polmc_any_perpendicular(ph->l, ph->e);
    }
    for (int j = 0; j < s->nsources; j++) {
        const polmc_source *sj = &s->sources[j];
        double xj[3], f = w0 * (sj->flux / s->source.flux) / PI;
        if (j == which) v3_copy(xj, ph->x);
        else source_point(s, sj, up, vp, xj);
        for (int d = 0; d < s->ndet; d++) {
            if (s->det[d].source != 0 && s->det[d].source != j + 1) continue;
            x[polmc_chan_det(d, POLMC_D_DIRECT)] += f * source_direct(s, sj, xj, &s->det[d]);
            /* a copy of another source than the history's: after the
             * per_source mask (direct_polarization_copies) */
            if (polmc_source_polarized(sj) && (s->det[d].source == 0 || j == which))
                direct_polarization(s, sj, xj, d, f, x);
        }
    }
    score_images(s, h, polmc_source_face(s, src), 0, ph->x, &em, w0 / PI, w0 / PI, x);
    return which;
}

/* The direct light's polarization at the per_source copies of the polarized
 * sources j other than the history's own (`which`), whose Q, U, V the mask
 * at the end of the history cleared: emit_sources' terms, for the same
 * draws. */
static void direct_polarization_copies(const polmc_scene *s, const history_ctx *h, int which,
                                       double *x)
{
    double u[4];
    draw(h->seed, h->index, 0, u);
    for (int j = 0; j < s->nsources; j++) {
        const polmc_source *sj = &s->sources[j];
        if (j == which || !polmc_source_polarized(sj)) continue;
        double xj[3], f = s->source.flux * (sj->flux / s->source.flux) / PI;
        source_point(s, sj, u[POLMC_SRC_POINT_U], u[POLMC_SRC_POINT_V], xj);
        for (int d = 0; d < s->ndet; d++)
            if (s->det[d].source == j + 1) direct_polarization(s, sj, xj, d, f, x);
    }
}

/* The emission; returns the source (0 for the one-source form). */
static int emit(const polmc_scene *s, history_ctx *h, photon *ph, double *x)
{
    if (s->nsources == 0) {
        emit_disk(s, h, ph, x);
        return 0;
    }
    return emit_sources(s, h, ph, x);
}

/* The first obstacle face the ray x + t·l, 0 <= t < *t, enters (METHOD §4):
 * the slab test of each box, a hit where the entry t0 >= 0 and the exit
 * t1 > 0 with t0 <= t1 (a photon leaving a face of a box is not inside it:
 * its exit is 0), no farther than *t: a tie goes to the obstacle, so that a
 * panel lying on a room face (a rug on the floor) is what the light meets,
 * and among obstacles to the later one.  Returns the surface
 * (POLMC_NFACES + 6·o + lf) and lowers *t, or −1. */
static int fly_obstacles(const polmc_scene *s, const double x[3], const double l[3], double *t)
{
    int hit = -1;
    for (int o = 0; o < s->nobstacles; o++) {
        const polmc_obstacle *ob = &s->obstacles[o];
        double t0 = -INFINITY, t1 = INFINITY;
        int axis = -1, ok = 1;
        for (int k = 0; k < 3 && ok; k++) {
            if (l[k] == 0) {
                ok = x[k] >= ob->lo[k] && x[k] <= ob->hi[k];
                continue;
            }
            double ta = (ob->lo[k] - x[k]) / l[k], tb = (ob->hi[k] - x[k]) / l[k];
            if (l[k] < 0) { double q = ta; ta = tb; tb = q; }
            if (ta > t0) t0 = ta, axis = k;
            if (tb < t1) t1 = tb;
        }
        if (!ok || axis < 0 || !(t0 <= t1) || !(t1 > 0) || !(t0 >= 0) || !(t0 <= *t)) continue;
        *t = t0;
        hit = POLMC_NFACES + POLMC_NFACES * o + 2 * axis + (l[axis] < 0);
    }
    return hit;
}

/* Step 2: flight to the first surface hit (a face of the room or of an
 * obstacle); the hit point is put exactly on the surface's plane and the
 * other coordinates are kept inside the box (and inside the face of an
 * obstacle).  Returns the surface; raw gets the end point as computed,
 * before either correction. */
static int fly(const polmc_scene *s, photon *ph, double raw[3])
{
    double tmin = INFINITY;
    int face = -1;
    for (int k = 0; k < 3; k++) {
        if (ph->l[k] == 0) continue;
        int side = ph->l[k] > 0;
        double t = ((side ? s->size[k] : 0.0) - ph->x[k]) / ph->l[k];
        if (t < tmin) tmin = t, face = 2 * k + side;
    }
    if (tmin < 0) tmin = 0;
    if (s->nobstacles > 0) {
        int h = fly_obstacles(s, ph->x, ph->l, &tmin);
        if (h >= 0) {
            const polmc_obstacle *ob = &s->obstacles[(h - POLMC_NFACES) / POLMC_NFACES];
            int lf = (h - POLMC_NFACES) % POLMC_NFACES, k = lf / 2;
            for (int i = 0; i < 3; i++) {
                ph->x[i] += tmin * ph->l[i];
                raw[i] = ph->x[i];
                if (ph->x[i] < ob->lo[i]) ph->x[i] = ob->lo[i];
                if (ph->x[i] > ob->hi[i]) ph->x[i] = ob->hi[i];
            }
            ph->x[k] = lf % 2 ? ob->hi[k] : ob->lo[k];
            return h;
        }
    }
    for (int k = 0; k < 3; k++) {
        ph->x[k] += tmin * ph->l[k];
        raw[k] = ph->x[k];
        if (ph->x[k] < 0) ph->x[k] = 0;
        if (ph->x[k] > s->size[k]) ph->x[k] = s->size[k];
    }
    int k = polmc_face_axis(face);
    ph->x[k] = polmc_face_side(face) ? s->size[k] : 0.0;
    return face;
}

static int in_absorbing_source(const polmc_scene *s, int face, const double x[3])
{
    return face == POLMC_CEILING && polmc_in_absorbing_disk(s, x);
}

/* The local estimate and the image chains of a collision on a rough or
 * polarizing-diffuse face (METHOD §3.4–3.5, §5): the event's whole pBRDF
 * toward each detector, its Q, U, V turned into the detector's frame, and
 * the same pBRDF along each image chain's first leg. */
static void score_extended(const polmc_scene *s, const history_ctx *h, int face, int nf, long event,
                           const polmc_material *m, const double N[3], const photon *in, double *x)
{
    for (int d = 0; d < s->ndet; d++) {
        if (!scores_history(s, h, d)) continue;
        const polmc_detector *det = &s->det[d];
        double g = local_kernel(s, face, in->x, N, det);
        if (g == 0) continue;
        double v[3] = { det->pos[0] - in->x[0], det->pos[1] - in->x[1], det->pos[2] - in->x[2] };
        v3_scale(v, 1 / v3_norm(v));
        double So[4], eo[3], wo, ed[3];
        polmc_event_pbrdf(m, N, in->l, in->e, in->S, in->w, v, So, eo, &wo);
        x[polmc_chan_det(d, POLMC_D_DIF_POL)] += So[0] * g;
        x[polmc_chan_det(d, POLMC_D_DIF_SCA)] += wo * g;
        polmc_detector_frame_axis(det, v, ed);
        polmc_rotate_stokes(So, eo, ed, v);
        x[polmc_chan_det(d, POLMC_D_Q)] += So[1] * g;
        x[polmc_chan_det(d, POLMC_D_U)] += So[2] * g;
        x[polmc_chan_det(d, POLMC_D_V)] += So[3] * g;
    }
    polmc_event_emitter ev = { m, in->l, in->e, in->S, in->w };
    polmc_emitter em = { N, NULL, NULL, &ev };
    score_images(s, h, nf, (uint32_t)event, in->x, &em, 1, 1, x);
}

/* Step 3: scoring at a collision on surface h with the incoming S (and w).
 * The specular outcome (S_spec, w_spec, l', e') is computed by the caller
 * since the absorbed flux needs it, and on a rough or polarizing-diffuse
 * face the diffuse outcome too (dif; NULL otherwise): there the expected
 * reflected weight is estimated by the two sampled outcomes, weighted by
 * their probabilities.  An obstacle's faces have no face channels: their
 * absorbed flux goes to the global channels only. */
static void score_collision(const polmc_scene *s, const history_ctx *h, int face, long event,
                            const photon *in, const photon *spec, const photon *dif, double *x)
{
    const polmc_material *m = polmc_surface_material(s, face);
    int nf = polmc_surface_normal_face(face), room = face < POLMC_NFACES;
    double N[3];
    v3_face_normal(nf, N);
    double I = in->S[0], w = in->w;

    if (room) {
        double A = polmc_face_area(s, face);
        x[polmc_chan_face(s->ndet, face, POLMC_F_INC_POL)] += I / A;
        x[polmc_chan_face(s->ndet, face, POLMC_F_INC_SCA)] += w / A;
    }

    /* Expected absorbed weight: incoming minus the expected reflected weight. */
    double abs_pol, abs_sca;
    if (dif) {
        abs_pol = I - (m->a * spec->S[0] + (1 - m->a) * dif->S[0]);
        abs_sca = w - (m->a * spec->w + (1 - m->a) * dif->w);
    } else {
        abs_pol = I - (m->a * spec->S[0] + (1 - m->a) * m->rho_d * I);
        abs_sca = w - (m->a * spec->w + (1 - m->a) * m->rho_d * w);
    }
    if (room) {
        x[polmc_chan_face(s->ndet, face, POLMC_F_ABS_POL)] += abs_pol;
        x[polmc_chan_face(s->ndet, face, POLMC_F_ABS_SCA)] += abs_sca;
    }
    x[polmc_chan_global(s->ndet, POLMC_G_ABS_POL)] += abs_pol;
    x[polmc_chan_global(s->ndet, POLMC_G_ABS_SCA)] += abs_sca;
    if (!room) {
        x[polmc_chan_global(s->ndet, POLMC_G_ABS_OBST_POL)] += abs_pol;
        x[polmc_chan_global(s->ndet, POLMC_G_ABS_OBST_SCA)] += abs_sca;
    }
    if (dif) {
        score_extended(s, h, face, nf, event, m, N, in, x);
        return;
    }

    /* Local estimate through the diffuse part (paper eq. 19–20). */
    double kd = (1 - m->a) * m->rho_d / PI;
    if (kd > 0)
        for (int d = 0; d < s->ndet; d++) {
            if (!scores_history(s, h, d)) continue;
            double g = local_kernel(s, face, in->x, N, &s->det[d]);
            x[polmc_chan_det(d, POLMC_D_DIF_POL)] += kd * I * g;
            x[polmc_chan_det(d, POLMC_D_DIF_SCA)] += kd * w * g;
        }
    polmc_emitter em = { N, NULL, NULL, NULL };
    score_images(s, h, nf, (uint32_t)event, in->x, &em, kd * I, kd * w, x);
}

/* The hit on a black source disk: everything is absorbed, and the ceiling
 * still counts the irradiance it received. */
static void score_absorbing_source(const polmc_scene *s, const photon *in, double *x)
{
    double A = polmc_face_area(s, POLMC_CEILING);
    x[polmc_chan_face(s->ndet, POLMC_CEILING, POLMC_F_INC_POL)] += in->S[0] / A;
    x[polmc_chan_face(s->ndet, POLMC_CEILING, POLMC_F_INC_SCA)] += in->w / A;
    x[polmc_chan_face(s->ndet, POLMC_CEILING, POLMC_F_ABS_POL)] += in->S[0];
    x[polmc_chan_face(s->ndet, POLMC_CEILING, POLMC_F_ABS_SCA)] += in->w;
    x[polmc_chan_global(s->ndet, POLMC_G_ABS_POL)] += in->S[0];
    x[polmc_chan_global(s->ndet, POLMC_G_ABS_SCA)] += in->w;
}

/* Step 4, diffuse branch: cosine-distributed about N; unpolarized (Lambert),
 * or, for the polarizing diffuse part (METHOD §3.5), the light that got in,
 * ρ_d·(Ta_i I + Tb_i Q_p), leaving as (Ta_o, Tb_o, 0, 0) in the exit plane —
 * the pBRDF times π/cosθ_o·cosθ_o/π, the cosine sample's exact weight. */
static void reflect_diffuse(const polmc_material *m, int face, double u_cos, double u_az,
                            photon *ph)
{
    if (m->diffuse_model == POLMC_DIFFUSE_FRESNEL) {
        double N[3], ta_i, So[4];
        v3_face_normal(face, N);
        double in = polmc_pdiff_inside(m->n, N, ph->l, ph->e, ph->S, &ta_i);
        cosine_direction(polmc_face_axis(face), polmc_face_side(face) ? -1.0 : 1.0, u_cos, u_az, ph->l);
        double ta_o = polmc_pdiff_out(m->n, N, ph->l, So, ph->e);
        for (int k = 0; k < 4; k++) ph->S[k] = m->rho_d * in * So[k];
        ph->w = m->rho_d * (ta_i * ph->w) * ta_o;   /* I's operations: (ρ_d·(Ta_i·I))·Ta_o */
        return;
    }
    cosine_direction(polmc_face_axis(face), polmc_face_side(face) ? -1.0 : 1.0, u_cos, u_az, ph->l);
    polmc_any_perpendicular(ph->l, ph->e);
    ph->S[0] *= m->rho_d;
    ph->S[1] = ph->S[2] = ph->S[3] = 0;
    ph->w *= m->rho_d;
}

/* Step 5: Russian roulette on w = max(I, w_scalar); both weights share the
 * decision.  Returns 0 when the photon dies. */
static int roulette(double w_min, double u, photon *ph)
{
    double w = fmax(ph->S[0], ph->w);
    if (w >= w_min) return 1;
    double p = w / w_min;
    if (!(u < p)) return 0;
    for (int k = 0; k < 4; k++) ph->S[k] /= p;
    ph->w /= p;
    return 1;
}

/* One history (METHOD §4) with its tail table given. */
static int history(const polmc_scene *s, const polmc_tail *tail, uint64_t seed, uint64_t index,
                   double *x, polmc_hit_fn hook, void *ctx)
{
    memset(x, 0, (size_t)polmc_nchan(s->ndet) * sizeof *x);
    history_ctx hc = { tail, seed, index, -1 };
    photon ph;
    const int src = emit(s, &hc, &ph, x);
    double w_min = s->roulette_threshold * s->source.flux;
    long events = 0;
    int capped = 0;
    for (;;) {
        if (events >= s->max_events) { capped = 1; break; }
        double from[3], raw[3];
        v3_copy(from, ph.x);
        int face = fly(s, &ph, raw);
        events++;
        if (hook) {
            polmc_hit h = { events, face, from, raw, ph.x, ph.l, ph.S, ph.w };
            hook(ctx, &h);
        }
        double u[4];
        draw(seed, index, (uint32_t)events, u);
        if (in_absorbing_source(s, face, ph.x)) {
            score_absorbing_source(s, &ph, x);
            break;
        }
        const polmc_material *m = polmc_surface_material(s, face);
        photon spec = ph, dif = ph;
        int nf = polmc_surface_normal_face(face), ext = polmc_material_is_extended(m);
        double N[3];
        v3_face_normal(nf, N);
        /* a rough face draws its visible normal with the uniforms the
         * diffuse branch would take for its direction: the branches are
         * alternatives, each with its own exact distribution */
        if (m->a > 0 && m->roughness > 0)
            polmc_rough_reflect(m, polmc_face_axis(nf), polmc_face_side(nf) ? -1.0 : 1.0,
                                u[POLMC_HIT_COS], u[POLMC_HIT_AZIMUTH], spec.l, spec.e, spec.S, &spec.w);
        else if (m->a > 0)
            spec.w *= polmc_reflect_specular(m, N, spec.l, spec.e, spec.S);
        if (ext) reflect_diffuse(m, nf, u[POLMC_HIT_COS], u[POLMC_HIT_AZIMUTH], &dif);
        score_collision(s, &hc, face, events, &ph, &spec, ext ? &dif : NULL, x);
        if (u[POLMC_HIT_SPECULAR] < m->a) {
            ph = spec;   /* the probability a cancels the factor a of ρ */
            if (m->roughness > 0 && spec.w == 0 && spec.S[0] == 0) break;   /* reflected below the face */
        } else if (ext) {
            ph = dif;
        } else {
            reflect_diffuse(m, nf, u[POLMC_HIT_COS], u[POLMC_HIT_AZIMUTH], &ph);
        }
        if (!roulette(w_min, u[POLMC_HIT_ROULETTE], &ph)) break;
    }
    x[polmc_chan_global(s->ndet, POLMC_G_EVENTS)] = (double)events;
    /* per_source: a source's copies score its own histories only, and its
     * direct light in every history (emit_sources) */
    if (s->per_source)
        for (int d = 0; d < s->ndet; d++)
            if (s->det[d].source != 0 && s->det[d].source != src + 1)
                for (int c = 0; c < POLMC_D_NCHAN; c++)
                    if (c != POLMC_D_DIRECT) x[polmc_chan_det(d, c)] = 0;   /* its own, every history */
    if (s->per_source && polmc_scene_polarized_sources(s)) direct_polarization_copies(s, &hc, src, x);
    for (int d = 0; d < s->ndet; d++) {
        double dir = x[polmc_chan_det(d, POLMC_D_DIRECT)];
        x[polmc_chan_det(d, POLMC_D_TOT_POL)] =
            dir + x[polmc_chan_det(d, POLMC_D_IMG_POL)] + x[polmc_chan_det(d, POLMC_D_DIF_POL)];
        x[polmc_chan_det(d, POLMC_D_TOT_SCA)] =
            dir + x[polmc_chan_det(d, POLMC_D_IMG_SCA)] + x[polmc_chan_det(d, POLMC_D_DIF_SCA)];
    }
    return capped;
}

int polmc_reference_history(const polmc_scene *s, uint64_t seed, uint64_t index, double *x)
{
    return polmc_reference_history_hook(s, seed, index, x, NULL, NULL);
}

int polmc_reference_history_hook(const polmc_scene *s, uint64_t seed, uint64_t index, double *x,
                                 polmc_hit_fn hook, void *ctx)
{
    /* Without detectors the tail scores nothing, and its table is not made
     * (the analog walk traces detector-less histories by the million).  A q
     * out of range (an unvalidated scene) leaves the tail off. */
    polmc_tail tail;
    if (s->ndet > 0) polmc_tail_init(&tail, s);
    else tail.on = 0;
    return history(s, &tail, seed, index, x, hook, ctx);
}

int polmc_reference_run(const polmc_scene *s, uint64_t seed, uint64_t first, uint64_t count,
                        polmc_tally *t)
{
    double *x = malloc((size_t)polmc_nchan(s->ndet) * sizeof *x);
    polmc_tail *tail = malloc(sizeof *tail);
    if (!x || !tail || polmc_tail_init(tail, s) != 0) {
        free(x);
        free(tail);
        return -1;
    }
    for (uint64_t i = 0; i < count; i++) {
        t->truncated += (uint64_t)history(s, tail, seed, first + i, x, NULL, NULL);
        polmc_tally_add_history(t, x, s->source.flux);
    }
    free(tail);
    free(x);
    return 0;
}

int polmc_reference_each(const polmc_scene *s, uint64_t seed, uint64_t first, uint64_t count,
                         polmc_history_fn fn, void *ctx)
{
    double *x = malloc((size_t)polmc_nchan(s->ndet) * sizeof *x);
    polmc_tail *tail = malloc(sizeof *tail);
    int rc = 0;
    if (!x || !tail || polmc_tail_init(tail, s) != 0) rc = -1;
    for (uint64_t i = 0; rc == 0 && i < count; i++) {
        int capped = history(s, tail, seed, first + i, x, NULL, NULL);
        rc = fn(ctx, first + i, x, capped);
    }
    free(tail);
    free(x);
    return rc;
}
