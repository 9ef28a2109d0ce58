/* The stochastic tail of the image series (include/polmc/image_tail.h,
 * host/physics/image_tail.h, docs/USER_GUIDE.md "The image series").
 *
 * 1. The integer sampling, exactly: for n = 1…6 every one of the 2^24 draws
 *    m1 is counted and the counts are k_t; for larger n the boundaries of
 *    every t's range of m1; t -> (i, j, k) is a bijection onto the images of
 *    order n not behind the emitting face (against a brute-force
 *    enumeration), for every face; the threshold table and the order draw
 *    (every one of the 2^24 values of m0 for one q).
 * 2. Unbiasedness of the tail at fixed emitter points: the mean of W·chain
 *    over many draws against the exact Σ of orders K+1… (K = 3), for physical
 *    Fresnel (n = 1.5) and fresnel-normalized (ρ_s = 0.5) at a = 0.6 and 1,
 *    polarized, scalar and their difference (what Δ is made of), from the
 *    source centre, a floor point and a wall point to three floor detectors.
 *    The exact sum runs to order 60 or until the terms are < 1e-14 of it;
 *    only fresnel-normalized at a = 1 decays so slowly (0.9 per order at
 *    order 60) that orders > 60 matter: their sum is estimated as
 *    A_60·ρ/(1 − ρ) from the last orders' ratio ρ and allowed with half its
 *    size again as slack.  q is the auto value of each scene, so this also
 *    tests the rule's choice.
 * 3. The engine's wiring, history by history: with the stochastic series the
 *    IMGK channels must hold exactly the tail that the test recomputes from
 *    the collisions (observer hook), the draws of polmc_tail_draw and
 *    polmc_image_chain_one, and IMG − IMGK must be the deterministic run's IMG.
 * 4. End to end: paper room, physical Fresnel, a = 1 (where K = 3 truncates
 *    Δ by ~100 of its own SEs), the stochastic estimate at K = 3 against
 *    the deterministic one at K = 8 (orders > 8 are < 1e-9 of order 4) on
 *    the same 8000 histories: E_pol, E_sca and Δ within 4 SE of their paired
 *    difference; and the deterministic K = 3 must be > 10 SE off in E (so the
 *    comparison can tell a missing tail).  In Δ the tail's own noise at
 *    K = 3 is of the size of the truncation at this N (printed, not checked).
 *
 * Fixed seeds.  The 4-SE checks: 108 in part 2, 9 in part 4; a correct code
 * fails one by chance with probability 6.3e-5, so the file about 0.7 % of
 * the time for a given seed (a union bound; the checks are correlated).
 * Parts 1 and 3 are exact.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "check.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"
#include "physics/image_tail.h"
#include "physics/images.h"
#include "physics/vec3.h"

/* ---- 1. the integer sampling ------------------------------------------------- */

static void test_counts_exhaustive(void)
{
    uint32_t hits[128];   /* C_6 = 85 */
    for (uint32_t n = 1; n <= 6; n++) {
        uint32_t C = polmc_tail_count(n);
        memset(hits, 0, sizeof hits);
        for (uint32_t m1 = 0; m1 < POLMC_TAIL_ONE; m1++) hits[polmc_tail_pick(m1, C)]++;
        uint64_t total = 0;
        int bad = 0;
        for (uint32_t t = 0; t < C; t++) {
            uint32_t kt = polmc_tail_kt(t, C);
            total += kt;
            if (hits[t] != kt) bad++;
        }
        CHECK(bad == 0, "n = %u: %d of %u images have a count other than k_t", n, bad, C);
        CHECK(total == POLMC_TAIL_ONE, "n = %u: the k_t sum to %llu", n, (unsigned long long)total);
    }
}

/* Larger n: pick is monotone in m1, so "the first m1 of t's range picks t,
 * the one before picks t − 1, the last picks t" is the whole statement. */
