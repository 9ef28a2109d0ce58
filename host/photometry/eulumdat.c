/* EULUMDAT (.ldt) files: one field per line, in this order:
 *   1 company/format identification   2 Ityp (0..3)   3 Isym (0..4)
 *   4 Mc, the C planes over 0..360°   5 Dc   6 Ng, the γ angles   7 Dg
 *   8..12 report, luminaire name and number, file name, date/user
 *   13..15 luminaire length (diameter), width, height (mm)
 *   16, 17 luminous area length (diameter), width (0: circular) (mm)
 *   18..21 luminous area height in the C0, C90, C180, C270 planes (mm)
 *   22 DFF %   23 LORL %   24 conversion factor for the intensities
 *   25 tilt during measurement   26 n, the number of lamp sets
 *   26a..26f: n lines each (all sets' 26a first, then all 26b, ...):
 *     number of lamps (negative: absolute photometry), type, total flux
 *     (lm), colour, colour rendering, wattage
 *   27 ten direct ratios   28 Mc C angles   29 Ng γ angles
 *   30 the intensities (cd/klm), Ng per stored C plane, the stored planes
 *      (Mc1..Mc2 of the C list, 1-based) by Isym:
 *        0: 1..Mc (no symmetry)            1: 1 (about the vertical axis)
 *        2: 1..Mc/2+1 (C0..C180, symmetric about the C0–C180 plane)
 *        3: 3Mc/4+1..3Mc/4+1+Mc/2 (C270 through C0 to C90, wrapping past
 *           the end of the list: symmetric about the C90–C270 plane)
 *        4: 1..Mc/4+1 (C0..C90, both planes)
 * Sources: the layout as documented by Paul Bourke's "EULUMDAT" page and
 * the DIALux knowledge base; the same Mc1/Mc2 table is in several readers.
 * Isym 3 stores C270 → C0 → C90 by that rule (a writer that stores C90 →
 * C270 instead cannot be told apart: same count; its file reads mirrored).
 * Decimal commas ("12,5") are read as points.  cd = cd/klm × (Σ of the lamp
 * sets' total flux)/1000, every lamp set counting (a set of 0 lm adds
 * nothing; the sum must be > 0): with absolute photometry (a negative number
 * of lamps, DIALux's convention) the flux field holds the luminaire's flux
 * and the same formula gives candela.  The cd/klm values are per 1000 lm of
 * lamp flux, so the table's flux is LORL × the lamps' flux.  Dc, when not 0,
 * must satisfy Mc × Dc = 360 (to 0.05°); the C angles themselves are read
 * from the file. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "photometry/photometry_internal.h"

/* the most lines read: 4 million, some 30 MB (an EULUMDAT file of 1° C
 * planes and 0.5° γ angles has 130 000) */
#define PHOT_LDT_MAX_LINES 4000000

typedef struct {
    const char *s;
    size_t n;
} span;

typedef struct {
    span *line;
    int nline;
    const char *name;
    char *err;
} ldt;

static span trim(span l)
{
    while (l.n && (l.s[0] == ' ' || l.s[0] == '\t')) l.s++, l.n--;
    while (l.n && (l.s[l.n - 1] == ' ' || l.s[l.n - 1] == '\t' || l.s[l.n - 1] == 0x1A)) l.n--;
    return l;
}

/* line k (1-based) must exist */
static int need(ldt *f, int k, const char *what)
{
    if (k > f->nline)
        return phot_fail(f->err, f->name, f->nline, "the file ends before the %s (line %d)", what, k);
    return 0;
}

static int num(ldt *f, int k, const char *what, double *v)
{
    if (need(f, k, what) != 0) return -1;
    span l = trim(f->line[k - 1]);
    if (l.n == 0) return phot_fail(f->err, f->name, k, "%s: missing (blank line)", what);
    if (phot_number(l.s, l.n, 1, v) != 0) {
        char q[32];
        return phot_fail(f->err, f->name, k, "%s: not a number (%s)", what, phot_quote(l.s, l.n, q, sizeof q));
    }
    return 0;
}

static int whole(ldt *f, int k, const char *what, int min, int max, int *out)
{
    double v;
    if (num(f, k, what, &v) != 0) return -1;
    if (v != floor(v) || v < min || v > max)
        return phot_fail(f->err, f->name, k, "%s %g: must be a whole number from %d to %d", what, v, min, max);
    *out = (int)v;
    return 0;
}

static int nonneg(ldt *f, int k, const char *what, double *v)
{
    if (num(f, k, what, v) != 0) return -1;
    if (*v < 0) return phot_fail(f->err, f->name, k, "%s %g: negative", what, *v);
    return 0;
}

