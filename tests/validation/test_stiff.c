/* Stiff and extreme scenes, each on both engines with the
 * assertions of stiff.h, plus the exact answers of METHOD §10 (and a few more
 * derived here) where they exist.  Usage: test_stiff CASE, CASE one of
 *   grazing normal brewster ior reflectance a1_K10 tiny_source long_room
 *   thin_room detectors rough
 * (one CTest test each, see tests/validation/validation.cmake).
 */
#include "stiff.h"
#include "physics/analog.h"
#include "physics/mueller.h"

/* ---- scenes -------------------------------------------------------------- */

static polmc_scene paper(double a, int model, double n, double rho_s)
{
    return fixture_paper_room(0.5, a, n, model, rho_s);
}

static void set_material(polmc_scene *s, int f, double rho_d, double a, double n)
{
    s->face[f].rho_d = rho_d;
    s->face[f].a = a;
    s->face[f].n = n;
    s->face[f].model = POLMC_FRESNEL;
}

typedef struct { double p[3], n[3]; } det_spec;

static void set_dets(polmc_scene *s, int n, const det_spec *d)
{
    double pos[64][3], nrm[64][3];
    for (int i = 0; i < n; i++) {
        double l = sqrt(d[i].n[0] * d[i].n[0] + d[i].n[1] * d[i].n[1] + d[i].n[2] * d[i].n[2]);
        for (int k = 0; k < 3; k++) pos[i][k] = d[i].p[k], nrm[i][k] = d[i].n[k] / l;
    }
    fixture_set_detectors(s, n, (const double(*)[3])pos, (const double(*)[3])nrm);
}

/* An independent Fresnel reflectance (Snell's law), air onto index n. */
static void fresnel_RsRp(double ci, double n, double *Rs, double *Rp)
{
    double st = sqrt(fmax(0, 1 - ci * ci)) / n, ct = sqrt(1 - st * st);
    double rs = (ci - n * ct) / (ci + n * ct), rp = (n * ci - ct) / (n * ci + ct);
    *Rs = rs * rs, *Rp = rp * rp;
}

/* ---- cases ----------------------------------------------------------------- */

/* Detectors on walls and the ceiling, in mid-air (facing up, down, tilted),
 * 1e-3 from a wall and exactly in corners.  Exact: the direct part where the
 * detector is on a plane parallel to the source (floor, mid-air facing up,
 * ceiling: 0), and a corner detector facing up sees the walls at cos_p = 0. */
static void case_detectors(void)
{
    polmc_scene s = paper(0.6, POLMC_FRESNEL, 1.5, 0);
    const det_spec d[] = {
        { { 0, 0.5, 0.5 }, { 1, 0, 0 } },       /* on wall_x0 */
        { { 1, 0.3, 0.2 }, { -1, 0, 0 } },      /* on wall_x1 */
        { { 0.5, 0, 0.7 }, { 0, 1, 0 } },       /* on wall_y0 */
        { { 0.3, 0.5, 1 }, { 0, 0, -1 } },      /* on the ceiling */
        { { 0.56, 0.5, 1 }, { 0, 0, -1 } },     /* on the ceiling, just beside the source */
        { { 0.5, 0.5, 0.5 }, { 0, 0, 1 } },     /* mid-air facing up */
        { { 0.5, 0.5, 0.5 }, { 0, 0, -1 } },    /* mid-air facing down */
        { { 0.3, 0.6, 0.4 }, { 1, -1, 1 } },    /* mid-air tilted */
        { { 1e-3, 0.5, 0 }, { 0, 0, 1 } },      /* floor, 1e-3 from wall_x0 */
        { { 0.5, 1e-3, 0.5 }, { 0, 1, 0 } },    /* 1e-3 off wall_y0, facing away from it */
        { { 0.5, 0.5, 1e-3 }, { 1, 0, 0 } },    /* 1e-3 above the floor, facing +x */
        { { 0, 0, 0 }, { 0, 0, 1 } },           /* floor corner, facing up */
        { { 1, 1, 1 }, { 0, 0, -1 } },          /* ceiling corner, facing down */
        { { 0, 0, 0 }, { 1, 1, 1 } },           /* floor corner, facing the room's diagonal */
        { { 1, 0, 0.5 }, { -1, 1, 0 } },        /* on the vertical edge x1/y0 */
    };
    int n = (int)(sizeof d / sizeof d[0]);
    set_dets(&s, n, d);
    stiff_opts o = stiff_defaults();
    o.n_ref = 3000, o.n_cl = 100000, o.n_hbh = 1000;
    o.heavy = 1u << 8 | 1u << 10;   /* 1e-3 off a face they see at grazing */
    /* their nearest collisions are ~h = 1e-3 away, with float coordinates good
     * to ~6e-8 (an ulp at 1): 6e-5 of h, which G ∝ h/r³ turns into ~1e-4 */
    o.hbh_tol = 3e-4;
    stiff_out out;
    stiff_run("detectors", &s, &o, &out);
    const double R = s.source.radius;
    EXACT_BOTH(&out, "detectors mid-air up", det[5].direct, direct_disk(1, R, 0.5, 0), 0, 1e-5);
    EXACT_BOTH(&out, "detectors 1e-3 from wall", det[8].direct, direct_disk(1, R, 1, hypot(0.499, 0)), 0, 1e-5);
    EXACT_BOTH(&out, "detectors floor corner", det[11].direct, direct_disk(1, R, 1, hypot(0.5, 0.5)), 0, 1e-5);
    EXACT_BOTH(&out, "detectors ceiling", det[3].direct, 0, 0, 0);
    EXACT_BOTH(&out, "detectors ceiling beside source", det[4].direct, 0, 0, 0);
    EXACT_BOTH(&out, "detectors ceiling corner", det[12].direct, 0, 0, 0);
    EXACT_BOTH(&out, "detectors mid-air down", det[6].direct, 0, 0, 0);
    stiff_free(&out);
    polmc_scene_free(&s);
}


