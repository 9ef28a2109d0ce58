/* The photometric table: format dispatch, the full-circle expansion, the
 * exact cell integrals, evaluation and sampling (the algorithm is stated in
 * photometry.h; the readers are ies.c and eulumdat.c). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "photometry/photometry_internal.h"

/* the largest intensity accepted, cd after every factor (the Sun seen from
 * the Earth is about 3e27 cd): keeps every sum and product finite */
#define PHOT_MAX_CD 1e30

/* ---- messages and numbers ------------------------------------------------ */

int phot_fail(char err[POLMC_PHOT_ERR], const char *name, int line, const char *fmt, ...)
{
    char msg[POLMC_PHOT_ERR];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* a long name or message is cut at POLMC_PHOT_ERR: still one line */
    int n = line > 0 ? snprintf(err, POLMC_PHOT_ERR, "%.96s: line %d: %.140s", name, line, msg)
                     : snprintf(err, POLMC_PHOT_ERR, "%.96s: %.150s", name, msg);
    (void)n;
    /* one line, whatever the file name or a quoted token holds */
    for (char *q = err; *q; q++)
        if (*q == '\n' || *q == '\r') *q = ' ';
    return -1;
}

const char *phot_quote(const char *s, size_t n, char *buf, size_t cap)
{
    /* 'at most 20 characters..' */
    size_t k = 0, lim = cap < 26 ? cap - 6 : 20;
    buf[k++] = '\'';
    for (size_t i = 0; i < n && i < lim; i++)
        buf[k++] = isprint((unsigned char)s[i]) ? s[i] : '?';
    if (n > lim) {
        buf[k++] = '.';
        buf[k++] = '.';
    }
    buf[k++] = '\'';
    buf[k] = '\0';
    return buf;
}

int phot_number(const char *s, size_t n, int decimal_comma, double *out)
{
    char buf[72];
    size_t i = 0, k = 0;
    int digits = 0, point = 0;
    if (n == 0 || n >= sizeof buf) return -1;
    if (s[i] == '+' || s[i] == '-') buf[k++] = s[i++];
    for (; i < n; i++) {
        char ch = s[i];
        if (ch >= '0' && ch <= '9') {
            buf[k++] = ch;
            digits++;
        } else if ((ch == '.' || (decimal_comma && ch == ',')) && !point) {
            buf[k++] = '.';
            point = 1;
        } else {
            break;
        }
    }
    if (!digits) return -1;
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        buf[k++] = s[i++];
        if (i < n && (s[i] == '+' || s[i] == '-')) buf[k++] = s[i++];
        int ed = 0;
        for (; i < n && s[i] >= '0' && s[i] <= '9'; i++, ed++) buf[k++] = s[i];
        if (!ed) return -1;
    }
    if (i != n) return -1;
    buf[k] = '\0';
    errno = 0;
    double v = strtod(buf, NULL);
    /* underflow to a tiny value is harmless; overflow is not a number we
     * could use */
    if (!isfinite(v)) return -1;
    *out = v;
    return 0;
}

/* ---- the cell integrals -------------------------------------------------- */

/* H − sin H without cancellation: its Taylor series below 1, where the
 * direct difference would lose up to all digits (H = 1e-4: 8 of 16) */
static double h_minus_sin(double h)
{
    if (fabs(h) >= 1.0) return h - sin(h);
    double h2 = h * h, term = h * h2 / 6.0, sum = 0.0;
    for (int k = 2; k < 30 && term != 0.0; k++) {
        sum += term;
        term *= -h2 / ((2.0 * k) * (2.0 * k + 1.0));
        if (fabs(term) < 1e-18 * fabs(sum)) break;
    }
    return sum;
}

/* 1 − cos H = 2 sin²(H/2): no cancellation */
static double one_minus_cos(double h)
{
    double s = sin(0.5 * h);
    return 2.0 * s * s;
}

/* ∫ over [ga, ga + H] of (the linear function that is ma at ga and mb at
 * ga + H) · sinγ dγ; photometry.h's W0, W1 */
static double lin_sin_integral(double ga, double h, double ma, double mb)
{
    if (!(h > 0.0)) return 0.0;
    double gb = ga + h, b = one_minus_cos(h), d = h_minus_sin(h);
    double w0 = (sin(ga) * b + cos(ga) * d) / h;
    double w1 = (sin(gb) * b - cos(gb) * d) / h;
    return ma * w0 + mb * w1;
}

