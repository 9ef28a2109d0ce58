/* IES LM-63 files (1986 without a header line, "IESNA91", "IESNA:LM-63-1995",
 * "IESNA:LM-63-2002", "IES:LM-63-2019"), type C photometry, TILT=NONE.
 *
 * Layout: free text and [KEYWORD] lines up to the TILT= line; then numbers
 * separated by blanks or commas, wrapping lines anywhere:
 *   lamps, lumens per lamp (-1: absolute photometry), candela multiplier,
 *   number of vertical angles, number of horizontal angles, photometric type
 *   (1 = C), units (1 feet, 2 metres), width, length, height;
 *   ballast factor, ballast-lamp photometric factor (1986–1995; "future use"
 *   in 2002, the file generation type in 2019: not a factor), input watts;
 *   the vertical angles γ, the horizontal angles C, then for each horizontal
 *   angle the candela values at the vertical angles.
 * Width is along the 90°–270° axis, length along 0°–180° (LM-63-2002 §5.11);
 * negative width and length give a circular opening of that diameter (one
 * of them 0 or both equal); a negative height (a sphere or cylinder in
 * LM-63-2002) is taken as its magnitude.  Intensity = value × candela
 * multiplier × ballast factor (× the ballast-lamp photometric factor for
 * 1986–1995).  A file too short for its counts is refused before anything
 * is allocated.
 * The horizontal angles say the symmetry: one angle 0 (rotational), 0..90
 * (each quadrant), 0..180 (about the 0–180 plane), 90..270 (LM-63-2002:
 * about the 90–270 plane), 0..360 (none). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "photometry/photometry_internal.h"

typedef struct {
    const char *t;
    size_t len, pos;
    int line;          /* the line at pos */
    const char *name;
    char *err;
} lexer;

static int is_sep(char ch)
{
    /* 0x1A: the DOS end-of-file mark some old files end with */
    return ch == ' ' || ch == '\t' || ch == ',' || ch == '\r' || ch == '\n' || ch == '\f' ||
           ch == '\v' || ch == 0x1A;
}

/* the next token: its start, length and line; 0, or -1 at the end */
static int next_token(lexer *lx, const char **tok, size_t *n, int *line)
{
    while (lx->pos < lx->len && is_sep(lx->t[lx->pos])) {
        char ch = lx->t[lx->pos++];
        /* CRLF, LF and CR each end one line */
        if (ch == '\n' || (ch == '\r' && !(lx->pos < lx->len && lx->t[lx->pos] == '\n')))
            lx->line++;
    }
    if (lx->pos >= lx->len) return -1;
    size_t start = lx->pos;
    while (lx->pos < lx->len && !is_sep(lx->t[lx->pos])) lx->pos++;
    *tok = lx->t + start;
    *n = lx->pos - start;
    *line = lx->line;
    return 0;
}

/* the next number, called `what` in messages; its line in *line */
static int number(lexer *lx, const char *what, double *v, int *line)
{
    const char *tok;
    size_t n;
    if (next_token(lx, &tok, &n, line) != 0)
        return phot_fail(lx->err, lx->name, lx->line, "the file ends before the %s", what);
    if (phot_number(tok, n, 0, v) != 0) {
        char q[32];
        return phot_fail(lx->err, lx->name, *line, "%s: not a number (%s)", what,
                         phot_quote(tok, n, q, sizeof q));
    }
    return 0;
}

static int count(lexer *lx, const char *what, int min, int *out)
{
    double v;
    int line;
    if (number(lx, what, &v, &line) != 0) return -1;
    if (v != floor(v) || v < min || v > PHOT_MAX_COUNT)
        return phot_fail(lx->err, lx->name, line, "%s %g: must be a whole number from %d to %d",
                         what, v, min, PHOT_MAX_COUNT);
    *out = (int)v;
    return 0;
}

