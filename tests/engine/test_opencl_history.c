/* History by history: the OpenCL engine against the reference on the same
 * seed and the same histories (METHOD §7).  Every tally channel (per detector:
 * direct, images, diffuse, highest image order, totals, the Stokes Q, U, V in
 * the detector frame; per face: E_avg and absorbed; absorbed total, events)
 * must agree to 1e-4 relative, and the sums of squares too (Q, U, V on the
 * scale of the image chains, see compare()).  The engines differ only by rounding (float kernel,
 * double reference; PoCL's sin/log/acos differ from glibc's by an ulp), so
 * the differences are ~1e-7; a logic error gives differences of the order of
 * the statistical error (1e-3 and more).  In double precision the bound is
 * 1e-9 for the sums; the squares then show the resolution of their fixed
 * point, 2^-61 of the detector's scale σ² (σ ≈ 1/(π h²), see
 * exact_sums.c): the highest-order image scores of a history can be 1e-6 σ
 * and below, their squares keep only some 20 bits, and the sum of squares of
 * that channel differs by ~1e-8 (float cannot see this: its own squares are
 * rounded to 6e-8).  So squares get 1e-7 in double precision.  Usage: test_opencl_history a0 | a0.6 | a1 | varied | near | tail | metal | double | stokes | rooms | rough
 * (near: the bounded local estimate near faces, float and double; tail: the
 * stochastic image series; metal: complex indices, float and double; stokes: the polarization at
 * the detectors, see stokes_kernel()).
 * Exit 77 (skip) without an OpenCL device. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <cjson/cJSON.h>
#include "check.h"
#include "compare.h"
#include "engines/opencl/cl_internal.h"
#include "engines/opencl/engine_opencl.h"
#include "engines/reference/engine_reference.h"
#include "fixture.h"
#include "physics/image_tail.h"
#include "scene/scene_json.h"
#include "scale/runner.h"
#include "util/clock.h"
#include "stokes_scenes.h"

static double rel(double a, double b)
{
    double m = fmax(fabs(a), fabs(b));
    return m == 0 ? 0 : fabs(a - b) / m;
}

/* A scene with every feature the paper's room lacks: per-face materials
 * (a = 0 on one wall, fresnel-normalized on the floor, another index on the
 * ceiling), a black source disk, a non-cubic room, 17 detectors (two vector
 * chunks) on the floor, on a wall, on a work plane and tilted in the room. */
static polmc_scene varied_scene(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    s.size[0] = 1.3, s.size[1] = 0.9, s.size[2] = 0.8;
    s.source.center[0] = 0.6, s.source.center[1] = 0.45, s.source.center[2] = 0.8;
    s.source.radius = 0.1;
    s.source.absorbing = 1;
    s.face[POLMC_WALL_X0].a = 0;
    s.face[POLMC_WALL_X1].rho_d = 0.8, s.face[POLMC_WALL_X1].a = 0.3;
    s.face[POLMC_WALL_Y0].a = 1.0, s.face[POLMC_WALL_Y0].n = 1.7;
    s.face[POLMC_FLOOR].model = POLMC_FRESNEL_NORMALIZED, s.face[POLMC_FLOOR].rho_s = 0.5;
    s.face[POLMC_FLOOR].rho_d = 0.3, s.face[POLMC_FLOOR].a = 0.5;
    s.face[POLMC_CEILING].n = 2.0, s.face[POLMC_CEILING].a = 0.8;
    double pos[17][3], nrm[17][3];
    double r3 = 1 / sqrt(3.0);
    for (int i = 0; i < 17; i++) {
        if (i < 6) {          /* floor, facing up */
            pos[i][0] = 0.1 + 0.2 * i, pos[i][1] = 0.3, pos[i][2] = 0;
            nrm[i][0] = 0, nrm[i][1] = 0, nrm[i][2] = 1;
        } else if (i < 10) {  /* work plane at 0.5 m */
            pos[i][0] = 0.2 + 0.3 * (i - 6), pos[i][1] = 0.6, pos[i][2] = 0.5;
            nrm[i][0] = 0, nrm[i][1] = 0, nrm[i][2] = 1;
        } else if (i < 13) {  /* on wall_x0, facing +x */
            pos[i][0] = 0, pos[i][1] = 0.2 + 0.25 * (i - 10), pos[i][2] = 0.4;
            nrm[i][0] = 1, nrm[i][1] = 0, nrm[i][2] = 0;
        } else {              /* tilted, inside */
            pos[i][0] = 0.3 + 0.2 * (i - 13), pos[i][1] = 0.5, pos[i][2] = 0.3;
            nrm[i][0] = r3, nrm[i][1] = (i % 2 ? -r3 : r3), nrm[i][2] = -r3;
        }
    }
    fixture_set_detectors(&s, 17, (const double(*)[3])pos, (const double(*)[3])nrm);
    s.image_order = 2;
    return s;
}

/* Metals (METHOD §3.2) beside dielectrics: aluminium (a = 1 on the floor,
 * 0.6 on the ceiling), silver (a = 0.6 fresnel-normalized on wall_x0, a = 1
 * on wall_x1), glass a = 0.6 and a Lambertian wall; the stochastic tail
 * on, so that the sampled chains reflect on metals too. */
static polmc_scene metal_scene(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    polmc_material *m = s.face;
    m[POLMC_FLOOR].n = 0.96, m[POLMC_FLOOR].k = 6.69, m[POLMC_FLOOR].a = 1;
    m[POLMC_CEILING].n = 0.96, m[POLMC_CEILING].k = 6.69;
    m[POLMC_WALL_X0].n = 0.12, m[POLMC_WALL_X0].k = 3.3;
    m[POLMC_WALL_X0].model = POLMC_FRESNEL_NORMALIZED, m[POLMC_WALL_X0].rho_s = 0.5;
    m[POLMC_WALL_X1].n = 0.12, m[POLMC_WALL_X1].k = 3.3, m[POLMC_WALL_X1].a = 1;
    m[POLMC_WALL_Y1].a = 0;
    s.image_series = POLMC_SERIES_STOCHASTIC;
    s.image_tail_ratio = 0.7;
    return s;
}

