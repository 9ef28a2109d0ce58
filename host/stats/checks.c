/* Statistical checks; see checks.h and METHOD §8.5. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "stats/checks.h"

const char *const polmc_check_names[POLMC_CK_N] = { "rse", "rse_trend", "vov", "vov_trend",
                                                    "fom", "batch_se", "tail" };

double polmc_tail_edge(int j)
{
    return ldexp(j % POLMC_TAIL_SUB ? 1.5 : 1.0, j / POLMC_TAIL_SUB);
}

/* ln P(bin j | X ≥ edge j0) for a Pareto tail of index a, P(X ≥ x) ∝ x^−a:
 * (u_j^−a − u_{j+1}^−a) with u = edge/edge_j0, the top bin open. */
static double bin_logp(int j, int j0, double a)
{
    double lu = log(polmc_tail_edge(j) / polmc_tail_edge(j0));
    if (j == POLMC_TAIL_BINS - 1) return -a * lu;
    double lv = log(polmc_tail_edge(j + 1) / polmc_tail_edge(j0));
    /* ln(e^{−a·lu} − e^{−a·lv}) = −a·lu + ln(1 − e^{−a(lv − lu)}) */
    return -a * lu + log(-expm1(-a * (lv - lu)));
}

static double loglik(const uint64_t *c, int j0, double a)
{
    double l = 0;
    for (int j = j0; j < POLMC_TAIL_BINS; j++)
        if (c[j]) l += (double)c[j] * bin_logp(j, j0, a);
    return l;
}

int polmc_tail_fit_size(double histories, int clustered)
{
    if (clustered) return POLMC_CK_TAIL_FIT;
    double n = floor(histories / POLMC_CK_TAIL_PER);
    return n < POLMC_CK_TAIL_FIT ? POLMC_CK_TAIL_FIT : n > POLMC_CK_TAIL_FIT_MAX ? POLMC_CK_TAIL_FIT_MAX : (int)n;
}

polmc_tail_fit polmc_tail_fit_counts(const uint64_t *c, int n_fit)
{
    polmc_tail_fit f = { NAN, NAN, 0, 0 };
    uint64_t above = 0;
    int j0 = 0;
    for (int j = POLMC_TAIL_BINS - 1; j >= 0; j--) {
        above += c[j];
        j0 = j;
        if (above >= (uint64_t)n_fit) break;
    }
    f.floor_bin = j0, f.n = above;
    if (above < POLMC_CK_TAIL_FEWEST) {
        f.n = 0;
        return f;
    }
    /* the likelihood of binned Pareto data is unimodal in a: golden-section
     * search in ln a over [1e-3, 100] */
    double lo = log(1e-3), hi = log(100.0), g = (sqrt(5.0) - 1) / 2;
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = loglik(c, j0, exp(x1)), f2 = loglik(c, j0, exp(x2));
    for (int it = 0; it < 200 && hi - lo > 1e-10; it++) {
        if (f1 < f2) {
            lo = x1, x1 = x2, f1 = f2;
            x2 = lo + g * (hi - lo), f2 = loglik(c, j0, exp(x2));
        } else {
            hi = x2, x2 = x1, f2 = f1;
            x1 = hi - g * (hi - lo), f1 = loglik(c, j0, exp(x1));
        }
    }
    /* (n−1)/n: the maximum-likelihood index of n Pareto scores is biased
     * up by the factor n/(n−1) (exactly so for unbinned scores above a known floor) */
    double a = exp((lo + hi) / 2) * ((double)above - 1) / (double)above;
    f.slope = 1 + a;
    if (f.slope >= POLMC_CK_TAIL_CAP) {
        f.slope = POLMC_CK_TAIL_CAP;
        return f;
    }
    /* the observed information, by a central second difference */
    double h = 1e-3 * a;
    double d2 = (loglik(c, j0, a + h) - 2 * loglik(c, j0, a) + loglik(c, j0, a - h)) / (h * h);
    f.se = d2 < 0 ? 1 / sqrt(-d2) : NAN;
    return f;
}