/* does line [s, s+n) start with word, the rest blank? */
static int line_is(const char *s, size_t n, const char *word)
{
    size_t w = strlen(word);
    if (n < w || strncmp(s, word, w) != 0) return 0;
    for (size_t i = w; i < n; i++)
        if (s[i] != ' ' && s[i] != '\t') return 0;
    return 1;
}

int phot_parse_ies(const char *text, size_t len, const char *name, polmc_photometry *p,
                   char err[POLMC_PHOT_ERR])
{
    /* the header: the version line, keywords, TILT= */
    int version = 1986, line = 1, tilt_line = 0;
    size_t pos = 0, after_tilt = 0;
    while (pos < len && !tilt_line) {
        size_t e = pos;
        while (e < len && text[e] != '\n' && text[e] != '\r') e++;
        const char *s = text + pos;
        size_t n = e - pos;
        if (line == 1) {
            if (line_is(s, n, "IESNA:LM-63-1995"))
                version = 1995;
            else if (line_is(s, n, "IESNA:LM-63-2002"))
                version = 2002;
            else if (line_is(s, n, "IES:LM-63-2019"))
                version = 2019;
            else if (line_is(s, n, "IESNA91"))
                version = 1991;
            else if ((n >= 5 && strncmp(s, "IESNA", 5) == 0) || (n >= 4 && strncmp(s, "IES:", 4) == 0)) {
                char q[32];
                return phot_fail(err, name, 1,
                                 "unknown IES version %s (known: IESNA91, IESNA:LM-63-1995, "
                                 "IESNA:LM-63-2002, IES:LM-63-2019)",
                                 phot_quote(s, n, q, sizeof q));
            }
        }
        size_t b = 0;
        while (b < n && (s[b] == ' ' || s[b] == '\t')) b++;
        if (n - b >= 4 && strncmp(s + b, "TILT", 4) == 0) {
            size_t k = b + 4;
            while (k < n && (s[k] == ' ' || s[k] == '\t')) k++;
            if (k < n && s[k] == '=') {
                k++;
                while (k < n && (s[k] == ' ' || s[k] == '\t')) k++;
                if (!line_is(s + k, n - k, "NONE"))
                    return phot_fail(err, name, line, "tilt data not supported, only TILT=NONE");
                tilt_line = line;
            }
        }
        /* past the line end (CRLF as one) */
        if (e < len && text[e] == '\r' && e + 1 < len && text[e + 1] == '\n') e++;
        pos = e < len ? e + 1 : e;
        if (tilt_line) after_tilt = pos;
        line++;
    }
    if (!tilt_line) return phot_fail(err, name, 0, "no TILT= line (it ends the IES header)");

    lexer lx = {text, len, after_tilt, tilt_line + 1, name, err};
    double lamps, lumens, mult, ptype, units, width, length, height, ballast, bfactor, watts;
    int nv, nh, ln, lumens_line, mult_line, units_line, width_line, length_line, height_line;
    int ballast_line, bfactor_line;
    if (number(&lx, "number of lamps", &lamps, &ln) != 0) return -1;
    if (!(lamps >= 1) || lamps != floor(lamps))
        return phot_fail(err, name, ln, "number of lamps %g: must be a whole number >= 1", lamps);
    if (number(&lx, "lumens per lamp", &lumens, &lumens_line) != 0) return -1;
    if (number(&lx, "candela multiplier", &mult, &mult_line) != 0) return -1;
    if (count(&lx, "number of vertical angles", 2, &nv) != 0) return -1;
    if (count(&lx, "number of horizontal angles", 1, &nh) != 0) return -1;
    if (number(&lx, "photometric type", &ptype, &ln) != 0) return -1;
    if (ptype == 2 || ptype == 3)
        return phot_fail(err, name, ln, "photometric type %g (type %s) not supported, only type C (1)",
                         ptype, ptype == 2 ? "B" : "A");
    if (ptype != 1)
        return phot_fail(err, name, ln, "photometric type %g: must be 1 (type C)", ptype);
    if (number(&lx, "units type", &units, &units_line) != 0) return -1;
    if (number(&lx, "width", &width, &width_line) != 0) return -1;
    if (number(&lx, "length", &length, &length_line) != 0) return -1;
    if (number(&lx, "height", &height, &height_line) != 0) return -1;
    if (number(&lx, "ballast factor", &ballast, &ballast_line) != 0) return -1;
    if (number(&lx, version >= 2002 ? "future use / file generation type" : "ballast-lamp photometric factor",
               &bfactor, &bfactor_line) != 0)
        return -1;
    if (number(&lx, "input watts", &watts, &ln) != 0) return -1;

    if (!(lumens > 0) && lumens != -1)
        return phot_fail(err, name, lumens_line, "lumens per lamp %g: must be > 0, or -1 for absolute photometry", lumens);
    if (!(mult > 0))
        return phot_fail(err, name, mult_line, "candela multiplier %g: must be > 0", mult);
    if (units != 1 && units != 2)
        return phot_fail(err, name, units_line, "units type %g: must be 1 (feet) or 2 (metres)", units);
    if (!(ballast > 0))
        return phot_fail(err, name, ballast_line, "ballast factor %g: must be > 0", ballast);
    if (version < 2002 && !(bfactor > 0))
        return phot_fail(err, name, bfactor_line, "ballast-lamp photometric factor %g: must be > 0", bfactor);
    if (!isfinite(lumens * lamps))
        return phot_fail(err, name, lumens_line, "lumens per lamp %g × %g lamps: too large", lumens, lamps);
    /* a negative height (LM-63-2002: a sphere or a vertical cylinder) is
     * read as its size: the opening is then the disk or rectangle of width
     * and length, with that height */
    (void)height_line;
    if (height < 0) height = -height;
    /* the opening: negative width or length is the circular convention */
    double unit = units == 1 ? 0.3048 : 1.0;
    if (width < 0 || length < 0) {
        double d = width < 0 ? -width : -length;
        double other = width < 0 ? length : width;
        if (!(other == 0 || fabs(other) == d))
            return phot_fail(err, name, width < 0 ? width_line : length_line,
                             "width %g and length %g: an elliptical opening, not supported (a circle has width = length < 0)",
                             width, length);
        p->opening = POLMC_OPENING_DISK;
        p->width = p->length = d * unit;
    } else {
        p->opening = width == 0 && length == 0 ? POLMC_OPENING_POINT : POLMC_OPENING_RECT;
        p->width = width * unit;
        p->length = length * unit;
    }
    p->height = height * unit;
    double scale = mult * ballast * (version < 2002 ? bfactor : 1.0);

    /* every value takes at least two bytes (a digit and a separator): a
     * file too short for its counts is refused before the arrays are
     * allocated (10000 × 10000 values would be 800 MB) */
    {
        size_t need = (size_t)nv + (size_t)nh + (size_t)nv * (size_t)nh;
        if (need > (len - lx.pos + 1) / 2)
            return phot_fail(err, name, lx.line,
                             "the file ends before the %d vertical angles, %d horizontal angles and their candela values",
                             nv, nh);
    }
    double *vang = malloc((size_t)nv * sizeof *vang), *hang = malloc((size_t)nh * sizeof *hang);
    double *cd = malloc((size_t)nv * (size_t)nh * sizeof *cd);
    int rc = -1;
    if (!vang || !hang || !cd) {
        phot_fail(err, name, 0, "out of memory");
        goto done;
    }
    for (int k = 0; k < nv; k++) {
        if (number(&lx, "vertical angle", &vang[k], &ln) != 0) goto done;
        if (k == 0 && vang[0] != 0 && vang[0] != 90) {
            phot_fail(err, name, ln, "first vertical angle %g: must be 0 or 90 for type C", vang[0]);
            goto done;
        }
        if (k > 0 && !(vang[k] > vang[k - 1])) {
            phot_fail(err, name, ln, "vertical angles not ascending (%g after %g)", vang[k], vang[k - 1]);
            goto done;
        }
        if (vang[k] > 180) {
            phot_fail(err, name, ln, "vertical angle %g: beyond 180", vang[k]);
            goto done;
        }
    }
    for (int k = 0; k < nh; k++) {
        if (number(&lx, "horizontal angle", &hang[k], &ln) != 0) goto done;
        if (k == 0 && hang[0] != 0 && hang[0] != 90) {
            phot_fail(err, name, ln, "first horizontal angle %g: must be 0 (or 90 for the 90-270 symmetric form)", hang[0]);
            goto done;
        }
        if (k > 0 && !(hang[k] > hang[k - 1])) {
            phot_fail(err, name, ln, "horizontal angles not ascending (%g after %g)", hang[k], hang[k - 1]);
            goto done;
        }
        if (k == nh - 1) {
            double first = hang[0], last = hang[k];
            int ok = first == 0 ? (last == 0 || last == 90 || last == 180 || last == 360)
                                : last == 270;
            if (!ok) {
                phot_fail(err, name, ln,
                          first == 0 ? "last horizontal angle %g: must be 0, 90, 180 or 360"
                                     : "last horizontal angle %g: must be 270 when the first is 90",
                          last);
                goto done;
            }
        }
    }
    for (int h = 0; h < nh; h++)
        for (int v = 0; v < nv; v++) {
            double *x = &cd[(size_t)h * nv + v];
            if (number(&lx, "candela value", x, &ln) != 0) goto done;
            if (*x < 0) {
                phot_fail(err, name, ln, "candela value %g (horizontal angle %g, vertical angle %g): negative",
                          *x, hang[h], vang[v]);
                goto done;
            }
            *x *= scale;
        }
    {
        const char *tok;
        size_t n;
        int tl;
        if (next_token(&lx, &tok, &n, &tl) == 0) {
            char q[32];
            phot_fail(err, name, tl, "extra data after the %d candela values (%s)", nv * nh,
                      phot_quote(tok, n, q, sizeof q));
            goto done;
        }
    }

    enum phot_symmetry sym = PHOT_SYM_NONE;
    double last = hang[nh - 1];
    if (nh == 1)
        sym = PHOT_SYM_ROTATIONAL;
    else if (hang[0] == 90) {
        sym = PHOT_SYM_MIRROR_90;
        int has180 = 0;
        for (int k = 0; k < nh; k++) has180 |= hang[k] == 180;
        if (!has180) {
            phot_fail(err, name, 0, "horizontal angles from 90 to 270 must include 180");
            goto done;
        }
    } else if (last == 90)
        sym = PHOT_SYM_QUADRANT;
    else if (last == 180)
        sym = PHOT_SYM_MIRROR_0;
    else if (last == 0) { /* several angles all 0 is refused above (ascending) */
        sym = PHOT_SYM_ROTATIONAL;
    } else {
        /* full circle: the 360 plane is the 0 plane measured again */
        const double *a = cd, *b = cd + (size_t)(nh - 1) * nv;
        double peak = 0;
        for (size_t k = 0; k < (size_t)nv * nh; k++) peak = fmax(peak, cd[k]);
        for (int v = 0; v < nv; v++)
            if (fabs(a[v] - b[v]) > 1e-9 * peak) {
                phot_fail(err, name, 0,
                          "the 360 plane differs from the 0 plane at vertical angle %g (%g and %g cd)",
                          vang[v], b[v] / scale, a[v] / scale);
                goto done;
            }
    }
    if (phot_build(p, sym, nh, hang, nv, vang, cd, name, err) != 0) goto done;
    p->file_lumens = lumens == -1 ? -1.0 : lumens * lamps;
    snprintf(p->format, sizeof p->format, "IES LM-63-%d", version);
    rc = 0;
done:
    free(vang);
    free(hang);
    free(cd);
    return rc;
}
