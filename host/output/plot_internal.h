/* What the files of --plot share: plot.c draws with the colour maps of
 * colormap.c and the isolux lines of contour.c; see plot.h. */
#ifndef POLMC_PLOT_INTERNAL_H
#define POLMC_PLOT_INTERNAL_H

/* The code calls these by their short names; the symbols carry the
 * library's polmc_ prefix, since libpolmc.a is installed. */
#define cmap_pos polmc_plot_cmap_pos
#define cmap_stop polmc_plot_cmap_stop
#define cmap_nstops polmc_plot_cmap_nstops
#define cmap_at polmc_plot_cmap_at
#define contour polmc_plot_contour

/* ---- colour maps (colormap.c) ---------------------------------------------- */

typedef struct { double r, g, b; } rgb;

typedef enum { MAP_VIRIDIS, MAP_DIVERGING } cmap;

/* The map's stops k = 0 .. cmap_nstops(m) - 1: each one's place in [0, 1]
 * and its colour. */
double cmap_pos(cmap m, int k);
rgb cmap_stop(cmap m, int k);
int cmap_nstops(cmap m);

/* The colour at t, linear between the stops; t outside (0, 1) gets the end's. */
rgb cmap_at(cmap m, double t);

/* ---- isolux lines (contour.c) ---------------------------------------------- */

typedef struct { double x0, y0, x1, y1; } seg;
typedef struct {
    seg *s;
    int n, cap;
} segs;

/* Appends the segments of the level line of the nx × ny lattice z to out;
 * -1 when out of memory. */
int contour(const double *z, int nx, int ny, double level, segs *out);

#endif