static void test_counts_boundaries(void)
{
    const uint32_t ns[] = { 7, 10, 33, 100, 400, 1000, 1789 };
    for (size_t i = 0; i < sizeof ns / sizeof *ns; i++) {
        uint32_t n = ns[i], C = polmc_tail_count(n);
        uint64_t lo = 0;
        int bad = 0;
        for (uint32_t t = 0; t < C; t++) {
            uint32_t kt = polmc_tail_kt(t, C);
            if (kt == 0 || polmc_tail_pick((uint32_t)lo, C) != t ||
                polmc_tail_pick((uint32_t)(lo + kt - 1), C) != t ||
                (t > 0 && polmc_tail_pick((uint32_t)lo - 1, C) != t - 1))
                bad++;
            lo += kt;
        }
        CHECK(bad == 0 && lo == POLMC_TAIL_ONE, "n = %u: %d bad ranges, k_t sum %llu", n, bad,
              (unsigned long long)lo);
        CHECK(polmc_tail_pick(POLMC_TAIL_ONE - 1, C) == C - 1, "n = %u: the last draw", n);
    }
    CHECK(polmc_tail_count(1789) < POLMC_TAIL_ONE, "the highest order has < 2^24 images");
}

static void test_bijection(void)
{
    for (int n = 1; n <= 30; n++) {
        int w = 2 * n + 1;
        unsigned char *seen = calloc((size_t)w * w * w, 1);
        for (int f = 0; f < POLMC_NFACES; f++) {
            int a = polmc_face_axis(f), sigma = polmc_face_side(f) ? -1 : 1;
            memset(seen, 0, (size_t)w * w * w);
            uint32_t C = polmc_tail_count((uint32_t)n);
            int bad = 0;
            for (uint32_t t = 0; t < C; t++) {
                int idx[3];
                polmc_tail_image((uint32_t)n, t, a, sigma, idx);
                int l1 = abs(idx[0]) + abs(idx[1]) + abs(idx[2]);
                if (l1 != n || sigma * idx[a] < 0) {
                    bad++;
                    continue;
                }
                seen[((idx[0] + n) * w + idx[1] + n) * w + idx[2] + n]++;
            }
            /* brute force: every allowed image exactly once, nothing else */
            int want = 0;
            for (int i = -n; i <= n; i++)
                for (int j = -n; j <= n; j++)
                    for (int k = -n; k <= n; k++) {
                        int idx[3] = { i, j, k };
                        int allowed = abs(i) + abs(j) + abs(k) == n && sigma * idx[a] >= 0;
                        unsigned char c = seen[((i + n) * w + j + n) * w + k + n];
                        want += allowed;
                        if (c != (allowed ? 1 : 0)) bad++;
                    }
            CHECK(bad == 0 && want == (int)C, "n = %d face %d: %d errors, %d allowed images vs C = %u",
                  n, f, bad, want, C);
        }
        free(seen);
    }
    /* the documented order: block h = 0 first, quads in turn */
    int idx[3];
    polmc_tail_image(2, 0, 2, -1, idx);
    CHECK(idx[0] == 2 && idx[1] == 0 && idx[2] == 0, "n 2 t 0: (%d %d %d)", idx[0], idx[1], idx[2]);
    polmc_tail_image(2, 3, 2, -1, idx);
    CHECK(idx[0] == -1 && idx[1] == 1 && idx[2] == 0, "n 2 t 3: (%d %d %d)", idx[0], idx[1], idx[2]);
    polmc_tail_image(2, 12, 2, -1, idx);
    CHECK(idx[0] == 0 && idx[1] == 0 && idx[2] == -2, "n 2 t 12: (%d %d %d)", idx[0], idx[1], idx[2]);
    polmc_tail_image(2, 9, 0, 1, idx);   /* h = 1 block, s = 1: quad 1, o = 0 of r = 1 */
    CHECK(idx[0] == 1 && idx[1] == 0 && idx[2] == 1, "axis 0 n 2 t 9: (%d %d %d)", idx[0], idx[1], idx[2]);
}

