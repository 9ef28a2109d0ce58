/* Gauss–Legendre quadrature; see gauss.h. */
#include <math.h>
#include "util/gauss.h"

static const double PI = 3.14159265358979323846;

void polmc_gauss_legendre(int n, double *xs, double *ws)
{
    for (int i = 0; i < n; i++) {
        double x = cos(PI * (i + 0.75) / (n + 0.5)), dp = 1;
        for (int it = 0; it < 100; it++) {
            double p0 = 1, p1 = x;
            for (int k = 2; k <= n; k++) {
                double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
                p0 = p1, p1 = p2;
            }
            dp = n * (x * p1 - p0) / (x * x - 1);
            double dx = p1 / dp;
            x -= dx;
            if (fabs(dx) < 1e-16) break;
        }
        xs[i] = x;
        ws[i] = 2 / ((1 - x * x) * dp * dp);
    }
}
