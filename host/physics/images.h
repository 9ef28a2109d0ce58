/* Specular image chains (METHOD §5), reference engine, double.
 *
 * The paths from a point p (a Lambertian emitter or re-emitter with unit
 * normal Np) that reach detector d through 1…K specular reflections on the
 * faces of the box, found exactly by the image method.
 */
#ifndef POLMC_IMAGES_H
#define POLMC_IMAGES_H

#include "polmc/image_tail.h"
#include "polmc/scene.h"

/* The highest order a chain can have: K plus the stochastic tail's longest
 * reach (include/polmc/image_tail.h). */
#define POLMC_IMAGE_CHAIN_MAX (POLMC_MAX_IMAGE_ORDER + POLMC_TAIL_TABLE_MAX)

typedef struct {
    double pol, sca;      /* Σ over images of chain·cos_p·cos_d/D²; chain = I of Π(a_f R M_f)(1,0,0,0), or Π a_f M_f[0][0] */
    double pol_K, sca_K;  /* the part from images of order exactly K */
    double q, u, v;       /* Σ of the chains' Q, U, V·cos_p·cos_d/D² in the detector frame (METHOD §5.1) */
} polmc_image_sum;

/* One image's term chain·cos_p·cos_d/D² (polarized, scalar, and the
 * chain's Q, U, V turned into the detector frame of METHOD §5.1), without the
 * emitter factor: the image (i, j, k) of detector d seen from p (unit
 * normal Np).  0 when cos_p <= 0, when the segment shows a crossing count
 * other than |i|+|j|+|k| (d on a reflecting plane), when the chain is
 * blocked (a face with a = 0 or a rough one, the black source disk) or cos_d <= 0; also for
 * order 0 (the direct term is not an image) and above POLMC_IMAGE_CHAIN_MAX.
 * Pure. */
typedef struct { double pol, sca, q, u, v; } polmc_image_term;
polmc_image_term polmc_image_chain_one(const polmc_scene *s, const double p[3], const double Np[3],
                                       const polmc_detector *d, int i, int j, int k);

/* What emits toward the images: a Lambertian point of normal N (the chain
 * term has cos_p = N·u), or a photometric source's opening, whose chain term
 * has π·Î(u) in place of cos_p, Î = I/Φ_s its normalised intensity (sr⁻¹;
 * for a Lambertian emitter Î = cos_p/π), so that every emitter factor stays
 * w₀/π (METHOD §5). */
/* A collision as an emitter (METHOD §5): the light that arrived along l
 * with reference e, Stokes S and scalar weight w on a face of unit normal
 * N and material m leaves along u as polmc_event_pbrdf(u)·S, already
 * multiplied by the pBRDF's factors (the chain's emitter factor is 1). */
typedef struct {
    const polmc_material *m;
    const double *l, *e, *S;
    double w;
} polmc_event_emitter;

typedef struct {
    const double *N;            /* the Lambertian emitter's unit normal, or NULL */
    const polmc_source *src;    /* the photometric source, or NULL */
    const polmc_source *pol;    /* the polarized source whose light this is (its
                                   stokes about polmc_source_frame_axis), or NULL:
                                   the chains start unpolarized */
    const polmc_event_emitter *ev;  /* a collision on a rough or polarizing-diffuse
                                       face (with N its normal), or NULL */
} polmc_emitter;

/* π·Î(u) of a photometric source toward the unit world direction u. */
double polmc_source_pi_intensity(const polmc_source *src, const double u[3]);

polmc_image_term polmc_image_chain_one_from(const polmc_scene *s, const double p[3],
                                            const polmc_emitter *em, const polmc_detector *d,
                                            int i, int j, int k);
polmc_image_sum polmc_image_chains_from(const polmc_scene *s, const double p[3],
                                        const polmc_emitter *em, const polmc_detector *d);

/* The image sum of orders 1..K (Σ of polmc_image_chain_one), without the emitter factor (w0/π or (1−a)ρ_d I_in/π). */
polmc_image_sum polmc_image_chains(const polmc_scene *s, const double p[3], const double Np[3],
                                   const polmc_detector *d);

/* The image of r (one coordinate) for image index i on an axis of length L:
 * i·L + r for i even, (i+1)·L − r for i odd. */
double polmc_image_coord(int i, double L, double r);

/* Folds an unfolded coordinate x back into [0, L] (the mirror images of the box). */
double polmc_fold_coord(double x, double L);

#endif
