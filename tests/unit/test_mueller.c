/* Stokes/Mueller algebra (METHOD §2, §3, §10): facts a physicist would check. */
#include <math.h>
#include <stdlib.h>
#include "check.h"
#include "physics/mueller.h"
#include "physics/vec3.h"

static const double PI = 3.14159265358979323846;

static polmc_material fresnel(double n)
{
    polmc_material m = { "glass", 0.5, 1.0, n, POLMC_FRESNEL, 0, 0, 0, 0 };
    return m;
}

/* Unit vector ⊥ l at angle phi from e (counter-clockwise looking towards the source). */
static void turned(const double e[3], const double l[3], double phi, double out[3])
{
    double le[3];
    v3_cross(l, e, le);
    for (int k = 0; k < 3; k++) out[k] = cos(phi) * e[k] + sin(phi) * le[k];
}

static void test_rotation(void)
{
    double l[3] = { 0.3, -0.4, sqrt(1 - 0.25) }, e[3], e1[3], e2[3];
    polmc_any_perpendicular(l, e);
    CHECK(fabs(v3_dot(l, e)) < 1e-15 && fabs(v3_norm(e) - 1) < 1e-15, "perpendicular");
    double S0[4] = { 1, 0.3, -0.5, 0.2 };
    for (double a = -3; a <= 3; a += 0.37) {
        for (double b = -2; b <= 2; b += 0.61) {
            /* R(a) then R(b) = R(a + b); I and V untouched. */
            double S[4] = { S0[0], S0[1], S0[2], S0[3] }, T[4] = { S0[0], S0[1], S0[2], S0[3] };
            turned(e, l, a, e1);
            turned(e, l, a + b, e2);
            polmc_rotate_stokes(S, e, e1, l);
            polmc_rotate_stokes(S, e1, e2, l);
            polmc_rotate_stokes(T, e, e2, l);
            CHECK(fabs(S[1] - T[1]) < 1e-13 && fabs(S[2] - T[2]) < 1e-13, "composition a=%g b=%g", a, b);
            CHECK(S[0] == S0[0] && S[3] == S0[3], "rotation changed I or V");
            /* Against the matrix of METHOD §2 with the angle itself. */
            double c = cos(2 * (a + b)), s = sin(2 * (a + b));
            CHECK(fabs(T[1] - (c * S0[1] + s * S0[2])) < 1e-13 &&
                  fabs(T[2] - (-s * S0[1] + c * S0[2])) < 1e-13, "R(φ) matrix at φ=%g", a + b);
        }
    }
    /* R(π) = 1, R(90°) flips Q and U. */
    double S[4] = { 1, 0.3, -0.5, 0.2 };
    turned(e, l, PI, e1);
    polmc_rotate_stokes(S, e, e1, l);
    CHECK(fabs(S[1] - 0.3) < 1e-14 && fabs(S[2] + 0.5) < 1e-14, "R(pi) != 1");
    turned(e, l, PI / 2, e1);
    polmc_rotate_stokes(S, e, e1, l);
    CHECK(fabs(S[1] + 0.3) < 1e-14 && fabs(S[2] - 0.5) < 1e-14, "R(90) must negate Q and U");
    /* Malus-type fact: light linearly polarized along e2 reads Q = I in the e2 frame. */
    double P[4] = { 1, 0, 0, 0 };
    turned(e, l, 0.7, e2);
    /* polarized along e2, seen in the e frame: U is measured from e turned by +45° */
    P[1] = cos(2 * 0.7), P[2] = sin(2 * 0.7);
    polmc_rotate_stokes(P, e, e2, l);
    CHECK(fabs(P[1] - 1) < 1e-14 && fabs(P[2]) < 1e-14, "polarized along e2: Q=%g U=%g", P[1], P[2]);
}

