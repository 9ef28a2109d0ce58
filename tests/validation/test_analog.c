/* The analog estimator (METHOD §5, validation only) against the local estimate
 * averaged over the same floor disks (host/physics/analog.h), in the paper's room at
 * a = 0.3, 0.6, 1 for both specular models.  The two passes run on disjoint
 * history ranges of one stream, so they are independent and the difference
 * has the SE sqrt(SE_analog² + SE_local²).  Every comparison (9 detectors ×
 * polarized/scalar × 6 cases = 108) must lie within 4 SE; for a normal error
 * each fails by chance with probability 6.3e-5, all together with at most
 * 6.8e-3 (Bonferroni; polarized and scalar are strongly correlated, so less)
 * for a random choice of seeds — with the fixed seeds here the outcome is fixed.
 *
 * The local estimate truncates the image chains at order K (METHOD §5), the
 * analog estimate does not.  The test computes a bound on the truncation bias
 * (truncation_bound below) and demands that it be below 0.1 of the SE of the
 * difference, so that the comparison tests the estimators and not K:
 *   - emission part: Σ over images of order > K of
 *     Φ/π · Π_reflections a·g_max / D_min², with D_min = |q − c| − R − r_v
 *     (q the image of the disk centre, c the source centre: every emission
 *     point and every jittered detector is within R + r_v of them) and g_max
 *     the largest factor I_out/I_in of one reflection over the range of
 *     incidence cosines the axis can have (cos_p, cos_d ≤ 1).  A reflection
 *     multiplies I by at most A + |B| = R_s (physical Fresnel; B ≤ 0) or
 *     rho_s·R_s/A ≤ 2 rho_s (fresnel-normalized), whatever the polarization.
 *     Orders beyond M are added as a geometric series of the last order.
 *   - collision part: an order-m chain from a Lambertian re-emitter of
 *     radiance (1−a)·rho_d·E(p)/π, seen from the detector in direction ω,
 *     meets exactly one re-emitting point per direction and order, so the
 *     order-m part is at most (1−a)·rho_d·E_max·∫ chain_m(ω) cos_d dω/π,
 *     integrated here on a 128×128 cosine-weighted grid (the chain along the
 *     unfolded ray: the axis cosines are fixed, a·g(|ω_k|) per crossing of
 *     an axis-k plane).  E_max = 1 Φ/m² bounds the irradiance of any face
 *     point of this unit room (the direct part is at most 1/(π(1+R²)) =
 *     0.318; the largest illuminances measured are below 0.6).
 * For fresnel-normalized the polarized series decays slowly (up to a·2·rho_s
 * per order, METHOD §5), so the cases at a = 0.6 and 1 take a smaller rho_s
 * (0.35 and 0.25) and deeper K (7 and 8): see main().
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "physics/analog.h"
#include "engines/reference/engine_reference.h"
#include "check.h"
#include "fixture.h"
#include "physics/images.h"
#include "physics/mueller.h"
#include "scale/runner.h"
#include "util/clock.h"

static const double PI = 3.14159265358979323846;
#define NSIGMA 4.0

/* The largest factor I_out/I_in of one reflection at incidence cosine c. */
static double g_at(const polmc_material *m, double c)
{
    double rs, rp;
    polmc_fresnel_amplitudes(c, m->n, &rs, &rp);
    double Rs = rs * rs, Rp = rp * rp;
    if (m->model == POLMC_FRESNEL) return Rs;
    return m->rho_s * 2 * Rs / (Rs + Rp);
}

/* ... and its maximum over cosines in [lo, hi]: R_s falls with c; the
 * normalized factor rises to 2 rho_s at Brewster and falls on either side. */
static double g_max(const polmc_material *m, double lo, double hi)
{
    if (m->model == POLMC_FRESNEL) return g_at(m, lo);
    double cB = 1 / sqrt(1 + m->n * m->n);
    if (lo <= cB && cB <= hi) return 2 * m->rho_s;
    return fmax(g_at(m, lo), g_at(m, hi));
}

