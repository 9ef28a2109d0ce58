/* The near region of a detector on a face and its bias bound; see near_wall.h. */
#include <math.h>
#include <stdlib.h>
#include "physics/near_wall.h"
#include "physics/vec3.h"
#include "util/gauss.h"

static const double PI = 3.14159265358979323846;

/* 32-point Gauss–Legendre on [-1, 1] (util/gauss.h), per call. */
#define GN 32

/* ∫_0^x sin²θ dθ = x/2 − sin(2x)/4, by its series where the difference
 * cancels (x < 0.02: the terms left out are ~1e-18 relative, the closed form
 * above loses ~1e-16/x²), so that a
 * region that is a sliver (h just below ε) keeps its relative accuracy. */
static double sin2_integral(double x)
{
    if (x < 0.02) {
        double x2 = x * x;
        return x * x2 * (1.0 / 3 - x2 * (1.0 / 15 - x2 * (2.0 / 315 - x2 / 2835)));
    }
    return x / 2 - sin(2 * x) / 4;
}

/* ∫_0^t sinθ·max(0, A cosθ + B sinθ) dθ for 0 ≤ t < π/2. */
static double theta_integral(double A, double B, double t)
{
#define PRIM(x) (A * sin(x) * sin(x) / 2 + B * sin2_integral(x))
    double f0 = A, f1 = A * cos(t) + B * sin(t);
    if (f0 >= 0 && f1 >= 0) return PRIM(t);
    if (f0 <= 0 && f1 <= 0) return 0;
    double t0 = atan2(-A, B);               /* a root of A cosθ + B sinθ */
    if (t0 < 0) t0 += PI;
    if (t0 > t) t0 = t;
    return f0 > 0 ? PRIM(t0) : PRIM(t) - PRIM(t0);
#undef PRIM
}

typedef struct {
    double h, rho_eps, q1, q2, L1, L2, A, n1, n2;
} region_geo;

/* Distance from the foot to the rectangle's boundary in direction φ. */
static double rho_boundary(const region_geo *g, double c, double s)
{
    double r = INFINITY;
    if (c > 0) r = fmin(r, (g->L1 - g->q1) / c);
    if (c < 0) r = fmin(r, -g->q1 / c);
    if (s > 0) r = fmin(r, (g->L2 - g->q2) / s);
    if (s < 0) r = fmin(r, -g->q2 / s);
    return r;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

polmc_near_region polmc_near_region_of(const polmc_scene *s, const polmc_detector *d, int f,
                                       double eps)
{
    polmc_near_region out = { 0, 0, 0 };
    int k = polmc_face_axis(f), a1 = (k + 1) % 3, a2 = (k + 2) % 3;
    double plane = polmc_face_side(f) ? s->size[k] : 0.0;
    double N[3];
    v3_face_normal(f, N);
    out.h = fabs(d->pos[k] - plane);
    if (!(eps > out.h) || out.h == 0) return out;   /* empty, or the detector's own plane: G = 0 */
    double gx[GN], gw[GN];
    polmc_gauss_legendre(GN, gx, gw);
    region_geo g;
    g.h = out.h;
    g.rho_eps = sqrt(eps * eps - out.h * out.h);
    g.q1 = d->pos[a1], g.q2 = d->pos[a2];
    g.L1 = s->size[a1], g.L2 = s->size[a2];
    /* the detector's cosine: cos_d = A cosθ + B(φ) sinθ with A = −n_d·N,
     * B = cosφ·n_d·e1 + sinφ·n_d·e2 (u = cosθ N − sinθ (cosφ e1 + sinφ e2)) */
    g.A = -v3_dot(d->normal, N);
    g.n1 = d->normal[a1], g.n2 = d->normal[a2];

    /* breakpoints of ρ_max(φ) = min(ρ_ε, ρ_boundary(φ)): the corners and
     * the circle's crossings of the edges */
    double br[16];
    int nb = 0;
    br[nb++] = 0;
    br[nb++] = 2 * PI;
    const double cx[2] = { -g.q1, g.L1 - g.q1 }, cy[2] = { -g.q2, g.L2 - g.q2 };
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            double a = atan2(cy[j], cx[i]);
            br[nb++] = a < 0 ? a + 2 * PI : a;
        }
    for (int i = 0; i < 2; i++) {
        if (fabs(cx[i]) < g.rho_eps) {
            double a = acos(cx[i] / g.rho_eps);      /* cosφ = cx/ρ_ε at ±a */
            br[nb++] = a, br[nb++] = 2 * PI - a;
        }
        if (fabs(cy[i]) < g.rho_eps) {
            double a = asin(cy[i] / g.rho_eps);      /* sinφ = cy/ρ_ε at a, π − a */
            br[nb++] = a < 0 ? a + 2 * PI : a, br[nb++] = PI - a;
        }
    }
    qsort(br, (size_t)nb, sizeof *br, cmp_double);
    double area = 0, omega = 0;
    for (int b = 0; b + 1 < nb; b++) {
        double lo = br[b], hi = br[b + 1];
        if (hi - lo < 1e-15) continue;
        double mid = (lo + hi) / 2, half = (hi - lo) / 2;
        for (int i = 0; i < GN; i++) {
            double phi = mid + half * gx[i], c = cos(phi), sn = sin(phi);
            double rho = fmin(g.rho_eps, rho_boundary(&g, c, sn));
            area += half * gw[i] * rho * rho / 2;
            double B = c * g.n1 + sn * g.n2;
            omega += half * gw[i] * theta_integral(g.A, B, atan(rho / g.h));
        }
    }
    out.area = area;
    out.omega = omega;
    return out;
}

double polmc_near_bias_bound(const polmc_scene *s, const polmc_detector *d, double grad_E)
{
    double eps = s->near_wall_radius, B = 0;
    if (!(eps > 0)) return 0;
    for (int f = 0; f < POLMC_NFACES; f++) {
        const polmc_material *m = &s->face[f];
        polmc_near_region r = polmc_near_region_of(s, d, f, eps);
        B += (1 - m->a) * m->rho_d / PI * r.omega * 2 * eps * grad_E;
    }
    return B;
}
