/* The polarization algebra checked without its conventions.
 *
 * The reference's image chains (host/physics/images.c: Stokes vectors, reference
 * vectors, rotation angles, Mueller blocks with a signed r_s·r_p) depend on
 * conventions — the sense of the rotation angle, the sign of U and V, the
 * sign of r_p — that must fit together; a wrong pair cancels in the
 * intensity of one or two reflections and shows only from the third on, and
 * only when the planes of incidence differ (non-coplanar chains).  The
 * intensity itself is convention-free: here it is computed from the electric
 * field.  The field is a complex 3-vector E ⊥ l in the lab frame; at each
 * reflection it is split on the explicit basis s = (l × N)/|l × N|,
 * p = s × l, and rebuilt after it as E' = r_s (E·s) s + r_p (E·p) p' with
 * p' = s × l' — no Stokes vector, no rotation formula, no Mueller matrix.
 * (Only the sign of r_p depends on the choice of p and p'; with this one
 * r_p = −r_s at normal incidence, where the reflection must be a scalar
 * multiple of the mirror map, which the test checks.)  Unpolarized light
 * gives the mean of |E|² over two orthogonal input fields.  The specular
 * fraction a_f and, for fresnel-normalized, ρ_s/((|r_s|² + |r_p|²)/2)
 * scale the intensity of each reflection (the field by their square root),
 * as the engines scale their Mueller matrices.  The Fresnel coefficients are
 * written here in complex arithmetic from n·cosθ_t = √(n² − sin²θ), so the
 * same code takes an absorbing (complex) index N = n + ik, a metal (METHOD
 * §3.2): there the Mueller block's S couples U and V, and V comes back into
 * I from the fourth reflection on, which the metal rooms below resolve.
 *
 * The image geometry is the test's own too: each image (i, j, k) is unfolded
 * and the segment p → q walked cell by cell (not by sorting the plane
 * crossings), the face of each crossing is read from the parity of the plane
 * index, the folded direction from the parity of the cell, and the
 * reflection point in the room from the cell (for the absorbing disk).
 *
 * Compared per image order K = 1 … 6 (polmc_image_chains with image_order K
 * returns the order-K part separately) and in total, polarized and scalar,
 * to 1e-12 relative, in two rooms (1×1×1 and 2×1.3×0.9) with six different
 * materials (n from 1.33 to 2.4, a < 1, two faces fresnel-normalized), from
 * emitters on the ceiling, floor and walls to detectors on the floor, on a
 * wall and inside with tilted normals; and with an absorbing source disk,
 * whose blocked chains are found here independently.  Measured agreement:
 * ≤ 2.3e-15 relative in every case.  The test shows that it can fail: with
 * the sign of r_p flipped (C = r_s·r_p → −C in Mueller terms) orders 1 and 2
 * still agree and orders ≥ 3 change by ≥ 1.8e-2.  (Tried on host/physics/mueller.c
 * and not kept: −C, or the rotation by φ instead of 2φ, fails half of the
 * comparisons; reversing the sense of every rotation passes, as it must —
 * it conjugates the chain by diag(1, 1, −1, 1), which leaves I alone.  For
 * metals: dropping the block's S term (U' = C·U, V' = C·V) fails orders
 * >= 4; S → −S passes, as it must: it conjugates by diag(1, 1, 1, −1), the
 * sign convention of V, invisible in I from an unpolarized source.)
 *
 * The polarization at the detector (METHOD §5.1) too: the Stokes Q, U, V of
 * the two output fields on the axes e' and v × e', with e' from the
 * detector's reference axis by spherical coordinates (Ludwig's third
 * definition; frame_axis_spherical), against the reference's Q, U, V of
 * orders 1..K, to 1e-12 of I (measured ≤ 8e-16).  That comparison catches
 * what the intensity cannot: reversing the sense of every rotation fails 288
 * of its checks, and so does the detector frame taken as the projection of
 * r onto the wavefront instead of its transport (both tried on the host
 * code and not kept).
 * Deterministic: no random numbers, so no chance failures.
 */
#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "fixture.h"
#include "physics/images.h"

#define KMAX 6

typedef double complex cplx;