/* Grazing incidence.  (1) Detectors 1e-6 off a face: the local estimates
 * and image chains from that face reach them at incidence cosines ~1e-6 (and
 * the face's Fresnel reflection at grazing, R_s, R_p -> 1).  They are
 * heavy-tailed (see stiff.h), so they are compared history by history, and a
 * detector 1e-6 off a face it cannot see (facing away) statistically too.
 * Next to the faces at coordinate 1 the offset is 2^-20 = 9.5e-7, which
 * float represents exactly (1 − 1e-6 it rounds by 3%, so the float engine
 * would see another detector: a float32 hazard of detector positions, not
 * of the engines' arithmetic).
 * (2) Photon flights within 1e-6 of a face plane: with METHOD §7's 24-bit
 * uniforms a direction component |l_k| < 1e-6 comes only from an azimuth a
 * few grid steps from ±π/2, about once in 1e6 flights, so such histories
 * are found by scanning stream 303 with the watch and then traced on both
 * engines one by one. */
static void case_grazing(void)
{
    polmc_scene s = paper(0.6, POLMC_FRESNEL, 1.5, 0);
    const det_spec d[] = {
        { { 0.5, 0.5, 1e-6 }, { 1, 0, 0 } },       /* 1e-6 above the floor, facing +x */
        { { 0.3, 0.5, 1e-6 }, { 0, 0, -1 } },      /* 1e-6 above the floor, facing it */
        { { 1e-6, 0.5, 0.5 }, { 0, 0, 1 } },       /* 1e-6 off wall_x0, facing up */
        { { 0.7, 0.5, 1 - 0x1p-20 }, { 0, 1, 0 } },   /* 9.5e-7 below the ceiling, facing +y */
        { { 0.5, 1 - 0x1p-20, 0.4 }, { 0, -1, 0 } },  /* 9.5e-7 off wall_y1, facing away from it */
        { { 0.5, 0.5, 0 }, { 0, 0, 1 } },          /* the floor centre, for reference */
    };
    set_dets(&s, 6, d);
    stiff_opts o = stiff_defaults();
    o.n_ref = 3000, o.n_cl = 60000, o.n_hbh = 2000;
    o.heavy = 0xF;   /* the first four */
    stiff_out out;
    stiff_run("grazing detectors", &s, &o, &out);
    stiff_free(&out);

    /* (2) photon flights within 1e-6 of a face */
    polmc_scene walk = s;
    walk.ndet = 0, walk.det = NULL;
    const uint64_t seed = 303, nscan = 1500000;
    uint64_t found[64];
    int nfound = 0;
    double *x = malloc((size_t)polmc_nchan(s.ndet) * sizeof *x);
    watch w;
    watch_init(&w, &walk);
    double t0 = polmc_now();
    for (uint64_t h = 0; h < nscan && nfound < 64; h++) {
        uint64_t before = w.grazing_flights;
        w.prev_face = -1;
        polmc_reference_history_hook(&walk, seed, h, x, watch_hit, &w);
        if (w.grazing_flights > before) found[nfound++] = h;
    }
    CHECK(w.escapes == 0 && w.unphysical == 0, "grazing flights: %llu escapes, %llu unphysical: %s",
          (unsigned long long)w.escapes, (unsigned long long)w.unphysical, w.first);
    CHECK(nfound >= 3, "only %d histories with a flight within 1e-6 of a face in %llu", nfound,
          (unsigned long long)nscan);
    printf("grazing flights: %d histories of %llu scanned (%.1f s) fly within 1e-6 of a face plane; "
           "smallest |l_k| %.2e, smallest incidence cosine %.2e; %llu hits, no escape\n",
           nfound, (unsigned long long)nscan, polmc_now() - t0, w.min_component, w.min_cos_hit,
           (unsigned long long)w.hits);
    /* those histories, with the grazing detectors, on both engines */
    polmc_tally tr, tc;
    polmc_tally_init(&tr, s.ndet);
    polmc_tally_init(&tc, s.ndet);
    watch w2;
    watch_init(&w2, &s);
    for (int i = 0; i < nfound; i++) {
        w2.prev_face = -1;
        tr.truncated += (uint64_t)polmc_reference_history_hook(&s, seed, found[i], x, watch_hit, &w2);
        CHECK(all_finite(x, polmc_nchan(s.ndet)), "grazing history %llu: non-finite scores",
              (unsigned long long)found[i]);
        polmc_tally_add_history(&tr, x, s.source.flux);
    }
    CHECK(w2.escapes == 0 && w2.unphysical == 0, "grazing histories: %s", w2.first);
    if (have_device()) {
        char err[1024];
        polmc_cl_options co;
        memset(&co, 0, sizeof co);
        polmc_cl *cl = polmc_cl_create(&s, &co, err, sizeof err);
        CHECK(cl != NULL, "grazing: %s", err);
        for (int i = 0; cl && i < nfound; i++)
            CHECK(polmc_cl_run(cl, seed, found[i], 1, &tc, err, sizeof err) == 0, "grazing: %s", err);
        if (cl) {
            CHECK(all_finite(tc.sum, tc.nchan), "grazing histories: OpenCL tallies not finite");
            double worst = compare_hbh("grazing flights", &s, &tr, &tc, 1e-4);
            printf("grazing flights: the %d histories on both engines agree to %.1e\n", nfound, worst);
            polmc_cl_free(cl);
        }
    }
    polmc_tally_free(&tr);
    polmc_tally_free(&tc);
    free(x);
    polmc_scene_free(&s);
}

