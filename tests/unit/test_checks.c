/* The statistical checks (host/stats/checks.h, METHOD §8.5) on per-history scores
 * drawn from distributions with known answers, fed through the tally and
 * batch code the engines' runs use.
 *
 * 1. VOV: R = 300 replicates of N = 32768 iid scores in 32 batches.  For an
 *    exponential score the true VOV is (μ4/σ⁴ − 1)/N = 8/N, for a uniform one
 *    0.8/N; the mean of the batch estimate over the replicates must match
 *    within 4 of its standard errors (chance failure 6e-5 each).
 *    (Measured over 3000 replicates: the uniform's estimate is 1.3 % high,
 *    2.9 of those SEs; over 300 that is 0.9 SE.)
 * 2. False alarms: on those exponential runs no check may fail.  Over 5000
 *    replicates (POLMC_TEST_CHECKS_R=5000) none did: the largest values seen
 *    were 0.62 of the FOM bound, |RSE slope + 0.5| = 0.032 (bound 0.25) and a
 *    VOV ratio of 2.6 at VOV ~ 2e-4 (bound: 2, above 0.01 only).  A true
 *    rate of 1e-3 would fail this 26 % of the time, 1e-4 3 %.
 * 3. An infinite variance (Pareto index 1.5, pdf ∝ x^−2.5), 131072 scores
 *    (the tail fit's full 200): at least 85 % of the replicates must fail
 *    some check (measured: 99 %, the tail check alone 96 %; at 32768 scores,
 *    a fit of 65, 78 %: a short run can only say less).
 * 4. The tail fit: Pareto pdf slopes 2.5, 3 and 4.5, 10^5 scores binned by
 *    the rule of polmc/tail_bins.h (written here from that header's
 *    comment, not taken from an engine) above τ = 1, the fit over the 200
 *    largest (polmc_tail_fit_size): the mean slope over 200 replicates
 *    within 4 SE + 3 % of the truth (the 3 %: the fit's small-sample bias,
 *    from a floor chosen by the counts themselves), the fit's own SE within
 *    25 % of the replicates' spread; the tail check (p below 1 %/2, one
 *    detector's two rows) failing for 2.5 in ≥ 85 % of them (measured
 *    96.5 %), never for 4.5; at the boundary, slope 3, the p-value is
 *    uniform: p < 0.05 in 10 ± 4·3.1 of 200 (measured 7; p < 0.005 in 1).
 *    A bounded score (uniform) reports the capped slope 10, p = 1.  The
 *    incomplete gamma function against its finite sum for integer s.
 * 5. The bin edges and the fit's bookkeeping, exactly.
 * Fixed seeds. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "stats/batch.h"
#include "check.h"
#include "stats/checks.h"
#include "splitmix.h"

static uint64_t rng_state = 0x2545F4914F6CDD1Dull;
static double uniform(void) { return splitmix_uniform_open(&rng_state); }

enum { EXPONENTIAL, UNIFORM, PARETO15, PARETO2, PARETO35, CONSTANT, NEARLY_CONSTANT };

static double draw(int kind)
{
    double u = uniform();
    switch (kind) {
    case EXPONENTIAL: return -log(u);
    case UNIFORM: return u;
    case PARETO15: return pow(u, -1 / 1.5);
    case PARETO2: return pow(u, -0.5);
    /* a point luminaire's direct light, exact but for the float kernel's
     * rounding (relative 2^-24), and a score that spreads by 1 % */
    case CONSTANT: return 33.07 * (1 + 0x1p-24 * (2 * u - 1));
    case NEARLY_CONSTANT: return 33.07 * (1 + 0.01 * (2 * u - 1));
    default: return pow(u, -1 / 3.5);
    }
}

/* The bin of x ≥ τ = 2^e by tail_bins.h's rule; -1 below τ. */
static int tail_bin(double x, int e)
{
    int ex;
    double m = frexp(x, &ex);   /* x = m·2^ex, m in [0.5, 1) */
    int o = ex - 1 - e;         /* floor(log2 x) − e */
    if (o < 0) return -1;
    int j = POLMC_TAIL_SUB * o + (2 * m >= 1.5);
    return j < POLMC_TAIL_BINS ? j : POLMC_TAIL_BINS - 1;
}

/* One run of n histories of one detector scoring draw(kind) in both totals,
 * batched as host/scale/runner.c does, the tail counted by the tally above τ = 1. */
static void run(int kind, uint64_t n, polmc_tally *t, polmc_batches *b, polmc_det_checks *c,
                const polmc_scene *s)
{
    polmc_tally_zero(t);
    t->tail_exp[0] = 0;
    polmc_batches_init(b, 1, n / 32);
    double *x = calloc((size_t)t->nchan, sizeof *x);
    for (uint64_t h = 0; h < n; h++) {
        double v = draw(kind);
        x[polmc_chan_det(0, POLMC_D_TOT_POL)] = v;
        x[polmc_chan_det(0, POLMC_D_TOT_SCA)] = v;
        polmc_tally_add_history(t, x, 1);
        polmc_batches_update(b, t);
    }
    polmc_batches_finish(b, t);
    polmc_checks_compute(s, t, b, 1.0, c);
    free(x);
}

