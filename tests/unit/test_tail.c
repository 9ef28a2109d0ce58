/* The high-score tail (METHOD §8.4, include/polmc/tail_bins.h) on the host:
 * polmc_tail_bin at the exact bin edges (2^e, 1.5·2^e, the doubles just
 * below them, the clamp, a threshold that is off, NaN and infinity), and
 * polmc_tail_thresholds on scenes whose a-priori mean is known (the paper's
 * room; a point source over a black room: the direct term alone, in closed
 * form; no light at all; a room so large that 2^e is no normal float).
 * Deterministic. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "fixture.h"
#include "physics/tail.h"

static void test_bins(void)
{
    const int es[] = { 0, -3, 7, -126, 127 };
    for (size_t k = 0; k < sizeof es / sizeof *es; k++) {
        int e = es[k];
        double t = ldexp(1.0, e);
        struct { double x; int j; } c[] = {
            { t, 0 },
            { nextafter(t, 0), -1 },
            { 1.5 * t, 1 },
            { nextafter(1.5 * t, 0), 0 },
            { 2 * t, 2 },
            { nextafter(2 * t, 0), 1 },
            { 3 * t, 3 },
            { nextafter(3 * t, 0), 2 },
            { ldexp(1.5, e + 31), 63 },
            { nextafter(ldexp(1.5, e + 31), 0), 62 },
            { ldexp(1.0, e + 31), 62 },
            { ldexp(1.0, e + 32), 63 },   /* the clamp: bin 64 and above */
            { ldexp(1.0, e + 600), 63 },
            { INFINITY, 63 },
            { NAN, -1 },
            { -t, -1 },
            { 0, -1 },
        };
        for (size_t i = 0; i < sizeof c / sizeof *c; i++) {
            int j = polmc_tail_bin(c[i].x, e);
            CHECK(j == c[i].j, "e = %d, x = %a: bin %d, expected %d", e, c[i].x, j, c[i].j);
            CHECK(polmc_tail_bin(c[i].x, POLMC_TAIL_OFF) == -1, "threshold off, x = %a: counted", c[i].x);
        }
    }
    /* every bin once: j = 2·o + s between its two edges */
    for (int j = 0; j < POLMC_TAIL_BINS - 1; j++) {
        double lo = ldexp(j % 2 ? 1.5 : 1.0, -5 + j / 2);
        double hi = ldexp(j % 2 ? 1.0 : 1.5, -5 + j / 2 + (j % 2));
        CHECK(polmc_tail_bin(lo, -5) == j && polmc_tail_bin(nextafter(hi, 0), -5) == j &&
                  polmc_tail_bin(hi, -5) == j + 1,
              "bin %d: [%a, %a) not its own", j, lo, hi);
    }
}

static void test_thresholds(void)
{
    /* The paper's room: direct ≈ 0.24–0.32, reflected ρ̄/(1 − ρ̄)/A with
     * ρ̄ = 0.4·0.5 + 0.6·0.04 = 0.224: 0.048; 4Ê in [1.1, 1.5): e = 0 for
     * every detector (the runs measure E = 0.29–0.37). */
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    int e[16];
    polmc_tail_thresholds(&s, e);
    for (int d = 0; d < s.ndet; d++) CHECK(e[d] == 0, "paper room, %s: e = %d, expected 0", s.det[d].name, e[d]);

    /* A point source over a black room: Ê = G/π exactly.  A floor detector
     * under it at depth L: G = 1/L², 4Ê = 4/(π L²); L = 1: 1.27, e = 0;
     * L = 4: 0.0796, e = −4.  One facing away: 0, off. */
    for (int f = 0; f < POLMC_NFACES; f++) s.face[f].rho_d = 0, s.face[f].a = 0;
    s.source.radius = 0;
    double pos[3][3] = { { 0.5, 0.5, 0 }, { 0.5, 0.5, 0.5 }, { 0.5, 0.5, 0 } };
    double nrm[3][3] = { { 0, 0, 1 }, { 0, 0, 1 }, { 0, 0, -1 } };
    fixture_set_detectors(&s, 3, (const double(*)[3])pos, (const double(*)[3])nrm);
    polmc_tail_thresholds(&s, e);
    CHECK(e[0] == 0, "black room, point source, L = 1: e = %d, expected 0", e[0]);
    CHECK(e[1] == 2, "black room, point source, L = 0.5: e = %d, expected 2 (4/(π/4) = 5.09)", e[1]);
    CHECK(e[2] == POLMC_TAIL_OFF, "black room, detector facing away: e = %d, expected off", e[2]);
    s.size[2] = 4, s.source.center[2] = 4;
    polmc_tail_thresholds(&s, e);
    CHECK(e[0] == -4, "black room, point source, L = 4: e = %d, expected -4", e[0]);

    /* A room of 1e30 m: Ê ~ 1e-60, 2^e no normal float: off. */
    s.size[0] = s.size[1] = s.size[2] = 1e30;
    s.source.center[0] = s.source.center[1] = 5e29, s.source.center[2] = 1e30;
    for (int f = 0; f < POLMC_NFACES; f++) s.face[f].rho_d = 0.5;
    for (int d = 0; d < 3; d++) s.det[d].pos[0] = s.det[d].pos[1] = 5e29;
    polmc_tail_thresholds(&s, e);
    CHECK(e[0] == POLMC_TAIL_OFF, "a room of 1e30 m: e = %d, expected off", e[0]);
    polmc_scene_free(&s);
}

int main(void)
{
    test_bins();
    test_thresholds();
    return check_finish("test_tail");
}