/* Q(s, x) by the series of P for x < s + 1 and Legendre's continued
 * fraction (modified Lentz) above, as in Numerical Recipes' gammq. */
double polmc_gamma_q(double s, double x)
{
    if (!(s > 0) || !(x >= 0)) return NAN;
    if (x == 0) return 1;
    double lpre = s * log(x) - x - lgamma(s);
    if (x < s + 1) {
        double term = 1 / s, sum = term;
        for (int k = 1; k < 1000 && fabs(term) > 1e-17 * sum; k++) {
            term *= x / (s + k);
            sum += term;
        }
        return 1 - sum * exp(lpre);
    }
    const double tiny = 1e-300;
    double b = x + 1 - s, c = 1 / tiny, d = 1 / b, h = d;
    for (int i = 1; i < 1000; i++) {
        double an = -i * (i - s);
        b += 2;
        d = an * d + b;
        if (fabs(d) < tiny) d = tiny;
        c = b + an / c;
        if (fabs(c) < tiny) c = tiny;
        d = 1 / d;
        double del = d * c;
        h *= del;
        if (fabs(del - 1) < 1e-16) break;
    }
    return exp(lpre) * h;
}

double polmc_tail_p_value(polmc_tail_fit f)
{
    if (f.n == 0 || !isfinite(f.slope)) return NAN;
    if (f.slope >= POLMC_CK_TAIL_CAP) return 1;
    double n = (double)f.n, a = (f.slope - 1) * n / (n - 1);
    double a0 = POLMC_CK_TAIL_MIN - 1;
    return polmc_gamma_q(n, a0 * n / a);
}

/* (R, F = 1/(R²N)) of sums s1, s2 over n histories; R NaN where E = 0. */
static void rse_of(double s1, double s2, double n, double *R, double *F)
{
    double m = s1 / n, v = s2 / n - m * m;
    if (v < 0) v = 0;
    *R = m != 0 ? sqrt(v / n) / fabs(m) : NAN;
    *F = v > 0 ? m * m / v : INFINITY;
}

/* VOV from the first nb batches: the batch-means variance of their
 * variances s²_b (weighted by n_b, centred on their weighted mean),
 * relative to s⁴.  NaN with fewer than POLMC_BATCH_MIN batches. */
static double vov_of(const polmc_batches *b, int nb, int c1, int c2)
{
    if (nb < POLMC_BATCH_MIN) return NAN;
    double N = 0;
    for (int k = 0; k < nb; k++) N += (double)b->n[k];
    double th[POLMC_BATCH_CAP], mean = 0;
    for (int k = 0; k < nb; k++) {
        const double *row = b->sum + (size_t)k * (size_t)b->nchan;
        double n = (double)b->n[k], m = row[c1] / n;
        th[k] = row[c2] / n - m * m;
        mean += n / N * th[k];
    }
    if (!(mean > 0)) return NAN;
    double acc = 0;
    for (int k = 0; k < nb; k++) {
        double w = (double)b->n[k] / N * (th[k] - mean);
        acc += w * w;
    }
    return acc * nb / (nb - 1) / (mean * mean);
}

/* The batch-means SE of the mean over the first nb batches, relative to
 * the per-history SE of the same histories. */
static double batch_ratio_of(const polmc_batches *b, int nb, int c1, int c2)
{
    double N = 0, S1 = 0, S2 = 0;
    for (int k = 0; k < nb; k++) {
        const double *row = b->sum + (size_t)k * (size_t)b->nchan;
        N += (double)b->n[k], S1 += row[c1], S2 += row[c2];
    }
    double m = S1 / N, v = S2 / N - m * m;
    if (!(v > 0)) return NAN;
    double acc = 0;
    for (int k = 0; k < nb; k++) {
        const double *row = b->sum + (size_t)k * (size_t)b->nchan;
        double w = (double)b->n[k] / N * (row[c1] / (double)b->n[k] - m);
        acc += w * w;
    }
    return sqrt(acc * nb / (nb - 1)) / sqrt(v / N);
}