static void test_fresnel(void)
{
    double n = 1.5, R0 = pow((n - 1) / (n + 1), 2);
    polmc_fresnel_block M = polmc_fresnel_mueller(1.0, n);
    /* Normal incidence: ((n−1)/(n+1))²·diag(1,1,−1,−1) (paper eq. 8). */
    CHECK(fabs(M.A - R0) < 1e-15 && fabs(M.B) < 1e-15 && fabs(M.C + R0) < 1e-15,
          "normal incidence A=%g B=%g C=%g", M.A, M.B, M.C);
    /* Brewster: R_p = 0, R_s = cos²2θ_B, r_s r_p changes sign across it. */
    double tb = atan(n), cb = cos(tb);
    double rs, rp;
    polmc_fresnel_amplitudes(cb, n, &rs, &rp);
    CHECK(fabs(rp) < 1e-15, "r_p at Brewster = %g", rp);
    CHECK(fabs(rs * rs - pow(cos(2 * tb), 2)) < 1e-15, "R_s at Brewster");
    M = polmc_fresnel_mueller(cb, n);
    CHECK(fabs(M.A + M.B) < 1e-15, "reflected light must be s-polarized (Q = -I) at Brewster");
    polmc_fresnel_block below = polmc_fresnel_mueller(cos(tb - 0.01), n);
    polmc_fresnel_block above = polmc_fresnel_mueller(cos(tb + 0.01), n);
    CHECK(below.C < 0 && above.C > 0, "sign of r_s r_p: below %g above %g", below.C, above.C);
    /* Grazing: R_s, R_p → 1, so M → identity with C → +1. */
    M = polmc_fresnel_mueller(1e-9, n);
    CHECK(fabs(M.A - 1) < 1e-8 && fabs(M.B) < 1e-8 && fabs(M.C - 1) < 1e-8, "grazing A=%g C=%g", M.A, M.C);
    M = polmc_fresnel_mueller(0.0, n);
    CHECK(M.A == 1 && M.C == 1, "exactly grazing must be the identity");
    /* R_s + R_p against the unpolarized Fresnel reflectance via Snell's law. */
    for (double th = 0.01; th < PI / 2; th += 0.05) {
        double ci = cos(th), st = sin(th) / n, tt = asin(st);
        double Rs = pow(sin(th - tt) / sin(th + tt), 2), Rp = pow(tan(th - tt) / tan(th + tt), 2);
        M = polmc_fresnel_mueller(ci, n);
        CHECK(fabs(2 * M.A - (Rs + Rp)) < 1e-13 && fabs(2 * M.B - (Rp - Rs)) < 1e-13,
              "Fresnel via Snell at θ=%g", th);
        CHECK(fabs(M.A * M.A - M.B * M.B - M.C * M.C) < 1e-13, "a pure reflector: A²=B²+C² at θ=%g", th);
    }
    /* Extreme indices stay finite. */
    double ns[3] = { 1.0001, 100, 1e3 };
    for (int i = 0; i < 3; i++)
        for (double ci = 0; ci <= 1; ci += 0.125) {
            M = polmc_fresnel_mueller(ci, ns[i]);
            CHECK(isfinite(M.A) && isfinite(M.B) && isfinite(M.C) && M.A >= 0 && M.A <= 1 + 1e-15,
                  "n=%g cos=%g: A=%g", ns[i], ci, M.A);
        }
}

static void test_normalized(void)
{
    polmc_material m = { "norm", 0.5, 1.0, 1.5, POLMC_FRESNEL_NORMALIZED, 0.5, 0, 0, 0 };
    for (double ci = 0.001; ci <= 1; ci += 0.01) {
        polmc_fresnel_block M = polmc_specular_mueller(&m, ci);
        CHECK(fabs(M.A - 0.5) < 1e-15, "normalized A = rho_s");
        /* Never more light out than in: A + |B| ≤ 1 when rho_s ≤ 0.5 (METHOD §3.3). */
        CHECK(M.A + fabs(M.B) <= 1 + 1e-12, "normalized model gains energy at cos=%g", ci);
    }
    polmc_fresnel_block M = polmc_specular_mueller(&m, cos(atan(1.5)));
    CHECK(fabs(M.A + M.B) < 1e-12 && fabs(M.A + fabs(M.B) - 1) < 1e-12,
          "normalized at Brewster must reach exactly A + |B| = 2 rho_s = 1");
}

