/* polmc_scene_warn(): what is valid but likely not meant, a detector or a
 * grid that faces out of the room. */
#include "scene/scene_json.h"
#include "scene/schema.h"

#include <stdio.h>

/* ---- warnings ------------------------------------------------------------------ */

/* A grid on a face whose normal points out of the room through it: one
 * warning for the grid, not one per point. */
static int grid_warnings(FILE *err, const polmc_scene *s)
{
    int n = 0;
    for (int g = 0; g < s->ngrid; g++) {
        const polmc_grid *gr = &s->grid[g];
        int k = gr->axis;
        for (int side = 0; side < 2; side++) {
            if (gr->offset != (side ? s->size[k] : 0)) continue;
            double inward = side ? -gr->normal[k] : gr->normal[k];
            if (!(inward < 0)) continue;
            fprintf(err,
                    "polmc: warning: grids[%d].normal: grid '%s' lies on the %s (%c = %s) and "
                    "its normal points out of the room through it: %s\n",
                    g, gr->name, polmc_face_names[2 * k + side], "xyz"[k],
                    fmtnum(gr->offset).s,
                    inward <= -1 + 1e-6 ? "its points see nothing and read 0"
                                        : "its points see only part of the room");
            n++;
        }
    }
    return n;
}

/* Grid points inside an obstacle, or on its face looking into it (a floor
 * grid under a cabinet), see nothing: E = 0 there, and the grid's summary
 * leaves them out (host/stats/grid.c).  Once per grid, not per source's
 * copy of it. */
static int grid_obstacle_warnings(FILE *err, const polmc_scene *s)
{
    int n = 0;
    for (int g = 0; g < s->ngrid; g++) {
        const polmc_grid *gr = &s->grid[g];
        if (gr->source) continue;
        int inside = 0, first = -1, where = -1;
        for (int k = 0; k < gr->nx * gr->ny; k++) {
            int o = polmc_detector_in_obstacle(s, gr->first + k);
            if (!o) continue;
            if (first < 0) first = k, where = o - 1;
            inside++;
        }
        if (!inside) continue;
        fprintf(err,
                "polmc: warning: grids[%d]: %d of its %d points lie inside obstacles or look into one (the first, "
                "%s, inside '%s'): they read 0 and are left out of the grid's E_avg, E_min, E_max, "
                "U0 and U1\n",
                g, inside, gr->nx * gr->ny, s->det[gr->first + first].name, s->obstacles[where].name);
        n++;
    }
    return n;
}

/* A room or a flux that a room in metres lit in lumens would not have (a
 * room written in millimetres gives E 10⁶ times too small, silently).  The
 * rule: a room dimension outside [0.05 m, 1000 m], or a total source flux
 * outside [10⁻³ lm, 10⁸ lm] (a candle is 12 lm, a stadium 10⁷–10⁸ lm; the
 * default 1 is the normalisation, per lumen). */
static int plausibility_warnings(FILE *err, const polmc_scene *s)
{
    int n = 0;
    double lo = s->size[0], hi = s->size[0];
    for (int k = 1; k < 3; k++) lo = s->size[k] < lo ? s->size[k] : lo, hi = s->size[k] > hi ? s->size[k] : hi;
    if (hi > 1000 || lo < 0.05) {
        fprintf(err,
                "polmc: warning: room.size: %s x %s x %s m is not a room in metres%s (polmc's lengths are in "
                "m: E scales as 1/length²)\n",
                fmtnum(s->size[0]).s, fmtnum(s->size[1]).s, fmtnum(s->size[2]).s,
                hi > 1000 ? " (millimetres? divide by 1000)" : "");
        n++;
    }
    double phi = s->source.flux;
    if (phi > 1e8 || phi < 1e-3) {
        fprintf(err,
                "polmc: warning: the sources emit %s lm in all, not a luminaire's flux (1e-3 … 1e8 lm; "
                "E is in lx for a flux in lm, per lm with the default 1)\n",
                fmtnum(phi).s);
        n++;
    }
    return n;
}

int polmc_scene_warn(FILE *err, const polmc_scene *s)
{
    int n = grid_warnings(err, s) + grid_obstacle_warnings(err, s) + plausibility_warnings(err, s);
    for (int i = 0; i < s->ndet; i++) {
        if (polmc_scene_grid_of(s, i) >= 0) continue;   /* once per grid, above */
        const polmc_detector *d = &s->det[i];
        for (int k = 0; k < 3; k++)
            for (int side = 0; side < 2; side++) {
                double plane = side ? s->size[k] : 0;
                if (d->pos[k] != plane) continue;
                double inward = side ? -d->normal[k] : d->normal[k];   /* n · inward normal */
                if (!(inward < 0)) continue;
                static const char *const axis = "xyz";
                /* face names: wall_x0, wall_x1, wall_y0, wall_y1, floor, ceiling */
                const char *face = polmc_face_names[2 * k + side];
                fprintf(err,
                        "polmc: warning: detectors[%d].normal: detector '%s' lies on the %s "
                        "(%c = %s) and its normal points out of the room through it: %s\n",
                        i, d->name, face, axis[k], fmtnum(plane).s,
                        inward <= -1 + 1e-6 ? "it sees nothing and reads 0"
                                            : "it sees only part of the room");
                n++;
            }
    }
    return n;
}