int phot_parse_eulumdat(const char *text, size_t len, const char *name, polmc_photometry *p,
                        char err[POLMC_PHOT_ERR])
{
    ldt f = {NULL, 0, name, err};
    int rc = -1;
    double *cang = NULL, *gang = NULL, *cd = NULL, *sc = NULL;
    /* the lines; CRLF, LF and CR each end one */
    size_t cap = 64;
    f.line = malloc(cap * sizeof *f.line);
    if (!f.line) return phot_fail(err, name, 0, "out of memory");
    for (size_t pos = 0; pos < len;) {
        size_t e = pos;
        while (e < len && text[e] != '\n' && text[e] != '\r') e++;
        if ((size_t)f.nline == cap) {
            span *bigger = realloc(f.line, (cap *= 2) * sizeof *f.line);
            if (!bigger) {
                phot_fail(err, name, 0, "out of memory");
                goto done;
            }
            f.line = bigger;
        }
        if (f.nline >= PHOT_LDT_MAX_LINES) {
            phot_fail(err, name, 0, "more than %d lines: too large for an EULUMDAT file", PHOT_LDT_MAX_LINES);
            goto done;
        }
        f.line[f.nline++] = (span){text + pos, e - pos};
        if (e < len && text[e] == '\r' && e + 1 < len && text[e + 1] == '\n') e++;
        pos = e + 1;
    }
    if (f.nline == 0) {
        phot_fail(err, name, 0, "empty (neither an IES nor an EULUMDAT file)");
        goto done;
    }

    int ityp, isym, mc, ng, nsets;
    double dc;
    if (whole(&f, 2, "type indicator Ityp", 0, 3, &ityp) != 0) goto done;
    if (whole(&f, 3, "symmetry indicator Isym", 0, 4, &isym) != 0) goto done;
    if (whole(&f, 4, "number of C planes Mc", 1, PHOT_MAX_COUNT, &mc) != 0) goto done;
    if (nonneg(&f, 5, "distance between C planes Dc", &dc) != 0) goto done;
    if (whole(&f, 6, "number of gamma angles Ng", 2, PHOT_MAX_COUNT, &ng) != 0) goto done;
    /* Dc = 0 says the planes are not equidistant; otherwise the Mc planes
     * cover the circle (Mc = 1, a rotational file, may give any Dc) */
    if (mc > 1 && dc > 0 && fabs(mc * dc - 360.0) > 0.05) {
        phot_fail(err, name, 5, "Mc %d and Dc %g inconsistent: Mc × Dc must be 360 (or Dc 0 for unequal steps)",
                  mc, dc);
        goto done;
    }
    if ((isym == 2 && mc % 2 != 0) || ((isym == 3 || isym == 4) && mc % 4 != 0)) {
        phot_fail(err, name, 4, "number of C planes Mc %d: must be a multiple of %d for Isym %d", mc,
                  isym == 2 ? 2 : 4, isym);
        goto done;
    }
    double area_l, area_w, h[4], cfli;
    if (nonneg(&f, 16, "length/diameter of the luminous area", &area_l) != 0) goto done;
    if (nonneg(&f, 17, "width of the luminous area", &area_w) != 0) goto done;
    for (int k = 0; k < 4; k++)
        if (nonneg(&f, 18 + k, "height of the luminous area", &h[k]) != 0) goto done;
    if (num(&f, 24, "conversion factor for luminous intensities", &cfli) != 0) goto done;
    /* the interface defines cd = cd/klm × flux/1000; a factor other than 1
     * would have to multiply them too: refused rather than guessed */
    if (fabs(cfli - 1.0) > 1e-9) {
        phot_fail(err, name, 24, "conversion factor for luminous intensities %g: only 1 is supported", cfli);
        goto done;
    }
    if (whole(&f, 26, "number of lamp sets", 1, 100, &nsets) != 0) goto done;
    double flux = 0;
    for (int k = 0; k < nsets; k++) {
        double lamps, phi;
        if (num(&f, 27 + k, "number of lamps", &lamps) != 0) goto done;
        if (lamps == 0 || lamps != floor(lamps)) {
            phot_fail(err, name, 27 + k, "number of lamps %g: must be a whole number, not 0 (negative: absolute photometry)", lamps);
            goto done;
        }
        if (num(&f, 27 + 2 * nsets + k, "total luminous flux of the lamp set (lumens)", &phi) != 0) goto done;
        if (!(phi >= 0) || phi > 1e12) {
            phot_fail(err, name, 27 + 2 * nsets + k, "total luminous flux of the lamp set %g: must be from 0 to 1e12 lm", phi);
            goto done;
        }
        flux += phi;
    }
    if (!(flux > 0)) {
        phot_fail(err, name, 27 + 2 * nsets, "total luminous flux of the lamp sets: 0 lm");
        goto done;
    }
    int first_c = 27 + 6 * nsets + 10, first_g = first_c + mc, first_i = first_g + ng;
    for (int k = 0; k < 10; k++) {
        double dr;
        if (num(&f, 27 + 6 * nsets + k, "direct ratio", &dr) != 0) goto done;
    }

    /* every line the table needs is there before anything is allocated */
    {
        int nst_max = isym == 1 ? 1 : isym == 2 || isym == 3 ? mc / 2 + 1 : isym == 4 ? mc / 4 + 1 : mc;
        long long last = (long long)first_i + (long long)nst_max * ng - 1;
        if (last > f.nline) {
            phot_fail(err, name, f.nline, "the file ends before the intensities (%d lines, %lld needed)", f.nline, last);
            goto done;
        }
    }
    cang = malloc((size_t)mc * sizeof *cang);
    gang = malloc((size_t)ng * sizeof *gang);
    if (!cang || !gang) {
        phot_fail(err, name, 0, "out of memory");
        goto done;
    }
    for (int k = 0; k < mc; k++) {
        int ln = first_c + k;
        if (num(&f, ln, "C angle", &cang[k]) != 0) goto done;
        if (k == 0 && cang[0] != 0) {
            phot_fail(err, name, ln, "first C angle %g: must be 0", cang[0]);
            goto done;
        }
        if (k > 0 && !(cang[k] > cang[k - 1])) {
            phot_fail(err, name, ln, "C angles not ascending (%g after %g)", cang[k], cang[k - 1]);
            goto done;
        }
        if (cang[k] >= 360) {
            phot_fail(err, name, ln, "C angle %g: must be below 360", cang[k]);
            goto done;
        }
    }
    for (int k = 0; k < ng; k++) {
        int ln = first_g + k;
        if (num(&f, ln, "gamma angle", &gang[k]) != 0) goto done;
        if (gang[k] < 0 || gang[k] > 180) {
            phot_fail(err, name, ln, "gamma angle %g: must be within 0 to 180", gang[k]);
            goto done;
        }
        if (k > 0 && !(gang[k] > gang[k - 1])) {
            phot_fail(err, name, ln, "gamma angles not ascending (%g after %g)", gang[k], gang[k - 1]);
            goto done;
        }
    }

    /* the stored planes (0-based indices into the C list) */
    int nst, start;
    enum phot_symmetry sym;
    switch (isym) {
    case 1: nst = 1, start = 0, sym = PHOT_SYM_ROTATIONAL; break;
    case 2: nst = mc / 2 + 1, start = 0, sym = PHOT_SYM_MIRROR_0; break;
    case 3: nst = mc / 2 + 1, start = 3 * mc / 4, sym = PHOT_SYM_MIRROR_90; break;
    case 4: nst = mc / 4 + 1, start = 0, sym = PHOT_SYM_QUADRANT; break;
    default: nst = mc, start = 0, sym = PHOT_SYM_NONE; break;
    }
    sc = malloc((size_t)nst * sizeof *sc);
    cd = malloc((size_t)nst * (size_t)ng * sizeof *cd);
    if (!sc || !cd) {
        phot_fail(err, name, 0, "out of memory");
        goto done;
    }
    for (int k = 0; k < nst; k++) sc[k] = cang[(start + k) % mc];
    /* the symmetric half or quadrant must end where its symmetry says */
    {
        double want_first = isym == 3 ? 270 : 0, want_last = isym == 2 ? 180 : isym >= 3 ? 90 : sc[nst - 1];
        if (sc[0] != want_first || sc[nst - 1] != want_last) {
            phot_fail(err, name, first_c,
                      "the stored C planes for Isym %d run from %g to %g: must be %g to %g", isym, sc[0],
                      sc[nst - 1], want_first, want_last);
            goto done;
        }
    }
    double scale = flux / 1000.0;
    for (int k = 0; k < nst; k++)
        for (int j = 0; j < ng; j++) {
            int ln = first_i + k * ng + j;
            double *x = &cd[(size_t)k * ng + j];
            if (num(&f, ln, "luminous intensity (cd/klm)", x) != 0) goto done;
            if (*x < 0) {
                phot_fail(err, name, ln, "luminous intensity %g (C %g, gamma %g): negative", *x, sc[k], gang[j]);
                goto done;
            }
            *x *= scale;
        }
    for (int ln = first_i + nst * ng; ln <= f.nline; ln++)
        if (trim(f.line[ln - 1]).n) {
            span l = trim(f.line[ln - 1]);
            char q[32];
            phot_fail(err, name, ln, "extra data after the %d intensities (%s)", nst * ng,
                      phot_quote(l.s, l.n, q, sizeof q));
            goto done;
        }
    if (area_w == 0 && area_l == 0)
        p->opening = POLMC_OPENING_POINT;
    else if (area_w == 0)
        p->opening = POLMC_OPENING_DISK;
    else
        p->opening = POLMC_OPENING_RECT;
    p->length = area_l / 1000.0;
    p->width = (area_w == 0 ? area_l : area_w) / 1000.0;
    /* one height for the opening: the largest of the four planes' */
    p->height = fmax(fmax(h[0], h[1]), fmax(h[2], h[3])) / 1000.0;
    if (phot_build(p, sym, nst, sc, ng, gang, cd, name, err) != 0) goto done;
    p->file_lumens = flux;
    strcpy(p->format, "EULUMDAT");
    (void)ityp;
    rc = 0;
done:
    free(f.line);
    free(cang);
    free(gang);
    free(sc);
    free(cd);
    return rc;
}