static void test_table(void)
{
    static uint32_t T[POLMC_TAIL_TABLE_MAX];
    const double qs[] = { 1e-9, 0.3, 0.5, 0.69, 0.9, 0.95, POLMC_TAIL_Q_MAX };
    for (size_t i = 0; i < sizeof qs / sizeof *qs; i++) {
        double q = qs[i];
        int len = polmc_tail_table(q, T, POLMC_TAIL_TABLE_MAX);
        CHECK(len >= 2 && len <= POLMC_TAIL_TABLE_MAX, "q = %g: length %d", q, len);
        if (len < 2) continue;
        int bad = 0;
        for (int m = 0; m < len; m++) {
            double x = pow(q, m);
            /* the definition: T = #{v: (v + 0.5)·2^-24 < q^m} */
            if (T[m] > 0 && !(((double)(T[m] - 1) + 0.5) / 16777216.0 < x)) bad++;
            if (T[m] < POLMC_TAIL_ONE && (((double)T[m] + 0.5) / 16777216.0 < x)) bad++;
            if (m > 0 && T[m] > T[m - 1]) bad++;
            if (m < len - 1 && T[m] == 0) bad++;
        }
        CHECK(bad == 0 && T[0] == POLMC_TAIL_ONE && T[len - 1] == 0, "q = %g: %d errors", q, bad);
        /* M_max = len − 2; 2^-25 < q^m_max: the last sampled order is where it should be */
        CHECK(pow(q, len - 1) <= 0.5 / 16777216.0 && pow(q, len - 2) > 0.5 / 16777216.0,
              "q = %g: the table ends at the wrong order (%d)", q, len);
        CHECK(polmc_tail_table(q, T, len - 1) == -1, "q = %g: a short cap is not reported", q);
    }
    CHECK(polmc_tail_table(POLMC_TAIL_Q_MAX, T, POLMC_TAIL_TABLE_MAX) <= 1726, "q = 0.99 table");
    CHECK(polmc_tail_table(0, T, POLMC_TAIL_TABLE_MAX) == -1, "q = 0 accepted");
    CHECK(polmc_tail_table(0.995, T, POLMC_TAIL_TABLE_MAX) == -1, "q = 0.995 accepted");
    CHECK(polmc_tail_table(NAN, T, POLMC_TAIL_TABLE_MAX) == -1, "q = NaN accepted");
}

/* Every m0: the frequencies of M are the table's differences, exactly. */
static void test_order_draw(void)
{
    static uint32_t T[POLMC_TAIL_TABLE_MAX];
    static uint32_t hits[POLMC_TAIL_TABLE_MAX];
    int len = polmc_tail_table(0.9, T, POLMC_TAIL_TABLE_MAX);
    memset(hits, 0, sizeof hits);
    int out = 0;
    for (uint32_t m0 = 0; m0 < POLMC_TAIL_ONE; m0++) {
        int M = polmc_tail_order(m0, T);
        if (M < 0 || M > len - 2) out++;
        else hits[M]++;
    }
    int bad = 0;
    double wsum = 0;
    for (int M = 0; M <= len - 2; M++) {
        if (hits[M] != T[M] - T[M + 1]) bad++;
        if (hits[M]) wsum += hits[M] * polmc_tail_weight(T, M, 1) / 16777216.0;
    }
    CHECK(out == 0 && bad == 0, "q = 0.9: %d draws out of range, %d orders with wrong frequency",
          out, bad);
    /* Σ P(M)·W(M, k_t = 2^24) = the number of orders that can be drawn */
    int reachable = 0;
    for (int M = 0; M <= len - 2; M++) reachable += T[M] > T[M + 1];
    CHECK(fabs(wsum / 16777216.0 - reachable) < 1e-9, "Σ P·W = %.12g, %d orders", wsum / 16777216.0,
          reachable);
}