/* Rough and polarizing diffuse faces (METHOD §3.4–3.5) beside smooth ones:
 * smooth Fresnel walls (the image chains reflect there, from rough and
 * polarizing-diffuse events too), a rough polarizing-diffuse floor, a
 * smooth polarizing-diffuse ceiling, a rough aluminium wall (a = 1), the
 * stochastic tail, K = 2. */
static polmc_scene rough_scene(void)
{
    polmc_scene s = fixture_paper_room(0.6, 0.3, 1.5, POLMC_FRESNEL, 0);
    polmc_material *m = s.face;
    m[POLMC_FLOOR].roughness = 0.15, m[POLMC_FLOOR].diffuse_model = POLMC_DIFFUSE_FRESNEL;
    m[POLMC_FLOOR].a = 0.5;
    m[POLMC_CEILING].diffuse_model = POLMC_DIFFUSE_FRESNEL, m[POLMC_CEILING].a = 0.2;
    m[POLMC_WALL_Y1].n = 0.96, m[POLMC_WALL_Y1].k = 6.69, m[POLMC_WALL_Y1].a = 1;
    m[POLMC_WALL_Y1].roughness = 0.2;
    m[POLMC_WALL_X0].model = POLMC_FRESNEL_NORMALIZED, m[POLMC_WALL_X0].rho_s = 0.4;
    m[POLMC_WALL_X0].roughness = 0.4;
    s.image_series = POLMC_SERIES_STOCHASTIC;
    s.image_tail_ratio = 0.6;
    s.image_order = 2;
    return s;
}

/* One polarizing face (a polarizing diffuse wall, or a rough one, every
 * other face Lambertian): the light is polarized (Q ≠ 0), but no path meets
 * a second polarizing reflection and the first one of unpolarized light
 * scales I and the scalar weight by the same operations, so Δ = 0: the
 * tallies of E_pol and E_sca (exact fixed-point sums, whose resolution
 * hides an ulp) are equal, in both engines, float and double
 * (polmc_scene_delta_zero; METHOD §5.1). */
static void delta_zero_one_face(void)
{
    for (int c = 0; c < 2; c++) {
        polmc_scene s = fixture_paper_room(0.5, 0, 1.5, POLMC_FRESNEL, 0);
        if (c == 0) s.face[POLMC_WALL_X0].diffuse_model = POLMC_DIFFUSE_FRESNEL;
        else s.face[POLMC_WALL_X0].a = 0.6, s.face[POLMC_WALL_X0].roughness = 0.3;
        CHECK(polmc_scene_delta_zero(&s), "one polarizing face: not delta-zero by construction");
        for (int dbl = 0; dbl <= 1; dbl++) {
            polmc_cl_options o;
            memset(&o, 0, sizeof o);
            o.double_precision = dbl;
            char err[1024];
            polmc_tally tr, tc;
            polmc_tally_init(&tr, s.ndet);
            polmc_tally_init(&tc, s.ndet);
            polmc_reference_run(&s, 61, 0, 2000, &tr);
            polmc_cl *cl = polmc_cl_create(&s, &o, err, sizeof err);
            CHECK(cl && polmc_cl_run(cl, 61, 0, 2000, &tc, err, sizeof err) == 0, "%s", err);
            int same_r = 1, same_c = 1;
            double q = 0;
            for (int d = 0; d < s.ndet; d++) {
                int p = polmc_chan_det(d, POLMC_D_TOT_POL), sc = polmc_chan_det(d, POLMC_D_TOT_SCA);
                same_r &= tr.sum[p] == tr.sum[sc] && tr.sumsq[p] == tr.sumsq[sc];
                same_c &= tc.sum[p] == tc.sum[sc] && tc.sumsq[p] == tc.sumsq[sc];
                q += fabs(tc.sum[polmc_chan_det(d, POLMC_D_Q)]);
            }
            printf("one polarizing face (%s, %s): E_pol = E_sca exactly: reference %d, opencl %d; sum |Q| %.3g\n",
                   c ? "rough wall" : "polarizing diffuse wall", dbl ? "double" : "float", same_r, same_c, q);
            CHECK(same_r && same_c, "one polarizing face: E_pol differs from E_sca (reference %d, opencl %d)",
                  same_r, same_c);
            CHECK(q > 0, "one polarizing face: the light is not polarized");
            if (cl) polmc_cl_free(cl);
            polmc_tally_free(&tr);
            polmc_tally_free(&tc);
        }
        polmc_scene_free(&s);
    }
}

/* The bounded local estimate near faces (estimator.near_wall_radius): floor
 * detectors 2 mm from a wall and 3 mm from a corner, one in mid-air 5 mm
 * from wall_x0 facing it, one on the floor far from the walls (untouched),
 * ε = 0.02, a = 0.6, K = 2. */
static polmc_scene near_scene(void)
{
    polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
    const double pos[4][3] = { { 0.002, 0.5, 0 }, { 0.003, 0.003, 0 }, { 0.005, 0.4, 0.3 }, { 0.5, 0.5, 0 } };
    const double nrm[4][3] = { { 0, 0, 1 }, { 0, 0, 1 }, { -1, 0, 0 }, { 0, 0, 1 } };
    fixture_set_detectors(&s, 4, pos, nrm);
    /* the float squares of the image chains (which keep their kernel) of
     * detectors mm from a wall differ by 9e-5 on PoCL, K = 1 or 2: near the
     * 1e-4 bound, a float hazard of the ordinary kernel, not of the remedy */
    s.image_order = 2;
    s.near_wall_radius = 0.02;
    return s;
}

