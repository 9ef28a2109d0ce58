/* The colour maps of --plot's pictures: viridis for E, a diverging map
 * for delta. */
#include "output/plot_internal.h"

/* ---- colour maps ------------------------------------------------------------ */

/* viridis (matplotlib's, CC0): entries 0, 8, …, 248 and 255 of its 256,
 * interpolated linearly in between; perceptually uniform and legible in grey. */
static const double viridis[33][3] = {
    { 0.267004, 0.004874, 0.329415 }, { 0.277018, 0.050344, 0.375715 },
    { 0.282327, 0.094955, 0.417331 }, { 0.282884, 0.135920, 0.453427 },
    { 0.278826, 0.175490, 0.483397 }, { 0.270595, 0.214069, 0.507052 },
    { 0.258965, 0.251537, 0.524736 }, { 0.244972, 0.287675, 0.537260 },
    { 0.229739, 0.322361, 0.545706 }, { 0.214298, 0.355619, 0.551184 },
    { 0.199430, 0.387607, 0.554642 }, { 0.185556, 0.418570, 0.556753 },
    { 0.172719, 0.448791, 0.557885 }, { 0.160665, 0.478540, 0.558115 },
    { 0.149039, 0.508051, 0.557250 }, { 0.137770, 0.537492, 0.554906 },
    { 0.127568, 0.566949, 0.550556 }, { 0.120565, 0.596422, 0.543611 },
    { 0.120638, 0.625828, 0.533488 }, { 0.132268, 0.655014, 0.519661 },
    { 0.157851, 0.683765, 0.501686 }, { 0.196571, 0.711827, 0.479221 },
    { 0.246070, 0.738910, 0.452024 }, { 0.304148, 0.764704, 0.419943 },
    { 0.369214, 0.788888, 0.382914 }, { 0.440137, 0.811138, 0.340967 },
    { 0.515992, 0.831158, 0.294279 }, { 0.595839, 0.848717, 0.243329 },
    { 0.678489, 0.863742, 0.189503 }, { 0.762373, 0.876424, 0.137064 },
    { 0.845561, 0.887322, 0.099702 }, { 0.926106, 0.897330, 0.104071 },
    { 0.993248, 0.906157, 0.143936 },
};

/* ColorBrewer RdBu (Cynthia Brewer, Apache 2.0), 11 classes, blue for
 * Δ < 0 to red for Δ > 0, near-white at 0. */
static const double rdbu[11][3] = {
    { 5, 48, 97 },     { 33, 102, 172 }, { 67, 147, 195 }, { 146, 197, 222 },
    { 209, 229, 240 }, { 247, 247, 247 }, { 253, 219, 199 }, { 244, 165, 130 },
    { 214, 96, 77 },   { 178, 24, 43 },  { 103, 0, 31 },
};

double cmap_pos(cmap m, int k)   /* the stop's place in [0, 1] */
{
    if (m == MAP_DIVERGING) return k / 10.0;
    return (k < 32 ? 8.0 * k : 255.0) / 255.0;
}

rgb cmap_stop(cmap m, int k)
{
    if (m == MAP_DIVERGING) return (rgb){ rdbu[k][0] / 255, rdbu[k][1] / 255, rdbu[k][2] / 255 };
    return (rgb){ viridis[k][0], viridis[k][1], viridis[k][2] };
}

int cmap_nstops(cmap m) { return m == MAP_DIVERGING ? 11 : 33; }

rgb cmap_at(cmap m, double t)
{
    int n = cmap_nstops(m);
    if (!(t > 0)) return cmap_stop(m, 0);
    if (t >= 1) return cmap_stop(m, n - 1);
    int k = 0;
    while (k < n - 2 && cmap_pos(m, k + 1) < t) k++;
    double a = cmap_pos(m, k), b = cmap_pos(m, k + 1), f = (t - a) / (b - a);
    rgb x = cmap_stop(m, k), y = cmap_stop(m, k + 1);
    return (rgb){ x.r + f * (y.r - x.r), x.g + f * (y.g - x.g), x.b + f * (y.b - x.b) };
}