/* polmc_tail_draw follows the layout: block POLMC_TAIL_BLOCK + e, word 0
 * the order, word 1 the image. */
static void test_draw_layout(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    s.image_series = POLMC_SERIES_STOCHASTIC;
    s.image_tail_ratio = 0.8;
    polmc_tail tail;
    CHECK(polmc_tail_init(&tail, &s) == 0 && tail.on && tail.q == 0.8, "tail init");
    int bad = 0;
    for (uint64_t h = 0; h < 1000; h++) {
        uint32_t e = (uint32_t)(h % 7);
        polmc_tail_sample t = polmc_tail_draw(&tail, 3, 99, h, e, 0, 1);
        philox4x32_ctr_t v = polmc_rng_block(99, h, POLMC_TAIL_BLOCK + e);
        int M = polmc_tail_order(v.v[0] >> 8, tail.T);
        uint32_t C = polmc_tail_count((uint32_t)(4 + M));
        uint32_t ti = (uint32_t)(((uint64_t)(v.v[1] >> 8) * C) >> 24);
        int idx[3];
        polmc_tail_image((uint32_t)(4 + M), ti, 0, -1, idx);
        double W = 16777216.0 / (tail.T[M] - tail.T[M + 1]) * (16777216.0 / polmc_tail_kt(ti, C));
        if (t.M != M || t.n != 4 + M || t.t != ti || t.idx[0] != idx[0] || t.idx[1] != idx[1] ||
            t.idx[2] != idx[2] || t.W != W || idx[0] > 0)
            bad++;
    }
    CHECK(bad == 0, "%d draws differ from the documented layout", bad);
    s.image_tail_ratio = 0;
    CHECK(polmc_scene_tail_ratio(&s) == polmc_tail_ratio_auto(&s), "q = 0 means auto");
    s.image_series = POLMC_SERIES_DETERMINISTIC;
    CHECK(polmc_tail_init(&tail, &s) == 0 && !tail.on, "deterministic: tail off");
    polmc_scene_free(&s);
}

/* ---- 2. unbiasedness at fixed emitter points ---------------------------------- */

typedef struct { double pol, sca; } pair;

/* Σ over the allowed images of order n from p (face f) to d. */
static pair order_sum(const polmc_scene *s, const double p[3], int f, const polmc_detector *d, int n)
{
    pair sum = { 0, 0 };
    double Np[3] = { 0, 0, 0 };
    int a = polmc_face_axis(f), sigma = polmc_face_side(f) ? -1 : 1;
    Np[a] = sigma;
    uint32_t C = polmc_tail_count((uint32_t)n);
    for (uint32_t t = 0; t < C; t++) {
        int idx[3];
        polmc_tail_image((uint32_t)n, t, a, sigma, idx);
        polmc_image_term x = polmc_image_chain_one(s, p, Np, d, idx[0], idx[1], idx[2]);
        sum.pol += x.pol;
        sum.sca += x.sca;
    }
    return sum;
}

typedef struct {
    double pol, sca, slack_pol, slack_sca;
} exact_tail;

/* Σ_{n > K} A_n, to order 60 or until the orders stop mattering; beyond 60
 * a geometric estimate of the rest, which is also the slack allowed. */
static exact_tail exact(const polmc_scene *s, const double p[3], int f, const polmc_detector *d,
                        int K)
{
    exact_tail e = { 0, 0, 0, 0 };
    pair hist[61];
    int n;
    for (n = K + 1; n <= 60; n++) {
        pair A = order_sum(s, p, f, d, n);
        hist[n] = A;
        e.pol += A.pol;
        e.sca += A.sca;
        if (n >= K + 4 && fabs(A.pol) < 1e-14 * fabs(e.pol) && fabs(A.sca) < 1e-14 * fabs(e.sca))
            return e;
    }
    n = 60;
    double rp = pow(hist[n].pol / hist[n - 6].pol, 1.0 / 6), rs = pow(hist[n].sca / hist[n - 6].sca, 1.0 / 6);
    double rem_p = rp < 1 ? hist[n].pol * rp / (1 - rp) : 0, rem_s = rs < 1 ? hist[n].sca * rs / (1 - rs) : 0;
    e.pol += rem_p;
    e.sca += rem_s;
    e.slack_pol = 0.5 * fabs(rem_p);
    e.slack_sca = 0.5 * fabs(rem_s);
    return e;
}