double polmc_photometry_gamma_integral(double g0, double g1, double m0, double m1)
{
    return lin_sin_integral(g0, g1 - g0, m0, m1);
}

double polmc_photometry_sample_gamma(double g0, double g1, double m0, double m1, double u)
{
    double h = g1 - g0;
    double total = lin_sin_integral(g0, h, m0, m1);
    if (!(total > 0.0) || !(h > 0.0)) return g0 + 0.5 * h;
    double target = u * total, slope = (m1 - m0) / h;
    double lo = 0.0, hi = h, x = u * h;
    for (int it = 0; it < POLMC_PHOT_NEWTON_MAX; it++) {
        double mx = m0 + slope * x;
        /* the partial integral over [g0, g0 + x] by the same formula */
        double r = lin_sin_integral(g0, x, m0, mx) - target;
        if (r > 0.0)
            hi = x;
        else
            lo = x;
        double dens = mx * sin(g0 + x), xn;
        if (dens > 0.0) {
            xn = x - r / dens;
            if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
        } else {
            xn = 0.5 * (lo + hi);
        }
        double step = fabs(xn - x);
        x = xn;
        if (step <= 1e-14 * h || hi - lo <= 1e-15 * h) break;
    }
    if (x < 0.0) x = 0.0;
    if (x > h) x = h;
    /* g0 + (g1 − g0) may round above g1: the sample stays in its cell */
    double g = g0 + x;
    return g > g1 ? g1 : g;
}

/* ---- building the table -------------------------------------------------- */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int same_angle(double a, double b)
{
    return fabs(a - b) <= PHOT_ANGLE_EPS;
}

/* the images of the stored angle s (degrees) under sym, into out; their
 * number */
static int images(enum phot_symmetry sym, double s, double out[4])
{
    switch (sym) {
    case PHOT_SYM_MIRROR_0:
        out[0] = s;
        out[1] = 360.0 - s;
        return 2;
    case PHOT_SYM_MIRROR_90:
        out[0] = s;
        out[1] = s <= 180.0 ? 180.0 - s : 540.0 - s;
        if (out[1] < 0.0) out[1] += 360.0;
        return 2;
    case PHOT_SYM_QUADRANT:
        out[0] = s;
        out[1] = 180.0 - s;
        out[2] = 180.0 + s;
        out[3] = 360.0 - s;
        return 4;
    default:
        out[0] = s;
        return 1;
    }
}

/* the stored plane whose angle (or an image of it) is a; direct matches
 * first, so that a stored 360 plane is used for 360 */
static int stored_plane(enum phot_symmetry sym, int nstored, const double *cdeg, double a)
{
    for (int k = 0; k < nstored; k++)
        if (same_angle(cdeg[k], a)) return k;
    for (int k = 0; k < nstored; k++) {
        double im[4];
        int n = images(sym, cdeg[k], im);
        for (int j = 0; j < n; j++)
            if (same_angle(im[j], a)) return k;
    }
    if (same_angle(a, 360.0)) return stored_plane(sym, nstored, cdeg, 0.0);
    return -1;
}

static double rad_c(double deg)
{
    return deg * (PHOT_PI / 180.0);
}

/* γ in radians, kept within [0, π] whatever the rounding of 180·(π/180) */
static double rad_g(double deg)
{
    double r = deg * (PHOT_PI / 180.0);
    return r < 0.0 ? 0.0 : r > PHOT_PI ? PHOT_PI : r;
}