static void cross3(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void unit3(double a[3])
{
    double n = sqrt(dot3(a, a));
    a[0] /= n, a[1] /= n, a[2] /= n;
}

/* Fresnel amplitude coefficients from air onto index n (Im n ≥ 0 absorbs) at
 * incidence cosine ci ∈ (0, 1], for the basis p = s × l, p' = s × l':
 * with k = n·cosθ_t = √(n² − sin²θ) (Snell), r_s = (ci − k)/(ci + k),
 * r_p = (n²·ci − k)/(n²·ci + k). */
static void fresnel_rs_rp(double ci, cplx n, cplx *rs, cplx *rp)
{
    cplx n2 = n * n, k = csqrt(n2 - (1 - ci * ci));
    *rs = (ci - k) / (ci + k);
    *rp = (n2 * ci - k) / (n2 * ci + k);
}

/* One specular reflection of the field E (complex, ⊥ l) on the face with
 * inward normal N and material m: E := sqrt(a·k)·(r_s E_s s + r_p E_p p'),
 * k = 1 (fresnel) or ρ_s/((|r_s|²+|r_p|²)/2) (fresnel-normalized), and l := l'.
 * rp_sign = −1 is the deliberately wrong algebra of the power check.
 * Returns the scalar factor a·M00, M00 = (|r_s|²+|r_p|²)/2 or ρ_s; sets *bad
 * when E was not ⊥ l or the incidence is too close to normal for l × N. */
static double reflect_field(cplx E[3], double l[3], const double N[3], const polmc_material *m,
                            double rp_sign, int *bad)
{
    double s[3], p[3], lr[3], pr[3], ci = -dot3(N, l);
    cross3(l, N, s);
    if (sqrt(dot3(s, s)) < 1e-9) *bad = 1;
    unit3(s);
    cross3(s, l, p);
    for (int c = 0; c < 3; c++) lr[c] = l[c] + 2 * ci * N[c];
    cross3(s, lr, pr);
    cplx El = 0, Es = 0, Ep = 0;
    for (int c = 0; c < 3; c++) El += E[c] * l[c], Es += E[c] * s[c], Ep += E[c] * p[c];
    if (cabs(El) > 1e-12) *bad = 1;
    cplx rs, rp;
    fresnel_rs_rp(ci, m->n + m->k * I, &rs, &rp);
    rp *= rp_sign;
    double R = 0.5 * (creal(rs * conj(rs)) + creal(rp * conj(rp)));
    double k = m->model == POLMC_FRESNEL_NORMALIZED ? m->rho_s / R : 1;
    double f = sqrt(m->a * k);
    for (int c = 0; c < 3; c++) E[c] = f * (rs * Es * s[c] + rp * Ep * pr[c]);
    memcpy(l, lr, sizeof lr);
    return m->a * (m->model == POLMC_FRESNEL_NORMALIZED ? m->rho_s : R);
}

/* One reflection of an unfolded path: the face, the incident folded
 * direction, and the reflection point in the room. */
typedef struct {
    int face;
    double l[3], x[3];
} bounce;

/* The image coordinate of r for index i on an axis of length L (METHOD §5). */
static double image_coord(int i, double L, double r) { return (i % 2 == 0) ? i * L + r : (i + 1) * L - r; }

/* Walks the unfolded segment from p (in the room, cell (0,0,0)) along the unit
 * u for the length D to q, cell by cell: the next plane x_a = m·L_a on each
 * axis is m = c_a + 1 (u_a > 0) or c_a (u_a < 0); it is a crossing when it
 * lies strictly between p and q.  A crossing of plane m is a reflection on the
 * face x_a = 0 (m even) or x_a = L_a (m odd); in cell c the folded direction
 * is u_b·(−1)^c_b and the folded coordinate x − c·L (c even) or (c+1)·L − x
 * (c odd).  Fills b[] (up to cap), the final folded direction v; returns the
 * number of crossings, −1 when two planes are crossed at once (an edge). */
static int walk_image(const double L[3], const double p[3], const double u[3], const double q[3],
                      double D, bounce *b, int cap, double v[3])
{
    int c[3] = { 0, 0, 0 }, n = 0;
    for (;;) {
        double tbest = INFINITY, tnext = INFINITY;
        int abest = -1, mbest = 0;
        for (int a = 0; a < 3; a++) {
            if (u[a] == 0) continue;
            int m = u[a] > 0 ? c[a] + 1 : c[a];
            double x = m * L[a];
            if (u[a] > 0 ? !(x < q[a]) : !(x > q[a])) continue;
            double t = (x - p[a]) / u[a];
            if (t < tbest) tnext = tbest, tbest = t, abest = a, mbest = m;
            else if (t < tnext) tnext = t;
        }
        if (abest < 0) break;
        if (tnext - tbest < 1e-9 * D) return -1;
        if (n < cap) {
            bounce *r = &b[n];
            r->face = 2 * abest + (mbest % 2 != 0);
            for (int a = 0; a < 3; a++) {
                double x = p[a] + tbest * u[a];
                r->l[a] = (c[a] % 2 == 0) ? u[a] : -u[a];
                r->x[a] = (c[a] % 2 == 0) ? x - c[a] * L[a] : (c[a] + 1) * L[a] - x;
            }
            r->x[abest] = (mbest % 2 != 0) ? L[abest] : 0;
        }
        n++;
        c[abest] += u[abest] > 0 ? 1 : -1;
    }
    for (int a = 0; a < 3; a++) v[a] = (c[a] % 2 == 0) ? u[a] : -u[a];
    return n;
}

/* Per order K, Σ over the images of order K of chain·cos_p·cos_d/D², the
 * polarized chain from the field, the scalar one as Π a_f·M00; and counts. */
typedef struct {
    double pol[KMAX + 1], sca[KMAX + 1];
    double q[KMAX + 1], u[KMAX + 1], v[KMAX + 1];   /* Stokes Q, U, V in the detector frame */
    double pol_blocked[KMAX + 1], sca_blocked[KMAX + 1];   /* what an absorbing disk drops */
    long chains, noncoplanar, blocked, ceiling_passed, edges, bad;
} jones_sums;

/* The detector frame's first axis for light arriving along v (METHOD §5.1)
 * from spherical coordinates, not from the engine's rotation formula: in the
 * frame (r, t = n × r, n) the direction the light comes from, ω = −v, has
 * polar angle θ and azimuth φ, and the axis is Ludwig's third definition,
 * cos φ·θ̂ − sin φ·φ̂ — the reference axis r carried along the great circle
 * from n to ω. */
static void frame_axis_spherical(const polmc_detector *d, const double v[3], double e[3])
{
    double r[3], t[3];
    polmc_detector_reference(d, r);
    cross3(d->normal, r, t);
    double w[3] = { -v[0], -v[1], -v[2] };
    double ct = dot3(w, d->normal), st = sqrt(fmax(0, 1 - ct * ct));
    double ph = atan2(dot3(w, t), dot3(w, r)), cp = cos(ph), sp = sin(ph);
    for (int c = 0; c < 3; c++) {
        double th = ct * cp * r[c] + ct * sp * t[c] - st * d->normal[c];
        double phi = -sp * r[c] + cp * t[c];
        e[c] = cp * th - sp * phi;
    }
}

static void jones_chains(const polmc_scene *s, const double p[3], const double Np[3],
                         const polmc_detector *d, int K, double rp_sign, jones_sums *out)
{
    memset(out, 0, sizeof *out);
    for (int i = -K; i <= K; i++)
        for (int j = -K; j <= K; j++)
            for (int k = -K; k <= K; k++) {
                int order = abs(i) + abs(j) + abs(k);
                if (order == 0 || order > K) continue;
                double q[3] = { image_coord(i, s->size[0], d->pos[0]),
                                image_coord(j, s->size[1], d->pos[1]),
                                image_coord(k, s->size[2], d->pos[2]) };
                double u[3] = { q[0] - p[0], q[1] - p[1], q[2] - p[2] };
                double D = sqrt(dot3(u, u));
                for (int c = 0; c < 3; c++) u[c] /= D;
                double cos_p = dot3(Np, u);
                if (cos_p <= 0) continue;
                bounce b[KMAX + 1];
                double v[3];
                int n = walk_image(s->size, p, u, q, D, b, KMAX + 1, v);
                if (n < 0) { out->edges++; continue; }
                if (n != order) continue;   /* the detector on a reflecting plane (METHOD §5) */
                double cos_d = -dot3(d->normal, v);
                if (cos_d <= 0) continue;
                /* two orthonormal input fields ⊥ u */
                double h[3] = { 0, 0, 0 }, e1[3], e2[3];
                h[fabs(u[0]) < 0.5 ? 0 : (fabs(u[1]) < 0.5 ? 1 : 2)] = 1;
                cross3(u, h, e1);
                unit3(e1);
                cross3(u, e1, e2);
                cplx E1[3], E2[3];
                for (int c = 0; c < 3; c++) E1[c] = e1[c], E2[c] = e2[c];
                double l1[3], l2[3], w = 1;
                memcpy(l1, u, sizeof l1);
                memcpy(l2, u, sizeof l2);
                int axes = 0, blocked = 0, bad = 0;
                for (int r = 0; r < n; r++) {
                    int f = b[r].face;
                    double N[3] = { 0, 0, 0 };
                    N[f / 2] = (f % 2) ? -1 : 1;
                    axes |= 1 << (f / 2);
                    /* the walk's folded direction is the one the field carries */
                    for (int c = 0; c < 3; c++)
                        if (fabs(b[r].l[c] - l1[c]) > 1e-12) bad = 1;
                    if (dot3(N, l1) >= 0) bad = 1;
                    if (f == POLMC_CEILING) {
                        double dx = b[r].x[0] - s->source.center[0], dy = b[r].x[1] - s->source.center[1];
                        if (dx * dx + dy * dy <= s->source.radius * s->source.radius) blocked = 1;
                        else out->ceiling_passed++;
                    }
                    w *= reflect_field(E1, l1, N, &s->face[f], rp_sign, &bad);
                    reflect_field(E2, l2, N, &s->face[f], rp_sign, &bad);
                }
                for (int c = 0; c < 3; c++)
                    if (fabs(l1[c] - v[c]) > 1e-12) bad = 1;
                out->bad += bad;
                double inten = 0;   /* (|E1|² + |E2|²)/2: unpolarized */
                for (int c = 0; c < 3; c++)
                    inten += 0.5 * (creal(E1[c] * conj(E1[c])) + creal(E2[c] * conj(E2[c])));
                /* Stokes in the detector frame (e', v × e'), the mean over
                 * the two inputs: Q = |E_e'|² − |E_f'|², U the same on axes
                 * turned by 45° (2 Re E_e' E_f'*), V = 2 Im(E_e'* E_f') (METHOD
                 * §3.2: time factor exp(−iωt), V > 0 counter-clockwise) */
                double ed[3], fd[3], Q = 0, U = 0, V = 0;
                frame_axis_spherical(d, v, ed);
                cross3(v, ed, fd);
                const cplx *Es[2] = { E1, E2 };
                for (int k2 = 0; k2 < 2; k2++) {
                    cplx a = 0, b2 = 0;
                    for (int c = 0; c < 3; c++) a += Es[k2][c] * ed[c], b2 += Es[k2][c] * fd[c];
                    Q += 0.5 * (creal(a * conj(a)) - creal(b2 * conj(b2)));
                    U += creal(a * conj(b2));
                    V += cimag(conj(a) * b2);
                }
                double g = cos_p * cos_d / (D * D);
                out->chains++;
                if (axes == 7) out->noncoplanar++;
                if (blocked && s->source.absorbing) {
                    out->blocked++;
                    out->pol_blocked[order] += inten * g;
                    out->sca_blocked[order] += w * g;
                    continue;
                }
                out->pol[order] += inten * g;
                out->sca[order] += w * g;
                out->q[order] += Q * g;
                out->u[order] += U * g;
                out->v[order] += V * g;
            }
}

static double rel(double a, double b)
{
    double m = fmax(fabs(a), fabs(b));
    return m == 0 ? 0 : fabs(a - b) / m;
}

typedef struct {
    double p[3], Np[3];
} emitter;

/* The Jones sums against the reference's per order and in total, for every
 * emitter/detector pair; returns the largest relative difference. */
static double compare_case(const char *label, polmc_scene *s, const emitter *em, int nem,
                           const polmc_detector *det, int ndet)
{
    double worst_pol = 0, worst_sca = 0, worst_quv = 0;
    long chains = 0, noncop = 0, edges = 0, bad = 0;
    /* the power check: the largest change the flipped r_p makes at orders
     * 1–2 (must be rounding) and the smallest largest-change at order ≥ 3 */
    double flip_low = 0, flip_high = INFINITY;
    for (int e = 0; e < nem; e++)
        for (int d = 0; d < ndet; d++) {
            jones_sums J, F;
            jones_chains(s, em[e].p, em[e].Np, &det[d], KMAX, 1, &J);
            jones_chains(s, em[e].p, em[e].Np, &det[d], KMAX, -1, &F);
            chains += J.chains, noncop += J.noncoplanar, edges += J.edges, bad += J.bad;
            double tot_pol = 0, tot_sca = 0, flip_max3 = 0, tq = 0, tu = 0, tv = 0;
            for (int K = 1; K <= KMAX; K++) {
                s->image_order = K;
                polmc_image_sum r = polmc_image_chains(s, em[e].p, em[e].Np, &det[d]);
                tot_pol += J.pol[K], tot_sca += J.sca[K];
                double dp = rel(r.pol_K, J.pol[K]), ds = rel(r.sca_K, J.sca[K]);
                double tp = rel(r.pol, tot_pol), ts = rel(r.sca, tot_sca);
                CHECK(dp <= 1e-12 && ds <= 1e-12,
                      "%s emitter %d det %d order %d: reference %.17g / %.17g, Jones %.17g / %.17g "
                      "(pol/sca; rel %.1e / %.1e)", label, e, d, K, r.pol_K, r.sca_K, J.pol[K],
                      J.sca[K], dp, ds);
                CHECK(tp <= 1e-12 && ts <= 1e-12, "%s emitter %d det %d orders <= %d: rel %.1e / %.1e",
                      label, e, d, K, tp, ts);
                worst_pol = fmax(worst_pol, fmax(dp, tp));
                worst_sca = fmax(worst_sca, fmax(ds, ts));
                /* Q, U, V (orders 1..K) on the scale of I: they may cancel to ~0 */
                tq += J.q[K], tu += J.u[K], tv += J.v[K];
                double sc = fmax(tot_pol, 1e-300);
                double dq = fmax(fabs(r.q - tq), fmax(fabs(r.u - tu), fabs(r.v - tv))) / sc;
                CHECK(dq <= 1e-12, "%s emitter %d det %d orders <= %d: Q, U, V reference %.17g %.17g "
                      "%.17g, Jones %.17g %.17g %.17g (%.1e of I)", label, e, d, K, r.q, r.u, r.v, tq,
                      tu, tv, dq);
                worst_quv = fmax(worst_quv, dq);
                double fl = rel(F.pol[K], J.pol[K]);
                if (K <= 2) flip_low = fmax(flip_low, fl);
                else flip_max3 = fmax(flip_max3, fl);
                CHECK(F.sca[K] == J.sca[K], "%s: the flipped sign of r_p changed the scalar chain", label);
            }
            flip_high = fmin(flip_high, flip_max3);
        }
    printf("%s: %d emitters x %d detectors, orders 1-%d: %ld chains (%ld reflect on all three "
           "axes); max rel diff to the reference: pol %.1e, sca %.1e; r_p sign flipped: orders 1-2 "
           "change by <= %.1e, orders 3-%d by >= %.1e (smallest over the pairs of the largest); "
           "Q, U, V in the detector frames: %.1e of I\n",
           label, nem, ndet, KMAX, chains, noncop, worst_pol, worst_sca, flip_low, KMAX, flip_high,
           worst_quv);
    CHECK(edges == 0, "%s: %ld images run through an edge of the box; move the points", label, edges);
    CHECK(bad == 0, "%s: %ld chains with E not ⊥ l, a walk/field direction mismatch or normal incidence",
          label, bad);
    CHECK(noncop > 0, "%s: no chain reflects on all three axes", label);
    /* power: the comparison resolves the sign of r_s·r_p, and only from order 3 */
    CHECK(flip_low <= 1e-13, "%s: flipping r_p changed orders 1-2 by %.1e", label, flip_low);
    CHECK(flip_high > 1e-9, "%s: flipping r_p changed orders >= 3 only by %.1e", label, flip_high);
    return fmax(fmax(worst_pol, worst_sca), worst_quv);
}

static polmc_detector detector(double x, double y, double z, double nx, double ny, double nz)
{
    polmc_detector d;
    memset(&d, 0, sizeof d);
    d.pos[0] = x, d.pos[1] = y, d.pos[2] = z;
    double n[3] = { nx, ny, nz };
    unit3(n);
    memcpy(d.normal, n, sizeof n);
    return d;
}

static void set_material(polmc_material *m, double n, double a, int model, double rho_s)
{
    m->rho_d = 0.5, m->n = n, m->a = a, m->model = model, m->rho_s = rho_s, m->k = 0;
}

static void set_metal(polmc_material *m, double n, double k, double a, int model, double rho_s)
{
    set_material(m, n, a, model, rho_s);
    m->k = k;
}

/* Metals and dielectrics: aluminium, silver (normalized too), a gold-like
 * index, a weak absorber, and glass. */
static void metal_materials(polmc_scene *s)
{
    set_metal(&s->face[POLMC_WALL_X0], 0.96, 6.69, 0.9, POLMC_FRESNEL, 0);
    set_metal(&s->face[POLMC_WALL_X1], 0.12, 3.3, 1.0, POLMC_FRESNEL, 0);
    set_metal(&s->face[POLMC_WALL_Y0], 0.27, 2.9, 0.8, POLMC_FRESNEL_NORMALIZED, 0.5);
    set_material(&s->face[POLMC_WALL_Y1], 1.5, 0.7, POLMC_FRESNEL, 0);
    set_metal(&s->face[POLMC_FLOOR], 0.96, 6.69, 1.0, POLMC_FRESNEL, 0);
    set_metal(&s->face[POLMC_CEILING], 1.6, 0.05, 0.6, POLMC_FRESNEL, 0);
}

/* Six different faces. */
static void varied_materials(polmc_scene *s, double scale_a)
{
    set_material(&s->face[POLMC_WALL_X0], 1.33, 0.7 * scale_a, POLMC_FRESNEL, 0);
    set_material(&s->face[POLMC_WALL_X1], 1.5, 0.9 * scale_a, POLMC_FRESNEL, 0);
    set_material(&s->face[POLMC_WALL_Y0], 1.8, 0.6 * scale_a, POLMC_FRESNEL_NORMALIZED, 0.45);
    set_material(&s->face[POLMC_WALL_Y1], 2.4, 0.8 * scale_a, POLMC_FRESNEL, 0);
    set_material(&s->face[POLMC_FLOOR], 1.6, 0.95 * scale_a, POLMC_FRESNEL_NORMALIZED, 0.5);
    set_material(&s->face[POLMC_CEILING], 1.45, 0.5 * scale_a, POLMC_FRESNEL, 0);
}

/* The test's own Fresnel coefficients: r_p = −r_s at normal incidence (also
 * for a complex index), r_p = 0 at Brewster, |r|² + T = 1 for both
 * polarizations with the transmitted share T = (k/cosθ)|t|², t_s = 1 + r_s,
 * t_p = (1 + r_p)/n (from the continuity of the tangential fields), and
 * |r| → 1 at grazing. */
static void check_fresnel(void)
{
    cplx rs, rp;
    const cplx metal = 0.2 + 3.4 * I;
    fresnel_rs_rp(1, metal, &rs, &rp);
    CHECK(cabs(rp + rs) < 1e-15 && fabs(cabs(rs) - cabs((1 - metal) / (1 + metal))) < 1e-15,
          "normal incidence, n = 0.2+3.4i: r_s %g%+gi, r_p %g%+gi", creal(rs), cimag(rs), creal(rp),
          cimag(rp));
    fresnel_rs_rp(1, 1.5, &rs, &rp);
    CHECK(fabs(creal(rs) + 0.2) < 1e-15 && fabs(creal(rp) - 0.2) < 1e-15, "normal incidence, n = 1.5");
    double thB = atan(1.5);
    fresnel_rs_rp(cos(thB), 1.5, &rs, &rp);
    CHECK(cabs(rp) < 1e-15 && creal(rs) < 0, "Brewster: r_p = %g", cabs(rp));
    for (double ci = 0.05; ci < 1; ci += 0.1) {
        double n = 1.7, k = sqrt(n * n - (1 - ci * ci));
        fresnel_rs_rp(ci, n, &rs, &rp);
        double ts = 1 + creal(rs), tp = (1 + creal(rp)) / n;
        double Ts = k / ci * ts * ts, Tp = k / ci * tp * tp;
        CHECK(fabs(creal(rs * rs) + Ts - 1) < 1e-14 && fabs(creal(rp * rp) + Tp - 1) < 1e-14,
              "energy at cos %.2f: R_s + T_s = %.16g, R_p + T_p = %.16g", ci, creal(rs * rs) + Ts,
              creal(rp * rp) + Tp);
    }
    fresnel_rs_rp(1e-9, 1.5, &rs, &rp);
    CHECK(fabs(cabs(rs) - 1) < 1e-8 && fabs(cabs(rp) - 1) < 1e-8, "grazing: |r_s| %g |r_p| %g",
          cabs(rs), cabs(rp));
}

/* The absorbing disk: the reference drops exactly the chains that reflect
 * inside it (found here from the walk's reflection points), so
 *   reference(absorbing) = Jones(unblocked) and
 *   reference(reflecting) − reference(absorbing) = Jones(blocked). */
static double check_absorbing(const char *label, polmc_scene *s, const emitter *em, int nem,
                              const polmc_detector *det, int ndet)
{
    double worst = 0;
    long blocked = 0, passed = 0;
    int differs = 0;
    for (int e = 0; e < nem; e++)
        for (int d = 0; d < ndet; d++) {
            jones_sums J;
            s->source.absorbing = 1;
            jones_chains(s, em[e].p, em[e].Np, &det[d], KMAX, 1, &J);
            blocked += J.blocked, passed += J.ceiling_passed;
            for (int K = 1; K <= KMAX; K++) {
                s->image_order = K;
                s->source.absorbing = 1;
                polmc_image_sum black = polmc_image_chains(s, em[e].p, em[e].Np, &det[d]);
                s->source.absorbing = 0;
                polmc_image_sum white = polmc_image_chains(s, em[e].p, em[e].Np, &det[d]);
                double dp = rel(black.pol_K, J.pol[K]), ds = rel(black.sca_K, J.sca[K]);
                /* the blocked part is a difference: relative to the whole order */
                double db = fmax(fabs((white.pol_K - black.pol_K) - J.pol_blocked[K]) / fmax(white.pol_K, 1e-300),
                                 fabs((white.sca_K - black.sca_K) - J.sca_blocked[K]) / fmax(white.sca_K, 1e-300));
                CHECK(dp <= 1e-12 && ds <= 1e-12 && db <= 1e-12,
                      "%s emitter %d det %d order %d: reference %.17g, Jones %.17g (rel %.1e, sca %.1e); "
                      "blocked part %.17g vs %.17g", label, e, d, K, black.pol_K, J.pol[K], dp, ds,
                      white.pol_K - black.pol_K, J.pol_blocked[K]);
                worst = fmax(worst, fmax(fmax(dp, ds), db));
                if (K == KMAX && rel(white.pol, black.pol) > 1e-6) differs++;
            }
        }
    s->source.absorbing = 1;
    printf("%s: %ld chains blocked by the disk, %ld ceiling reflections beside it; %d of %d sums "
           "change with the disk; max rel diff to the reference %.1e\n",
           label, blocked, passed, differs, nem * ndet, worst);
    CHECK(blocked > 0 && passed > 0, "%s: test too weak (%ld blocked, %ld beside the disk)", label,
          blocked, passed);
    CHECK(differs > 0, "%s: the disk changes no sum", label);
    return worst;
}

int main(void)
{
    check_fresnel();

    /* The paper's room, six materials. */
    polmc_scene s = fixture_paper_room(0.5, 1, 1.5, POLMC_FRESNEL, 0);
    varied_materials(&s, 1);
    const emitter emA[4] = { { { 0.47, 0.52, 1.0 }, { 0, 0, -1 } },
                             { { 0.337, 0.781, 0.0 }, { 0, 0, 1 } },
                             { { 1.0, 0.23, 0.61 }, { -1, 0, 0 } },
                             { { 0.64, 0.0, 0.29 }, { 0, 1, 0 } } };
    const polmc_detector detA[4] = { detector(0.5, 0.5, 0, 0, 0, 1),
                                     detector(0.23, 0.71, 0.37, 0.3, -0.5, 0.8),
                                     detector(0.81, 0.17, 0.64, -0.7, 0.2, -0.4),
                                     detector(0, 0.42, 0.55, 1, 0.3, -0.2) };
    double w1 = compare_case("room 1x1x1", &s, emA, 4, detA, 4);

    /* Strong polarization: every face fresnel-normalized, ρ_s = 0.5, a = 1. */
    for (int f = 0; f < POLMC_NFACES; f++) set_material(&s.face[f], 1.5, 1, POLMC_FRESNEL_NORMALIZED, 0.5);
    double w2 = compare_case("room 1x1x1, all normalized", &s, emA, 4, detA, 4);

    /* Metals (METHOD §3.2), and every face silver. */
    metal_materials(&s);
    double w6 = compare_case("room 1x1x1, metals", &s, emA, 4, detA, 4);
    for (int f = 0; f < POLMC_NFACES; f++) set_metal(&s.face[f], 0.12, 3.3, 1, POLMC_FRESNEL, 0);
    double w7 = compare_case("room 1x1x1, all silver", &s, emA, 4, detA, 4);

    /* An absorbing disk of radius 0.3 at the centre of the ceiling. */
    varied_materials(&s, 1);
    s.source.radius = 0.3;
    double w3 = check_absorbing("room 1x1x1, absorbing disk", &s, emA, 4, detA, 4);
    polmc_scene_free(&s);

    /* A non-cubic room, other materials (a scaled by 0.8). */
    s = fixture_paper_room(0.5, 1, 1.5, POLMC_FRESNEL, 0);
    s.size[0] = 2, s.size[1] = 1.3, s.size[2] = 0.9;
    s.source.center[0] = 1.1, s.source.center[1] = 0.6, s.source.center[2] = 0.9;
    varied_materials(&s, 0.8);
    s.face[POLMC_CEILING].n = 2.1;
    const emitter emB[4] = { { { 1.13, 0.58, 0.9 }, { 0, 0, -1 } },
                             { { 0.37, 0.91, 0.0 }, { 0, 0, 1 } },
                             { { 0.0, 0.33, 0.52 }, { 1, 0, 0 } },
                             { { 1.71, 1.3, 0.41 }, { 0, -1, 0 } } };
    const polmc_detector detB[4] = { detector(1.37, 0.41, 0, 0, 0, 1),
                                     detector(0.52, 0.83, 0.27, 0.2, 0.6, 0.7),
                                     detector(1.66, 0.29, 0.63, -0.5, 0.3, -0.6),
                                     detector(2, 0.71, 0.38, -1, -0.25, 0.3) };
    double w4 = compare_case("room 2x1.3x0.9", &s, emB, 4, detB, 4);
    metal_materials(&s);
    double w8 = compare_case("room 2x1.3x0.9, metals", &s, emB, 4, detB, 4);
    varied_materials(&s, 0.8);
    s.face[POLMC_CEILING].n = 2.1;
    s.source.radius = 0.35;
    double w5 = check_absorbing("room 2x1.3x0.9, absorbing disk", &s, emB, 4, detB, 4);
    polmc_scene_free(&s);

    printf("worst relative difference, Jones field vs reference Mueller chains: %.1e %.1e %.1e %.1e %.1e; "
           "metals %.1e %.1e %.1e\n", w1, w2, w3, w4, w5, w6, w7, w8);
    return check_finish("test_jones");
}