typedef struct { double s, ss; } acc;
static void acc_add(acc *a, double x) { a->s += x, a->ss += x * x; }
static double acc_se(const acc *a, double n)
{
    double m = a->s / n, v = (a->ss / n - m * m) / n;
    return v > 0 ? sqrt(v) : 0;
}

static void test_unbiased_fixed_points(void)
{
    struct { const char *label; double a; int model; int draws; } cases[] = {
        { "fresnel a=0.6", 0.6, POLMC_FRESNEL, 100000 },
        { "fresnel a=1", 1, POLMC_FRESNEL, 100000 },
        { "normalized a=0.6", 0.6, POLMC_FRESNEL_NORMALIZED, 100000 },
        { "normalized a=1", 1, POLMC_FRESNEL_NORMALIZED, 100000 },
    };
    struct { const char *name; double p[3]; int face; } points[] = {
        { "source centre", { 0.5, 0.5, 1 }, POLMC_CEILING },
        { "floor point", { 0.3, 0.6, 0 }, POLMC_FLOOR },
        { "wall point", { 0, 0.3, 0.4 }, POLMC_WALL_X0 },
    };
    const int K = 3, dets[] = { 0, 4, 7 };   /* x0.1, x0.5, x0.8 */
    double worst = 0;
    for (size_t c = 0; c < sizeof cases / sizeof *cases; c++) {
        polmc_scene s = fixture_paper_room(0.5, cases[c].a, 1.5, cases[c].model, 0.5);
        s.image_series = POLMC_SERIES_STOCHASTIC;
        s.image_order = K;
        polmc_tail tail;
        CHECK(polmc_tail_init(&tail, &s) == 0, "%s: tail init", cases[c].label);
        printf("%s: auto q = %.4f, table of %d\n", cases[c].label, tail.q, tail.len);
        for (size_t pi = 0; pi < sizeof points / sizeof *points; pi++) {
            const double *p = points[pi].p;
            int f = points[pi].face, ax = polmc_face_axis(f);
            double Np[3] = { 0, 0, 0 };
            Np[ax] = polmc_face_side(f) ? -1 : 1;
            acc mp[3], ms[3], md[3];
            memset(mp, 0, sizeof mp), memset(ms, 0, sizeof ms), memset(md, 0, sizeof md);
            int N = cases[c].draws;
            for (int h = 0; h < N; h++) {
                polmc_tail_sample t = polmc_tail_draw(&tail, K, 2024 + c, (uint64_t)h, (uint32_t)(pi + 1),
                                                      ax, polmc_face_side(f));
                for (int k = 0; k < 3; k++) {
                    polmc_image_term x = polmc_image_chain_one(&s, p, Np, &s.det[dets[k]], t.idx[0],
                                                               t.idx[1], t.idx[2]);
                    acc_add(&mp[k], t.W * x.pol);
                    acc_add(&ms[k], t.W * x.sca);
                    acc_add(&md[k], t.W * (x.pol - x.sca));
                }
            }
            for (int k = 0; k < 3; k++) {
                const polmc_detector *d = &s.det[dets[k]];
                exact_tail e = exact(&s, p, f, d, K);
                double m[3] = { mp[k].s / N, ms[k].s / N, md[k].s / N };
                double se[3] = { acc_se(&mp[k], N), acc_se(&ms[k], N), acc_se(&md[k], N) };
                double want[3] = { e.pol, e.sca, e.pol - e.sca };
                double slack[3] = { e.slack_pol, e.slack_sca, e.slack_pol + e.slack_sca };
                const char *what[3] = { "pol", "sca", "pol-sca" };
                for (int i = 0; i < 3; i++) {
                    double z = se[i] > 0 ? fabs(m[i] - want[i]) / se[i] : (m[i] == want[i] ? 0 : INFINITY);
                    if (fabs(m[i] - want[i]) > slack[i]) worst = fmax(worst, z);
                    CHECK(fabs(m[i] - want[i]) <= 4 * se[i] + slack[i],
                          "%s, %s -> %s, %s: sampled %.6e ± %.1e, exact %.6e (slack %.1e): %.2f SE",
                          cases[c].label, points[pi].name, d->name, what[i], m[i], se[i], want[i],
                          slack[i], z);
                }
                if (k == 1)
                    printf("  %s -> %s: pol %.5e ± %.1e (exact %.5e), sca %.5e ± %.1e (exact %.5e)\n",
                           points[pi].name, d->name, m[0], se[0], want[0], m[1], se[1], want[1]);
            }
        }
        polmc_scene_free(&s);
    }
    printf("fixed points: worst |sampled − exact| / SE = %.2f\n", worst);
}