/* Random fully polarized light stays physical after reflection on any face,
 * at any angle, including exactly normal incidence. */
static void test_physical(void)
{
    srand(12345);
    polmc_material mats[2] = { fresnel(1.5), { "n", 0.5, 1, 1.5, POLMC_FRESNEL_NORMALIZED, 0.5, 0, 0, 0 } };
    for (int trial = 0; trial < 20000; trial++) {
        double N[3] = { 0, 0, 1 };
        double l[3], e[3], S[4];
        double ct = (trial % 100 == 0) ? 1.0 : rand() / (double)RAND_MAX;   /* include normal incidence */
        double ph = 2 * PI * rand() / (double)RAND_MAX, st = sqrt(1 - ct * ct);
        l[0] = st * cos(ph), l[1] = st * sin(ph), l[2] = -ct;
        polmc_any_perpendicular(l, e);
        double a = PI * rand() / (double)RAND_MAX, b = PI * rand() / (double)RAND_MAX - PI / 2;
        S[0] = 1, S[1] = cos(b) * cos(a), S[2] = cos(b) * sin(a), S[3] = sin(b);
        const polmc_material *m = &mats[trial % 2];
        double A = polmc_reflect_specular(m, N, l, e, S);
        double pol = sqrt(S[1] * S[1] + S[2] * S[2] + S[3] * S[3]);
        CHECK(isfinite(S[0]) && isfinite(pol) && S[0] >= pol - 1e-12 && S[0] <= 1 + 1e-12,
              "unphysical reflected Stokes at cos=%g: I=%g |P|=%g", ct, S[0], pol);
        CHECK(isfinite(A), "A not finite");
        CHECK(fabs(l[2] - ct) < 1e-15 && fabs(v3_dot(l, e)) < 1e-12 && fabs(v3_norm(e) - 1) < 1e-12,
              "reflected frame broken at cos=%g", ct);
        if (check_failed > 20) return;
    }
}

/* At exactly normal incidence the reflected result does not depend on the
 * choice of s (METHOD §3.2): compare two reference vectors. */
static void test_normal_incidence(void)
{
    polmc_material m = fresnel(1.5);
    double N[3] = { 0, 0, 1 };
    double l1[3] = { 0, 0, -1 }, l2[3] = { 0, 0, -1 };
    double e1[3] = { 1, 0, 0 }, e2[3] = { 0.6, 0.8, 0 };
    double S1[4] = { 1, 0.6, 0.0, 0.8 }, S2[4];
    /* The same physical light described in frame e2. */
    S2[0] = S1[0], S2[3] = S1[3], S2[1] = S1[1], S2[2] = S1[2];
    polmc_rotate_stokes(S2, e1, e2, l1);
    polmc_reflect_specular(&m, N, l1, e1, S1);
    polmc_reflect_specular(&m, N, l2, e2, S2);
    /* Bring result 2 into frame e1'. */
    polmc_rotate_stokes(S2, e2, e1, l2);
    CHECK(fabs(S1[0] - S2[0]) < 1e-15 && fabs(S1[1] - S2[1]) < 1e-15 && fabs(S1[2] - S2[2]) < 1e-15 &&
          fabs(S1[3] - S2[3]) < 1e-15, "normal incidence depends on the frame");
    CHECK(isfinite(S1[0] + S1[1] + S1[2] + S1[3]), "NaN at normal incidence");
    CHECK(l1[2] == 1, "normal incidence must reverse the ray");
}

int main(void)
{
    test_rotation();
    test_fresnel();
    test_normalized();
    test_physical();
    test_normal_incidence();
    return check_finish("test_mueller");
}