static void mean_sd(const double *v, int n, double *m, double *sd)
{
    double a = 0, q = 0;
    for (int i = 0; i < n; i++) a += v[i];
    a /= n;
    for (int i = 0; i < n; i++) q += (v[i] - a) * (v[i] - a);
    *m = a, *sd = sqrt(q / (n - 1));
}

static void test_vov_and_alarms(const polmc_scene *s)
{
    /* POLMC_TEST_CHECKS_R: more replicates, to measure the rates better */
    const char *env = getenv("POLMC_TEST_CHECKS_R");
    int R = env ? atoi(env) : 300;
    if (R < 300) R = 300;
    const uint64_t N = 32768;
    polmc_tally t;
    polmc_tally_init(&t, 1);
    polmc_batches b;
    polmc_det_checks c;
    double *v = malloc((size_t)R * sizeof *v);
    int kinds[2] = { EXPONENTIAL, UNIFORM };
    double truth[2] = { 8.0 / 32768, 0.8 / 32768 };
    for (int k = 0; k < 2; k++) {
        int fails[POLMC_CK_N] = { 0 }, any = 0;
        for (int r = 0; r < R; r++) {
            run(kinds[k], N, &t, &b, &c, s);
            v[r] = c.q[0].vov;
            for (int i = 0; i < POLMC_CK_N; i++) fails[i] += c.q[0].status[i] == POLMC_CK_FAIL;
            any += !c.passed;
            polmc_batches_free(&b);
        }
        double m, sd;
        mean_sd(v, R, &m, &sd);
        printf("%s: VOV %.4g ± %.2g (truth %.4g), replicate sd %.2g; failures of %d:",
               k ? "uniform" : "exponential", m, sd / sqrt(R), truth[k], sd, R);
        for (int i = 0; i < POLMC_CK_N; i++) printf(" %s %d", polmc_check_names[i], fails[i]);
        printf(", any %d\n", any);
        CHECK(fabs(m - truth[k]) <= 4 * sd / sqrt(R), "VOV %.4g ± %.2g, truth %.4g", m, sd / sqrt(R),
              truth[k]);
        if (kinds[k] == EXPONENTIAL)
            for (int i = 0; i < POLMC_CK_N; i++)
                CHECK(fails[i] == 0, "%s failed %d of %d well-behaved runs", polmc_check_names[i],
                      fails[i], R);
    }
    int failed = 0, pf[POLMC_CK_N] = { 0 };
    for (int r = 0; r < 100; r++) {
        run(PARETO15, 4 * N, &t, &b, &c, s);
        failed += !c.passed;
        for (int i = 0; i < POLMC_CK_N; i++) pf[i] += c.q[0].status[i] == POLMC_CK_FAIL;
        polmc_batches_free(&b);
    }
    free(v);
    printf("Pareto 1.5: %d of 100 runs fail a check:", failed);
    for (int i = 0; i < POLMC_CK_N; i++) printf(" %s %d", polmc_check_names[i], pf[i]);
    printf("\n");
    CHECK(failed >= 85, "an infinite variance failed the checks in only %d of 100 runs", failed);
    polmc_tally_free(&t);
}