/* ---- 3. the engine's wiring, history by history -------------------------------- */

typedef struct {
    const polmc_scene *s;
    const polmc_tail *tail;
    uint64_t seed, index;
    double *pol, *sca;   /* [ndet] the tail recomputed */
} wiring_ctx;

static void add_tail(wiring_ctx *c, const double p[3], int face, uint32_t event, double fp, double fs)
{
    const polmc_scene *s = c->s;
    if (fp == 0 && fs == 0) return;
    double Np[3];
    v3_face_normal(face, Np);
    polmc_tail_sample t = polmc_tail_draw(c->tail, s->image_order, c->seed, c->index, event,
                                          polmc_face_axis(face), polmc_face_side(face));
    for (int d = 0; d < s->ndet; d++) {
        polmc_image_term x = polmc_image_chain_one(s, p, Np, &s->det[d], t.idx[0], t.idx[1], t.idx[2]);
        c->pol[d] += fp * (t.W * x.pol);
        c->sca[d] += fs * (t.W * x.sca);
    }
}

static void wiring_hit(void *ctx, const polmc_hit *h)
{
    wiring_ctx *c = ctx;
    const polmc_material *m = &c->s->face[h->face];
    double kd = (1 - m->a) * m->rho_d / 3.14159265358979323846;
    if (h->event == 1)   /* the emission point: where the first flight started */
        add_tail(c, h->from, POLMC_CEILING, 0, c->s->source.flux / 3.14159265358979323846,
                 c->s->source.flux / 3.14159265358979323846);
    if (kd > 0) add_tail(c, h->x, h->face, (uint32_t)h->event, kd * h->S[0], kd * h->w);
}

