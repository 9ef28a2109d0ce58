/* The scene: room, materials, source, detectors, estimator settings.
 *
 * Shared by both engines by definition (METHOD §1).  Units: metres, the flux in
 * whatever unit the user likes (lm gives lx).  The faces' numbering and the
 * specular models are in polmc/faces.h (shared with the kernel).
 */
#ifndef POLMC_SCENE_H
#define POLMC_SCENE_H

#include <stddef.h>
#include <stdint.h>
#include "polmc/faces.h"

/* How the image series of METHOD §5 beyond order K is handled (docs/USER_GUIDE.md "The
 * image series").  0 is deterministic, so that a scene built by memset and
 * field assignments keeps the truncated series it always had; scene files
 * and the built-in scene default to the stochastic (unbiased) one. */
enum polmc_image_series { POLMC_SERIES_DETERMINISTIC = 0, POLMC_SERIES_STOCHASTIC = 1 };

#define POLMC_NAME_MAX 64
#define POLMC_MAX_DETECTORS 4096
#define POLMC_MAX_IMAGE_ORDER 64
#define POLMC_MAX_SOURCES 64
#define POLMC_MAX_OBSTACLES 64
#define POLMC_PATH_MAX 1024
#define POLMC_ROUGHNESS_MIN 1e-3   /* the narrowest rough lobe (METHOD §3.4) */

typedef struct {
    char name[POLMC_NAME_MAX];
    double rho_d;   /* diffuse reflectance, [0,1] */
    double a;       /* specular fraction, [0,1] */
    double n;       /* refractive index n of the face (the room is air): > 1 when k = 0,
                       > 0 for a metal */
    int model;      /* enum polmc_specular_model */
    double rho_s;   /* specular reflectance (fresnel-normalized only), (0,0.5] */
    double k;       /* extinction coefficient κ of the complex index N = n + iκ
                       (METHOD §3.2), >= 0; 0: a dielectric.  After the
                       others, so that positional initialisers keep their
                       meaning. */
    double roughness;   /* GGX α of the specular part (METHOD §3.4), [0, 1]; 0: a smooth mirror */
    int diffuse_model;  /* enum polmc_diffuse_model (METHOD §3.5) */
} polmc_material;

typedef struct {
    char name[POLMC_NAME_MAX];
    double pos[3];
    double normal[3];  /* unit; the detector measures irradiance through it */
    double reference[3];  /* unit, ⊥ normal: the first axis of the detector's
                             polarization frame (METHOD §5.1); all zero: the
                             default, see polmc_detector_reference() */
    int source;        /* 0; s + 1: a copy that scores the histories of source s
                          alone, its contribution ("per_source") */
} polmc_detector;

/* A calculation grid (docs/USER_GUIDE.md "Work-plane grids"): nx × ny points at the
 * centres of equal cells of the rectangle [lo, hi] on the plane
 * x_axis = offset.  They are detectors of the scene like the others, so both
 * engines need nothing of this; it is here so that reports know which
 * detectors form which grid.  Point (i, j), i along axis u and j along v
 * (the plane's two other axes in x, y, z order), is detector
 * first + j·nx + i, named NAME[i,j]. */
typedef struct {
    char name[POLMC_NAME_MAX];
    int axis;            /* the plane's normal axis, 0..2 */
    int u, v;            /* its in-plane axes, u < v */
    double offset;       /* the plane x_axis = offset, in [0, L_axis] */
    int face;            /* enum polmc_face of a grid given by "face", else -1 */
    double margin;
    double lo[2], hi[2]; /* the rectangle along u and v: the plane's extent less the margin */
    int nx, ny;
    double normal[3];    /* unit, every point's */
    int first;           /* the detector index of point (0, 0) */
    int obstacle;        /* 1 + the index of the obstacle whose face the grid lies on, else 0 */
    int source;          /* 0; s + 1: the copy of a grid for source s's contribution */
} polmc_grid;

/* A light source of the `sources` form (METHOD §1, "Sources").  Every emitted
 * history starts with the scene's total flux Φ = Σ Φ_s as its weight and
 * picks source s with probability Φ_s/Φ. */