int phot_build(polmc_photometry *p, enum phot_symmetry sym, int nstored, const double *cdeg,
               int ng, const double *gdeg, const double *Istored, const char *name,
               char err[POLMC_PHOT_ERR])
{
    double *full = NULL;
    int *src = NULL, nfull = 0;
    if (sym == PHOT_SYM_ROTATIONAL) {
        full = malloc(2 * sizeof *full);
        src = malloc(2 * sizeof *src);
        if (!full || !src) goto nomem;
        full[0] = 0.0;
        full[1] = 360.0;
        src[0] = src[1] = 0;
        nfull = 2;
    } else {
        full = malloc(((size_t)nstored * 4 + 1) * sizeof *full);
        if (!full) goto nomem;
        for (int k = 0; k < nstored; k++) {
            double im[4];
            int n = images(sym, cdeg[k], im);
            for (int j = 0; j < n; j++) full[nfull++] = im[j];
        }
        full[nfull++] = 360.0;
        qsort(full, (size_t)nfull, sizeof *full, cmp_double);
        int m = 0;
        for (int k = 0; k < nfull; k++)
            if (m == 0 || !same_angle(full[k], full[m - 1])) full[m++] = full[k];
        nfull = m;
        if (!same_angle(full[0], 0.0)) {
            free(full);
            return phot_fail(err, name, 0, "the C planes (with their mirror images) do not include C = 0");
        }
        src = malloc((size_t)nfull * sizeof *src);
        if (!src) goto nomem;
        for (int k = 0; k < nfull; k++) {
            src[k] = stored_plane(sym, nstored, cdeg, full[k]);
            if (src[k] < 0) { /* cannot happen: every angle is an image */
                double a = full[k];
                free(full);
                free(src);
                return phot_fail(err, name, 0, "C plane %g has no stored plane", a);
            }
        }
    }

    /* the table only: the reader has set the opening */
    p->c = p->g = p->I = p->cell_cdf = NULL;
    p->nc = nfull;
    p->ng = ng;
    size_t ncell = (size_t)(nfull - 1) * (size_t)(ng - 1);
    p->c = malloc((size_t)nfull * sizeof *p->c);
    p->g = malloc((size_t)ng * sizeof *p->g);
    p->I = malloc((size_t)nfull * (size_t)ng * sizeof *p->I);
    p->cell_cdf = malloc((ncell + 1) * sizeof *p->cell_cdf);
    if (!p->c || !p->g || !p->I || !p->cell_cdf) goto nomem;
    for (int k = 0; k < nfull; k++) {
        p->c[k] = rad_c(full[k]);
        memcpy(p->I + (size_t)k * ng, Istored + (size_t)src[k] * ng, (size_t)ng * sizeof *p->I);
    }
    p->c[0] = 0.0;
    p->c[nfull - 1] = 2.0 * PHOT_PI;
    for (int j = 0; j < ng; j++) p->g[j] = rad_g(gdeg[j]);
    free(full);
    free(src);
    full = NULL;
    src = NULL;
    /* cells of zero width would divide 0 by 0 in the interpolation: the
     * readers ask for ascending degrees, but two of them within rounding
     * of each other (or of 180) can still meet in radians */
    for (int j = 1; j < ng; j++)
        if (!(p->g[j] > p->g[j - 1])) {
            double a = gdeg[j - 1], b = gdeg[j];
            polmc_photometry_free(p);
            return phot_fail(err, name, 0, "gamma angles %.17g and %.17g: too close to tell apart", a, b);
        }
    /* every value a finite, non-negative candela the sums below cannot
     * overflow (PHOT_MAX_CD is far above any luminaire's) */
    for (size_t k = 0; k < (size_t)nfull * (size_t)ng; k++)
        if (!(p->I[k] >= 0.0 && p->I[k] <= PHOT_MAX_CD)) {
            double v = p->I[k];
            polmc_photometry_free(p);
            return phot_fail(err, name, 0, "intensity %g cd (after the file's factors): must be from 0 to %g",
                             v, PHOT_MAX_CD);
        }

    /* the cells' integrals: the cdf by a running sum (monotone), the flux
     * by a compensated one */
    double run = 0.0, sum = 0.0, comp = 0.0;
    p->cell_cdf[0] = 0.0;
    for (int ic = 0; ic + 1 < p->nc; ic++) {
        double dc = p->c[ic + 1] - p->c[ic];
        const double *a = p->I + (size_t)ic * ng, *b = a + ng;
        for (int ig = 0; ig + 1 < ng; ig++) {
            double m0 = 0.5 * (a[ig] + b[ig]), m1 = 0.5 * (a[ig + 1] + b[ig + 1]);
            double v = dc * lin_sin_integral(p->g[ig], p->g[ig + 1] - p->g[ig], m0, m1);
            run += v;
            p->cell_cdf[(size_t)ic * (ng - 1) + ig + 1] = run;
            double t = sum + v;
            comp += fabs(sum) >= fabs(v) ? (sum - t) + v : (v - t) + sum;
            sum = t;
        }
    }
    p->flux = sum + comp;
    if (!(run > 0.0) || !(p->flux > 0.0)) {
        polmc_photometry_free(p);
        return phot_fail(err, name, 0, "the luminaire emits nothing: zero flux (every intensity is zero)");
    }
    if (!isfinite(run) || !isfinite(p->flux)) { /* cannot happen below PHOT_MAX_CD */
        polmc_photometry_free(p);
        return phot_fail(err, name, 0, "the flux is not a finite number");
    }
    for (size_t k = 1; k <= ncell; k++) p->cell_cdf[k] /= run;
    p->cell_cdf[ncell] = 1.0;
    return 0;

nomem:
    free(full);
    free(src);
    polmc_photometry_free(p);
    return phot_fail(err, name, 0, "out of memory");
}