static void test_wiring(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL_NORMALIZED, 0.5);
    const double pos[3][3] = { { 0.1, 0.5, 0 }, { 0.5, 0.5, 0 }, { 0, 0.4, 0.6 } };
    const double nrm[3][3] = { { 0, 0, 1 }, { 0, 0, 1 }, { 1, 0, 0 } };
    fixture_set_detectors(&s, 3, pos, nrm);
    s.image_series = POLMC_SERIES_STOCHASTIC;
    s.image_tail_ratio = polmc_tail_ratio_auto(&s);
    polmc_tail tail;
    polmc_tail_init(&tail, &s);
    int nch = polmc_nchan(s.ndet), bad = 0, nonzero = 0;
    double *xs = malloc((size_t)nch * sizeof *xs), *xd = malloc((size_t)nch * sizeof *xd);
    double pol[3], sca[3];
    for (uint64_t h = 0; h < 60; h++) {
        memset(pol, 0, sizeof pol), memset(sca, 0, sizeof sca);
        wiring_ctx c = { &s, &tail, 5, h, pol, sca };
        s.image_series = POLMC_SERIES_STOCHASTIC;
        polmc_reference_history_hook(&s, 5, h, xs, wiring_hit, &c);
        s.image_series = POLMC_SERIES_DETERMINISTIC;
        polmc_reference_history(&s, 5, h, xd);
        for (int d = 0; d < s.ndet; d++) {
            double kp = xs[polmc_chan_det(d, POLMC_D_IMGK_POL)], ks = xs[polmc_chan_det(d, POLMC_D_IMGK_SCA)];
            double ip = xs[polmc_chan_det(d, POLMC_D_IMG_POL)] - xd[polmc_chan_det(d, POLMC_D_IMG_POL)];
            double is = xs[polmc_chan_det(d, POLMC_D_IMG_SCA)] - xd[polmc_chan_det(d, POLMC_D_IMG_SCA)];
            double sc = fabs(xd[polmc_chan_det(d, POLMC_D_IMG_POL)]) + fabs(kp);
            nonzero += kp != 0;
            if (!check_rel(kp, pol[d], 1e-12, 1e-300) || !check_rel(ks, sca[d], 1e-12, 1e-300) ||
                fabs(ip - kp) > 1e-13 * sc || fabs(is - ks) > 1e-13 * sc)
                bad++;
            /* the walk itself is the same: direct and diffuse untouched */
            if (xs[polmc_chan_det(d, POLMC_D_DIRECT)] != xd[polmc_chan_det(d, POLMC_D_DIRECT)] ||
                xs[polmc_chan_det(d, POLMC_D_DIF_POL)] != xd[polmc_chan_det(d, POLMC_D_DIF_POL)])
                bad++;
        }
    }
    CHECK(bad == 0, "wiring: %d detector-histories whose tail is not the recomputed one", bad);
    CHECK(nonzero > 60, "wiring: only %d non-zero tails in 180 detector-histories", nonzero);
    free(xs);
    free(xd);
    polmc_scene_free(&s);
}

/* ---- 4. end to end ----------------------------------------------------------------- */

