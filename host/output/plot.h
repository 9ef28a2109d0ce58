/* Pictures and matrices of the grids (--plot DIR, docs/USER_GUIDE.md "Work-plane grids").
 *
 * Per grid NAME, in DIR:
 *   NAME_E.png      false colour of E polarized (viridis), isolux lines with
 *                   their values, a colour bar with the unit, the plane's
 *                   outline and the grid points; the title gives E_avg, U0, U1
 *   NAME_delta.png  Δ = E_pol/E_sca − 1 of every point in % (a diverging map
 *                   centred on 0); a dot where |Δ| ≥ 2 SE(Δ), a ring elsewhere
 *   NAME.csv        the matrix of E polarized: row j (the second axis), column i
 *   NAME_delta.csv  Δ as a fraction, nan where undefined (E scalar = 0)
 *   NAME_se.csv     the SE of E polarized
 * Every file is written to FILE.tmp and renamed, as the other outputs.
 *
 * Size of both pictures: the plane (Lu × Lv, u the plane's first axis) is
 * drawn 660 px wide, or 600 px high where that is smaller (mw × mh px,
 * rounded); the picture is max(mw + 240, 640) × (max(mh, 240) + 160) px:
 * 900 × 600 for a 6 × 4 m plane, 840 × 760 for a square one. */
#ifndef POLMC_PLOT_H
#define POLMC_PLOT_H

#include <stddef.h>
#include "polmc/scene.h"
#include "polmc/tally.h"

/* Before the run: the scene has grids; DIR is a directory, created (with its
 * parents) when missing; every file above can be written there.  0, or −1
 * with a one-line message. */
int polmc_plot_prepare(const char *dir, const polmc_scene *s, char *err, size_t errlen);

/* Writes every grid's files; label names the scene in the titles. */
int polmc_plot_write(const char *dir, const char *label, const polmc_scene *s,
                     const polmc_results *r, char *err, size_t errlen);

#endif
