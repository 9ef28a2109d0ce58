/* Specular image chains (METHOD §5) against an independent calculation.
 *
 * At a = 1 no history ever reflects diffusely, so the whole estimate is the
 * direct term plus the image chains from the emission point, averaged over
 * the source disk.  Here that average is computed deterministically
 * (Gauss–Legendre in r², uniform in angle) with a chain evaluator of the
 * test's own: it finds each image path by tracing the ray with specular
 * reflections through the box (not by sorting plane crossings) and applies
 * explicit 4×4 Mueller and rotation matrices built with trigonometry (not
 * the reference's block form and c/s rotation).  A chain that reflects on
 * the ceiling inside an absorbing source disk is blocked (METHOD §5): the tracer
 * tests the reflection point it reaches, the reference folds unfolded
 * coordinates.  The reference's Monte Carlo estimate must agree within 4 SE
 * (a fixed seed; by chance one comparison in ~16000 would fail, ~0.1% for the
 * whole file).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"
#include "physics/images.h"

static const double PI = 3.14159265358979323846;

typedef double mat4[4][4];

static void mat_vec(const mat4 M, double S[4])
{
    double o[4];
    for (int i = 0; i < 4; i++) o[i] = M[i][0] * S[0] + M[i][1] * S[1] + M[i][2] * S[2] + M[i][3] * S[3];
    memcpy(S, o, sizeof o);
}

static void cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void normalize(double a[3])
{
    double n = sqrt(dot(a, a));
    a[0] /= n, a[1] /= n, a[2] /= n;
}

/* Rotation of the Stokes frame by the angle from e to e2 about l, via atan2. */
static void rotate(double S[4], const double e[3], const double e2[3], const double l[3])
{
    double x[3];
    cross(e, e2, x);
    double phi = atan2(dot(x, l), dot(e, e2));
    mat4 R = { { 1, 0, 0, 0 },
               { 0, cos(2 * phi), sin(2 * phi), 0 },
               { 0, -sin(2 * phi), cos(2 * phi), 0 },
               { 0, 0, 0, 1 } };
    mat_vec(R, S);
}

/* Full Fresnel Mueller matrix from Snell's law, in the (p, s) frame. */
static void fresnel_matrix(double cos_i, const polmc_material *m, mat4 M)
{
    double n = m->n, ci = cos_i, si = sqrt(fmax(0, 1 - ci * ci)), ct = sqrt(1 - si * si / (n * n));
    double rs = (ci - n * ct) / (ci + n * ct), rp = (n * ci - ct) / (n * ci + ct);
    double Rs = rs * rs, Rp = rp * rp;
    memset(M, 0, sizeof(mat4));
    M[0][0] = M[1][1] = 0.5 * (Rp + Rs);
    M[0][1] = M[1][0] = 0.5 * (Rp - Rs);
    M[2][2] = M[3][3] = rs * rp;
    if (m->model == POLMC_FRESNEL_NORMALIZED) {
        double k = m->rho_s / M[0][0];
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) M[i][j] *= k;
    }
}

/* Ceiling reflections of the traced chains: inside an absorbing disk (the
 * chain is dropped) and elsewhere; so that a test can tell that both occur. */
static long tracer_blocked, tracer_ceiling_passed;

/* Traces from p along u for the distance D with specular reflections,
 * applying a·Mueller at each; returns the number of reflections (−1 when the
 * chain reflects inside an absorbing source disk), the I of the polarized
 * chain and the scalar chain, and the final direction. */