/* ---- the public functions ------------------------------------------------ */

int polmc_photometry_parse(const char *text, size_t len, const char *name, polmc_photometry *p,
                           char err[POLMC_PHOT_ERR])
{
    memset(p, 0, sizeof *p);
    err[0] = '\0';
    if (!name) name = "photometry";
    /* IES by its first line or by a TILT= line anywhere (LM-63-1986 files
     * have no header line); everything else is read as EULUMDAT, whose
     * first line is free text */
    size_t i = 0;
    if (len >= 3 && (unsigned char)text[0] == 0xEF && (unsigned char)text[1] == 0xBB &&
        (unsigned char)text[2] == 0xBF)
        i = 3;
    int ies = (len - i >= 5 && strncmp(text + i, "IESNA", 5) == 0) ||
              (len - i >= 4 && strncmp(text + i, "IES:", 4) == 0);
    for (size_t k = i; !ies && k < len; k++) {
        if (k > i && text[k - 1] != '\n' && text[k - 1] != '\r') continue;
        size_t j = k;
        while (j < len && (text[j] == ' ' || text[j] == '\t')) j++;
        if (len - j >= 5 && strncmp(text + j, "TILT", 4) == 0) {
            size_t e = j + 4;
            while (e < len && (text[e] == ' ' || text[e] == '\t')) e++;
            if (e < len && text[e] == '=') ies = 1;
        }
    }
    int rc = ies ? phot_parse_ies(text + i, len - i, name, p, err)
                 : phot_parse_eulumdat(text + i, len - i, name, p, err);
    if (rc != 0) {
        polmc_photometry_free(p);
        memset(p, 0, sizeof *p);
        if (!err[0]) phot_fail(err, name, 0, "cannot be read");
    }
    return rc;
}

int polmc_photometry_read(const char *path, polmc_photometry *p, char err[POLMC_PHOT_ERR])
{
    memset(p, 0, sizeof *p);
    FILE *f = fopen(path, "rb");
    if (!f) return phot_fail(err, path, 0, "cannot open: %s", strerror(errno));
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    while (buf) {
        n += fread(buf + n, 1, cap - n, f);
        if (n < cap) break;
        if (cap >= ((size_t)1 << 26)) { /* 64 MiB: not a photometric file */
            free(buf);
            fclose(f);
            return phot_fail(err, path, 0, "too large for a photometric file");
        }
        char *bigger = realloc(buf, cap *= 2);
        if (!bigger) free(buf);
        buf = bigger;
    }
    int bad = ferror(f);
    fclose(f);
    if (!buf) return phot_fail(err, path, 0, "out of memory");
    if (bad) {
        free(buf);
        return phot_fail(err, path, 0, "read error");
    }
    int rc = polmc_photometry_parse(buf, n, path, p, err);
    free(buf);
    return rc;
}

void polmc_photometry_free(polmc_photometry *p)
{
    if (!p) return;
    free(p->c);
    free(p->g);
    free(p->I);
    free(p->cell_cdf);
    p->c = p->g = p->I = p->cell_cdf = NULL;
    p->nc = p->ng = 0;
}