int polmc_checks_applicable(const polmc_batches *b)
{
    return b && b->nbatch >= 2 * POLMC_BATCH_MIN;
}

/* The trends over the last half of the checkpoints (the batch boundaries
 * with N_k ≥ N/2). */
static void trends(const polmc_batches *b, int c1, int c2, polmc_check_row *q)
{
    int nb = b->nbatch;
    double N = 0;
    for (int k = 0; k < nb; k++) N += (double)b->n[k];
    double n = 0, s1 = 0, s2 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, Fend = NAN, Rend = NAN;
    double F[POLMC_BATCH_CAP];
    int m = 0, ok = 1, half = -1;
    for (int k = 0; k < nb; k++) {
        const double *row = b->sum + (size_t)k * (size_t)b->nchan;
        n += (double)b->n[k], s1 += row[c1], s2 += row[c2];
        if (n < N / 2) continue;
        if (half < 0) half = k + 1;
        double R, f;
        rse_of(s1, s2, n, &R, &f);
        if (!(R > 0) || !isfinite(R) || !isfinite(f)) ok = 0;
        if (!ok) continue;
        double x = log(n), y = log(R);
        sx += x, sy += y, sxx += x * x, sxy += x * y;
        F[m++] = f;
        Fend = f, Rend = R;
    }
    if (ok && m >= 4) {
        double den = m * sxx - sx * sx;
        q->rse_slope = den > 0 ? (m * sxy - sx * sy) / den : NAN;
    }
    q->vov = vov_of(b, nb, c1, c2);
    if (half >= POLMC_BATCH_MIN && half < nb) q->vov_half = vov_of(b, half, c1, c2);
    if (ok && m >= 4 && isfinite(q->vov)) {
        double spread = 0;
        for (int k = 0; k < m; k++) spread = fmax(spread, fabs(F[k] / Fend - 1));
        q->fom_spread = spread;
        q->fom_tol = fmax(0.05, 3 * sqrt(q->vov) + 4 * Rend);
    }
    q->batch_ratio = batch_ratio_of(b, nb, c1, c2);
    q->batch_tol = 5 / sqrt(2.0 * (nb - 1));
}

static signed char pass_if(int applicable, int ok)
{
    return applicable ? (ok ? POLMC_CK_PASS : POLMC_CK_FAIL) : POLMC_CK_NA;
}

/* The distance to the nearest face whose plane the detector is not on. */
static double wall_distance(const polmc_scene *s, const polmc_detector *d, int *face)
{
    double h = INFINITY;
    *face = -1;
    for (int f = 0; f < POLMC_NFACES; f++) {
        int k = polmc_face_axis(f);
        double dist = polmc_face_side(f) ? s->size[k] - d->pos[k] : d->pos[k];
        if (dist > 0 && dist < h) h = dist, *face = f;
    }
    return h;
}

