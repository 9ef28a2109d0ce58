/* The polarization state of the light at a detector (METHOD §5.1).
 *
 * Every image chain arrives at detector d along its final direction v with a
 * Stokes vector in the frame of its last reflection; the reference engine
 * turns it into the detector's frame, whose first axis e'(v) is the
 * detector's reference axis r carried to the wavefront ⊥ v by the smallest
 * rotation that takes −n (light arriving along the normal) to v, and sums
 * Q, U, V over the contributions (channels POLMC_D_Q/U/V, tally.h).  From
 * the sums: the degree of polarization DoP = √(Q² + U² + V²)/I with I = E_pol,
 * and the angle of polarization AoP = ½·atan2(U, Q), from e' (r for light
 * arriving along the normal) towards v × e' — counter-clockwise for an
 * observer at the detector looking towards the incoming light — in degrees,
 * in (−90°, 90°].  Their standard errors come from batch means.
 */
#ifndef POLMC_STOKES_H
#define POLMC_STOKES_H

#include "polmc/scene.h"
#include "polmc/tally.h"

/* e'(v) = r − (r·v)(v − n)/(1 − n·v), normalised: the detector frame's first
 * axis for light arriving at d along the unit direction v.  Defined for
 * every v but v = n (light from behind the detector, which it does not see);
 * e'(−n) = r, and turning r by α about n turns e'(v) by α about v. */
void polmc_detector_frame_axis(const polmc_detector *d, const double v[3], double e[3]);

/* The first axis of source src's polarization frame for light leaving along
 * the unit direction u (METHOD §1, "Polarized sources"): c0 carried onto
 * the wavefront ⊥ u by the smallest rotation that takes aim to u,
 * e(u) = c0 − (c0·u)(u + aim)/(1 + aim·u), normalised — Ludwig's third
 * definition, the detector frame's construction seen from the emitter.
 * e(aim) = c0; defined for every u but u = −aim (straight behind the
 * luminaire), where it is c0 (a direction of measure zero). */
void polmc_source_frame_axis(const polmc_source *src, const double u[3], double e[3]);

/* DoP from the channel means (or sums) Q, U, V, I; NaN when I = 0. */
double polmc_dop(double Q, double U, double V, double I);

/* AoP in degrees, (−90, 90]; NaN when Q = U = 0 (no linear polarization). */
double polmc_aop_deg(double Q, double U);

#endif