enum polmc_source_type { POLMC_SOURCE_DISK = 0, POLMC_SOURCE_PHOTOMETRIC = 1 };

struct polmc_photometry;   /* host/photometry/photometry.h */

typedef struct {
    char name[POLMC_NAME_MAX];
    int type;                       /* enum polmc_source_type */
    double flux;                    /* Φ_s emitted, after `flux`, `multiplier` and the
                                       maintenance factors; > 0 */
    /* disk: a Lambertian disk on the ceiling emitting downwards (as `source`) */
    double center[3], radius;
    int absorbing;
    /* photometric: the intensity table of a file, the luminaire's frame and its opening */
    double pos[3];                  /* the centre of the luminous opening */
    double aim[3], c0[3], c90[3];   /* unit: γ = 0, C = 0 and C = 90° (c90 = c0 × aim) */
    struct polmc_photometry *phot;  /* owned; its I in cd as the file gives them */
    double iscale;                  /* I_emitted = iscale · phot I, i.e. Φ_s / phot flux */
    char file[POLMC_PATH_MAX];      /* the file as the scene names it */
    /* the emitted light's state: (1, q, u, v) = S/I, q² + u² + v² <= 1,
     * about the reference axis of polmc_source_frame_axis (METHOD §1);
     * (1, 0, 0, 0) unpolarized.  A disk's frame is aim = −z and a horizontal c0. */
    double stokes[4];
} polmc_source;

/* An axis-aligned box inside the room (METHOD §1, "Obstacles"): a desk, a
 * cabinet, a partition (zero thickness on one axis).  Its faces, numbered
 * lf = 2·axis + side like the room's, lie on x_axis = lo (side 0, outward
 * normal −e_axis) and x_axis = hi (side 1, +e_axis); each has a Lambertian
 * material (a = 0: the image chains reflect on the room's faces only). */
typedef struct {
    char name[POLMC_NAME_MAX];
    double lo[3], hi[3];
    polmc_material face[POLMC_NFACES];
} polmc_obstacle;

typedef struct {
    double size[3];                 /* Lx, Ly, Lz */
    polmc_material face[POLMC_NFACES];
    struct {
        double center[3];           /* on the ceiling plane z = Lz */
        double radius;
        double flux;
        int absorbing;              /* the disk is black instead of ceiling material */
    } source;                       /* the one-source form; with `sources` (nsources > 0)
                                       only .flux is used: Φ = Σ Φ_s, every history's
                                       starting weight */
    int nsources;                   /* 0: the disk of `source`; else the sources[] form */
    polmc_source *sources;          /* nsources entries, owned */
    int per_source;                 /* "per_source": every detector and grid has a copy per
                                       source (polmc_detector.source), after all the others */
    int nobstacles;
    polmc_obstacle *obstacles;      /* nobstacles entries, owned */
    int ndet;
    polmc_detector *det;            /* ndet entries, owned: those of "detectors", then
                                       every grid's points */
    int ngrid;
    polmc_grid *grid;               /* ngrid entries, owned */
    int image_order;                /* K of METHOD §5: the orders summed exactly */
    int image_series;               /* enum polmc_image_series */
    double image_tail_ratio;        /* q of the stochastic tail, (0, 0.99]; 0 = auto,
                                       which polmc_scene_tail_ratio() chooses and
                                       polmc_scene_resolve_tail_ratio() stores
                                       (host/physics/image_tail.h).  Ignored when
                                       deterministic. */
    double roulette_threshold;      /* w_min / w0 */
    long max_events;                /* cap of collisions per history */
    double near_wall_radius;        /* ε of the bounded local estimate near faces
                                       (host/physics/near_wall.h); 0 = off, the default */
} polmc_scene;

extern const char *const polmc_face_names[POLMC_NFACES];
/* An obstacle's faces by name: "x0", "x1", "y0", "y1", "z0", "z1". */
extern const char *const polmc_obstacle_face_names[POLMC_NFACES];

/* Surfaces a photon can hit: the room's faces 0..5, then obstacle o's face
 * lf as POLMC_NFACES + POLMC_NFACES·o + lf. */
