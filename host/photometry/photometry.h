/* Photometric data of a luminaire: IES LM-63 (1986, 1991, 1995, 2002, 2019)
 * and EULUMDAT files read into one full-circle table of type-C intensities,
 * its exact flux, and exact sampling of emission directions.  Pure C in
 * double; no engine code.  The OpenCL kernel reimplements the evaluation and
 * the sampling below in float, so the algorithm is stated here in full.
 *
 * Angles (type C photometry): γ is the polar angle from the luminaire's aim
 * (γ = 0 straight along +z_lum, the nadir for a downlight), C the azimuth of
 * the vertical half-plane, C = 0 along the luminaire's length (+x_lum),
 * C = 90° along +y_lum.  Radians everywhere in this interface (the files
 * give degrees).
 *
 * The table (after the files' symmetries are expanded, see ies.c and
 * eulumdat.c): C planes c[0] = 0 < c[1] < ... < c[nc-1] = 2π, the last
 * repeating the first, and polar angles g[0] < ... < g[ng-1] within [0, π].
 *
 * Interpolation.  In the cell [C0,C1]×[g0,g1] (C0 = c[ic], C1 = c[ic+1],
 * g0 = g[ig], g1 = g[ig+1]) the intensity is bilinear:
 *     I = (1−t)(1−s) I00 + t(1−s) I10 + (1−t)s I01 + t s I11,
 *     t = (C−C0)/(C1−C0),  s = (γ−g0)/(g1−g0),
 * I00 = I[ic*ng+ig], I10 = I[(ic+1)*ng+ig], I01 = I[ic*ng+ig+1],
 * I11 = I[(ic+1)*ng+ig+1];  I = 0 for γ outside [g[0], g[ng-1]].
 *
 * Cell integrals.  Linear in C, so ∫ I dC over the cell at fixed γ is
 * (C1−C0)·m(γ), m linear in γ from m0 = (I00+I10)/2 at g0 to
 * m1 = (I01+I11)/2 at g1.  With H = g1−g0:
 *     ∫_{g0}^{g1} m(γ) sinγ dγ = m0·W0 + m1·W1,
 *     W0 = (sin g0 · (1−cos H) + cos g0 · (H − sin H)) / H,
 *     W1 = (sin g1 · (1−cos H) − cos g1 · (H − sin H)) / H,
 * (W0 = ∫_0^H (1−k/H) sin(g0+k) dk, W1 = ∫_0^H (1−k/H) sin(g1−k) dk), with
 * 1−cos H = 2 sin²(H/2) and H − sin H by its Taylor series for H < 1: no
 * cancellation for small cells or near γ = 0 and π.  The cell's integral is
 * (C1−C0)·(m0·W0 + m1·W1); flux is their sum.
 *
 * Sampling (density I(C,γ)·sinγ / flux per dC dγ, i.e. I/flux per solid
 * angle), three uniforms u in (0,1):
 *   1. the cell k with cell_cdf[k] <= u_cell < cell_cdf[k+1] (binary search;
 *      a cell of zero integral has cell_cdf[k] = cell_cdf[k+1] and is never
 *      chosen);
 *   2. γ = g0 + x, x in [0, H] solving P(x) = u_g·P(H), P(x) the partial
 *      integral ∫_0^x m(g0+h) sin(g0+h) dh = m0·W0(g0, x) + m(g0+x)·W1(g0+x, x)
 *      (the formulas above on the sub-interval [g0, g0+x]); Newton's method
 *      from x = u_g·H, each step kept inside the bracket of the root by
 *      bisection, at most POLMC_PHOT_NEWTON_MAX steps, stopping when a step
 *      is below 1e-14·H;
 *   3. with a = I(C0, γ), b = I(C1, γ) (linear in s), the conditional
 *      density in t is ∝ (1−t)a + t b:
 *      t = u_c (a+b) / (a + sqrt(a²(1−u_c) + u_c b²))  (t = u_c when
 *      a = b = 0), C = C0 + t (C1−C0).
 */
#ifndef POLMC_PHOTOMETRY_H
#define POLMC_PHOTOMETRY_H

#include <stddef.h>

#define POLMC_PHOT_ERR 256
/* the most Newton steps of the sampling's γ inversion (bisection keeps it
 * convergent; it needs about 5 for 1e-14) */
#define POLMC_PHOT_NEWTON_MAX 60

enum polmc_opening { POLMC_OPENING_POINT = 0, POLMC_OPENING_RECT = 1, POLMC_OPENING_DISK = 2 };