static int compare(const char *label, const polmc_scene *s, uint64_t n, uint64_t seed, double tol,
                   const polmc_cl_options *o)
{
    double tolq = o->double_precision ? 1e-7 : tol;
    char err[1024];
    polmc_tally tr, tc;
    polmc_tally_init(&tr, s->ndet);
    polmc_tally_init(&tc, s->ndet);
    polmc_cl *cl = polmc_cl_create(s, o, err, sizeof err);
    CHECK(cl != NULL, "%s: %s", label, err);
    if (!cl) return 1;
    double t0 = polmc_now();
    polmc_reference_run(s, seed, 0, n, &tr);
    double t1 = polmc_now();
    int rc = polmc_cl_run(cl, seed, 0, n, &tc, err, sizeof err);
    double t2 = polmc_now();
    CHECK(rc == 0, "%s: %s", label, err);
    CHECK(tr.histories == tc.histories && tr.truncated == tc.truncated,
          "%s: histories %llu/%llu, capped %llu/%llu", label, (unsigned long long)tr.histories,
          (unsigned long long)tc.histories, (unsigned long long)tr.truncated,
          (unsigned long long)tc.truncated);
    /* the worst relative difference per kind of channel */
    static const char *dnames[POLMC_D_NCHAN] = { "direct", "img_pol", "img_sca", "dif_pol", "dif_sca",
                                                 "imgK_pol", "imgK_sca", "tot_pol", "tot_sca",
                                                 "S_Q", "S_U", "S_V" };
    static const char *fnames[POLMC_F_NCHAN] = { "inc_pol", "inc_sca", "abs_pol", "abs_sca" };
    static const char *gnames[POLMC_G_NCHAN] = { "abs_total_pol", "abs_total_sca", "abs_obst_pol",
                                                 "abs_obst_sca", "events" };
    double wd[POLMC_D_NCHAN] = { 0 }, wdq[POLMC_D_NCHAN] = { 0 }, wf[POLMC_F_NCHAN] = { 0 },
           wg[POLMC_G_NCHAN] = { 0 }, wq = 0, wc = 0;
    for (int d = 0; d < s->ndet; d++) {
        /* Q, U, V are sums of signed terms and may lie near 0 (U at a
         * detector on a mirror plane of the room): they are compared on the
         * scale of the image chains that carry them (|Q| <= I_images term by
         * term; a rounding error of the frame's angle moves Q by that much
         * times I), i.e. relative to max(|x|, |Σ x_img|) and, for their
         * squares, max(Σx², Σ x_img²) */
        int ci = polmc_chan_det(d, POLMC_D_IMG_POL), cd = polmc_chan_det(d, POLMC_D_DIRECT);
        /* polarized sources: the direct light carries Q, U, V too; rough
         * and polarizing diffuse faces: the local estimate */
        int pd = polmc_scene_polarized_sources(s) > 0, px = polmc_scene_has_extended(s);
        int cx = polmc_chan_det(d, POLMC_D_DIF_POL);
        for (int c = 0; c < POLMC_D_NCHAN; c++) {
            int ch = polmc_chan_det(d, c);
            int stokes = c == POLMC_D_Q || c == POLMC_D_U || c == POLMC_D_V;
            double fs = stokes ? fabs(tr.sum[ci]) + (pd ? fabs(tr.sum[cd]) : 0) + (px ? fabs(tr.sum[cx]) : 0) : 0;
            double fq = stokes ? tr.sumsq[ci] + (pd ? tr.sumsq[cd] : 0) + (px ? tr.sumsq[cx] : 0) : 0;
            wd[c] = fmax(wd[c], rel_floor(tr.sum[ch], tc.sum[ch], fs));
            wdq[c] = fmax(wdq[c], rel_floor(tr.sumsq[ch], tc.sumsq[ch], fq));
        }
        wc = fmax(wc, rel(tr.cross[d], tc.cross[d]));
    }
    for (int f = 0; f < POLMC_NFACES; f++)
        for (int c = 0; c < POLMC_F_NCHAN; c++) {
            int ch = polmc_chan_face(s->ndet, f, c);
            wf[c] = fmax(wf[c], rel(tr.sum[ch], tc.sum[ch]));
            wq = fmax(wq, rel(tr.sumsq[ch], tc.sumsq[ch]));
        }
    for (int c = 0; c < POLMC_G_NCHAN; c++) {
        int ch = polmc_chan_global(s->ndet, c);
        wg[c] = rel(tr.sum[ch], tc.sum[ch]);
        wq = fmax(wq, rel(tr.sumsq[ch], tc.sumsq[ch]));
    }
    printf("%s: %llu histories, reference %.2f s, opencl %.3f s (%s, build %.2f s)\n", label,
           (unsigned long long)n, t1 - t0, t2 - t1, polmc_cl_device_name(cl),
           polmc_cl_compile_seconds(cl));
    printf("  max relative difference of the sums, bound %.0e (squares %.0e):\n", tol, tolq);
    for (int c = 0; c < POLMC_D_NCHAN; c++) {
        printf("    %-14s %.2e   (squares %.2e)\n", dnames[c], wd[c], wdq[c]);
        CHECK(wd[c] <= tol, "%s: %s differs by %.3e", label, dnames[c], wd[c]);
        CHECK(wdq[c] <= tolq, "%s: squares of %s differ by %.3e", label, dnames[c], wdq[c]);
    }
    for (int c = 0; c < POLMC_F_NCHAN; c++) {
        printf("    face %-9s %.2e\n", fnames[c], wf[c]);
        CHECK(wf[c] <= tol, "%s: face %s differs by %.3e", label, fnames[c], wf[c]);
    }
    for (int c = 0; c < POLMC_G_NCHAN; c++) {
        printf("    %-14s %.2e\n", gnames[c], wg[c]);
        CHECK(wg[c] <= tol, "%s: %s differs by %.3e", label, gnames[c], wg[c]);
    }
    printf("    cross moment   %.2e, face/global squares %.2e\n", wc, wq);
    CHECK(wc <= tolq && wq <= tolq, "%s: cross %.3e squares %.3e", label, wc, wq);
    /* a difference should show if there were one: the images and diffuse
     * parts are not zero where they should not be */
    double img = 0, dif = 0;
    for (int d = 0; d < s->ndet; d++) {
        img += tc.sum[polmc_chan_det(d, POLMC_D_IMG_POL)];
        dif += tc.sum[polmc_chan_det(d, POLMC_D_DIF_POL)];
    }
    printf("  (sums: images %.6g, diffuse %.6g)\n", img, dif);
    polmc_cl_free(cl);
    polmc_tally_free(&tr);
    polmc_tally_free(&tc);
    return 0;
}

