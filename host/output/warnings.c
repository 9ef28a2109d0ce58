/* The warnings of a run (the statistical checks, the truncated
 * deterministic series) on stderr; see report.h. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "stats/checks.h"
#include "output/report.h"


/* What failed at detector d, one phrase per failed check (the polarized
 * total's value, or the scalar's where only that one fails), and the cause
 * where it is known. */
static void checks_failures(char *b, size_t n, const polmc_scene *s, const polmc_det_checks *c)
{
    size_t at = 0;
    b[0] = 0;
#define PUT(...) do { if (at < n) at += (size_t)snprintf(b + at, n - at, __VA_ARGS__); } while (0)
    for (int k = 0; k < POLMC_CK_N; k++) {
        int row = c->q[0].status[k] == POLMC_CK_FAIL ? 0 : (c->q[1].status[k] == POLMC_CK_FAIL ? 1 : -1);
        if (row < 0) continue;
        const polmc_check_row *q = &c->q[row];
        PUT("%s", at ? ", " : "");
        switch (k) {
        case POLMC_CK_RSE: PUT("RSE %.3g > %.3g", q->rse, POLMC_CK_RSE_MAX); break;
        case POLMC_CK_RSE_TREND: PUT("RSE falls as N^%.2f, not N^-0.5 +- %.2f", q->rse_slope, q->rse_slope_tol); break;
        case POLMC_CK_VOV: PUT("VOV %.3g > %.3g", q->vov, POLMC_CK_VOV_MAX); break;
        case POLMC_CK_VOV_TREND: PUT("VOV rose %.3g -> %.3g over the last half", q->vov_half, q->vov); break;
        case POLMC_CK_FOM: PUT("FOM varies by %.0f %% (> %.0f %%)", 100 * q->fom_spread, 100 * q->fom_tol); break;
        case POLMC_CK_BATCH_SE: PUT("batch SE / SE = %.3g", q->batch_ratio); break;
        case POLMC_CK_TAIL:
            PUT("tail slope %.2f +- %.2f, below %.0f (p = %.1e)", q->tail.slope, q->tail.se, POLMC_CK_TAIL_MIN, q->tail_p);
            break;
        }
        if (row == 1) PUT(" (scalar)");
    }
    if (c->causes & POLMC_CAUSE_NEAR_WALL)
        PUT("; likely cause: %.3g m from the %s face without estimator.near_wall_radius "
            "(docs/USER_GUIDE.md, \"Near walls\")", c->wall_distance, polmc_face_names[c->wall_face]);
    if (c->causes & POLMC_CAUSE_FEW)
        PUT("; likely cause: only ~%.0f effective histories ((sum x)^2/sum x^2): run longer",
            fmin(c->q[0].n_eff, c->q[1].n_eff));
#undef PUT
    (void)s;
}

/* The statistical checks (host/stats/checks.h): one line per failing detector, at
 * most a few, then a count. */
static void report_check_warnings(FILE *err, const polmc_scene *s, const polmc_results *r)
{
    if (r->target_met_checks_failed)
        fprintf(err, "polmc: warning: the SE target was met, but the statistical checks did not pass; "
                     "stopped by the %s with the SE target met alone\n",
                strcmp(r->stop_reason, "time_limit") == 0 ? "time limit"
                : strcmp(r->stop_reason, "interrupted") == 0 ? "interruption" : "history count");
    if (!r->checks) return;
    int nf = polmc_checks_failed(r->checks, s->ndet), nfew = 0;
    if (nf == 0) return;
    for (int d = 0; d < s->ndet; d++) nfew += !r->checks[d].passed && (r->checks[d].causes & POLMC_CAUSE_FEW);
    /* A detector that few histories reach is not shown to be wrong: its
     * checks have too little to judge from, and the words say so. */
    if (nf > nfew)
        fprintf(err, "polmc: warning: the statistical checks fail at %d of %d detector%s: their error "
                     "bars may be too small (METHOD §8.5; the JSON's \"checks\" hold every value)\n",
                nf - nfew, s->ndet, s->ndet == 1 ? "" : "s");
    if (nfew)
        fprintf(err, "polmc: warning: not yet enough histories to judge the error bars at %d of %d "
                     "detector%s (fewer than %d effective histories reach %s): run longer\n",
                nfew, s->ndet, s->ndet == 1 ? "" : "s", POLMC_CK_FEW, nfew == 1 ? "it" : "each");
    enum { SHOWN = 8 };
    int shown = 0;
    for (int d = 0; d < s->ndet && shown < SHOWN; d++) {
        if (r->checks[d].passed) continue;
        char b[1024];
        checks_failures(b, sizeof b, s, &r->checks[d]);
        fprintf(err, "polmc: warning:   %s: %s\n", s->det[d].name, b);
        shown++;
    }
    if (nf > shown) fprintf(err, "polmc: warning:   ... and %d more\n", nf - shown);
}

void polmc_report_warnings(FILE *err, const polmc_scene *s, const polmc_results *r)
{
    report_check_warnings(err, s, r);
    if (!polmc_scene_has_specular(s) || s->image_series != POLMC_SERIES_DETERMINISTIC ||
        r->ndet == 0)
        return;
    int K = s->image_order, w = r->delta_truncation_worst;
    if (r->image_truncation_share > POLMC_E_TRUNCATION_WARN)
        fprintf(err, "polmc: warning: E is truncated: order %d is %.2e of E; raise "
                     "estimator.image_order or set estimator.image_series=stochastic\n",
                K, r->image_truncation_share);
    if (r->delta_truncation_over_se > POLMC_DELTA_TRUNCATION_WARN)
        fprintf(err, "polmc: warning: delta is truncated: order %d's part of it is %.3g SE(delta) "
                     "at %s; raise estimator.image_order or set estimator.image_series=stochastic\n",
                K, r->delta_truncation_over_se, s->det[w].name);
}
