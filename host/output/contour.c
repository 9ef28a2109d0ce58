/* The isolux lines of --plot's E picture. */
#include <stdlib.h>
#include "output/plot_internal.h"

/* ---- isolux lines: marching squares on the point lattice ------------------- */

static int seg_add(segs *v, double x0, double y0, double x1, double y1)
{
    if (v->n == v->cap) {
        int cap = v->cap ? 2 * v->cap : 64;
        seg *s = realloc(v->s, (size_t)cap * sizeof *s);
        if (!s) return -1;
        v->s = s, v->cap = cap;
    }
    v->s[v->n++] = (seg){ x0, y0, x1, y1 };
    return 0;
}

/* The level's segments in lattice coordinates (i, j), z[j·nx + i] at the
 * point (i, j): inside each cell of four points the crossings of its edges
 * (linear along an edge, so the lines are those of the bilinear surface at
 * the edges); a saddle is resolved by the cell's mean. */
int contour(const double *z, int nx, int ny, double level, segs *out)
{
    for (int j = 0; j + 1 < ny; j++)
        for (int i = 0; i + 1 < nx; i++) {
            double c[4] = { z[j * nx + i], z[j * nx + i + 1], z[(j + 1) * nx + i + 1],
                            z[(j + 1) * nx + i] };   /* 00, 10, 11, 01: counter-clockwise */
            static const double cx[4] = { 0, 1, 1, 0 }, cy[4] = { 0, 0, 1, 1 };
            double ex[4], ey[4];
            int cross[4], nc = 0;
            for (int e = 0; e < 4; e++) {   /* edge e joins corners e and e+1 */
                int a = e, b = (e + 1) % 4;
                cross[e] = (c[a] >= level) != (c[b] >= level);
                if (!cross[e]) continue;
                double t = (level - c[a]) / (c[b] - c[a]);
                ex[e] = i + cx[a] + t * (cx[b] - cx[a]);
                ey[e] = j + cy[a] + t * (cy[b] - cy[a]);
                nc++;
            }
            if (nc == 2) {
                int p[2], k = 0;
                for (int e = 0; e < 4; e++)
                    if (cross[e]) p[k++] = e;
                if (seg_add(out, ex[p[0]], ey[p[0]], ex[p[1]], ey[p[1]])) return -1;
            } else if (nc == 4) {
                /* corners 00 and 11 on one side, 10 and 01 on the other: the
                 * mean decides which pair the region through the middle joins */
                int joined = ((c[0] + c[1] + c[2] + c[3]) / 4 >= level) == (c[0] >= level);
                int r = joined ? seg_add(out, ex[0], ey[0], ex[1], ey[1]) ||
                                     seg_add(out, ex[2], ey[2], ex[3], ey[3])
                               : seg_add(out, ex[3], ey[3], ex[0], ey[0]) ||
                                     seg_add(out, ex[1], ey[1], ex[2], ey[2]);
                if (r) return -1;
            }
        }
    return 0;
}
