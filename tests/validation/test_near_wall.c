/* The bounded local estimate near faces (host/physics/near_wall.h): the near
 * region's area and kernel integral against closed forms and an independent
 * quadrature, the bias of the region average for a linear irradiance against
 * its bound, and, in the paper's room, the variance it removes at a detector
 * 2 mm from a wall (on the same histories as the ordinary estimate).
 * End to end through the reference engine (estimator.near_wall_radius):
 * remedied against ordinary on the same histories, and the scores it must
 * not touch bitwise unchanged.
 * Statistical checks are within 4 SE on fixed seeds (each would fail by
 * chance with probability 6.3e-5; there are 7). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"
#include "physics/near_wall.h"
#include "physics/vec3.h"
#include "scale/runner.h"
#include "util/clock.h"

static const double PI = 3.14159265358979323846;

static polmc_detector det_at(double x, double y, double z, double nx, double ny, double nz)
{
    polmc_detector d;
    memset(&d, 0, sizeof d);
    d.pos[0] = x, d.pos[1] = y, d.pos[2] = z;
    double l = sqrt(nx * nx + ny * ny + nz * nz);
    d.normal[0] = nx / l, d.normal[1] = ny / l, d.normal[2] = nz / l;
    return d;
}

/* ∫ w(p)·G dA and ∫ w(p) dA over the points of wall_x0 (y, z) within eps of
 * d, by a product midpoint rule in (y, z) with the cells graded towards the
 * foot (independent of near_wall.c's polar quadrature; G is the reference
 * engine's).  w(p) = 1 + g·z. */
static void cartesian_wall_x0(const polmc_scene *s, const polmc_detector *d, double eps, double g,
                              double *iG, double *iA)
{
    const int M = 1200;
    double h = d->pos[0], rho = sqrt(eps * eps - h * h);
    double y0 = fmax(0, d->pos[1] - rho), y1 = fmin(s->size[1], d->pos[1] + rho);
    double z0 = fmax(0, d->pos[2] - rho), z1 = fmin(s->size[2], d->pos[2] + rho);
    double N[3];
    v3_face_normal(POLMC_WALL_X0, N);
    *iG = *iA = 0;
    /* graded grid: t in (0,1) -> offset from the foot ∝ t³ on each side */
    for (int a = 0; a < 2 * M; a++) {
        double ya, yb;
        {
            int side = a < M ? -1 : 1, i = a < M ? M - 1 - a : a - M;
            double lim = side < 0 ? d->pos[1] - y0 : y1 - d->pos[1];
            double t0 = (double)i / M, t1 = (double)(i + 1) / M;
            ya = d->pos[1] + side * lim * t0 * t0 * t0, yb = d->pos[1] + side * lim * t1 * t1 * t1;
        }
        double ym = (ya + yb) / 2, dy = fabs(yb - ya);
        for (int b = 0; b < 2 * M; b++) {
            int side = b < M ? -1 : 1, j = b < M ? M - 1 - b : b - M;
            double lim = side < 0 ? d->pos[2] - z0 : z1 - d->pos[2];
            if (lim <= 0) continue;
            double t0 = (double)j / M, t1 = (double)(j + 1) / M;
            double za = d->pos[2] + side * lim * t0 * t0 * t0, zb = d->pos[2] + side * lim * t1 * t1 * t1;
            double zm = (za + zb) / 2, dz = fabs(zb - za);
            double p[3] = { 0, ym, zm };
            double r2 = h * h + (ym - d->pos[1]) * (ym - d->pos[1]) + (zm - d->pos[2]) * (zm - d->pos[2]);
            if (r2 >= eps * eps) continue;
            double w = 1 + g * zm;
            *iG += w * polmc_reference_geometry_factor(p, N, d) * dy * dz;
            *iA += w * dy * dz;
        }
    }
}