int polmc_photometry_copy(polmc_photometry *dst, const polmc_photometry *src)
{
    *dst = *src;
    dst->c = dst->g = dst->I = dst->cell_cdf = NULL;
    /* an empty table (freed, or a failed parse) copies as an empty one */
    if (!src->c || !src->g || !src->I || !src->cell_cdf || src->nc < 2 || src->ng < 2) {
        dst->nc = dst->ng = 0;
        return 0;
    }
    size_t nc = (size_t)src->nc, ng = (size_t)src->ng;
    size_t ncell = (nc - 1) * (ng - 1);
    dst->c = malloc(nc * sizeof *dst->c);
    dst->g = malloc(ng * sizeof *dst->g);
    dst->I = malloc(nc * ng * sizeof *dst->I);
    dst->cell_cdf = malloc((ncell + 1) * sizeof *dst->cell_cdf);
    if (!dst->c || !dst->g || !dst->I || !dst->cell_cdf) {
        polmc_photometry_free(dst);
        return -1;
    }
    memcpy(dst->c, src->c, nc * sizeof *dst->c);
    memcpy(dst->g, src->g, ng * sizeof *dst->g);
    memcpy(dst->I, src->I, nc * ng * sizeof *dst->I);
    memcpy(dst->cell_cdf, src->cell_cdf, (ncell + 1) * sizeof *dst->cell_cdf);
    return 0;
}

/* the interval k of ascending x[0..n) with x[k] <= v <= x[k+1], k in
 * [0, n-2] (v within [x[0], x[n-1]]) */
static int interval(const double *x, int n, double v)
{
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = lo + (hi - lo) / 2;
        if (x[mid] <= v)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

double polmc_photometry_intensity(const polmc_photometry *p, double C, double gamma)
{
    if (!(gamma >= p->g[0] && gamma <= p->g[p->ng - 1]) || !isfinite(C)) return 0.0;
    double twopi = 2.0 * PHOT_PI;
    C = fmod(C, twopi);
    if (C < 0.0) C += twopi;
    if (C >= twopi) C = 0.0;
    int ic = interval(p->c, p->nc, C), ig = interval(p->g, p->ng, gamma);
    double t = (C - p->c[ic]) / (p->c[ic + 1] - p->c[ic]);
    double s = (gamma - p->g[ig]) / (p->g[ig + 1] - p->g[ig]);
    const double *a = p->I + (size_t)ic * p->ng + ig, *b = a + p->ng;
    return (1.0 - t) * (1.0 - s) * a[0] + t * (1.0 - s) * b[0] + (1.0 - t) * s * a[1] +
           t * s * b[1];
}

void polmc_photometry_angles(const double v[3], double *C, double *gamma)
{
    double rho = hypot(v[0], v[1]);
    *gamma = atan2(rho, v[2]);
    double c = atan2(v[1], v[0]);
    if (c < 0.0) c += 2.0 * PHOT_PI;
    if (c >= 2.0 * PHOT_PI) c = 0.0;
    *C = c;
}

void polmc_photometry_sample(const polmc_photometry *p, double u_cell, double u_g, double u_c,
                             double *C, double *gamma)
{
    int ncell = (p->nc - 1) * (p->ng - 1);
    /* the largest k with cell_cdf[k] <= u_cell: then cell_cdf[k+1] > u_cell,
     * so a cell of zero integral (equal neighbours) is never the answer */
    int lo = 0, hi = ncell;
    while (hi - lo > 1) {
        int mid = lo + (hi - lo) / 2;
        if (p->cell_cdf[mid] <= u_cell)
            lo = mid;
        else
            hi = mid;
    }
    int k = lo;
    /* u_cell within rounding of 1: the last cell of positive integral */
    while (k > 0 && !(p->cell_cdf[k + 1] > p->cell_cdf[k])) k--;
    int ic = k / (p->ng - 1), ig = k % (p->ng - 1);
    const double *a = p->I + (size_t)ic * p->ng + ig, *b = a + p->ng;
    double g0 = p->g[ig], g1 = p->g[ig + 1];
    double m0 = 0.5 * (a[0] + b[0]), m1 = 0.5 * (a[1] + b[1]);
    double gam = polmc_photometry_sample_gamma(g0, g1, m0, m1, u_g);
    double s = (gam - g0) / (g1 - g0);
    double ia = (1.0 - s) * a[0] + s * a[1], ib = (1.0 - s) * b[0] + s * b[1];
    double t;
    if (ia + ib > 0.0)
        t = u_c * (ia + ib) / (ia + sqrt(ia * ia * (1.0 - u_c) + u_c * ib * ib));
    else
        t = u_c;
    if (t > 1.0) t = 1.0;
    if (t < 0.0) t = 0.0;
    *C = p->c[ic] + t * (p->c[ic + 1] - p->c[ic]);
    *gamma = gam;
}