/* Exactly normal incidence.  A source of radius 1e-9 at the ceiling centre
 * (in float its emission point is the centre exactly, so the kernel's image
 * chains meet the floor at exactly normal incidence, l×N = 0) and every face
 * a = 1 (no diffuse part: the estimate is the direct part and the image
 * chains from the emission point).  With K = 1 a detector on the axis at
 * height h facing down sees only the floor's image, at distance 1 + h,
 * through one reflection at normal incidence (paper eq. 8, METHOD §3):
 *   E = Φ·((n−1)/(n+1))²/(π(1+h)²),  Δ = 0,
 * up to O((R/(1+h))²) = 1e-18 for the disk's size.  The floor centre facing
 * up has the direct part Φ/(π(1+R²)).  With K = 3 the engines are compared. */
static void case_normal(void)
{
    const double ns[2] = { 1.5, 4.0 };
    for (int i = 0; i < 2; i++) {
        for (int K = 1; K <= 3; K += 2) {
            polmc_scene s = paper(1.0, POLMC_FRESNEL, ns[i], 0);
            s.source.radius = 1e-9;
            s.image_order = K;
            const det_spec d[] = {
                { { 0.5, 0.5, 0.25 }, { 0, 0, -1 } }, { { 0.5, 0.5, 0.5 }, { 0, 0, -1 } },
                { { 0.5, 0.5, 0.75 }, { 0, 0, -1 } }, { { 0.5, 0.5, 0 }, { 0, 0, 1 } },
            };
            set_dets(&s, 4, d);
            stiff_opts o = stiff_defaults();
            o.n_ref = 3000, o.n_cl = 50000, o.n_hbh = 2000;
            /* every detector here lies on the vertical axis through the
             * source, so with K >= 2 it receives corner chains that run
             * through a vertical edge of the box (x and y reflect at one
             * point): the reference's emission point, 1e-9 off the centre,
             * orders the two reflections by that offset, the float kernel's,
             * exactly at the centre, meets a tie; the intensity does not
             * depend on the order, the polarization does (its Q changes
             * sign), so with K = 3 the detectors' Q, U, V are not compared
             * history by history (K = 1 compares them: no edge there) */
            o.no_stokes_hbh = K >= 2 ? 0xF : 0;
            char label[64];
            snprintf(label, sizeof label, "normal n %g K %d", ns[i], K);
            stiff_out out;
            stiff_run(label, &s, &o, &out);
            double R0 = (ns[i] - 1) / (ns[i] + 1);
            R0 *= R0;
            for (int k = 0; k < 3 && K == 1; k++) {
                double h = d[k].p[2], E = R0 / (PI * (1 + h) * (1 + h));
                char w[96];
                snprintf(w, sizeof w, "%s h %.2f", label, h);
                EXACT_BOTH(&out, w, det[k].E_pol, E, 1e-12, 1e-6);
                EXACT_BOTH(&out, w, det[k].E_sca, E, 1e-12, 1e-6);
                polmc_estimate one = out.ref.det[k].rel_diff;
                CHECK(fabs(one.mean) < 1e-12, "%s: reference delta %g", w, one.mean);
                if (out.have_cl)
                    CHECK(fabs(out.cl.det[k].rel_diff.mean) < 1e-6, "%s: opencl delta %g", w,
                          out.cl.det[k].rel_diff.mean);
            }
            EXACT_BOTH(&out, label, det[3].direct, 1 / (PI * (1 + 1e-18)), 1e-12, 1e-6);
            stiff_free(&out);
            polmc_scene_free(&s);
        }
    }
}