/* Emission part of the truncation bias for the floor disk about d. */
static double tail_emission(const polmc_scene *s, const double d[3], double r_v, int K, int M)
{
    const polmc_material *m = &s->face[0];   /* the same on every face here */
    double e = s->source.radius + r_v, last = 0, prev = 0, sum = 0;
    for (int ord = K + 1; ord <= M; ord++) {
        double sum_ord = 0;
        for (int i = -ord; i <= ord; i++)
            for (int j = -(ord - abs(i)); j <= ord - abs(i); j++) {
                int kk = ord - abs(i) - abs(j);
                for (int sg = -1; sg <= 1; sg += 2) {
                    int k = sg * kk;
                    if (kk == 0 && sg == 1) continue;
                    int idx[3] = { i, j, k };
                    double q[3], D2 = 0, dl[3];
                    for (int a = 0; a < 3; a++) {
                        q[a] = polmc_image_coord(idx[a], s->size[a], d[a]);
                        dl[a] = q[a] - s->source.center[a];
                        D2 += dl[a] * dl[a];
                    }
                    double D = sqrt(D2), Dmin = D - e;
                    if (Dmin <= 0) return INFINITY;
                    /* cos_p = (c_z − q_z)/D for the source normal −z; cos_d = −v_z
                     * for the final folded direction v, whose z sign is that of
                     * q_z − c_z flipped once per z reflection (|k| of them) */
                    double cp = fmin(1, (-dl[2] + e) / Dmin);
                    if (cp <= 0) continue;
                    double cd = fmin(1, (fabs(dl[2]) + e) / Dmin);
                    if (fabs(dl[2]) > e && ((dl[2] > 0) == (abs(k) % 2 == 0))) continue;  /* arrives from below */
                    double chain = cp * cd;
                    for (int a = 0; a < 3; a++) {
                        if (idx[a] == 0) continue;
                        double lo = fmax(0, fabs(dl[a]) - e) / (D + e);
                        double hi = fmin(1, (fabs(dl[a]) + e) / Dmin);
                        chain *= pow(m->a * g_max(m, lo, hi), abs(idx[a]));
                    }
                    sum_ord += chain / (Dmin * Dmin);
                }
            }
        sum_ord *= s->source.flux / PI;
        sum += sum_ord;
        prev = last, last = sum_ord;
    }
    double r = prev > 0 ? last / prev : 1;
    if (r >= 1) return INFINITY;
    return sum + last * r / (1 - r);
}

/* Collision part: (1−a)·rho_d·E_max·∫ Σ_{m>K} chain_m(ω) cos_d dω/π for a
 * floor detector at d, by a cosine-weighted midpoint grid; the chain is
 * followed for M crossings and the rest bounded by a geometric series. */
static double tail_collisions(const polmc_scene *s, const double d[3], int K, int M, double E_max)
{
    const polmc_material *m = &s->face[0];
    double kd = (1 - m->a) * m->rho_d;
    if (kd == 0) return 0;
    double gsup = m->model == POLMC_FRESNEL ? 1.0 : 2 * m->rho_s;
    if (m->a * gsup >= 1) return INFINITY;
    const int G = 128;
    double total = 0;
    for (int iu = 0; iu < G; iu++)
        for (int iv = 0; iv < G; iv++) {
            double u1 = (iu + 0.5) / G, u2 = (iv + 0.5) / G;
            double ct = sqrt(u1), st = sqrt(1 - u1), ph = 2 * PI * u2;
            double w[3] = { st * cos(ph), st * sin(ph), ct };
            double f[3], next[3], step[3];
            for (int a = 0; a < 3; a++) {
                f[a] = m->a * g_at(m, fabs(w[a]));
                if (w[a] == 0) { next[a] = INFINITY, step[a] = INFINITY; continue; }
                step[a] = s->size[a] / fabs(w[a]);
                /* distance to the first plane crossing strictly ahead */
                double x = d[a];
                double to = w[a] > 0 ? (floor(x / s->size[a]) + 1) * s->size[a] - x
                                     : x - (ceil(x / s->size[a]) - 1) * s->size[a];
                next[a] = to / fabs(w[a]);
            }
            double chain = 1, tail = 0;
            for (int c = 1; c <= M; c++) {
                int a = next[0] <= next[1] ? (next[0] <= next[2] ? 0 : 2) : (next[1] <= next[2] ? 1 : 2);
                next[a] += step[a];
                chain *= f[a];
                if (c > K) tail += chain;
            }
            tail += chain * (m->a * gsup) / (1 - m->a * gsup);
            total += tail;
        }
    return kd * E_max * total / ((double)G * G);
}

