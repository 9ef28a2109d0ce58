/* The faces of the room and the specular models of their materials, as
 * numbers: the scene (polmc/scene.h), both engines and the kernel use these,
 * so the numbering is defined here once, usable unchanged from C11 and
 * OpenCL C.
 *
 * Face f lies on the plane x_k = side·L_k with k = f/2 (its axis) and
 * side = f%2; its inward normal is +e_k (side 0) or −e_k (side 1).  The
 * source disk lies on the ceiling. */
#ifndef POLMC_FACES_H
#define POLMC_FACES_H

#include "polmc/static_check.h"

enum polmc_face {
    POLMC_WALL_X0 = 0, POLMC_WALL_X1, POLMC_WALL_Y0, POLMC_WALL_Y1,
    POLMC_FLOOR, POLMC_CEILING, POLMC_NFACES
};

/* METHOD §3.2 / §3.3 */
enum polmc_specular_model { POLMC_FRESNEL = 0, POLMC_FRESNEL_NORMALIZED = 1 };

/* METHOD §3.1 / §3.5: the diffuse part depolarizes (Lambert), or is light
 * refracted in, depolarized below the surface and refracted out (fresnel). */
enum polmc_diffuse_model { POLMC_DIFFUSE_LAMBERT = 0, POLMC_DIFFUSE_FRESNEL = 1 };

static inline int polmc_face_axis(int f) { return f / 2; }
static inline int polmc_face_side(int f) { return f % 2; }

/* the axis-and-side numbering above, which the kernel's face arithmetic uses */
POLMC_STATIC_CHECK(POLMC_NFACES == 6, six_faces);
POLMC_STATIC_CHECK(POLMC_FLOOR == 2 * 2 + 0 && POLMC_CEILING == 2 * 2 + 1, floor_and_ceiling_on_z);

#endif
