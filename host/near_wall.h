/* A bounded local estimate near faces (issue 5 item 4): the reference-side
 * geometry of the remedy, as pure functions.  Not wired into the engines:
 * that needs a scene key and kernel support (see the design below).
 *
 * The singularity.  A collision at p on face f scores, for detector d,
 * I·(1−a)·rho_d/π·G(p) with G = cos_p·cos_d/r².  A detector at distance h
 * from the plane of f sees the points of f at r ≈ h with G up to ~1/h²: the
 * mean of the score over f is finite, its second moment ~1/h² (for a floor
 * detector beside a wall ∫ G² dA = π/(24 h²)), so the RSE at fixed N grows
 * like 1/h, and below ~1/sqrt(N) the run no longer meets the collisions that
 * carry the light (bench/near_wall.sh).
 *
 * The remedy.  Fix ε > 0 (off by default: ε = 0).  For each detector d and
 * each face f whose plane it is not on, the near region
 *     R_f = { p ∈ f : |p − r_d| < ε }
 * (a disk of radius sqrt(ε² − h²) about the foot of d on the plane, clipped
 * by the face's rectangle; empty if h ≥ ε) has area A_f and kernel integral
 *     Ω_f = ∫_{R_f} G dA
 * (the projected solid angle of R_f seen from d, ≤ π).  A collision inside
 * R_f scores Ω_f/A_f instead of G(p): the kernel is replaced by its average
 * over the region.  The score is then bounded by Ω_f/A_f ≲ 1/ε² (instead
 * of 1/h²) and the variance is that of an analog estimate over a disk of
 * radius ε at worst.  The estimate of the region's part becomes
 * (1−a)rho_d/π·Ē_f·Ω_f, Ē_f the mean irradiance of R_f, in place of
 * (1−a)rho_d/π·∫ E_f G dA: the bias is
 *     B = (1−a)·rho_d/π · ∫_{R_f} (Ē_f − E_f(p)) G(p) dA,
 *     |B| ≤ (1−a)·rho_d/π · Ω_f · osc_{R_f} E_f ≤ (1−a)·rho_d/π · Ω_f · 2ε·|∇E_f|max,
 * zero when E_f is constant over the region and O(ε) otherwise; summed over
 * the faces (Σ Ω_f ≤ π) |B| ≤ 2ε·(1−a)·rho_d·|∇E|max.  Detectors farther
 * than ε from every face plane they are not on are untouched (no bias).
 * The same replacement applies to the image chains' re-emitters near a
 * mirror image of d (the images of order 1 through a face within ε).
 */
#ifndef POLMC_NEAR_WALL_H
#define POLMC_NEAR_WALL_H

#include "polmc/scene.h"

typedef struct {
    double h;       /* distance of the detector from the face plane */
    double area;    /* A_f: area of the near region (0: empty) */
    double omega;   /* Ω_f = ∫ G dA over it (0 where the detector cannot see the face) */
} polmc_near_region;

/* The near region of detector d on face f for the radius eps (quadrature:
 * Gauss–Legendre in the polar angle about the face normal at d, split at the
 * directions of the rectangle's corners; relative accuracy ~1e-10 where the
 * detector's cosine does not change sign inside the region). */
polmc_near_region polmc_near_region_of(const polmc_scene *s, const polmc_detector *d, int f,
                                       double eps);

/* G(p → d) of SPEC §5 for a point p of face f (0 unless both cosines are positive). */
double polmc_geometry_kernel(const polmc_detector *d, int f, const double p[3]);

/* The bounded kernel: Ω_f/A_f when p lies in the near region reg (|p − r_d| < eps),
 * else G(p → d). */
double polmc_near_kernel(const polmc_detector *d, int f, const double p[3], double eps,
                         const polmc_near_region *reg);

#endif