static double truncation_bound(const polmc_scene *s, const double d[3], double r_v)
{
    double worst = 0;
    const double off[5][2] = { { 0, 0 }, { 1, 0 }, { -1, 0 }, { 0, 1 }, { 0, -1 } };
    for (int i = 0; i < 5; i++) {   /* the collision part at the centre and the rim of the disk */
        double p[3] = { d[0] + r_v * off[i][0], d[1] + r_v * off[i][1], 0 };
        worst = fmax(worst, tail_collisions(s, p, s->image_order, 200, 1.0));
    }
    double em = tail_emission(s, d, r_v, s->image_order, 40);
    if (getenv("POLMC_TEST_VERBOSE"))
        printf("    bound at (%.2f, %.2f): emission %.3g, collisions %.3g\n", d[0], d[1], em, worst);
    return worst + em;
}

static double pull(polmc_estimate a, polmc_estimate b, double *se)
{
    *se = sqrt(a.se * a.se + b.se * b.se);
    return (a.mean - b.mean) / *se;
}

typedef struct {
    const char *label;
    double a;
    int model;
    double rho_s;
    int K;
    uint64_t n_local, n_analog;
} vcase;

static void run_case(const vcase *c, double r_v, uint64_t seed)
{
    polmc_scene s = fixture_paper_room(0.5, c->a, 1.5, c->model, c->rho_s);
    s.image_order = c->K;
    polmc_analog an;
    char err[256];
    CHECK(polmc_analog_init(&an, &s, r_v, err, sizeof err) == 0, "%s: %s", c->label, err);
    CHECK(an.n == 9, "%s: %d floor detectors", c->label, an.n);
    double t0 = polmc_now();
    polmc_analog_run_local(&an, &s, seed, 0, c->n_local);
    double t1 = polmc_now();
    polmc_analog_run_analog(&an, &s, seed, 1000000000ULL, c->n_analog);
    double t2 = polmc_now();
    CHECK(an.local_truncated == 0 && an.analog_truncated == 0, "%s: capped histories", c->label);
    double worst = 0, worst_bound = 0, t3 = polmc_now();
    for (int i = 0; i < an.n; i++) {
        const polmc_detector *d = &s.det[an.idx[i]];
        polmc_estimate ap = polmc_acc_estimate(&an.analog_pol[i]), as = polmc_acc_estimate(&an.analog_sca[i]);
        polmc_estimate lp = polmc_acc_estimate(&an.local_pol[i]), ls = polmc_acc_estimate(&an.local_sca[i]);
        double sep, ses, zp = pull(ap, lp, &sep), zs = pull(as, ls, &ses);
        CHECK(isfinite(zp) && fabs(zp) <= NSIGMA, "%s %s pol: analog %.5f ± %.2g local %.5f ± %.2g (%.2f SE)",
              c->label, d->name, ap.mean, ap.se, lp.mean, lp.se, zp);
        CHECK(isfinite(zs) && fabs(zs) <= NSIGMA, "%s %s sca: analog %.5f ± %.2g local %.5f ± %.2g (%.2f SE)",
              c->label, d->name, as.mean, as.se, ls.mean, ls.se, zs);
        worst = fmax(worst, fmax(fabs(zp), fabs(zs)));
        double b = truncation_bound(&s, d->pos, r_v);
        worst_bound = fmax(worst_bound, b / fmin(sep, ses));
        CHECK(b <= 0.1 * fmin(sep, ses), "%s %s: truncation bound %.3g vs SE %.3g", c->label, d->name,
              b, fmin(sep, ses));
        if (i == 4)
            printf("  %s x0.5: analog %.5f ± %.5f, local %.5f ± %.5f (pol), bound %.2g\n", c->label,
                   ap.mean, ap.se, lp.mean, lp.se, b);
    }
    printf("%-28s K %2d: local %llu hist %.1f s, analog %llu hist %.1f s, bound %.1f s; "
           "max |diff|/SE %.2f, truncation bound <= %.3f SE\n",
           c->label, c->K, (unsigned long long)c->n_local, t1 - t0, (unsigned long long)c->n_analog,
           t2 - t1, polmc_now() - t3, worst, worst_bound);
    polmc_analog_free(&an);
    polmc_scene_free(&s);
}