/* The polarization at the detectors in the kernel (METHOD §5.1; the
 * reference's side is tests/validation/test_stokes.c): the Brewster reflection's
 * closed form in float to 1e-5 (a source of radius 1e-6, the other faces
 * black, so that only the order-1 floor chain from the source centre
 * polarizes: ΣQ/ΣI_images is its Q/I); Δ = 0 exactly with one specular face
 * (the totals' sums and squares bitwise equal, the cross moment 0) while Q
 * and U are not 0; the reference axis turned by 90° flips ΣQ and ΣU (to
 * 1e-5 of |ΣQ| + |ΣU|) and keeps ΣI bitwise; and history by history
 * against the reference in all three scenes.  Deterministic given the seeds
 * (no statistical bound). */
static void stokes_kernel(polmc_cl_options o)
{
    char err[1024];
    double v[3][3];
    polmc_scene b = brewster_scene(v);
    b.source.radius = 1e-6;
    for (int f = 0; f < POLMC_NFACES; f++)
        if (f != POLMC_FLOOR) b.face[f].rho_d = 0;
    compare("stokes: Brewster", &b, 2000, 31, 1e-4, &o);
    polmc_tally t;
    polmc_tally_init(&t, b.ndet);
    polmc_cl *cl = polmc_cl_create(&b, &o, err, sizeof err);
    CHECK(cl && polmc_cl_run(cl, 31, 0, 2000, &t, err, sizeof err) == 0, "Brewster: %s", err);
    for (int d = 0; d < b.ndet; d++) {
        double qx, ux, I = t.sum[polmc_chan_det(d, POLMC_D_IMG_POL)];
        brewster_expected(&b.det[d], v[d], &qx, &ux);
        double q = t.sum[polmc_chan_det(d, POLMC_D_Q)] / I, u = t.sum[polmc_chan_det(d, POLMC_D_U)] / I;
        printf("  Brewster, float, %s: Q/I %.7f (closed form %.7f), U/I %.7f (%.7f)\n", b.det[d].name, q,
               qx, u, ux);
        CHECK(I > 0 && fabs(q - qx) <= 1e-5 && fabs(u - ux) <= 1e-5,
              "Brewster, float, %s: Q/I %.7g U/I %.7g, expected %.7g %.7g", b.det[d].name, q, u, qx, ux);
    }
    polmc_cl_free(cl);
    polmc_tally_free(&t);
    polmc_scene_free(&b);

    polmc_scene s = one_specular(0);
    polmc_scene_resolve_tail_ratio(&s);
    compare("stokes: one specular face", &s, 5000, 32, 1e-4, &o);
    polmc_scene s90 = s;
    s90.det = malloc((size_t)s.ndet * sizeof *s.det);
    memcpy(s90.det, s.det, (size_t)s.ndet * sizeof *s.det);
    for (int d = 0; d < s.ndet; d++) turn(&s90.det[d], PI / 2);
    polmc_tally t0, t90;
    polmc_tally_init(&t0, s.ndet);
    polmc_tally_init(&t90, s.ndet);
    polmc_cl *c0 = polmc_cl_create(&s, &o, err, sizeof err), *c90 = polmc_cl_create(&s90, &o, err, sizeof err);
    CHECK(c0 && c90 && polmc_cl_run(c0, 33, 0, 20000, &t0, err, sizeof err) == 0 &&
              polmc_cl_run(c90, 33, 0, 20000, &t90, err, sizeof err) == 0, "one specular face: %s", err);
    int exact = 1, same_i = 1;
    double e90 = 0, pol = 0;
    for (int d = 0; d < s.ndet; d++) {
        int p = polmc_chan_det(d, POLMC_D_TOT_POL), q = polmc_chan_det(d, POLMC_D_TOT_SCA);
        int cq = polmc_chan_det(d, POLMC_D_Q), cu = polmc_chan_det(d, POLMC_D_U);
        exact &= t0.sum[p] == t0.sum[q] && t0.sumsq[p] == t0.sumsq[q] && t0.cross[d] == 0;
        same_i &= t90.sum[p] == t0.sum[p];
        double sc = fabs(t0.sum[cq]) + fabs(t0.sum[cu]);
        pol = fmax(pol, sc / t0.sum[p]);
        if (sc > 0)
            e90 = fmax(e90, fmax(fabs(t90.sum[cq] + t0.sum[cq]), fabs(t90.sum[cu] + t0.sum[cu])) / sc);
    }
    printf("  one specular face, float: delta exactly 0: %s; (|Q| + |U|)/I up to %.2e; reference turned "
           "by 90 deg: Q, U flipped to %.1e, I %s\n", exact ? "yes" : "NO", pol, e90,
           same_i ? "bitwise the same" : "CHANGED");
    CHECK(exact, "one specular face, float: delta is not exactly 0");
    CHECK(pol > 1e-4, "one specular face, float: no polarization (%.2e)", pol);
    CHECK(e90 <= 1e-5 && same_i, "reference turned by 90 deg, float: Q, U off by %.2e, I %s", e90,
          same_i ? "kept" : "changed");
    polmc_cl_free(c0);
    polmc_cl_free(c90);
    polmc_tally_free(&t0);
    polmc_tally_free(&t90);
    polmc_scene_free(&s90);
    polmc_scene_free(&s);
}