/* The Brewster angle.  Room 2.5×1×1, a tiny source (R = 1e-4) at
 * (0.5, 0.5, 1); the floor and wall_x1 are mirrors (a = 1, fresnel n = 1.5),
 * the other faces black (rho_d = 0, a = 0), K = 2.  Two detectors in the
 * plane y = 0.5 are placed so that a chain meets the floor exactly at
 * θ_B = atan n: one at (2.3, 0.5, 0.2) facing down (the floor image), one at
 * (2.1, 0.5, 0.6) facing the ray floor -> wall_x1 (whose floor reflection is
 * at θ_B).  Every chain that reaches them lies in that plane, so s stays s
 * and p stays p along it, and for unpolarized light
 *   I_pol = ½(Π R_s + Π R_p),  I_sca = Π (R_s + R_p)/2
 * (R_p = 0 at θ_B: the light leaving the floor is fully s-polarized).  The
 * exact E is Φ/π Σ_chains I·cos_p·cos_d/D² for a point source (the disk
 * adds O((R/D)²) ≈ 1e-9), computed here with Snell's law independently of
 * host/physics/mueller.c and host/physics/images.c. */
static double brewster_exact(const polmc_scene *s, const polmc_detector *d, int pol)
{
    double E = 0;
    const double *c = s->source.center;
    for (int i = 0; i <= 1; i++)
        for (int k = -1; k <= 0; k++) {
            if (i == 0 && k == 0) continue;
            double q[3] = { i ? 2 * s->size[0] - d->pos[0] : d->pos[0], d->pos[1],
                            k ? -d->pos[2] : d->pos[2] };
            double u[3] = { q[0] - c[0], q[1] - c[1], q[2] - c[2] };
            double D = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
            for (int a = 0; a < 3; a++) u[a] /= D;
            double cos_p = -u[2];
            if (cos_p <= 0) continue;
            /* the crossings must lie strictly inside the segment */
            if (i && !((s->size[0] - c[0]) / u[0] > 0 && (s->size[0] - c[0]) / u[0] < D)) continue;
            if (k && !((0 - c[2]) / u[2] > 0 && (0 - c[2]) / u[2] < D)) continue;
            double Rs = 1, Rp = 1, sca = 1, v[3] = { u[0], u[1], u[2] };
            if (i) {
                double a, b;
                fresnel_RsRp(fabs(u[0]), s->face[POLMC_WALL_X1].n, &a, &b);
                Rs *= a, Rp *= b, sca *= (a + b) / 2, v[0] = -v[0];
            }
            if (k) {
                double a, b;
                fresnel_RsRp(fabs(u[2]), s->face[POLMC_FLOOR].n, &a, &b);
                Rs *= a, Rp *= b, sca *= (a + b) / 2, v[2] = -v[2];
            }
            double cos_d = -(d->normal[0] * v[0] + d->normal[1] * v[1] + d->normal[2] * v[2]);
            if (cos_d <= 0) continue;
            E += (pol ? (Rs + Rp) / 2 : sca) * cos_p * cos_d / (D * D);
        }
    return s->source.flux / PI * E;
}

