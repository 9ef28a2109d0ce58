/* Specular image chains (SPEC §5), reference engine, double.
 *
 * The paths from a point p (a Lambertian emitter or re-emitter with unit
 * normal Np) that reach detector d through 1…K specular reflections on the
 * faces of the box, found exactly by the image method.
 */
#ifndef POLMC_IMAGES_H
#define POLMC_IMAGES_H

#include "polmc/scene.h"

typedef struct {
    double pol, sca;      /* Σ over images of chain·cos_p·cos_d/D²; chain = I of Π(a_f R M_f)(1,0,0,0), or Π a_f M_f[0][0] */
    double pol_K, sca_K;  /* the part from images of order exactly K */
} polmc_image_sum;

/* The image sum, without the emitter factor (w0/π or (1−a)ρ_d I_in/π). */
polmc_image_sum polmc_image_chains(const polmc_scene *s, const double p[3], const double Np[3],
                                   const polmc_detector *d);

/* The image of r (one coordinate) for image index i on an axis of length L:
 * i·L + r for i even, (i+1)·L − r for i odd. */
double polmc_image_coord(int i, double L, double r);

/* Folds an unfolded coordinate x back into [0, L] (the mirror images of the box). */
double polmc_fold_coord(double x, double L);

#endif