static void test_geometry(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0, 1.5, POLMC_FRESNEL, 0);
    /* 1. on the axis, facing the face: the disk of radius sqrt(ε²−h²),
     *    A = π(ε²−h²), Ω = π sin²α = π(ε²−h²)/ε² */
    const double hs[] = { 1e-6, 1e-3, 0.01, 0.05 }, es[] = { 0.02, 0.1 };
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 2; j++) {
            double h = hs[i], e = es[j];
            polmc_detector d = det_at(0.5, 0.5, h, 0, 0, -1);
            polmc_near_region r = polmc_near_region_of(&s, &d, POLMC_FLOOR, e);
            if (h >= e) {
                CHECK(r.area == 0 && r.omega == 0, "h %g >= eps %g: region not empty", h, e);
                continue;
            }
            double A = PI * (e * e - h * h), O = PI * (e * e - h * h) / (e * e);
            CHECK(check_rel(r.area, A, 1e-10, 0) && check_rel(r.omega, O, 1e-10, 0),
                  "on axis h %g eps %g: area %.15g (%.15g), omega %.15g (%.15g)", h, e, r.area, A, r.omega, O);
        }
    /* the detector's own plane, and a face out of reach */
    polmc_detector fl = det_at(0.3, 0.5, 0, 0, 0, 1);
    polmc_near_region r0 = polmc_near_region_of(&s, &fl, POLMC_FLOOR, 0.1);
    CHECK(r0.area == 0 && r0.omega == 0, "the detector's own face has no near region");
    polmc_near_region r1 = polmc_near_region_of(&s, &fl, POLMC_WALL_X0, 0.1);
    CHECK(r1.area == 0, "wall_x0 0.3 away is outside eps 0.1");

    /* 2. clipped regions beside a wall and in a corner, against the
     *    independent Cartesian quadrature; ε = 10 takes the whole wall */
    struct { double x, y, eps; } c[] = {
        { 0.002, 0.5, 0.02 }, { 0.01, 0.5, 0.05 }, { 0.002, 0.004, 0.02 }, { 0.1, 0.5, 10 }, { 0.01, 0.02, 0.3 },
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        polmc_detector d = det_at(c[i].x, c[i].y, 0, 0, 0, 1);
        polmc_near_region r = polmc_near_region_of(&s, &d, POLMC_WALL_X0, c[i].eps);
        double iG, iA;
        cartesian_wall_x0(&s, &d, c[i].eps, 0, &iG, &iA);
        CHECK(check_rel(r.area, iA, 2e-4, 0) && check_rel(r.omega, iG, 2e-4, 0),
              "(%g, %g, 0) eps %g: area %.9g vs %.9g, omega %.9g vs %.9g", c[i].x, c[i].y, c[i].eps,
              r.area, iA, r.omega, iG);
        printf("region of (%g, %g, 0) on wall_x0, eps %g: area %.6g, omega %.6g (quadrature %.6g, %.6g)\n",
               c[i].x, c[i].y, c[i].eps, r.area, r.omega, iA, iG);
    }
    /* the whole wall seen from the floor beside it, far: Ω → π/2 as δ → 0
     * for an infinite wall; a 1×1 wall from (1e-4, 0.5, 0) gives a little less */
    polmc_detector dn = det_at(1e-4, 0.5, 0, 0, 0, 1);
    polmc_near_region rw = polmc_near_region_of(&s, &dn, POLMC_WALL_X0, 10);
    CHECK(rw.omega < PI / 2 && rw.omega > 0.8 * PI / 2, "whole wall from 1e-4: omega %.6g", rw.omega);
    polmc_scene_free(&s);
}

/* 3. The bias of the region average for E = 1 + g·z on wall_x0: exactly
 *    B = Ē·Ω − ∫ E G dA, bounded by Ω·osc(E) ≤ Ω·g·2ε (near_wall.h). */
static void test_bias_linear(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0, 1.5, POLMC_FRESNEL, 0);
    const double g = 3.0;
    const double cs[][3] = { { 0.002, 0.5, 0.02 }, { 0.01, 0.5, 0.05 }, { 0.001, 0.3, 0.01 } };
    for (int i = 0; i < 3; i++) {
        polmc_detector d = det_at(cs[i][0], cs[i][1], 0, 0, 0, 1);
        double eps = cs[i][2];
        polmc_near_region r = polmc_near_region_of(&s, &d, POLMC_WALL_X0, eps);
        double iEG, iE, iG, iA;
        cartesian_wall_x0(&s, &d, eps, g, &iEG, &iE);
        cartesian_wall_x0(&s, &d, eps, 0, &iG, &iA);
        double Ebar = iE / iA, B = Ebar * r.omega - iEG, bound = r.omega * g * 2 * eps;
        CHECK(fabs(B) <= bound, "delta %g eps %g: bias %.4g above its bound %.4g", cs[i][0], eps, B, bound);
        CHECK(B > 0, "delta %g eps %g: bias %.4g should be > 0 (G peaks at z ~ delta, below the mean z)",
              cs[i][0], eps, B);
        printf("linear E = 1 + %g z, detector %g from the wall, eps %g: exact %.6g, region average %.6g, "
               "bias %.3g (%.2g of the region's part), bound %.3g\n",
               g, cs[i][0], eps, iEG, Ebar * r.omega, B, B / iEG, bound);
    }
    polmc_scene_free(&s);
}