static void case_brewster(void)
{
    const double n = 1.5, tB = atan(n), cB = cos(tB), sB = sin(tB);
    /* unit level: M_F at θ_B (METHOD §3.2): R_p = 0, B = −A, C = 0, R_s = cos²2θ_B,
     * and unpolarized light leaves fully s-polarized, Q = −I */
    {
        polmc_fresnel_block M = polmc_fresnel_mueller(cB, n);
        double Rs, Rp;
        fresnel_RsRp(cB, n, &Rs, &Rp);
        CHECK(Rp < 1e-30 && fabs(M.A + M.B) < 1e-16 && fabs(M.C) < 1e-16, "Brewster block A %g B %g C %g",
              M.A, M.B, M.C);
        CHECK(fabs(Rs - cos(2 * tB) * cos(2 * tB)) < 1e-15 && fabs(2 * M.A - Rs) < 1e-15,
              "R_s at Brewster %.17g vs cos²2θ_B %.17g", Rs, cos(2 * tB) * cos(2 * tB));
        polmc_material m = { "glass", 0, 1, n, POLMC_FRESNEL, 0, 0, 0, 0 };
        double N[3] = { 0, 0, 1 }, l[3] = { sB, 0, -cB }, e[3], S[4] = { 1, 0, 0, 0 };
        polmc_any_perpendicular(l, e);
        polmc_reflect_specular(&m, N, l, e, S);
        CHECK(fabs(S[1] + S[0]) < 1e-15 && fabs(S[2]) < 1e-15 && fabs(S[3]) < 1e-15,
              "reflected at Brewster: S = (%g, %g, %g, %g), want Q = -I", S[0], S[1], S[2], S[3]);
        /* grazing (METHOD §10): R_s, R_p -> 1, and the block stays finite at cos 0 */
        polmc_fresnel_block G = polmc_fresnel_mueller(1e-9, n), G0 = polmc_fresnel_mueller(0, n);
        CHECK(fabs(G.A - 1) < 1e-8 && fabs(G.B) < 1e-8 && isfinite(G0.A) && fabs(G0.A - 1) < 1e-15,
              "grazing block A %.12g B %.3g (cos 0: A %.17g)", G.A, G.B, G0.A);
    }
    polmc_scene s = paper(0.0, POLMC_FRESNEL, n, 0);
    s.size[0] = 2.5;
    s.source.radius = 1e-4;
    for (int f = 0; f < POLMC_NFACES; f++) set_material(&s, f, 0, 0, n);
    set_material(&s, POLMC_FLOOR, 0.5, 1, n);
    set_material(&s, POLMC_WALL_X1, 0.5, 1, n);
    s.image_order = 2;
    const det_spec d[] = {
        { { 0.5 + 1.5 * 1.2, 0.5, 0.2 }, { 0, 0, -1 } },   /* tan θ = 1.8/1.2 = n */
        { { 2.1, 0.5, 0.6 }, { sB, 0, -cB } },             /* floor -> wall: tan θ = 2.4/1.6 */
        { { 1.5, 0.5, 0 }, { 0, 0, 1 } },                  /* on the floor (a mirror) */
    };
    set_dets(&s, 3, d);
    stiff_opts o = stiff_defaults();
    o.n_ref = 20000, o.n_cl = 200000, o.n_hbh = 5000;
    stiff_out out;
    stiff_run("brewster", &s, &o, &out);
    for (int k = 0; k < 2; k++) {
        double Ep = brewster_exact(&s, &s.det[k], 1), Es = brewster_exact(&s, &s.det[k], 0);
        char w[96];
        snprintf(w, sizeof w, "brewster %s", s.det[k].name);
        /* the point-source formula leaves out O((R/D)²) ~ 1e-9 */
        EXACT_BOTH(&out, w, det[k].E_pol, Ep, 1e-8, 1e-5);
        EXACT_BOTH(&out, w, det[k].E_sca, Es, 1e-8, 1e-5);
        EXACT_BOTH(&out, w, det[k].rel_diff, Ep / Es - 1, 1e-8, 1e-5);
        printf("%s: exact E_pol %.9g E_sca %.9g (delta %.4f); reference %.9g, opencl %.9g\n", w, Ep, Es,
               Ep / Es - 1, out.ref.det[k].E_pol.mean, out.have_cl ? out.cl.det[k].E_pol.mean : NAN);
    }
    stiff_free(&out);
    polmc_scene_free(&s);
}

/* Refractive indices 1.0001 (R ≈ 2.5e-9 at normal incidence: the normalized
 * model divides by it) and 100 (R ≈ 0.96: long specular histories).  At
 * n = 1.0001 r_s and r_p are differences of nearly equal numbers, and the
 * float kernel's Q differs history by history by up to 6.5e-5 of the image
 * chains' I (measured; the bound is 1e-4). */
static void case_ior(void)
{
    struct { const char *label; double a, n; int model; double rho_s; } c[] = {
        { "ior 1.0001 fresnel", 0.6, 1.0001, POLMC_FRESNEL, 0 },
        { "ior 1.0001 normalized", 0.6, 1.0001, POLMC_FRESNEL_NORMALIZED, 0.5 },
        { "ior 100 fresnel a 0.6", 0.6, 100, POLMC_FRESNEL, 0 },
        { "ior 100 fresnel a 1", 1.0, 100, POLMC_FRESNEL, 0 },
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        polmc_scene s = paper(c[i].a, c[i].model, c[i].n, c[i].rho_s);
        stiff_opts o = stiff_defaults();
        o.n_ref = c[i].a == 1 ? 2000 : 1500, o.n_cl = 50000, o.n_hbh = 500;
        o.seed_ref += i, o.seed_cl += i;
        stiff_out out;
        stiff_run(c[i].label, &s, &o, &out);
        stiff_free(&out);
        polmc_scene_free(&s);
    }
}

/* Σ_f A_f E_avg,f from the face channels; its SE is bounded by Σ A_f SE_f
 * (the SD of a sum is at most the sum of the SDs). */
static polmc_estimate enclosure_sum(const polmc_scene *s, const polmc_results *r)
{
    polmc_estimate e = { 0, 0 };
    for (int f = 0; f < POLMC_NFACES; f++) {
        double A = polmc_face_area(s, f);
        e.mean += A * r->face[f].E_avg_pol.mean;
        e.se += A * r->face[f].E_avg_pol.se;
    }
    return e;
}

