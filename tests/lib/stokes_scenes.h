/* Scenes and closed forms for the tests of the polarization at the
 * detectors (METHOD §5.1): tests/validation/test_stokes.c (reference engine) and
 * tests/engine/test_opencl_history.c (stokes: the kernel). */
#ifndef POLMC_TEST_STOKES_SCENES_H
#define POLMC_TEST_STOKES_SCENES_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fixture.h"
#include "polmc/scene.h"

#ifndef POLMC_CL_INTERNAL_H   /* which has its own */
static const double PI = 3.14159265358979323846;
#endif

static inline void cross3(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static inline double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static inline void unit3(double a[3])
{
    double n = sqrt(dot3(a, a));
    a[0] /= n, a[1] /= n, a[2] /= n;
}

static inline polmc_detector detector(const char *name, double x, double y, double z, const double n[3],
                               const double *ref)
{
    polmc_detector d;
    memset(&d, 0, sizeof d);
    snprintf(d.name, sizeof d.name, "%s", name);
    d.pos[0] = x, d.pos[1] = y, d.pos[2] = z;
    memcpy(d.normal, n, sizeof d.normal);
    unit3(d.normal);
    if (ref) {
        /* made exactly ⊥ n and unit, as the scene parser does */
        double k = dot3(ref, d.normal);
        for (int c = 0; c < 3; c++) d.reference[c] = ref[c] - k * d.normal[c];
        unit3(d.reference);
    }
    return d;
}

static inline void set_dets(polmc_scene *s, const polmc_detector *d, int n)
{
    free(s->det);
    s->det = calloc((size_t)n, sizeof *s->det);
    memcpy(s->det, d, (size_t)n * sizeof *d);
    s->ndet = n;
}

/* The frame's first axis for light arriving along v, from spherical
 * coordinates about the normal (Ludwig's third definition; the test's own
 * construction, as in test_jones). */
static inline void frame_axis_spherical(const polmc_detector *d, const double v[3], double e[3])
{
    double r[3], t[3];
    polmc_detector_reference(d, r);
    cross3(d->normal, r, t);
    double w[3] = { -v[0], -v[1], -v[2] };
    double ct = dot3(w, d->normal), st = sqrt(fmax(0, 1 - ct * ct));
    double ph = atan2(dot3(w, t), dot3(w, r)), cp = cos(ph), sp = sin(ph);
    for (int c = 0; c < 3; c++)
        e[c] = cp * (ct * cp * r[c] + ct * sp * t[c] - st * d->normal[c]) - sp * (-sp * r[c] + cp * t[c]);
}

/* r turned by angle al about n: cos al·r + sin al·(n × r). */
static inline void turn(polmc_detector *d, double al)
{
    double r[3], t[3];
    polmc_detector_reference(d, r);
    cross3(d->normal, r, t);
    for (int c = 0; c < 3; c++) d->reference[c] = cos(al) * r[c] + sin(al) * t[c];
}

/* A room whose floor only is specular (spec2: the wall x0 too), detectors in
 * mid-air facing down and one on a wall. */
static inline polmc_scene one_specular(int spec2)
{
    polmc_scene s = fixture_paper_room(0.5, 0, 1.5, POLMC_FRESNEL, 0);
    s.face[POLMC_FLOOR].a = 0.7;
    if (spec2) s.face[POLMC_WALL_X0].a = 0.7;
    const double down[3] = { 0, 0, -1 }, wall[3] = { -1, 0, 0.2 }, tilt[3] = { 0.3, -0.2, -1 };
    polmc_detector d[4] = { detector("down1", 0.2, 0.5, 0.5, down, NULL),
                            detector("down2", 0.7, 0.3, 0.3, down, NULL),
                            detector("tilt", 0.4, 0.6, 0.6, tilt, NULL),
                            detector("wall", 1, 0.5, 0.4, wall, NULL) };
    set_dets(&s, d, 4);
    s.image_order = 2;
    s.image_series = POLMC_SERIES_STOCHASTIC;
    return s;
}

/* A single reflection at the Brewster angle: a 3×2×1 room whose floor
 * alone is specular (a = 1, n = 1.5; the other faces Lambertian, ρ_d 0.5),
 * the source at (BREWSTER_SRC_X, BREWSTER_SRC_Y) on the ceiling, and three
 * detectors at height BREWSTER_ZD on the Brewster cone of the order-1 floor
 * chain from the source centre (horizontal distance n·(Lz + z_d)): at
 * azimuth 0° facing the light (e' = r, the default), tilted with an
 * explicit reference, and at azimuth 30° tilted with the default one.  v[i]
 * gets the chain's arrival direction at detector i. */
#define BREWSTER_SRC_X 0.5
#define BREWSTER_SRC_Y 0.5
#define BREWSTER_ZD 0.2
static inline polmc_scene brewster_scene(double v[3][3])
{
    const double n = 1.5, thB = atan(n), zd = BREWSTER_ZD, rho = n * (1 + zd);   /* Lz = 1 */
    polmc_scene s = fixture_paper_room(0.5, 0, n, POLMC_FRESNEL, 0);
    s.size[0] = 3, s.size[1] = 2, s.size[2] = 1;
    s.face[POLMC_FLOOR].a = 1;
    s.image_order = 1;
    s.source.center[0] = BREWSTER_SRC_X, s.source.center[1] = BREWSTER_SRC_Y;
    double az[3] = { 0, 0, 30 * PI / 180 };
    polmc_detector det[3];
    for (int i = 0; i < 3; i++) {
        double h[3] = { cos(az[i]), sin(az[i]), 0 };
        for (int c = 0; c < 3; c++) v[i][c] = sin(thB) * h[c] + (c == 2 ? cos(thB) : 0);
        double mv[3] = { -v[i][0], -v[i][1], -v[i][2] };
        double x = BREWSTER_SRC_X + rho * h[0], y = BREWSTER_SRC_Y + rho * h[1];
        if (i == 0) {
            det[i] = detector("facing", x, y, zd, mv, NULL);
        } else if (i == 1) {
            double nt[3] = { mv[0] + 0.3, mv[1] + 0.4, mv[2] + 0.1 }, r[3] = { 0.2, -0.5, 0.7 };
            det[i] = detector("tilted", x, y, zd, nt, r);
        } else {
            double nt[3] = { mv[0] - 0.2, mv[1] + 0.1, mv[2] - 0.3 };
            det[i] = detector("az30", x, y, zd, nt, NULL);
        }
    }
    set_dets(&s, det, 3);
    return s;
}

/* Q/I and U/I of light fully polarized along s ⊥ the plane of incidence
 * (the vertical plane through v) in the frame of detector d: cos 2ψ, sin 2ψ,
 * ψ the angle of s from e' towards v × e'. */
static inline void brewster_expected(const polmc_detector *d, const double v[3], double *q, double *u)
{
    double sv[3] = { -v[1], v[0], 0 }, e[3], f[3];
    unit3(sv);
    frame_axis_spherical(d, v, e);
    cross3(v, e, f);
    double psi = atan2(dot3(f, sv), dot3(e, sv));
    *q = cos(2 * psi), *u = sin(2 * psi);
}

#endif