/* 4. In the paper's room (all Lambertian, rho 0.5, K = 0), a floor detector
 *    2 mm from wall_x0: the local estimate (direct + diffuse collisions)
 *    with the ordinary kernel and with the bounded one (ε = 0.02, on
 *    wall_x0 and, where in reach, the other faces), on the same histories,
 *    both the reference engine's kernels (s_eps: the scene with ε). */
typedef struct {
    const polmc_scene *s, *s_eps;
    const polmc_detector *d;
    double eps;
    polmc_near_region reg[POLMC_NFACES];
    double x_std, x_bnd;
} demo_ctx;

static void demo_hit(void *ctx, const polmc_hit *h)
{
    demo_ctx *c = ctx;
    const polmc_material *m = &c->s->face[h->face];
    double kd = (1 - m->a) * m->rho_d / PI, N[3];
    v3_face_normal(h->face, N);
    c->x_std += kd * h->S[0] * polmc_reference_geometry_factor(h->x, N, c->d);
    c->x_bnd += kd * h->S[0] * polmc_reference_local_kernel(c->s_eps, h->face, h->x, c->d);
}

static void test_scene(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0, 1.5, POLMC_FRESNEL, 0);
    s.image_order = 0;
    const double pos[1][3] = { { 0.002, 0.5, 0 } }, nrm[1][3] = { { 0, 0, 1 } };
    fixture_set_detectors(&s, 1, pos, nrm);
    polmc_scene s_eps = s;
    s_eps.near_wall_radius = 0.02;
    demo_ctx c = { &s, &s_eps, &s.det[0], s_eps.near_wall_radius, { { 0, 0, 0 } }, 0, 0 };
    for (int f = 0; f < POLMC_NFACES; f++) c.reg[f] = polmc_near_region_of(&s, &s.det[0], f, c.eps);
    double *x = malloc((size_t)polmc_nchan(1) * sizeof *x);
    double ss = 0, sss = 0, sb = 0, ssb = 0, sd = 0, ssd = 0, sr = 0;
    const uint64_t N = 2000000;
    double t0 = polmc_now();
    for (uint64_t h = 0; h < N; h++) {
        c.x_std = c.x_bnd = 0;
        polmc_reference_history_hook(&s, 77, h, x, demo_hit, &c);
        double dir = x[polmc_chan_det(0, POLMC_D_DIRECT)];
        double a = dir + c.x_std, b = dir + c.x_bnd;
        /* the hook's ordinary estimate is the engine's, history by history */
        sr = fmax(sr, fabs(a - x[polmc_chan_det(0, POLMC_D_TOT_POL)]));
        ss += a, sss += a * a, sb += b, ssb += b * b, sd += b - a, ssd += (b - a) * (b - a);
    }
    double n = (double)N;
    double ma = ss / n, sa = sqrt((sss / n - ma * ma) / n), mb = sb / n, sbe = sqrt((ssb / n - mb * mb) / n);
    double md = sd / n, sde = sqrt((ssd / n - md * md) / n);
    CHECK(sr <= 1e-12, "the hook's ordinary estimate differs from the engine's by %g", sr);
    CHECK(isfinite(mb) && sbe > 0 && sbe < sa / 2, "bounded SE %.3g is not well below the ordinary %.3g", sbe, sa);
    /* a bias bound from the wall's own irradiance near the floor: E on
     * wall_x0 rises from the floor edge; take |∇E| ≤ 2 Φ/m² (the wall's mean
     * is ~0.28, its largest values near the floor ~0.4 within the first
     * 0.1 m) — an assumption, stated, not a proof */
    double omega = 0;
    for (int f = 0; f < POLMC_NFACES; f++) omega += c.reg[f].omega;
    double B = 0.5 / PI * omega * 2 * c.eps * 2.0;
    CHECK(fabs(md) <= 4 * sde + B, "bounded − ordinary %.4g ± %.2g beyond 4 SE + bound %.3g", md, sde, B);
    printf("detector 2 mm from wall_x0, eps %.3g, %llu histories (%.1f s): ordinary %.5f ± %.5f, "
           "bounded %.5f ± %.5f (SE %.1fx smaller, variance %.0fx), bounded − ordinary %.5f ± %.5f, "
           "bias bound %.3g (|grad E| <= 2)\n",
           c.eps, (unsigned long long)N, polmc_now() - t0, ma, sa, mb, sbe, sa / sbe,
           (sa / sbe) * (sa / sbe), md, sde, B);
    free(x);
    polmc_scene_free(&s);
}

/* 5. End to end, through the engine (estimator.near_wall_radius): the
 *    paper's room at a = 0.6 (fresnel, K = 0: the image chains keep their
 *    kernel, near_wall.h), a floor detector 2 mm from wall_x0 and one 3 mm
 *    from both walls of a corner, the same histories with ε = 0 and ε = 0.02.
 *    The remedied estimate must agree with the ordinary one within the bias
 *    bound (|∇E| <= 2 Φ/m² assumed, as above) + 4 SE of the paired
 *    difference, and have a much smaller SE; far detectors are untouched.
 *    NW_N sets the number of histories (default 4e6). */