static void check_row(const polmc_scene *s, const polmc_tally *t, const polmc_batches *b,
                      double seconds, int d, int row, polmc_check_row *q)
{
    int ch = polmc_chan_det(d, row ? POLMC_D_TOT_SCA : POLMC_D_TOT_POL);
    for (int k = 0; k < POLMC_CK_N; k++) q->status[k] = POLMC_CK_NA;
    q->rse_slope = q->vov = q->vov_half = q->fom = q->fom_spread = q->fom_tol = NAN;
    q->batch_ratio = q->batch_tol = q->tail_floor = NAN;
    q->tail_p = q->tail_alpha = q->rse_slope_tol = NAN;
    q->tail = (polmc_tail_fit){ NAN, NAN, 0, 0 };
    double N = (double)t->histories, F;
    q->mean = N > 0 ? t->sum[ch] / N : 0;
    rse_of(t->sum[ch], t->sumsq[ch], N, &q->rse, &F);
    q->fom_per_history = F;
    q->n_eff = t->sumsq[ch] > 0 ? t->sum[ch] * t->sum[ch] / t->sumsq[ch] : 0;
    if (!(N > 0) || q->mean == 0) return;   /* no light: nothing to check */
    if (q->rse * sqrt(N) < POLMC_CK_EXACT_SPREAD) return;   /* exact: nothing to check either */
    q->fom = seconds > 0 && q->rse > 0 ? 1 / (q->rse * q->rse * seconds) : NAN;
    q->status[POLMC_CK_RSE] = pass_if(1, q->rse <= POLMC_CK_RSE_MAX);
    if (b && b->nbatch >= POLMC_BATCH_MIN) {
        int c2 = polmc_batch_sq(b, d, row);
        trends(b, ch, c2, q);
        q->rse_slope_tol = isfinite(q->fom_tol) ? fmax(0.25, q->fom_tol / (2 * log(2.0))) : 0.25;
        q->status[POLMC_CK_RSE_TREND] =
            pass_if(isfinite(q->rse_slope), fabs(q->rse_slope + 0.5) <= q->rse_slope_tol);
        q->status[POLMC_CK_VOV] = pass_if(isfinite(q->vov), q->vov <= POLMC_CK_VOV_MAX);
        q->status[POLMC_CK_VOV_TREND] =
            pass_if(isfinite(q->vov) && isfinite(q->vov_half),
                    q->vov <= POLMC_CK_VOV_TREND_FLOOR || q->vov <= 2 * q->vov_half);
        q->status[POLMC_CK_FOM] = pass_if(isfinite(q->fom_spread), q->fom_spread <= q->fom_tol);
        q->status[POLMC_CK_BATCH_SE] =
            pass_if(isfinite(q->batch_ratio), fabs(q->batch_ratio - 1) <= q->batch_tol);
    }
    if (t->tail && t->tail_exp && t->tail_exp[d] != POLMC_TAIL_OFF) {
        int face;
        int clustered = s->near_wall_radius > 0 && wall_distance(s, &s->det[d], &face) < s->near_wall_radius;
        q->tail = polmc_tail_fit_counts(t->tail + ((size_t)d * POLMC_TAIL_ROWS + (size_t)row) *
                                                      POLMC_TAIL_BINS,
                                        polmc_tail_fit_size(N, clustered));
        if (q->tail.n)
            q->tail_floor = s->source.flux * ldexp(polmc_tail_edge(q->tail.floor_bin), t->tail_exp[d]);
        q->tail_p = polmc_tail_p_value(q->tail);
        q->tail_alpha = POLMC_CK_ALARM_RATE / (2.0 * (s->ndet > 0 ? s->ndet : 1));
        q->status[POLMC_CK_TAIL] = pass_if(q->tail.n > 0, !(q->tail_p < q->tail_alpha));
    }
}

void polmc_checks_compute(const polmc_scene *s, const polmc_tally *t, const polmc_batches *b,
                          double seconds, polmc_det_checks *c)
{
    for (int d = 0; d < s->ndet; d++) {
        polmc_det_checks *o = &c[d];
        memset(o, 0, sizeof *o);
        for (int row = 0; row < 2; row++) check_row(s, t, b, seconds, d, row, &o->q[row]);
        o->passed = 1;
        for (int row = 0; row < 2; row++)
            for (int k = 0; k < POLMC_CK_N; k++)
                if (o->q[row].status[k] == POLMC_CK_FAIL) o->passed = 0;
        o->wall_distance = wall_distance(s, &s->det[d], &o->wall_face);
        if (o->passed) continue;
        if (o->wall_distance < POLMC_CK_NEAR_WALL && !(s->near_wall_radius > 0))
            o->causes |= POLMC_CAUSE_NEAR_WALL;
        if (fmin(o->q[0].n_eff, o->q[1].n_eff) < POLMC_CK_FEW) o->causes |= POLMC_CAUSE_FEW;
    }
}

int polmc_checks_failed(const polmc_det_checks *c, int ndet)
{
    int n = 0;
    for (int d = 0; d < ndet; d++) n += !c[d].passed;
    return n;
}
