/* A bounded local estimate near faces: the geometry of the
 * remedy, as pure functions, used by both engines (the OpenCL host tabulates
 * Ω_f/A_f once per scene as kernel constants).
 *
 * The singularity.  A collision at p on face f scores, for detector d,
 * I·(1−a)·rho_d/π·G(p) with G = cos_p·cos_d/r².  A detector at distance h
 * from the plane of f sees the points of f at r ≈ h with G up to ~1/h²: the
 * mean of the score over f is finite, its second moment ~1/h² (for a floor
 * detector beside a wall ∫ G² dA = π/(24 h²)), so the RSE at fixed N grows
 * like 1/h, and below ~1/sqrt(N) the run no longer meets the collisions that
 * carry the light (bench/near_wall.sh).
 *
 * The remedy.  Fix ε > 0 (scene key estimator.near_wall_radius, metres;
 * off by default: ε = 0; validated 0 <= ε < half the smallest room
 * dimension, so the region stays a neighbourhood of the detector).  For each detector d and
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
 * Both engines apply it to the diffuse local estimate at collisions
 * (engine_reference.c local_kernel(), the kernel's near_v()); ε = 0 runs
 * are bitwise those of before.
 *
 * The image chains keep their kernel.  An image chain
 * from p on face f through a specular face g reaches d as if from the mirror
 * image d' of d in g, at distance h_g beyond g's plane; for p on f ≠ g,
 * |p − d'| is small only if d' lies near f's plane too, i.e. only if d is
 * within reach of two faces (an edge or corner: floor detector at (δ, δ, 0),
 * re-emitters on wall_y0 near the edge, image through wall_x0).  Its kernel
 * then has the same 1/r² peak, but carries the chain factor a_g·R_g(θ)
 * (0.6·0.04 at normal incidence for n = 1.5), so its variance is ~(a R)²
 * of the remedied one.  Measured (docs/USER_GUIDE.md, "Near walls"), the
 * images add nothing visible to the variance left, so the image code (and
 * its bias budget) stays untouched: no region average where it buys nothing.
 * A ceiling detector near the source disk (the direct term) is not covered.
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

/* The bias bound of detector d at the scene's ε (estimator.near_wall_radius):
 *     |B_d| <= Σ_f (1−a_f)·rho_d,f/π · Ω_f · 2ε · grad_E,
 * grad_E a bound on |∇E_f| over the near regions (the caller's knowledge of
 * the field: the estimator cannot bound it itself).  0 when ε = 0 or every
 * near region of d is empty. */
double polmc_near_bias_bound(const polmc_scene *s, const polmc_detector *d, double grad_E);

#endif