static void check_enclosure(const char *label, const polmc_scene *s, const stiff_out *out, double rho)
{
    char w[128];
    snprintf(w, sizeof w, "%s: reference enclosure identity", label);
    within_exact(w, enclosure_sum(s, &out->ref), s->source.flux / (1 - rho), 1e-12);
    if (out->have_cl) {
        snprintf(w, sizeof w, "%s: opencl enclosure identity", label);
        within_exact(w, enclosure_sum(s, &out->cl), s->source.flux / (1 - rho), 1e-5);
    }
    printf("%s: Σ A_f E_avg,f = %.6g ± %.2g (reference), %.6g ± %.2g (opencl); Φ/(1-ρ) = %.6g\n", label,
           enclosure_sum(s, &out->ref).mean, enclosure_sum(s, &out->ref).se,
           out->have_cl ? enclosure_sum(s, &out->cl).mean : NAN,
           out->have_cl ? enclosure_sum(s, &out->cl).se : NAN, s->source.flux / (1 - rho));
}

/* diffuse_reflectance 0 (every history ends at its first hit: E is the
 * direct part, exact) and 0.999 (some 7900 collisions per history before the
 * roulette ends it: long histories, float weights decaying 0.999 per hit).
 * All-Lambertian with a reflecting disk, so Σ_f A_f E_avg,f = Φ/(1−ρ). */
static void case_reflectance(void)
{
    const double rhos[2] = { 0, 0.999 };
    for (int i = 0; i < 2; i++) {
        polmc_scene s = paper(0.0, POLMC_FRESNEL, 1.5, 0);
        for (int f = 0; f < POLMC_NFACES; f++) s.face[f].rho_d = rhos[i];
        s.image_order = 0;
        if (i == 1) {   /* three detectors: the long histories cost per detector */
            const det_spec d[] = { { { 0.5, 0.5, 0 }, { 0, 0, 1 } }, { { 0.1, 0.5, 0 }, { 0, 0, 1 } },
                                   { { 0, 0.5, 0.5 }, { 1, 0, 0 } } };
            set_dets(&s, 3, d);
        }
        stiff_opts o = stiff_defaults();
        if (i == 0) o.n_ref = 200000, o.n_cl = 1000000, o.n_hbh = 20000;
        else o.n_ref = 400, o.n_cl = 8000, o.n_hbh = 0;   /* see below */
        char label[64];
        snprintf(label, sizeof label, "diffuse_reflectance %g", rhos[i]);
        stiff_out out;
        stiff_run(label, &s, &o, &out);
        check_enclosure(label, &s, &out, rhos[i]);
        if (i == 0)
            for (int k = 0; k < s.ndet; k++) {
                char w[200];
                snprintf(w, sizeof w, "%s %s", label, s.det[k].name);
                double E = direct_disk(1, s.source.radius, 1, fabs(s.det[k].pos[0] - 0.5));
                EXACT_BOTH(&out, w, det[k].E_pol, E, 0, 1e-5);
            }
        printf("%s: events per history %.1f (reference), %.1f (opencl)\n", label,
               out.ref.events_per_history.mean, out.have_cl ? out.cl.events_per_history.mean : NAN);
        if (i == 1 && have_device()) {
            /* History by history only over the first 25 collisions: a diffuse
             * box is chaotic for the photon's position.  A flight from face A to
             * face B maps a position error δ on A to one of δ·|l_j/l_k| on B (k
             * the axis of B), and these factors do not average out: measured
             * between the engines, the difference grows ~10x per 25 collisions
             * (λ ≈ 0.09 per collision), in double precision too (PoCL's and
             * glibc's sin/cos/sqrt differ by an ulp).  Float histories part
             * from the reference's after ~10² collisions (some, near an edge,
             * after 25-40: the faces hit differ) and double ones after ~350, so
             * these ~8000-collision histories agree only statistically (above);
             * the paper's (~7 collisions) are far inside the bound. */
            polmc_scene c = s;
            c.max_events = 25;
            polmc_tally hr, hc;
            polmc_tally_init(&hr, c.ndet);
            polmc_tally_init(&hc, c.ndet);
            watch w;
            watch_init(&w, &c);
            reference_watched(&c, 505, 500, &hr, &w, label);
            char err[1024];
            polmc_cl_options co;
            memset(&co, 0, sizeof co);
            polmc_cl *cl = polmc_cl_create(&c, &co, err, sizeof err);
            CHECK(cl && polmc_cl_run(cl, 505, 0, 500, &hc, err, sizeof err) == 0, "%s: %s", label, err);
            CHECK(hr.truncated == 500, "%s: %llu of 500 histories capped at 25 collisions", label,
                  (unsigned long long)hr.truncated);
            double worst = compare_hbh("diffuse_reflectance 0.999, first 25 collisions", &c, &hr, &hc, 1e-4);
            printf("%s: first 25 collisions of 500 histories: history by history worst %.1e\n", label, worst);
            if (cl) polmc_cl_free(cl);
            polmc_tally_free(&hr);
            polmc_tally_free(&hc);
        }
        stiff_free(&out);
        polmc_scene_free(&s);
    }
}

/* a = 1 with image_order 10, both models (the normalized one truncates
 * badly at rho_s = 0.5 — the share of order K is reported, not judged). */