static void test_end_to_end(void)
{
    polmc_scene s = fixture_paper_room(0.5, 1, 1.5, POLMC_FRESNEL, 0);
    const double pos[3][3] = { { 0.1, 0.5, 0 }, { 0.5, 0.5, 0 }, { 0.8, 0.5, 0 } };
    const double nrm[3][3] = { { 0, 0, 1 }, { 0, 0, 1 }, { 0, 0, 1 } };
    fixture_set_detectors(&s, 3, pos, nrm);
    s.image_tail_ratio = polmc_tail_ratio_auto(&s);
    enum { N = 8000, NE = 3 };   /* estimators: stochastic K = 3, deterministic K = 8, K = 3 */
    int nch = polmc_nchan(s.ndet);
    double *x = malloc((size_t)nch * sizeof *x);
    /* per history, detector and estimator: the polarized and scalar totals */
    double *tp = malloc((size_t)N * 3 * NE * sizeof *tp), *ts = malloc((size_t)N * 3 * NE * sizeof *ts);
    const int series[NE] = { POLMC_SERIES_STOCHASTIC, POLMC_SERIES_DETERMINISTIC, POLMC_SERIES_DETERMINISTIC };
    const int order[NE] = { 3, 8, 3 };
    for (int h = 0; h < N; h++)
        for (int e = 0; e < NE; e++) {
            s.image_series = series[e], s.image_order = order[e];
            polmc_reference_history(&s, 77, (uint64_t)h, x);
            for (int d = 0; d < 3; d++) {
                tp[((size_t)h * 3 + d) * NE + e] = x[polmc_chan_det(d, POLMC_D_TOT_POL)];
                ts[((size_t)h * 3 + d) * NE + e] = x[polmc_chan_det(d, POLMC_D_TOT_SCA)];
            }
        }
    for (int d = 0; d < 3; d++) {
        double P = 0, S = 0;
        for (int h = 0; h < N; h++) P += tp[((size_t)h * 3 + d) * NE + 1], S += ts[((size_t)h * 3 + d) * NE + 1];
        P /= N, S /= N;
        /* paired differences against K = 8; Δ's linearised per history about
         * the reference's (P, S): z = (p_e − p_8)/S − (P/S²)(s_e − s_8), whose
         * mean is Δ_e − Δ_8 to first order and whose SE is that of the
         * difference (written with p − s to avoid the cancellation of
         * p/S − q·s/S when p ≈ s: z = ((p − s) + (1 − P/S)·s)/S, differenced) */
        double m[2][3], se[2][3];
        for (int e = 0; e < 3; e += 2) {
            acc ap = { 0, 0 }, as = { 0, 0 }, az = { 0, 0 };
            for (int h = 0; h < N; h++) {
                size_t i = ((size_t)h * 3 + d) * NE;
                double dpol = tp[i + e] - tp[i + 1], dsca = ts[i + e] - ts[i + 1];
                double ddif = (tp[i + e] - ts[i + e]) - (tp[i + 1] - ts[i + 1]);
                acc_add(&ap, dpol);
                acc_add(&as, dsca);
                acc_add(&az, (ddif + (1 - P / S) * dsca) / S);
            }
            int r = e / 2;
            m[r][0] = ap.s / N, m[r][1] = as.s / N, m[r][2] = az.s / N;
            se[r][0] = acc_se(&ap, N), se[r][1] = acc_se(&as, N), se[r][2] = acc_se(&az, N);
        }
        const char *name = s.det[d].name, *what[3] = { "E_pol", "E_sca", "delta" };
        for (int i = 0; i < 3; i++) {
            double z = se[0][i] > 0 ? fabs(m[0][i]) / se[0][i] : INFINITY;
            CHECK(z <= 4, "end to end %s %s: stochastic K=3 − deterministic K=8 = %.3e ± %.1e (%.2f SE)",
                  name, what[i], m[0][i], se[0][i], z);
        }
        /* the deterministic K = 3 is truncated: its E must be far off (else
         * this test could not tell a missing tail from a correct one); its Δ
         * is printed (the stochastic tail's noise in Δ is of the size of
         * the truncation at these N) */
        double z3p = fabs(m[1][0]) / fmax(se[0][0], 1e-300), z3s = fabs(m[1][1]) / fmax(se[0][1], 1e-300);
        CHECK(z3p > 10 && z3s > 10, "end to end %s: deterministic K=3 is only %.2f / %.2f SE off in E",
              name, z3p, z3s);
        printf("end to end %s: delta(K=8) = %.7e; stochastic K=3 − K=8: %.2e ± %.1e (%.2f SE); "
               "deterministic K=3 − K=8: %.2e (%.1f SE of the stochastic), E_pol %.0f SE off\n",
               name, P / S - 1, m[0][2], se[0][2], fabs(m[0][2]) / se[0][2], m[1][2],
               fabs(m[1][2]) / se[0][2], z3p);
    }
    free(x), free(tp), free(ts);
    polmc_scene_free(&s);
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(void)
{
    void (*const parts[])(void) = { test_counts_exhaustive, test_counts_boundaries, test_bijection,
                                    test_table, test_order_draw, test_draw_layout,
                                    test_unbiased_fixed_points, test_wiring, test_end_to_end };
    const char *names[] = { "counts", "boundaries", "bijection", "table", "order draw", "layout",
                            "fixed points", "wiring", "end to end" };
    for (size_t i = 0; i < sizeof parts / sizeof *parts; i++) {
        double t0 = now();
        parts[i]();
        printf("[%s: %.2f s]\n", names[i], now() - t0);
    }
    return check_finish("test_image_tail");
}