typedef struct polmc_photometry {
    int nc, ng;        /* C planes over the FULL circle, the last at 2π repeating the first (nc >= 2), and γ angles (ng >= 2) */
    double *c;         /* nc azimuths C in radians, ascending, c[0] = 0, c[nc-1] = 2π */
    double *g;         /* ng polar angles γ in radians, ascending, within [0, π] */
    double *I;         /* candela, I[ic*ng + ig]: the file's values already multiplied by (IES) candela multiplier × ballast factor [× ballast-lamp photometric factor for 1986, 1991 and 1995 files], or (EULUMDAT) cd/klm × total lamp flux of the lamp sets / 1000; >= 0 */
    double *cell_cdf;  /* (nc-1)*(ng-1)+1 entries: cumulative, normalised to 1, of the cells' exact integrals, cell (ic, ig) at index ic*(ng-1)+ig + 1, cell_cdf[0] = 0 */
    double flux;       /* lm: ∫ I dΩ of the interpolated distribution (exact, see above) */
    double file_lumens;/* IES: lumens per lamp × number of lamps, or -1 for absolute photometry; EULUMDAT: total lamp flux */
    int opening;       /* enum polmc_opening */
    double length, width, height;  /* metres (IES feet converted: unit type 1 = feet, 2 = metres; EULUMDAT mm -> m): length along the C0–C180 axis, width along C90–C270; an IES negative width (or length) means a circular opening: opening DISK with width = length = diameter; zero width and length: POINT; EULUMDAT: the luminous area's length/width (or diameter when width is 0) */
    char format[16];   /* "IES LM-63-1995", "IES LM-63-2002", "IES LM-63-2019", "IES LM-63-1991", "IES LM-63-1986" (no header line), "EULUMDAT" */
} polmc_photometry;

/* Parse text (len bytes, not NUL-terminated necessarily).  `name` names the
 * file in messages.  Returns 0, or -1 with a one-line message in err (no
 * trailing newline), e.g. "downlight.ies: line 12: vertical angles not
 * ascending (45 after 50)"; on failure *p is left empty (all pointers NULL),
 * so polmc_photometry_free is safe either way.  Format chosen by content:
 * IES if the first line starts with "IESNA" or "IES:" or the text has a
 * "TILT=" line; else EULUMDAT. */
int polmc_photometry_parse(const char *text, size_t len, const char *name, polmc_photometry *p,
                           char err[POLMC_PHOT_ERR]);
/* reads the file; name in messages = path */
int polmc_photometry_read(const char *path, polmc_photometry *p, char err[POLMC_PHOT_ERR]);
void polmc_photometry_free(polmc_photometry *p);
/* deep copy; 0 or -1 (no memory; dst then empty) */
int polmc_photometry_copy(polmc_photometry *dst, const polmc_photometry *src);

/* I(C, γ) in cd, bilinear in C and γ between the table's angles; 0 for γ
 * outside [g[0], g[ng-1]] (or NaN); C any real (taken mod 2π). */
double polmc_photometry_intensity(const polmc_photometry *p, double C, double gamma);

/* The luminaire-frame direction of (C, γ): (sinγ cosC, sinγ sinC, cosγ)
 * with γ = 0 along +z_lum.  The engine maps it as
 *     world = x·c0 + y·c90 + z·aim,  c90 = c0 × aim
 * (so C runs counter-clockwise seen from the γ = 180° side, as Radiance's
 * ies2rad: for aim = −z, c0 = +x, C = 90° is +y).
 * Inverse: C in [0, 2π), γ in [0, π] of a luminaire-frame unit vector. */
void polmc_photometry_angles(const double v[3], double *C, double *gamma);

/* Exact sampling of a direction with density I(C,γ)·sinγ / flux (per dC dγ),
 * the algorithm of the header comment; all u in (0,1).  C in [0, 2π]. */
void polmc_photometry_sample(const polmc_photometry *p, double u_cell, double u_g, double u_c,
                             double *C, double *gamma);

/* The building blocks, for the tests and for whoever ports them:
 * ∫_{g0}^{g1} m(γ) sinγ dγ with m linear from m0 at g0 to m1 at g1
 * (0 <= g0 < g1 <= π; m0·W0 + m1·W1 above), and the γ of step 2 of the
 * sampling in that cell for uniform u. */
double polmc_photometry_gamma_integral(double g0, double g1, double m0, double m1);
double polmc_photometry_sample_gamma(double g0, double g1, double m0, double m1, double u);

#endif