/* The jitter: uniform in the disk (mean 0, E|r|² = r_v²/2), inside it, and
 * drawn from blocks that leave the photon's histories untouched. */
static void test_jitter(void)
{
    double sx = 0, sy = 0, sr2 = 0, rmax = 0;
    const int N = 200000;
    for (int h = 0; h < N; h++) {
        double j[2];
        polmc_analog_jitter(3, (uint64_t)h, h % 9, 0.05, j);
        sx += j[0], sy += j[1];
        double r2 = j[0] * j[0] + j[1] * j[1];
        sr2 += r2;
        rmax = fmax(rmax, sqrt(r2));
    }
    /* SE of the mean of x: r_v/2/sqrt(N); of r²: r_v² /sqrt(12 N)·... use 4 SE */
    double se_x = 0.05 / 2 / sqrt((double)N), se_r2 = 0.05 * 0.05 / sqrt(12.0 * N);
    CHECK(fabs(sx / N) <= NSIGMA * se_x && fabs(sy / N) <= NSIGMA * se_x, "jitter mean %g %g", sx / N, sy / N);
    CHECK(fabs(sr2 / N - 0.05 * 0.05 / 2) <= NSIGMA * se_r2, "jitter <r²> %g", sr2 / N);
    CHECK(rmax <= 0.05, "jitter outside the disk: %g", rmax);

    /* The local pass sees the same photon histories: with r_v → tiny the
     * jittered estimate equals the ordinary one (to the jitter's effect). */
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    polmc_analog an;
    char err[256];
    CHECK(polmc_analog_init(&an, &s, 1e-12, err, sizeof err) == 0, "%s", err);
    polmc_analog_run_local(&an, &s, 9, 0, 300);
    polmc_tally t;
    polmc_tally_init(&t, s.ndet);
    polmc_reference_run(&s, 9, 0, 300, &t);
    for (int i = 0; i < an.n; i++) {
        double a = an.local_pol[i].s, b = t.sum[polmc_chan_det(an.idx[i], POLMC_D_TOT_POL)];
        CHECK(check_rel(a, b, 1e-9, 0), "jitter 1e-12: %s %.12g vs %.12g", s.det[an.idx[i]].name, a, b);
    }
    polmc_tally_free(&t);
    polmc_analog_free(&an);

    /* Disks that cross a wall, and scenes without floor detectors, are refused. */
    CHECK(polmc_analog_init(&an, &s, 0.11, err, sizeof err) != 0, "r_v 0.11 crosses wall_x0");
    CHECK(polmc_analog_init(&an, &s, 0, err, sizeof err) != 0, "r_v 0 accepted");
    s.det[0].normal[2] = -1;
    CHECK(polmc_analog_init(&an, &s, 0.05, err, sizeof err) == 0 && an.n == 8, "a detector facing down is not a floor detector");
    polmc_analog_free(&an);
    polmc_scene_free(&s);
}

int main(void)
{
    test_jitter();
    const double r_v = 0.05;
    /* K and rho_s are chosen so that the truncation bound is below 0.1 SE
     * (it is printed): physical Fresnel needs only the default K = 3; the
     * normalized model at rho_s = 0.5 needs K = 5 at a = 0.3 and ~12 at
     * a = 0.6 (too slow for a test), so a = 0.6 uses rho_s = 0.35 (K = 7) and
     * a = 1 rho_s = 0.25 (K = 8). */
    const vcase cases[] = {
        { "fresnel a 0.3", 0.3, POLMC_FRESNEL, 0, 3, 1500, 2000000 },
        { "fresnel a 0.6", 0.6, POLMC_FRESNEL, 0, 3, 1500, 2000000 },
        { "fresnel a 1", 1.0, POLMC_FRESNEL, 0, 3, 1500, 2000000 },
        { "normalized 0.5 a 0.3", 0.3, POLMC_FRESNEL_NORMALIZED, 0.5, 5, 800, 2000000 },
        { "normalized 0.35 a 0.6", 0.6, POLMC_FRESNEL_NORMALIZED, 0.35, 7, 400, 2000000 },
        { "normalized 0.25 a 1", 1.0, POLMC_FRESNEL_NORMALIZED, 0.25, 8, 300, 2000000 },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) run_case(&cases[i], r_v, 40 + i);
    return check_finish("test_analog");
}