static void case_a1_K10(void)
{
    struct { const char *label; int model; double rho_s; } c[] = {
        { "a 1 K 10 fresnel", POLMC_FRESNEL, 0 },
        { "a 1 K 10 normalized 0.5", POLMC_FRESNEL_NORMALIZED, 0.5 },
    };
    for (int i = 0; i < 2; i++) {
        polmc_scene s = paper(1.0, c[i].model, 1.5, c[i].rho_s);
        s.image_order = 10;
        stiff_opts o = stiff_defaults();
        o.n_ref = 400, o.n_cl = 20000, o.n_hbh = 200;
        o.seed_ref += i, o.seed_cl += i;
        stiff_out out;
        stiff_run(c[i].label, &s, &o, &out);
        printf("%s: share of order 10 in E: %.3g (reference), %.3g (opencl)\n", c[i].label,
               out.ref.image_truncation_share, out.have_cl ? out.cl.image_truncation_share : NAN);
        CHECK(isfinite(out.ref.image_truncation_share), "%s: truncation share", c[i].label);
        stiff_free(&out);
        polmc_scene_free(&s);
    }
}

/* A source of radius 1e-4: the direct part at the floor detectors is exact. */
static void case_tiny_source(void)
{
    polmc_scene s = paper(0.6, POLMC_FRESNEL, 1.5, 0);
    s.source.radius = 1e-4;
    stiff_opts o = stiff_defaults();
    o.n_ref = 3000, o.n_cl = 100000, o.n_hbh = 2000;
    stiff_out out;
    stiff_run("tiny source", &s, &o, &out);
    for (int k = 0; k < s.ndet; k++) {
        char w[96];
        snprintf(w, sizeof w, "tiny source %s", s.det[k].name);
        /* the direct score varies by ~6e-9 relative over the disk, below
         * what sqrt(<x²> − <x>²) resolves (its SE reads 0): slack 1e-8 */
        EXACT_BOTH(&out, w, det[k].direct, direct_disk(1, 1e-4, 1, fabs(s.det[k].pos[0] - 0.5)), 1e-8, 1e-5);
    }
    stiff_free(&out);
    polmc_scene_free(&s);
}

/* A room of aspect Lx:Ly:Lz, the source at the ceiling centre, detectors on
 * the floor (direct part exact), on the end wall and the ceiling; then the
 * same room all-Lambertian for the enclosure identity. */
static void case_room(const char *label, double Lx, double R, const double *xs, int nx)
{
    for (int lamb = 0; lamb <= 1; lamb++) {
        polmc_scene s = paper(lamb ? 0.0 : 0.6, POLMC_FRESNEL, 1.5, 0);
        s.size[0] = Lx;
        s.source.center[0] = Lx / 2;
        s.source.radius = R;
        if (lamb) s.image_order = 0;
        det_spec d[16];
        int n = 0;
        for (int i = 0; i < nx; i++) d[n++] = (det_spec){ { xs[i], 0.5, 0 }, { 0, 0, 1 } };
        d[n++] = (det_spec){ { Lx, 0.5, 0.5 }, { -1, 0, 0 } };
        d[n++] = (det_spec){ { 0, 0.3, 0.8 }, { 1, 0, 0 } };
        d[n++] = (det_spec){ { Lx * 0.7, 0.5, 1 }, { 0, 0, -1 } };
        d[n++] = (det_spec){ { Lx / 2, 0.5, 0.5 }, { 0, 0, 1 } };
        set_dets(&s, n, d);
        stiff_opts o = stiff_defaults();
        o.n_ref = lamb ? 20000 : 3000, o.n_cl = 100000, o.n_hbh = 1000;
        char lab[96];
        snprintf(lab, sizeof lab, "%s%s", label, lamb ? " lambertian" : "");
        stiff_out out;
        stiff_run(lab, &s, &o, &out);
        for (int k = 0; k < nx; k++) {
            char w[200];
            snprintf(w, sizeof w, "%s %s", lab, s.det[k].name);
            EXACT_BOTH(&out, w, det[k].direct, direct_disk(1, R, 1, fabs(xs[k] - Lx / 2)), 0, 1e-5);
        }
        if (lamb) check_enclosure(lab, &s, &out, 0.5);
        stiff_free(&out);
        polmc_scene_free(&s);
    }
}

static void case_long_room(void)
{
    const double xs[] = { 50, 50.5, 52, 60, 99.5 };
    case_room("room 100:1:1", 100, 0.05, xs, 5);
}

static void case_thin_room(void)
{
    const double xs[] = { 0.005, 0.002 };
    case_room("room 0.01:1:1", 0.01, 0.004, xs, 2);
}

/* Rough and polarizing diffuse faces at their extremes (METHOD §3.4–3.5):
 * the roughest lobe (α = 1, a = 1: half the microfacets reflect below the
 * horizon at normal incidence, and many reflections graze), a polarizing
 * diffuse room at ρ_d = 1 (every history ends by transmission losses and
 * the roulette alone: some 40 collisions), a narrow rough aluminium lobe
 * (α = 0.05, a = 1, albedo ~0.9: long histories of rough reflections; the
 * float walk parts from the reference's after ~30 of them, see
 * test_opencl_history, so history by history over their first 2
 * collisions only, and the diffuse room's first 25),
 * and grazing detectors on the walls.  No photon may leave the box, every
 * Stokes vector must be physical, and the engines must agree. */