/* A room of the sources[] and obstacles[] form (the kernel's ROOM code):
 * two luminaires flush with the ceiling with a table that depends on C
 * (one file: the kernel shares the table), a
 * pendant that lights up and down (the image tail's both sides), a black
 * disk, and a desk, a cabinet against a wall and a zero-thickness panel;
 * detectors on the floor, on the desk top, under the desk, on a wall, on the
 * cabinet's side and tilted in the room.  The IES files are written into a
 * temporary folder; a = 0.6 on the walls (images through obstacles). */
static const char *room_ies_asym =
    "IESNA:LM-63-2002\r\n[TEST] asymmetric\r\nTILT=NONE\r\n"
    "1 -1 1 5 5 1 2 0.3 0.6 0\r\n1 1 0\r\n0 22.5 45 67.5 90\r\n0 45 90 135 180\r\n"
    "900 850 700 300 0\r\n900 800 600 250 0\r\n900 700 400 150 0\r\n900 800 600 250 0\r\n"
    "900 850 700 300 0\r\n";
static const char *room_ies_pendant =
    "IES:LM-63-2019\n[TEST] up and down\nTILT=NONE\n"
    "1 -1 1 7 1 1 2 -0.2 0 0\n1 1 0\n0 30 60 90 120 150 180\n0\n"
    "500 450 300 50 100 150 120\n";
static const char *room_json =
    "{\"room\": {\"size\": [3, 2.5, 2.7]},"
    " \"materials\": {\"wall\": {\"diffuse_reflectance\": 0.5, \"specular_fraction\": 0.6},"
    "   \"wood\": {\"diffuse_reflectance\": 0.4, \"specular_fraction\": 0},"
    "   \"white\": {\"diffuse_reflectance\": 0.8, \"specular_fraction\": 0}},"
    " \"faces\": {\"all\": \"wall\"},"
    " \"sources\": [{\"name\": \"L1\", \"type\": \"photometric\", \"file\": \"asym.ies\","
    "     \"position\": [1.0, 1.2, 2.7], \"c0\": [0, 1, 0]},"
    "   {\"name\": \"L2\", \"type\": \"photometric\", \"file\": \"asym.ies\","
    "     \"position\": [2.0, 0.6, 2.7], \"multiplier\": 0.5},"
    "   {\"name\": \"P\", \"type\": \"photometric\", \"file\": \"pendant.ies\", \"position\": [2.2, 1.3, 2.0],"
    "     \"multiplier\": 2},"
    "   {\"name\": \"D\", \"type\": \"disk\", \"center\": [2.4, 0.5, 2.7], \"radius\": 0.15, \"flux\": 800,"
    "     \"absorbing\": true}],"
    " \"obstacles\": [{\"name\": \"desk\", \"min\": [0.6, 0.7, 0.72], \"max\": [1.8, 1.5, 0.75], \"material\": \"wood\"},"
    "   {\"name\": \"cabinet\", \"min\": [2.5, 1.8, 0], \"max\": [3, 2.5, 1.9],"
    "     \"materials\": {\"all\": \"white\", \"x0\": \"wood\"}},"
    "   {\"name\": \"panel\", \"min\": [1.9, 0.2, 0], \"max\": [1.9, 1.0, 1.4], \"material\": \"white\"}],"
    " \"detectors\": ["
    "   {\"name\": \"floor1\", \"position\": [0.4, 0.4, 0], \"normal\": [0, 0, 1]},"
    "   {\"name\": \"floor2\", \"position\": [1.2, 1.1, 0], \"normal\": [0, 0, 1]},"
    "   {\"name\": \"floor3\", \"position\": [2.3, 0.6, 0], \"normal\": [0, 0, 1]},"
    "   {\"name\": \"floor4\", \"position\": [1.5, 2.2, 0], \"normal\": [0, 0, 1]},"
    "   {\"name\": \"desk\", \"position\": [1.0, 1.0, 0.75], \"normal\": [0, 0, 1]},"
    "   {\"name\": \"desk_edge\", \"position\": [1.79, 1.49, 0.75], \"normal\": [0, 0, 1]},"
    "   {\"name\": \"wall\", \"position\": [0, 1.25, 1.2], \"normal\": [1, 0, 0]},"
    "   {\"name\": \"cabinet\", \"position\": [2.5, 2.1, 1.0], \"normal\": [-1, 0, 0]},"
    "   {\"name\": \"tilted\", \"position\": [1.4, 1.9, 1.3], \"normal\": [0.48, -0.6, 0.64]}]}";

static int write_text(const char *dir, const char *name, const char *text)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fputs(text, f);
    return fclose(f);
}