static int trace_chain(const polmc_scene *s, const double p0[3], const double u0[3], double D,
                       double *pol, double *sca, double vout[3])
{
    double x[3] = { p0[0], p0[1], p0[2] }, v[3] = { u0[0], u0[1], u0[2] }, e[3];
    double S[4] = { 1, 0, 0, 0 }, w = 1, left = D;
    double helper[3] = { 0.123, 0.456, 0.789 };
    cross(v, helper, e);
    normalize(e);
    int nref = 0;
    for (;;) {
        double t = INFINITY;
        int axis = -1;
        for (int k = 0; k < 3; k++) {
            if (v[k] == 0) continue;
            double tk = ((v[k] > 0 ? s->size[k] : 0) - x[k]) / v[k];
            if (tk > 1e-12 && tk < t) t = tk, axis = k;
        }
        if (t >= left - 1e-12) break;       /* reaches the end before the next wall */
        for (int k = 0; k < 3; k++) x[k] += t * v[k];
        left -= t;
        int f = 2 * axis + (v[axis] > 0);
        const polmc_material *m = &s->face[f];
        if (f == POLMC_CEILING) {
            double dx = x[0] - s->source.center[0], dy = x[1] - s->source.center[1];
            if (s->source.absorbing && dx * dx + dy * dy <= s->source.radius * s->source.radius) {
                tracer_blocked++;
                return -1;
            }
            tracer_ceiling_passed++;
        }
        double N[3] = { 0, 0, 0 };
        N[axis] = (f % 2) ? -1 : 1;
        double cos_i = -dot(N, v), sv[3], pv[3], vr[3];
        cross(v, N, sv);
        normalize(sv);
        cross(sv, v, pv);
        for (int k = 0; k < 3; k++) vr[k] = v[k] + 2 * cos_i * N[k];
        rotate(S, e, pv, v);
        mat4 M;
        fresnel_matrix(cos_i, m, M);
        mat_vec(M, S);
        for (int k = 0; k < 4; k++) S[k] *= m->a;
        w *= m->a * M[0][0];
        cross(sv, vr, e);
        memcpy(v, vr, sizeof v);
        nref++;
    }
    *pol = S[0], *sca = w;
    memcpy(vout, v, sizeof v);
    return nref;
}

/* Direct + image sum at detector d from an emitter point p (normal −z), by
 * the test's own tracer; the same image set (1 ≤ |i|+|j|+|k| ≤ K). */
static void point_value_from(const polmc_scene *s, const double p[3], const double Np[3],
                             const polmc_detector *d, double *pol, double *sca)
{
    int K = s->image_order;
    *pol = *sca = 0;
    for (int i = -K; i <= K; i++)
        for (int j = -K; j <= K; j++)
            for (int k = -K; k <= K; k++) {
                int order = abs(i) + abs(j) + abs(k);
                if (order > K) continue;
                double q[3] = { polmc_image_coord(i, s->size[0], d->pos[0]),
                                polmc_image_coord(j, s->size[1], d->pos[1]),
                                polmc_image_coord(k, s->size[2], d->pos[2]) };
                double u[3] = { q[0] - p[0], q[1] - p[1], q[2] - p[2] };
                double D = sqrt(dot(u, u));
                for (int c = 0; c < 3; c++) u[c] /= D;
                double cos_p = dot(Np, u);
                if (cos_p <= 0) continue;
                double cp = 1, cs = 1, v[3] = { u[0], u[1], u[2] };
                if (order > 0 && trace_chain(s, p, u, D, &cp, &cs, v) != order) continue;
                double cos_d = -dot(d->normal, v);
                if (cos_d <= 0) continue;
                double g = cos_p * cos_d / (D * D) / PI;
                *pol += cp * g;
                *sca += cs * g;
            }
}

/* The same from a point of the source (normal −z). */
static void point_value(const polmc_scene *s, const double p[3], const polmc_detector *d,
                        double *pol, double *sca)
{
    static const double Np[3] = { 0, 0, -1 };
    point_value_from(s, p, Np, d, pol, sca);
}

/* 16-point Gauss–Legendre on [0,1]. */
static void gauss16(double *x, double *w)
{
    static const double xs[8] = { 0.0950125098376374, 0.2816035507792589, 0.4580167776572274,
                                  0.6178762444026438, 0.7554044083550030, 0.8656312023878318,
                                  0.9445750230732326, 0.9894009349916499 };
    static const double ws[8] = { 0.1894506104550685, 0.1826034150449236, 0.1691565193950025,
                                  0.1495959888165767, 0.1246289712555339, 0.0951585116824928,
                                  0.0622535239386479, 0.0271524594117541 };
    for (int i = 0; i < 8; i++) {
        x[i] = 0.5 - 0.5 * xs[i], x[15 - i] = 0.5 + 0.5 * xs[i];
        w[i] = w[15 - i] = 0.5 * ws[i];
    }
}

