/* The a = 1 rooms of bench/metals.sh without Monte Carlo (README "Metals").
 *
 * With a = 1 on every face no collision has a diffuse part, so every score
 * is the emission point's: the direct term and the image series (METHOD
 * §5).  From the source centre to the centre detector (0.5, 0.5, 0) of the
 * paper's room, the series' orders 1 … NMAX are summed exactly with the
 * reference's chains (host/physics/images.c), and the orders beyond from the
 * image sums of orders 250, 300, 341, 400 and 500, log-interpolated
 * between them and continued geometrically after 500 (without them when
 * NMAX >= 500: the last order's ratio to the one before).  With the exact
 * direct term under the centre, E/Φ = 1/(π(1 + R²)) (METHOD §10), that
 * gives Δ at the centre for a point source at the disk's centre.
 *
 *   metals_series N K NMAX     (e.g. 0.12 3.3 200; minutes: order n has
 *                               2n² + 2n + 1 images of n reflections)
 * prints one CSV line: n,k,nmax,sum_pol,sum_sca,tail_pol,tail_sca,delta
 * Built and run by bench/metals.sh (SERIES=1) against the polmc_core library.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "physics/images.h"

static const double PI = 3.14159265358979323846;

/* The image sum of order K (without the emitter factor). */
static void order_sum(const polmc_scene *s, const double p[3], const double Np[3], int K, double *pol,
                      double *sca)
{
    *pol = *sca = 0;
    for (int i = -K; i <= K; i++)
        for (int j = -K + abs(i); j <= K - abs(i); j++) {
            int r = K - abs(i) - abs(j);
            for (int k = -r; k <= r; k += r ? 2 * r : 1) {
                polmc_image_term t = polmc_image_chain_one(s, p, Np, &s->det[0], i, j, k);
                *pol += t.pol, *sca += t.sca;
            }
        }
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: metals_series N K NMAX\n");
        return 2;
    }
    polmc_scene s;
    memset(&s, 0, sizeof s);
    s.size[0] = s.size[1] = s.size[2] = 1;
    for (int f = 0; f < POLMC_NFACES; f++) {
        s.face[f].rho_d = 0.5, s.face[f].a = 1, s.face[f].model = POLMC_FRESNEL;
        s.face[f].n = atof(argv[1]), s.face[f].k = atof(argv[2]);
    }
    s.source.center[0] = s.source.center[1] = 0.5, s.source.center[2] = 1;
    s.source.radius = 0.05, s.source.flux = 1;
    polmc_detector det;
    memset(&det, 0, sizeof det);
    det.pos[0] = det.pos[1] = 0.5, det.normal[2] = 1;
    s.ndet = 1, s.det = &det;
    int nmax = atoi(argv[3]);
    const double p[3] = { 0.5, 0.5, 1 }, Np[3] = { 0, 0, -1 };
    double sp = 0, ss = 0, P = 0, S = 0, P1 = 0, S1 = 0;   /* orders nmax and nmax − 1 */
    for (int n = 1; n <= nmax; n++) {
        P1 = P, S1 = S;
        order_sum(&s, p, Np, n, &P, &S);
        sp += P, ss += S;
    }
    /* beyond nmax: geometric between the sampled orders, and after the last
     * with the ratio of the last two */
    const int o[] = { 250, 300, 341, 400, 500 };
    double tp = 0, ts = 0, lp = P, ls = S, pp = P1, ps = S1;
    int lo = nmax, prev = nmax - 1;
    for (int i = 0; i < 5; i++) {
        if (o[i] <= lo) continue;
        double Po, So;
        order_sum(&s, p, Np, o[i], &Po, &So);
        for (int n = lo + 1; n <= o[i]; n++) {
            double f = (double)(n - lo) / (o[i] - lo);
            tp += exp(log(lp) + f * (log(Po) - log(lp)));
            ts += exp(log(ls) + f * (log(So) - log(ls)));
        }
        pp = lp, ps = ls, prev = lo;
        lp = Po, ls = So, lo = o[i];
    }
    if (prev < lo) {
        double rp = pow(lp / pp, 1.0 / (lo - prev)), rs = pow(ls / ps, 1.0 / (lo - prev));
        tp += lp * rp / (1 - rp), ts += ls * rs / (1 - rs);
    }
    double R = s.source.radius, dir = 1 / (PI * (1 + R * R));
    double Ep = (sp + tp) / PI + dir, Es = (ss + ts) / PI + dir;
    printf("%s,%s,%d,%.10g,%.10g,%.6g,%.6g,%.8g\n", argv[1], argv[2], nmax, sp, ss, tp, ts, Ep / Es - 1);
    return 0;
}