static inline int polmc_surface_is_obstacle(int h) { return h >= POLMC_NFACES; }
/* The room face whose inward normal is the outward normal of surface h (h
 * itself for a room face): obstacle face 2k + side faces like room face
 * 2k + 1 − side. */
static inline int polmc_surface_normal_face(int h)
{
    if (h < POLMC_NFACES) return h;
    int lf = (h - POLMC_NFACES) % POLMC_NFACES;
    return 2 * (lf / 2) + 1 - lf % 2;
}

/* The material of surface h. */
const polmc_material *polmc_surface_material(const polmc_scene *s, int h);

/* Whether the open segment a → b (its points with parameter in
 * (POLMC_VIS_EPS, 1 − POLMC_VIS_EPS)) meets a closed obstacle box: the
 * visibility test of every estimate (METHOD §5).  0 without obstacles. */
#define POLMC_VIS_EPS 1e-5
int polmc_segment_blocked(const polmc_scene *s, const double a[3], const double b[3]);

/* Whether x (on the ceiling) lies inside an absorbing source disk. */
int polmc_in_absorbing_disk(const polmc_scene *s, const double x[3]);
/* The room face that source src lies on (a disk: the ceiling), or −1 for a
 * luminaire inside the room.  Such a luminaire emits into the room only
 * (polmc_scene_build refuses one that would emit into its face). */
int polmc_source_face(const polmc_scene *s, const polmc_source *src);

/* Whether detector d sees only the inside of an obstacle: it lies in one,
 * or on its face looking into it (a floor point under a cabinet).  Returns
 * 1 + the obstacle's index, or 0. */
int polmc_detector_in_obstacle(const polmc_scene *s, int d);
/* A room of the sources[] form or with obstacles (the kernel's ROOM code). */
int polmc_scene_is_room(const polmc_scene *s);
/* Whether the scene has an absorbing disk. */
int polmc_scene_has_absorbing(const polmc_scene *s);

double polmc_face_area(const polmc_scene *s, int f);
/* The grid whose points include detector d, or -1. */
int polmc_scene_grid_of(const polmc_scene *s, int d);
void polmc_scene_free(polmc_scene *s);

/* 1 when a and b hold the same values in every field (numbers compared as
 * values, so 0.0 == -0.0; a validated scene holds no NaN). */
int polmc_scene_equal(const polmc_scene *a, const polmc_scene *b);

/* True when some face has a specular part (a > 0). */
int polmc_scene_has_specular(const polmc_scene *s);

/* True when some face has a smooth specular part (a > 0, roughness 0): a
 * mirror that the image chains reflect on (METHOD §5).  Rough faces are
 * scored by the local estimate instead. */
int polmc_scene_has_mirror(const polmc_scene *s);

/* True when a material is one of METHOD §3.4–3.5's: rough, or a
 * polarizing diffuse part. */
int polmc_material_is_extended(const polmc_material *m);

/* True when some face's material is (polmc_material_is_extended). */
int polmc_scene_has_extended(const polmc_scene *s);

/* True when fewer than two faces polarize (a specular part, smooth or
 * rough, or a polarizing diffuse part): no photon and no image chain then
 * meets a second polarizing reflection, and the first one of unpolarized
 * light scales I exactly like the scalar weight, so
 * Δ = 0 exactly (METHOD §6) — while the light can still be polarized. */
int polmc_scene_delta_zero(const polmc_scene *s);

/* Whether source src emits polarized light (q, u or v ≠ 0), and whether
 * some source of the scene does: 1, and 2 when some source has a circular
 * part (v ≠ 0). */
int polmc_source_polarized(const polmc_source *src);
int polmc_scene_polarized_sources(const polmc_scene *s);

/* The detector's reference axis r (METHOD §5.1): d->reference when set,
 * else the default, +x projected onto the detector plane and normalised, or
 * +y projected when the normal lies within 45° of the x axis (|n_x| > 1/√2,
 * where the projection of +x would be short). */
void polmc_detector_reference(const polmc_detector *d, double r[3]);

#endif
