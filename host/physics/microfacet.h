/* Rough specular reflection (GGX microfacets) and the polarizing diffuse
 * part, as Mueller pBRDFs (METHOD §3.4, §3.5), reference engine, double.
 *
 * Conventions (METHOD §2, §3.2): a ray arrives along l (propagation, N·l < 0)
 * with reference vector e ⊥ l and Stokes S, and leaves along u (N·u > 0).
 * A pBRDF F (sr⁻¹) maps S to the Stokes vector the face sends along u per
 * unit solid angle and unit incident irradiance, about a reference e_out ⊥ u
 * that the function returns: the radiance is F·S_in·cosθ_i for incident
 * irradiance per unit area, and the local estimate toward a detector is
 * F·S_in·G(p→d) (METHOD §5: G holds cosθ_o).  Angles: cosθ_i = −N·l,
 * cosθ_o = N·u.  The scalar twin of every pBRDF is its element F[0][0].
 *
 * Microfacets: GGX (Trowbridge–Reitz), isotropic, roughness α:
 *   D(h) = α² / (π ((N·h)² (α² − 1) + 1)²),
 *   Λ(ω) = (√(1 + α² tan²θ) − 1)/2,   G1(ω) = 1/(1 + Λ(ω)),
 *   G2(ω_i, ω_o) = 1/(1 + Λ(ω_i) + Λ(ω_o))   (Smith, height-correlated).
 * Local frames: a face's normal is ±e_k; its tangent axes are e_{(k+1)%3}
 * and e_{(k+2)%3}, as for the cosine-distributed directions (METHOD §7).
 */
#ifndef POLMC_MICROFACET_H
#define POLMC_MICROFACET_H

#include "polmc/scene.h"

double polmc_ggx_d(double alpha, double cos_h);
double polmc_ggx_lambda(double alpha, double cos_t);
double polmc_ggx_g1(double alpha, double cos_t);
double polmc_ggx_g2(double alpha, double cos_i, double cos_o);

/* A visible normal of the GGX surface seen from the unit local direction
 * wi (z = the normal, wi_z > 0; Heitz, JCGT 7(4) 2018, "Sampling the GGX
 * distribution of visible normals"), for the uniforms u1, u2: its pdf is
 * G1(wi)·max(0, wi·h)·D(h)/wi_z. */
void polmc_ggx_sample_visible(double alpha, const double wi[3], double u1, double u2, double h[3]);

/* World ↔ local for face axis k and normal sign sg (N = sg·e_k). */
void polmc_face_to_local(int k, double sg, const double w[3], double loc[3]);
void polmc_face_to_world(int k, double sg, const double loc[3], double w[3]);

/* The rough specular pBRDF of material m (its Fresnel block at the
 * microfacet angle, METHOD §3.2–3.3) applied to S in place: S := F·S, with
 * e_out the reflected frame's reference (p′ of the microfacet's plane of
 * incidence).  Returns f = D·G2/(4 cosθ_i cosθ_o) and *A the facet's
 * reflectance, so that the scalar twin's factor is A·f; 0 (and S zero)
 * where u is not on the face's side or l does not arrive on it. */
double polmc_rough_pbrdf_apply(const polmc_material *m, const double N[3], const double l[3],
                               const double e[3], const double u[3], double S[4], double e_out[3],
                               double *A);

/* The walk's rough reflection (METHOD §4, step 4): a visible normal h for
 * the uniforms, the ray (l, e, S) reflected on it (l := l − 2(h·l)h, the
 * Fresnel block at h), S times G2/G1(ω_i), the exact weight of the
 * visible-normal sample, and the scalar weight *w := (A·w)·G2/G1 (I's
 * operations for unpolarized light).  Returns A·G2/G1, or 0 (S and *w
 * zero) when the reflected ray leaves below the face (the path ends). */
double polmc_rough_reflect(const polmc_material *m, int k, double sg, double u1, double u2,
                           double l[3], double e[3], double S[4], double *w);

/* The Fresnel energy transmittances into a dielectric of index n > 1 at
 * incidence cosine cos_t ∈ [0, 1], as Ta = (T_p + T_s)/2, Tb = (T_p − T_s)/2
 * (T = 1 − R; Tb ≥ 0: p passes more).  Transmission out of the face at
 * exit cosine cos_t outside is the same (T₁₂(θ₁) = T₂₁(θ₂)). */
void polmc_fresnel_transmission(double cos_t, double n, double *Ta, double *Tb);

/* T̄ = 2∫₀¹ Ta(μ) μ dμ, the transmittance of light leaving uniformly in
 * projected solid angle (by 64-point Gauss–Legendre in μ², exact to 1e-12). */
double polmc_fresnel_transmission_mean(double n);

/* The polarizing diffuse pBRDF (METHOD §3.5) times ρ_d/π: light in through
 * the surface, T(θ_i), depolarized below it, out through T(θ_o):
 *   F = ρ_d/π · (Ta_o, Tb_o, 0, 0)ᵀ (Ta_i, Tb_i, 0, 0)
 * in the planes of incidence and exit (reference vectors in the plane of N
 * and the ray).  inside = Ta_i·I + Tb_i·Q_p, the irradiance that gets in
 * (per unit incident); *ta_i its scalar twin Ta_i (times w). */
double polmc_pdiff_inside(double n, const double N[3], const double l[3], const double e[3],
                          const double S[4], double *ta_i);
/* The light leaving along u per unit inside irradiance: (Ta_o, Tb_o, 0, 0)
 * about e_out (in the plane of N and u).  Returns Ta_o. */
double polmc_pdiff_out(double n, const double N[3], const double u[3], double S_out[4], double e_out[3]);

/* The whole pBRDF of a collision toward u (METHOD §3.4–3.5, §5): the
 * diffuse part (1 − a)·(Lambert or polarizing) plus, on a rough face,
 * a·(the rough lobe); a smooth face's mirror reaches u only through the walk
 * and the image chains and is not in it.  S_out (about e_out) for the
 * incoming S, *w_out for the scalar weight w; 0 where u is below the face. */
void polmc_event_pbrdf(const polmc_material *m, const double N[3], const double l[3], const double e[3],
                       const double S[4], double w, const double u[3], double S_out[4], double e_out[3],
                       double *w_out);

#endif