/* The disk average: uniform in r² (Gauss) and in angle (trapezoid, 48 nodes). */
static void quadrature(const polmc_scene *s, const polmc_detector *d, double *pol, double *sca)
{
    double gx[16], gw[16];
    gauss16(gx, gw);
    *pol = *sca = 0;
    for (int i = 0; i < 16; i++)
        for (int j = 0; j < 48; j++) {
            double r = s->source.radius * sqrt(gx[i]), a = 2 * PI * (j + 0.5) / 48;
            double p[3] = { s->source.center[0] + r * cos(a), s->source.center[1] + r * sin(a), s->size[2] };
            double vp, vs;
            point_value(s, p, d, &vp, &vs);
            *pol += gw[i] / 48 * vp * s->source.flux;
            *sca += gw[i] / 48 * vs * s->source.flux;
        }
}

static void check_scene(polmc_scene *s, const char *label, uint64_t N, int demand_resolution)
{
    polmc_tally t;
    polmc_results r;
    polmc_tally_init(&t, s->ndet);
    polmc_reference_run(s, 7, 0, N, &t);
    polmc_results_from_tally(s, &t, &r);
    for (int d = 0; d < s->ndet; d++) {
        double qp, qs;
        quadrature(s, &s->det[d], &qp, &qs);
        const polmc_det_result *o = &r.det[d];
        CHECK(o->diffuse_pol.mean == 0, "%s: a = 1 must have no diffuse part", label);
        CHECK(fabs(o->E_pol.mean - qp) <= 4 * o->E_pol.se + 1e-12,
              "%s det %s: MC %.8f ± %.2g vs quadrature %.8f (%.1f SE)", label, s->det[d].name,
              o->E_pol.mean, o->E_pol.se, qp, (o->E_pol.mean - qp) / o->E_pol.se);
        CHECK(fabs(o->E_sca.mean - qs) <= 4 * o->E_sca.se + 1e-12,
              "%s det %s: scalar MC %.8f ± %.2g vs quadrature %.8f", label, s->det[d].name,
              o->E_sca.mean, o->E_sca.se, qs);
        /* The MC must resolve the image part: its SE well below the images. */
        if (demand_resolution)
            CHECK(o->E_pol.se < 0.05 * o->images_pol.mean, "%s: test too weak (SE %.2g, images %.2g)",
              label, o->E_pol.se, o->images_pol.mean);
    }
    polmc_results_free(&r);
    polmc_tally_free(&t);
}

/* The reference's chain sum from the point p (a Lambertian emitter with
 * normal Np, on a face) equals the tracer's. */
static void check_pointwise_from(polmc_scene *s, const char *label, const double p[3],
                                 const double Np[3])
{
    for (int d = 0; d < s->ndet; d++) {
        polmc_image_sum is = polmc_image_chains(s, p, Np, &s->det[d]);
        double vp, vs;
        point_value_from(s, p, Np, &s->det[d], &vp, &vs);
        const polmc_detector *dd = &s->det[d];
        double u[3] = { dd->pos[0] - p[0], dd->pos[1] - p[1], dd->pos[2] - p[2] };
        double r2 = dot(u, u), cp = dot(Np, u) / sqrt(r2), cd = -dot(dd->normal, u) / sqrt(r2);
        double g = (cp > 0 && cd > 0) ? cp * cd / r2 / PI : 0;
        CHECK(check_rel(is.pol / PI + g, vp, 1e-12, 1e-15) && check_rel(is.sca / PI + g, vs, 1e-12, 1e-15),
              "%s det %d: chains %.15g/%.15g vs tracer %.15g/%.15g", label, d, is.pol / PI + g,
              is.sca / PI + g, vp, vs);
    }
}

/* From a point of the source. */
static void check_pointwise(polmc_scene *s, const char *label)
{
    static const double p[3] = { 0.47, 0.52, 1.0 }, Np[3] = { 0, 0, -1 };
    check_pointwise_from(s, label, p, Np);
}

