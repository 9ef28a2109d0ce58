/* Stokes and Mueller algebra for the reference engine (METHOD §2, §3), double.
 *
 * Conventions (METHOD §2): a ray has direction l, Stokes vector S = (I,Q,U,V)
 * and a unit reference vector e ⊥ l.  Q = I∥ − I⊥ relative to the plane
 * (e, l); (e, l×e, l) is right-handed; angles about l are positive
 * counter-clockwise looking towards the source.
 */
#ifndef POLMC_MUELLER_H
#define POLMC_MUELLER_H

#include "polmc/scene.h"

/* The Fresnel Mueller matrix in the plane-of-incidence frame has the block
 * form  [[A, B, 0, 0], [B, A, 0, 0], [0, 0, C, S], [0, 0, −S, C]]
 * (METHOD §3.2; S = 0 for a dielectric, k = 0). */
typedef struct {
    double A;   /* (R_p + R_s)/2 : reflectance for unpolarized light */
    double B;   /* (R_p − R_s)/2 : ≤ 0 for a dielectric, polarizing power */
    double C;   /* Re(r_p r_s*), signed: for a dielectric r_s r_p, < 0 below Brewster,
                   0 at it, > 0 above */
    double S;   /* Im(r_p r_s*): couples U and V; 0 when k = 0, < 0 for a metal
                   between normal and grazing incidence */
} polmc_fresnel_block;

/* Amplitude coefficients r_s, r_p for incidence cosine cos_i ∈ [0,1] from air
 * onto a dielectric of index n > 1 (METHOD §3.2). */
void polmc_fresnel_amplitudes(double cos_i, double n, double *r_s, double *r_p);

/* The same for the complex index N = n + ik (k >= 0, n > 0; METHOD §3.2):
 * r_s = rs[0] + i·rs[1], r_p = rp[0] + i·rp[1].  With k = 0 (then n > 1) the
 * real values of polmc_fresnel_amplitudes and zero imaginary parts. */
void polmc_fresnel_amplitudes_nk(double cos_i, double n, double k, double rs[2], double rp[2]);

/* Physical Fresnel block of a dielectric (METHOD §3.2); S = 0. */
polmc_fresnel_block polmc_fresnel_mueller(double cos_i, double n);

/* Physical Fresnel block for N = n + ik: k = 0 is polmc_fresnel_mueller
 * exactly (bit for bit); k > 0 the complex amplitudes. */
polmc_fresnel_block polmc_fresnel_mueller_nk(double cos_i, double n, double k);

/* The specular Mueller block of a material: physical Fresnel, or for
 * fresnel-normalized rho_s·M_F/M_F[0][0] (METHOD §3.3). */
polmc_fresnel_block polmc_specular_mueller(const polmc_material *m, double cos_i);

/* S := R(φ) S for the rotation of the reference vector from e to e2, both ⊥ l
 * (METHOD §2), without trigonometry. */
void polmc_rotate_stokes(double S[4], const double e[3], const double e2[3], const double l[3]);

/* S := M S for a block in the plane-of-incidence frame. */
void polmc_apply_block(const polmc_fresnel_block *M, double S[4]);

/* A unit vector ⊥ l (l unit), for rays whose frame does not matter. */
void polmc_any_perpendicular(const double l[3], double e[3]);

/* Specular reflection of a ray (l, e, S) on a face with inward normal N
 * (N·l < 0): rotate S from e to p, apply the material's block, e := p',
 * l := l − 2(N·l)N.  Returns M[0][0] (= A), the factor of the scalar weight. */
double polmc_reflect_specular(const polmc_material *m, const double N[3], double l[3], double e[3],
                              double S[4]);

#endif