static int room_scene(polmc_scene *s, char *dir, size_t dirlen, int per_source)
{
    snprintf(dir, dirlen, "%s/polmc_rooms_XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(dir)) {
        CHECK(0, "mkdtemp: %s", strerror(errno));
        return -1;
    }
    CHECK(write_text(dir, "asym.ies", room_ies_asym) == 0, "writing asym.ies");
    CHECK(write_text(dir, "pendant.ies", room_ies_pendant) == 0, "writing pendant.ies");
    char err[1024];
    cJSON *t = polmc_scene_parse(room_json, strlen(room_json), "room", err, sizeof err);
    CHECK(t != NULL, "room scene: %s", err);
    if (!t) return -1;
    polmc_scene_fill_defaults(t);
    if (per_source) {
        cJSON_DeleteItemFromObjectCaseSensitive(t, "per_source");
        cJSON_AddTrueToObject(t, "per_source");
    }
    int rc = polmc_scene_build_at(t, dir, s, err, sizeof err);
    cJSON_Delete(t);
    CHECK(rc == 0, "room scene: %s", err);
    return rc;
}

/* per_source: every history comes from one source, and every source's
 * direct light is scored in every history, so the copies of a detector add
 * up to it, channel by channel, to rounding: in double (the reference) to
 * 1e-12, in the float kernel to 1e-6 (the detector's direct term is a sum
 * of the sources' terms rounded once per history, the copies' are not; the
 * other channels are bitwise those of their one source, in exact sums). */
static void per_source_sums(const polmc_scene *s, uint64_t n, uint64_t seed, const polmc_cl_options *o)
{
    char err[1024];
    polmc_tally tr, tc;
    polmc_tally_init(&tr, s->ndet);
    polmc_tally_init(&tc, s->ndet);
    polmc_cl *cl = polmc_cl_create(s, o, err, sizeof err);
    CHECK(cl != NULL, "per_source: %s", err);
    if (!cl) return;
    polmc_reference_run(s, seed, 0, n, &tr);
    CHECK(polmc_cl_run(cl, seed, 0, n, &tc, err, sizeof err) == 0, "per_source: %s", err);
    int nd = s->ndet / (1 + s->nsources);
    double wr = 0, wc = 0;
    for (int d = 0; d < nd; d++)
        for (int c = 0; c < POLMC_D_NCHAN; c++) {
            double sr = 0, sc = 0, mr = tr.sum[polmc_chan_det(d, c)], mc = tc.sum[polmc_chan_det(d, c)];
            for (int k = 1; k <= s->nsources; k++) {
                sr += tr.sum[polmc_chan_det(k * nd + d, c)];
                sc += tc.sum[polmc_chan_det(k * nd + d, c)];
            }
            double fr = fmax(fabs(tr.sum[polmc_chan_det(d, POLMC_D_TOT_POL)]), 1e-300);
            double fc = fmax(fabs(tc.sum[polmc_chan_det(d, POLMC_D_TOT_POL)]), 1e-300);
            wr = fmax(wr, fabs(sr - mr) / fr);
            wc = fmax(wc, fabs(sc - mc) / fc);
        }
    printf("per_source: the copies' sums against the detector's, worst relative to E: reference "
           "%.2e, opencl %.2e\n", wr, wc);
    CHECK(wr <= 1e-12, "per_source: the reference's copies add up to %.3e off", wr);
    CHECK(wc <= (o->double_precision ? 1e-12 : 1e-6), "per_source: the kernel's copies add up to %.3e off", wc);
    polmc_cl_free(cl);
    polmc_tally_free(&tr);
    polmc_tally_free(&tc);
}

/* A device whose constant memory cannot hold the room's tables refuses the
 * scene with one line naming sources; one that can takes it. */
static void constant_limit(const polmc_scene *s, const polmc_cl_options *o)
{
    size_t need = polmc_ocl_room_table_bytes(s, sizeof(float));
    CHECK(need > 1000, "constant memory: the room's tables are %zu bytes", need);
    for (int fits = 0; fits <= 1; fits++) {
        polmc_cl *e = calloc(1, sizeof *e);
        char err[512] = "";
        int rc = polmc_ocl_configure(e, s, o, 1, fits ? 65536 : need / 2, err, sizeof err);
        if (fits) {
            CHECK(rc == 0, "constant memory: 64 KiB refused: %s", err);
        } else {
            CHECK(rc != 0 && strncmp(err, "sources: the luminaires' and obstacles' tables need", 51) == 0 &&
                      !strchr(err, '\n'),
                  "constant memory: %zu bytes taken (%s)", need / 2, err);
        }
        printf("constant memory, %s: %s\n", fits ? "64 KiB" : "half the tables", rc ? err : "taken");
        polmc_cl_free(e);
    }
}

static void remove_room_dir(const char *dir)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/asym.ies", dir), remove(path);
    snprintf(path, sizeof path, "%s/pendant.ies", dir), remove(path);
    rmdir(dir);
}

