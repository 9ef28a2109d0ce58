/* What ies.c, eulumdat.c and photometry.c share: messages, numbers, and the
 * expansion of a file's stored C planes into the full circle. */
#ifndef POLMC_PHOTOMETRY_INTERNAL_H
#define POLMC_PHOTOMETRY_INTERNAL_H

#include "photometry/photometry.h"

#define PHOT_PI 3.14159265358979323846
/* the most angles either format may give (of each kind) */
#define PHOT_MAX_COUNT 10000
/* two angles in degrees closer than this are the same (files give a few
 * decimals; mirror images such as 360 − 0.1 round in the last bit) */
#define PHOT_ANGLE_EPS 1e-9

/* Formats "NAME: line N: MESSAGE" (line <= 0: "NAME: MESSAGE") into err,
 * newlines in the message or name replaced by spaces; returns -1. */
int phot_fail(char err[POLMC_PHOT_ERR], const char *name, int line, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* A decimal number (optional sign, digits with an optional point, an
 * optional exponent; with decimal_comma a ',' may stand for the point) that
 * is exactly s[0..n) (no spaces); 0 and *out, or -1 (not such a number, or
 * not finite: "nan", "inf", hex floats and overflow are refused). */
int phot_number(const char *s, size_t n, int decimal_comma, double *out);

/* Quotes s[0..n) into buf for a message (at most 20 characters, the
 * unprintable ones as '?'). */
const char *phot_quote(const char *s, size_t n, char *buf, size_t cap);

enum phot_symmetry {
    PHOT_SYM_NONE,        /* every plane given, 0 and 360 among them */
    PHOT_SYM_ROTATIONAL,  /* one plane for all C */
    PHOT_SYM_MIRROR_0,    /* about the C0–C180 plane: I(C) = I(360° − C) */
    PHOT_SYM_MIRROR_90,   /* about the C90–C270 plane: I(C) = I(180° − C mod 360°) */
    PHOT_SYM_QUADRANT     /* about both planes */
};

/* Fills p's table from the stored planes: nstored C angles cdeg (degrees,
 * any order, in [0, 360]), each with ng intensities (cd) in Istored[k*ng+ig],
 * γ angles gdeg (degrees, ascending, in [0, 180]).  The full circle is the
 * stored angles and their images under sym, 360 added as the image of 0
 * (which must be among them); then the cells' integrals, cdf and flux.
 * Returns 0, or -1 with a message (no memory, zero flux). */
int phot_build(polmc_photometry *p, enum phot_symmetry sym, int nstored, const double *cdeg,
               int ng, const double *gdeg, const double *Istored, const char *name,
               char err[POLMC_PHOT_ERR]);

int phot_parse_ies(const char *text, size_t len, const char *name, polmc_photometry *p,
                   char err[POLMC_PHOT_ERR]);
int phot_parse_eulumdat(const char *text, size_t len, const char *name, polmc_photometry *p,
                        char err[POLMC_PHOT_ERR]);

#endif