static void case_rough(void)
{
    struct { const char *label; double a, rho_d, alpha, n, k; int pdiff, n_hbh, cap; } c[] = {
        { "rough alpha 1, a 1", 1.0, 0.5, 1.0, 1.5, 0, 0, 2000, 0 },
        { "polarizing diffuse rho 1", 0.0, 1.0, 0.0, 1.5, 0, 1, 0, 25 },
        { "rough aluminium alpha 0.05, a 1", 1.0, 0.5, 0.05, 0.96, 6.69, 0, 0, 2 },
    };
    for (int i = 0; i < 3; i++) {
        polmc_scene s = paper(c[i].a, POLMC_FRESNEL, c[i].n, 0);
        for (int f = 0; f < POLMC_NFACES; f++) {
            s.face[f].rho_d = c[i].rho_d, s.face[f].k = c[i].k, s.face[f].roughness = c[i].alpha;
            s.face[f].diffuse_model = c[i].pdiff ? POLMC_DIFFUSE_FRESNEL : POLMC_DIFFUSE_LAMBERT;
        }
        const det_spec d[] = { { { 0.5, 0.5, 0 }, { 0, 0, 1 } }, { { 0.1, 0.5, 0 }, { 0, 0, 1 } },
                               { { 0, 0.5, 0.01 }, { 1, 0, 0 } }, { { 0.5, 0, 0.99 }, { 0, 1, 0 } } };
        set_dets(&s, 4, d);
        stiff_opts o = stiff_defaults();
        o.n_ref = 3000, o.n_cl = 50000, o.n_hbh = c[i].n_hbh;
        o.seed_ref += i, o.seed_cl += i;
        stiff_out out;
        stiff_run(c[i].label, &s, &o, &out);
        printf("%s: events per history %.1f (reference), E at the centre %.5f ± %.5f\n", c[i].label,
               out.ref.events_per_history.mean, out.ref.det[0].E_pol.mean, out.ref.det[0].E_pol.se);
        if (c[i].n_hbh == 0 && have_device()) {
            /* ~40 (diffuse) and ~70 (rough metal) collisions per history: the
             * walk is chaotic (case_reflectance; test_opencl_history), so
             * history by history over the first collisions of 500 only: 25
             * in the diffuse room; 2 for the narrow metal lobe, whose
             * visible-normal map triples a direction's error at each bounce
             * (measured: the worst difference 7e-5 after 2 collisions,
             * 1.5e-4 after 4 and 6, a history parted by 8) */
            polmc_scene cs = s;
            cs.max_events = c[i].cap;
            polmc_tally hr, hc;
            polmc_tally_init(&hr, cs.ndet);
            polmc_tally_init(&hc, cs.ndet);
            watch w;
            watch_init(&w, &cs);
            reference_watched(&cs, 606 + (uint64_t)i, 500, &hr, &w, c[i].label);
            char err[1024];
            polmc_cl_options co;
            memset(&co, 0, sizeof co);
            polmc_cl *cl = polmc_cl_create(&cs, &co, err, sizeof err);
            CHECK(cl && polmc_cl_run(cl, 606 + (uint64_t)i, 0, 500, &hc, err, sizeof err) == 0, "%s: %s",
                  c[i].label, err);
            double worst = compare_hbh(c[i].label, &cs, &hr, &hc, 1e-4);
            printf("%s: first %d collisions of 500 histories: history by history worst %.1e\n", c[i].label,
                   c[i].cap, worst);
            if (cl) polmc_cl_free(cl);
            polmc_tally_free(&hr);
            polmc_tally_free(&hc);
        }
        stiff_free(&out);
        polmc_scene_free(&s);
    }
}

int main(int argc, char **argv)
{
    const char *c = argc > 1 ? argv[1] : "";
    struct { const char *name; void (*fn)(void); } cases[] = {
        { "grazing", case_grazing },       { "normal", case_normal },
        { "brewster", case_brewster },     { "ior", case_ior },
        { "reflectance", case_reflectance }, { "a1_K10", case_a1_K10 },
        { "tiny_source", case_tiny_source }, { "long_room", case_long_room },
        { "thin_room", case_thin_room },   { "detectors", case_detectors },
        { "rough", case_rough },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        if (!strcmp(c, cases[i].name)) {
            double t0 = polmc_now();
            cases[i].fn();
            printf("%s: %.1f s in all\n", c, polmc_now() - t0);
            char name[64];
            snprintf(name, sizeof name, "test_stiff %s", c);
            return stiff_finish(name);
        }
    printf("usage: test_stiff CASE (");
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) printf(" %s", cases[i].name);
    printf(" )\n");
    return 2;
}