int main(int argc, char **argv)
{
    const char *which = argc > 1 ? argv[1] : "a0.6";
    if (!polmc_cl_available()) {
        printf("SKIP: no OpenCL device (install an OpenCL driver, e.g. pocl-opencl-icd)\n");
        return 77;
    }
    polmc_cl_options o;
    memset(&o, 0, sizeof o);
    if (!strcmp(which, "a0") || !strcmp(which, "a0.6") || !strcmp(which, "a1")) {
        double a = !strcmp(which, "a0") ? 0 : (!strcmp(which, "a1") ? 1 : 0.6);
        polmc_scene s = fixture_paper_room(0.5, a, 1.5, POLMC_FRESNEL, 0);
        /* at a = 0 the reference still walks all image chains (to reject
         * them), which makes it slow: fewer histories there */
        compare(which, &s, a == 0 ? 10000 : 20000, 1, 1e-4, &o);
        if (a == 0.6) {
            /* the fresnel-normalized model with the paper's reading rho_s = 0.5 */
            polmc_scene t = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL_NORMALIZED, 0.5);
            compare("a0.6 fresnel-normalized", &t, 5000, 3, 1e-4, &o);
            polmc_scene_free(&t);
        }
        if (a == 1) {
            /* one material and a black source disk: the one-material
             * kernel's blocked chains (a wide disk, so that enough chains
             * reflect inside it for a wrong test to show) */
            polmc_scene t = fixture_paper_room(0.5, 1.0, 1.5, POLMC_FRESNEL, 0);
            t.source.absorbing = 1;
            t.source.radius = 0.3;
            compare("a1 black disk R = 0.3", &t, 5000, 8, 1e-4, &o);
            polmc_scene_free(&t);
        }
        polmc_scene_free(&s);
    } else if (!strcmp(which, "varied")) {
        polmc_scene s = varied_scene();
        compare("varied scene", &s, 5000, 5, 1e-4, &o);
        polmc_scene_free(&s);
    } else if (!strcmp(which, "near")) {
        polmc_scene s = near_scene();
        compare("near-wall remedy (eps 0.02)", &s, 20000, 6, 1e-4, &o);
        o.double_precision = 1;
        compare("near-wall remedy (eps 0.02) double", &s, 5000, 7, 1e-9, &o);
        polmc_scene_free(&s);
    } else if (!strcmp(which, "tail")) {
        /* the stochastic image tail (include/polmc/image_tail.h): the same
         * image drawn at every scoring event, in float and in double */
        polmc_scene s = fixture_paper_room(0.5, 1.0, 1.5, POLMC_FRESNEL, 0);
        s.image_series = POLMC_SERIES_STOCHASTIC;
        compare("tail: a = 1 fresnel, K = 3", &s, 20000, 11, 1e-4, &o);
        polmc_scene t = fixture_paper_room(0.5, 0.8, 1.5, POLMC_FRESNEL_NORMALIZED, 0.5);
        t.image_series = POLMC_SERIES_STOCHASTIC;
        t.image_order = 1;
        t.image_tail_ratio = 0.9;
        compare("tail: a = 0.8 fresnel-normalized, K = 1, q = 0.9", &t, 5000, 12, 1e-4, &o);
        polmc_scene v = varied_scene();
        v.image_series = POLMC_SERIES_STOCHASTIC;
        v.image_order = 0;
        compare("tail: varied scene, K = 0 (every order sampled)", &v, 5000, 13, 1e-4, &o);
        o.double_precision = 1;
        v.image_order = 2;
        compare("tail: varied scene, K = 2, double", &v, 2000, 14, 1e-9, &o);
        polmc_scene_free(&s);
        polmc_scene_free(&t);
        polmc_scene_free(&v);
    } else if (!strcmp(which, "metal")) {
        /* one metal everywhere (the kernel's one-material path), a = 0.6 and 1 */
        polmc_scene s = fixture_paper_room(0.5, 0.6, 0.96, POLMC_FRESNEL, 0);
        for (int f = 0; f < POLMC_NFACES; f++) s.face[f].k = 6.69;
        compare("metal: aluminium a = 0.6", &s, 3000, 21, 1e-4, &o);
        for (int f = 0; f < POLMC_NFACES; f++) s.face[f].a = 1;
        compare("metal: aluminium a = 1", &s, 5000, 22, 1e-4, &o);
        polmc_scene t = metal_scene();
        compare("metal: aluminium, silver, glass", &t, 5000, 23, 1e-4, &o);
        o.double_precision = 1;
        compare("metal: aluminium, silver, glass, double", &t, 2000, 24, 1e-9, &o);
        for (int f = 0; f < POLMC_NFACES; f++) s.face[f].a = 0.6;
        compare("metal: aluminium a = 0.6, double", &s, 1000, 25, 1e-9, &o);
        polmc_scene_free(&s);
        polmc_scene_free(&t);
    } else if (!strcmp(which, "double")) {
        o.double_precision = 1;
        polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
        compare("a0.6 double", &s, 3000, 2, 1e-9, &o);
        polmc_scene_free(&s);
        polmc_scene t = varied_scene();
        compare("varied scene double", &t, 2000, 4, 1e-9, &o);
        polmc_scene_free(&t);
    } else if (!strcmp(which, "rooms")) {
        char dir[1100];
        polmc_scene s;
        if (room_scene(&s, dir, sizeof dir, 0) == 0) {
            polmc_scene_resolve_tail_ratio(&s);
            s.image_series = POLMC_SERIES_DETERMINISTIC;
            s.image_order = 2;
            compare("rooms: 4 sources, 3 obstacles, K = 2", &s, 3000, 31, 1e-4, &o);
            constant_limit(&s, &o);
            s.image_series = POLMC_SERIES_STOCHASTIC;
            s.image_order = 1;
            compare("rooms: the image tail, K = 1", &s, 3000, 32, 1e-4, &o);
            polmc_cl_options od = o;
            od.double_precision = 1;
            compare("rooms: double", &s, 1000, 33, 1e-9, &od);
            polmc_cl_options orec = o;
            orec.path = POLMC_CL_PATH_RECORDS;
            compare("rooms: the record path", &s, 2000, 34, 1e-4, &orec);
            /* no black disk: the chain's direction is followed for the
             * obstacles alone (CHAIN_V) */
            for (int i = 0; i < s.nsources; i++) s.sources[i].absorbing = 0;
            compare("rooms: no black disk", &s, 2000, 35, 1e-4, &o);
            polmc_scene_free(&s);
        }
        remove_room_dir(dir);
        if (room_scene(&s, dir, sizeof dir, 1) == 0) {
            polmc_scene_resolve_tail_ratio(&s);
            s.image_order = 1;
            compare("rooms: per_source (a copy of every detector per source)", &s, 2000, 36, 1e-4, &o);
            per_source_sums(&s, 2000, 36, &o);
            polmc_scene_free(&s);
        }
        remove_room_dir(dir);
        /* polarized sources: linear, elliptical (the kernel then carries V
         * without a metal), a disk with a turned c0, one unpolarized */
        for (int ps = 0; ps <= 1; ps++) {
            if (room_scene(&s, dir, sizeof dir, ps) != 0) break;
            polmc_scene_resolve_tail_ratio(&s);
            static const double st[4][4] = { { 1, 0.6, -0.3, 0.2 }, { 1, -0.8, 0, 0 },
                                             { 1, 0, 0, 0 }, { 1, 0.3, 0.5, -0.4 } };
            for (int i = 0; i < s.nsources; i++)
                for (int k = 0; k < 4; k++) s.sources[i].stokes[k] = st[i][k];
            polmc_source *disk = &s.sources[3];
            disk->c0[0] = 0.6, disk->c0[1] = 0.8, disk->c90[0] = -0.8, disk->c90[1] = 0.6;
            if (!ps) {
                s.image_series = POLMC_SERIES_DETERMINISTIC;
                s.image_order = 2;
                compare("rooms: polarized sources, K = 2", &s, 3000, 37, 1e-4, &o);
                s.image_series = POLMC_SERIES_STOCHASTIC;
                s.image_order = 1;
                compare("rooms: polarized sources, the image tail", &s, 3000, 38, 1e-4, &o);
                polmc_cl_options od = o;
                od.double_precision = 1;
                compare("rooms: polarized sources, double", &s, 1000, 39, 1e-9, &od);
                polmc_cl_options orec = o;
                orec.path = POLMC_CL_PATH_RECORDS;
                compare("rooms: polarized sources, the record path", &s, 2000, 40, 1e-4, &orec);
                /* without specular faces: Q, U, V from the direct light alone */
                for (int f = 0; f < POLMC_NFACES; f++) s.face[f].a = 0;
                compare("rooms: polarized sources, no specular face", &s, 2000, 41, 1e-4, &o);
            } else {
                s.image_order = 1;
                compare("rooms: polarized sources, per_source", &s, 2000, 42, 1e-4, &o);
                polmc_cl_options orec = o;
                orec.path = POLMC_CL_PATH_RECORDS;
                compare("rooms: polarized sources, per_source, the record path", &s, 2000, 43, 1e-4, &orec);
                per_source_sums(&s, 2000, 42, &o);
            }
            polmc_scene_free(&s);
            remove_room_dir(dir);
        }
    } else if (!strcmp(which, "rough")) {
        /* one rough material everywhere (no image chains at all), a
         * polarizing diffuse one (no specular part: the scalar twin still
         * differs from I), rough aluminium, and the mixed room with chains */
        polmc_scene s = fixture_paper_room(0.5, 0.6, 1.5, POLMC_FRESNEL, 0);
        for (int f = 0; f < POLMC_NFACES; f++) s.face[f].roughness = 0.3;
        compare("rough: glass alpha 0.3, a = 0.6", &s, 5000, 51, 1e-4, &o);
        for (int f = 0; f < POLMC_NFACES; f++)
            s.face[f].roughness = 0, s.face[f].a = 0, s.face[f].diffuse_model = POLMC_DIFFUSE_FRESNEL;
        compare("rough: polarizing diffuse, a = 0", &s, 5000, 52, 1e-4, &o);
        for (int f = 0; f < POLMC_NFACES; f++)
            s.face[f] = (polmc_material){ "al", 0.5, 1, 0.96, POLMC_FRESNEL, 0, 6.69, 0.2, POLMC_DIFFUSE_LAMBERT };
        /* A walk of many rough reflections is chaotic: for fixed uniforms
         * the visible-normal map stretches a direction's rounding error at
         * every bounce, so after ~30 of them the float path is another
         * (equally valid) one — at a = 1, seed 53, history 543 (42 events)
         * is the first to part, and before that the cross moment of
         * x_pol − x_sca (1e-3 of x) differs by 1.5e-4 in float.  So float
         * compares a = 0.6, and the double kernel a = 1 (all 2000 histories
         * follow the reference) */
        compare("rough: aluminium alpha 0.2, a = 1, double", &s, 2000, 53, 1e-9,
                &(polmc_cl_options){ .double_precision = 1 });
        for (int f = 0; f < POLMC_NFACES; f++) s.face[f].a = 0.6;
        compare("rough: aluminium alpha 0.2, a = 0.6", &s, 2000, 53, 1e-4, &o);
        polmc_scene t = rough_scene();
        compare("rough: mixed room, chains from rough and polarizing-diffuse events", &t, 3000, 54, 1e-4, &o);
        polmc_cl_options od = o;
        od.double_precision = 1;
        compare("rough: mixed room, double", &t, 1000, 55, 1e-9, &od);
        polmc_scene_free(&s);
        polmc_scene_free(&t);
        char dir[1100];
        polmc_scene r;
        if (room_scene(&r, dir, sizeof dir, 0) == 0) {
            /* luminaires and obstacles in a room of rough, polarizing-diffuse faces */
            polmc_scene_resolve_tail_ratio(&r);
            for (int f = 0; f < POLMC_NFACES; f++)
                if (f != POLMC_WALL_X1) r.face[f].roughness = 0.25, r.face[f].diffuse_model = POLMC_DIFFUSE_FRESNEL;
            r.image_order = 1;
            compare("rough: a room of luminaires and obstacles", &r, 2000, 57, 1e-4, &o);
            polmc_scene_free(&r);
        }
        remove_room_dir(dir);
        delta_zero_one_face();
    } else if (!strcmp(which, "stokes")) {
        stokes_kernel(o);
    } else {
        printf("usage: test_opencl_history a0|a0.6|a1|varied|near|tail|metal|double|stokes|rooms\n");
        return 2;
    }
    return check_finish("test_opencl_history");
}