/* An absorbing disk of radius 0.3 (fresnel-normalized, a = 1, K = 3, so
 * that the chains that reflect on the ceiling carry weight): from the source
 * and from points on the floor and a wall some chains reflect inside the disk
 * and are dropped, others reflect on the ceiling beside it.  The reference
 * must match the tracer, differ from the same scene with a reflecting disk,
 * and the Monte Carlo (photons that reach the disk are absorbed) must match
 * the quadrature over the source.  The points are chosen so that no chain
 * runs through an edge of the box: there the tracer would reflect once and
 * the image method twice (a measure-zero set, but (0, 0.45, 0.7) hits one). */
static void check_absorbing_disk(void)
{
    polmc_scene s = fixture_paper_room(0.5, 1.0, 1.5, POLMC_FRESNEL_NORMALIZED, 0.5);
    s.image_order = 3;
    s.source.radius = 0.3;
    s.source.absorbing = 1;
    static const double pts[3][3] = { { 0.47, 0.52, 1.0 }, { 0.353, 0.612, 0.0 }, { 0.0, 0.437, 0.713 } };
    static const double nps[3][3] = { { 0, 0, -1 }, { 0, 0, 1 }, { 1, 0, 0 } };
    tracer_blocked = tracer_ceiling_passed = 0;
    int differs = 0;
    for (int i = 0; i < 3; i++) {
        char label[64];
        snprintf(label, sizeof label, "absorbing disk, from point %d", i);
        check_pointwise_from(&s, label, pts[i], nps[i]);
        for (int d = 0; d < s.ndet; d++) {
            polmc_image_sum black = polmc_image_chains(&s, pts[i], nps[i], &s.det[d]);
            s.source.absorbing = 0;
            polmc_image_sum white = polmc_image_chains(&s, pts[i], nps[i], &s.det[d]);
            s.source.absorbing = 1;
            if (!check_rel(black.pol, white.pol, 1e-6, 0) && !check_rel(black.sca, white.sca, 1e-6, 0))
                differs++;
        }
    }
    printf("absorbing disk: the tracer dropped %ld chains and passed %ld ceiling reflections beside "
           "the disk; %d of 27 point/detector sums change when the disk reflects\n",
           tracer_blocked, tracer_ceiling_passed, differs);
    CHECK(tracer_blocked > 0 && tracer_ceiling_passed > 0,
          "absorbing disk: test too weak (%ld blocked, %ld ceiling reflections beside the disk)",
          tracer_blocked, tracer_ceiling_passed);
    CHECK(differs >= 9, "absorbing disk: only %d sums depend on the disk", differs);
    check_scene(&s, "absorbing disk", 4000, 1);
    polmc_scene_free(&s);
}

int main(void)
{
    char label[64];
    for (int K = 1; K <= 4; K++) {
        polmc_scene s = fixture_paper_room(0.5, 1.0, 1.5, POLMC_FRESNEL, 0);
        s.image_order = K;
        snprintf(label, sizeof label, "fresnel K=%d", K);
        check_pointwise(&s, label);
        check_scene(&s, label, 4000, 1);
        polmc_scene_free(&s);
    }
    /* The normalized model polarizes strongly: the polarized and scalar chains differ. */
    polmc_scene s = fixture_paper_room(0.5, 1.0, 1.5, POLMC_FRESNEL_NORMALIZED, 0.5);
    s.image_order = 4;
    check_pointwise(&s, "normalized K=4");
    check_scene(&s, "normalized K=4", 4000, 1);
    polmc_scene_free(&s);
    /* Detectors off the floor and on walls. */
    s = fixture_paper_room(0.5, 1.0, 1.5, POLMC_FRESNEL, 0);
    s.image_order = 3;
    const double pos[4][3] = { { 0.3, 0.7, 0.8 }, { 0.0, 0.4, 0.5 }, { 0.6, 1.0, 0.3 }, { 0.2, 0.2, 0.4 } };
    const double nrm[4][3] = { { 0, 0, 1 }, { 1, 0, 0 }, { 0, -1, 0 }, { 0.6, 0, 0.8 } };
    fixture_set_detectors(&s, 4, pos, nrm);
    check_pointwise(&s, "walls");
    check_scene(&s, "walls", 4000, 0);
    polmc_scene_free(&s);
    check_absorbing_disk();
    return check_finish("test_images");
}