static void test_tail_fit(void)
{
    enum { R = 200 };
    const int n = 100000, n_fit = polmc_tail_fit_size(n, 0);
    const double alpha = POLMC_CK_ALARM_RATE / 2;   /* one detector, two rows */
    static double sl[R], se[R];
    int kinds[3] = { PARETO15, PARETO2, PARETO35 };
    double truth[3] = { 2.5, 3.0, 4.5 };
    CHECK(n_fit == POLMC_CK_TAIL_FIT_MAX && polmc_tail_fit_size(n, 1) == POLMC_CK_TAIL_FIT &&
              polmc_tail_fit_size(1e4, 0) == POLMC_CK_TAIL_FIT && polmc_tail_fit_size(5e4, 0) == 100,
          "fit sizes");
    for (int k = 0; k < 3; k++) {
        int fail = 0, below05 = 0;
        for (int r = 0; r < R; r++) {
            uint64_t c[POLMC_TAIL_BINS] = { 0 };
            for (int i = 0; i < n; i++) c[tail_bin(draw(kinds[k]), 0)]++;
            polmc_tail_fit f = polmc_tail_fit_counts(c, n_fit);
            sl[r] = f.slope, se[r] = f.se;
            double p = polmc_tail_p_value(f);
            fail += p < alpha;
            below05 += p < 0.05;
        }
        double m, sd, mse, sdse;
        mean_sd(sl, R, &m, &sd);
        mean_sd(se, R, &mse, &sdse);
        printf("Pareto pdf slope %.1f: fitted %.4f ± %.3f from %d scores, replicate sd %.3f, fit SE %.3f; "
               "p < 0.05 in %d, tail check fails %d of %d\n",
               truth[k], m, sd / sqrt(R), n_fit, sd, mse, below05, fail, R);
        CHECK(fabs(m - truth[k]) <= 4 * sd / sqrt(R) + 0.03 * truth[k], "slope %.4f ± %.3f, truth %.1f", m, sd / sqrt(R),
              truth[k]);
        CHECK(fabs(mse / sd - 1) <= 0.25, "fit SE %.3f against the spread %.3f", mse, sd);
        if (truth[k] < POLMC_CK_TAIL_MIN) CHECK(fail >= R * 85 / 100, "heavy tail passed: %d fails", fail);
        else if (truth[k] == POLMC_CK_TAIL_MIN)
            /* at the boundary p is uniform: 10 of 200 below 0.05 expected,
             * SD 3.1; 4 SD either way fails by chance 6e-5 of the time */
            CHECK(abs(below05 - R / 20) <= 4 * sqrt(R * 0.05 * 0.95), "p < 0.05 in %d of %d at slope 3", below05, R);
        else CHECK(fail == 0, "light tail failed %d times", fail);
    }
    uint64_t c[POLMC_TAIL_BINS] = { 0 };
    for (int i = 0; i < n; i++) {
        int j = tail_bin(1 + 3 * uniform(), 0);   /* bounded: [1, 4) */
        c[j]++;
    }
    polmc_tail_fit f = polmc_tail_fit_counts(c, n_fit);
    CHECK(f.slope == POLMC_CK_TAIL_CAP && polmc_tail_p_value(f) == 1, "a bounded score: slope %g", f.slope);
    /* Q(s, x) for integer s is e^−x Σ_{k<s} x^k/k! */
    double worst = 0;
    for (int si = 1; si <= 200; si += 7)
        for (double x = 0.5; x < 400; x *= 1.7) {
            double sum = 0, term = 1;
            for (int k = 0; k < si; k++) sum += term, term *= x / (k + 1);
            double q = exp(-x) * sum, g = polmc_gamma_q(si, x);
            if (q > 1e-250) worst = fmax(worst, fabs(g / q - 1));
        }
    CHECK(worst < 1e-10, "Q(s, x) off by %.2g relative", worst);
}

static void test_bookkeeping(void)
{
    CHECK(polmc_tail_edge(0) == 1 && polmc_tail_edge(1) == 1.5 && polmc_tail_edge(2) == 2 &&
              polmc_tail_edge(3) == 3 && polmc_tail_edge(63) == 1.5 * 0x1p31,
          "tail edges");
    CHECK(tail_bin(1, 0) == 0 && tail_bin(nextafter(1.5, 0), 0) == 0 && tail_bin(1.5, 0) == 1 &&
              tail_bin(nextafter(1, 0), 0) == -1 && tail_bin(0x1p40, 0) == POLMC_TAIL_BINS - 1 &&
              tail_bin(4, 1) == 2,
          "the test's own binning");
    uint64_t c[POLMC_TAIL_BINS] = { 0 };
    c[5] = 24;
    polmc_tail_fit f = polmc_tail_fit_counts(c, POLMC_CK_TAIL_FIT);
    CHECK(f.n == 0 && isnan(f.slope), "24 scores: n/a (n %llu)", (unsigned long long)f.n);
    c[3] = 1000, c[7] = 20, c[9] = 10;
    f = polmc_tail_fit_counts(c, POLMC_CK_TAIL_FIT);
    /* from the top: 10 (bin 9), 30 (bin 7) ≥ POLMC_CK_TAIL_FIT: the fit starts at bin 7 */
    CHECK(f.floor_bin == 7 && f.n == 30, "floor bin %d, n %llu", f.floor_bin, (unsigned long long)f.n);
}

/* A score the same in every history to rounding is exact: every check n/a
 * (none can fail); one that spreads by 1 % is checked as usual. */
static void test_exact_scores(const polmc_scene *s)
{
    polmc_tally t;
    polmc_batches b;
    polmc_det_checks c;
    polmc_tally_init(&t, 1);
    run(CONSTANT, 32000, &t, &b, &c, s);
    int applied = 0;
    for (int k = 0; k < POLMC_CK_N; k++) applied += c.q[0].status[k] != POLMC_CK_NA;
    CHECK(applied == 0 && c.passed, "a constant score: %d checks applied", applied);
    polmc_batches_free(&b);
    run(NEARLY_CONSTANT, 32000, &t, &b, &c, s);
    CHECK(c.q[0].status[POLMC_CK_RSE] == POLMC_CK_PASS && c.q[0].status[POLMC_CK_BATCH_SE] != POLMC_CK_NA,
          "a score spread by 1 %%: the checks were not applied");
    polmc_batches_free(&b);
    polmc_tally_free(&t);
}

int main(void)
{
    polmc_scene s;
    memset(&s, 0, sizeof s);
    polmc_detector det;
    memset(&det, 0, sizeof det);
    s.size[0] = s.size[1] = s.size[2] = 1;
    det.pos[0] = det.pos[1] = det.pos[2] = 0.5;
    s.ndet = 1, s.det = &det, s.source.flux = 1;
    test_bookkeeping();
    test_tail_fit();
    test_vov_and_alarms(&s);
    test_exact_scores(&s);
    return check_finish("test_checks");
}