static void test_engine(void)
{
    polmc_scene s0 = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    s0.image_order = 0;
    const double pos[3][3] = { { 0.002, 0.5, 0 }, { 0.003, 0.003, 0 }, { 0.5, 0.5, 0 } };
    const double nrm[3][3] = { { 0, 0, 1 }, { 0, 0, 1 }, { 0, 0, 1 } };
    fixture_set_detectors(&s0, 3, pos, nrm);
    polmc_scene s1 = s0;
    s1.near_wall_radius = 0.02;
    int nd = s0.ndet, nc = polmc_nchan(nd);
    double *x0 = malloc((size_t)nc * sizeof *x0), *x1 = malloc((size_t)nc * sizeof *x1);
    double S0[3] = { 0 }, Q0[3] = { 0 }, S1[3] = { 0 }, Q1[3] = { 0 }, SD[3] = { 0 }, QD[3] = { 0 };
    int same_far = 1;
    const uint64_t N = getenv("NW_N") ? strtoull(getenv("NW_N"), NULL, 10) : 4000000;
    double t0 = polmc_now();
    for (uint64_t h = 0; h < N; h++) {
        polmc_reference_history(&s0, 31, h, x0);
        polmc_reference_history(&s1, 31, h, x1);
        for (int d = 0; d < nd; d++) {
            double a = x0[polmc_chan_det(d, POLMC_D_TOT_POL)], b = x1[polmc_chan_det(d, POLMC_D_TOT_POL)];
            S0[d] += a, Q0[d] += a * a, S1[d] += b, Q1[d] += b * b, SD[d] += b - a, QD[d] += (b - a) * (b - a);
        }
        /* everything but the near detectors' diffuse scores is bitwise the same */
        for (int c = 0; c < nc; c++) {
            int det = c < nd * POLMC_D_NCHAN ? c / POLMC_D_NCHAN : -1, k = c % POLMC_D_NCHAN;
            int touched = det >= 0 && det < 2 &&
                          (k == POLMC_D_DIF_POL || k == POLMC_D_DIF_SCA || k == POLMC_D_TOT_POL ||
                           k == POLMC_D_TOT_SCA);
            if (!touched && memcmp(&x0[c], &x1[c], sizeof x0[c]) != 0) same_far = 0;
        }
    }
    double secs = polmc_now() - t0, n = (double)N;
    CHECK(same_far, "eps > 0 changed a score it should not touch");
    const char *what[3] = { "2 mm from wall_x0", "3 mm from the corner", "room centre" };
    for (int d = 0; d < nd; d++) {
        double m0 = S0[d] / n, e0 = sqrt((Q0[d] / n - m0 * m0) / n);
        double m1 = S1[d] / n, e1 = sqrt((Q1[d] / n - m1 * m1) / n);
        double md = SD[d] / n, ed = sqrt(fmax(0, QD[d] / n - md * md) / n);
        double B = polmc_near_bias_bound(&s1, &s1.det[d], 2.0);
        printf("engine, a = 0.6, %s, %llu histories (%.1f s for both): eps 0: %.5f ± %.5f (RSE %.2f%%), "
               "eps 0.02: %.5f ± %.5f (RSE %.2f%%, SE %.1fx smaller), difference %.5f ± %.5f, "
               "bias bound %.4f\n",
               what[d], (unsigned long long)N, secs, m0, e0, 100 * e0 / m0, m1, e1, 100 * e1 / m1, e0 / e1,
               md, ed, B);
        CHECK(fabs(md) <= 4 * ed + B, "%s: remedied − ordinary %.4g ± %.2g beyond 4 SE + bound %.3g", what[d],
              md, ed, B);
        /* 1.8: below the ratios measured in this setting at 2 mm and in the
         * corner (docs/USER_GUIDE.md, "Near walls"); at a = 0.6 only the
         * diffuse part (1 − a) is remedied, and what is left is the
         * analog-like variance of the region average within ε */
        if (d < 2) CHECK(e1 < e0 / 1.8, "%s: remedied SE %.3g not well below the ordinary %.3g", what[d], e1, e0);
        else CHECK(md == 0 && B == 0, "%s: untouched (difference %g, bound %g)", what[d], md, B);
    }
    free(x0);
    free(x1);
    polmc_scene_free(&s0);
}

int main(void)
{
    test_geometry();
    test_bias_linear();
    test_scene();
    test_engine();
    return check_finish("test_near_wall");
}
