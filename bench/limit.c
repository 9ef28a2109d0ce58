/* The limit loop: how fast one core can evaluate the Lambertian
 * local-estimate kernel of a collision at a set of detectors, with nothing
 * else in the way (no random walk, no images, no fixed point).  It is the
 * ceiling against which bench/scaling.sh measures the engines' scoring
 * efficiency.
 *
 *   cc -O3 -march=native -o limit bench/limit.c        (bench/limit.sh does this)
 *   limit [SECONDS] [ND]...       (default 0.5 s per ND; ND default 9 256 1024 4096)
 *
 * Detectors: ND points on a floor grid of the paper's room (1 x 1 x 1, the
 * centres of the cells of a ceil(sqrt(ND))^2 grid, row by row), normals +z,
 * held as structure-of-arrays (positions and normals: the loop reads the
 * normals, as a scoring kernel with arbitrary detectors must).  Collisions: a
 * precomputed stream of 4096 random points on the six faces (area-weighted,
 * here uniform over faces), with the faces' inward normals and a weight.
 * For every collision p and detector d, with r = x_d − p:
 *   c_p = n_p·r, c_d = −n_d·r,  G = w·max(0,c_p)·max(0,c_d)/(r²)²
 * (cos_p·cos_d/r² without a square root), accumulated as ΣG and ΣG² per
 * detector in float.  The detector loop has no branches and restrict
 * pointers, so gcc -O3 vectorises it (check with -fopt-info-vec-optimized).
 *
 * Output, one line per ND:  nd=<ND> evals=<N> seconds=<T> evals_per_second=<R>
 * ns_per_eval=<t> checksum=<x>   (single thread; evaluations per second per core)
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define NCOLL 4096

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* xorshift64*: reproducible collision points */
static uint64_t rng_state = 0x9e3779b97f4a7c15ULL;
static float urand(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (float)((rng_state * 0x2545f4914f6cdd1dULL) >> 40) * (1.0f / 16777216.0f);
}

/* One collision at all nd detectors: the loop being measured. */
static void score(size_t nd, const float *restrict dx, const float *restrict dy,
                  const float *restrict dz, const float *restrict nx, const float *restrict ny,
                  const float *restrict nz, float px, float py, float pz, float qx, float qy,
                  float qz, float w, float *restrict g1, float *restrict g2)
{
    for (size_t d = 0; d < nd; d++) {
        float rx = dx[d] - px, ry = dy[d] - py, rz = dz[d] - pz;
        float r2 = rx * rx + ry * ry + rz * rz;
        float cp = qx * rx + qy * ry + qz * rz;
        float cd = -(nx[d] * rx + ny[d] * ry + nz[d] * rz);
        cp = cp > 0.0f ? cp : 0.0f;
        cd = cd > 0.0f ? cd : 0.0f;
        float g = w * cp * cd / (r2 * r2);
        g1[d] += g;
        g2[d] += g * g;
    }
}

static int run(size_t nd, double seconds)
{
    size_t n = nd ? nd : 1;
    float *a = calloc(8 * n, sizeof *a);
    float *c = malloc(7 * NCOLL * sizeof *c);
    if (!a || !c) {
        free(a);
        free(c);
        fprintf(stderr, "limit: out of memory\n");
        return 1;
    }
    float *dx = a, *dy = a + n, *dz = a + 2 * n, *nx = a + 3 * n, *ny = a + 4 * n,
          *nz = a + 5 * n, *g1 = a + 6 * n, *g2 = a + 7 * n;
    size_t side = 1;
    while (side * side < nd) side++;
    for (size_t d = 0; d < nd; d++) {
        dx[d] = ((float)(d % side) + 0.5f) / (float)side;
        dy[d] = ((float)(d / side) + 0.5f) / (float)side;
        dz[d] = 0.0f;
        nz[d] = 1.0f;
    }
    /* collisions: face f (x0, x1, y0, y1, floor, ceiling), inward normal */
    float *px = c, *py = c + NCOLL, *pz = c + 2 * NCOLL, *qx = c + 3 * NCOLL,
          *qy = c + 4 * NCOLL, *qz = c + 5 * NCOLL, *w = c + 6 * NCOLL;
    for (size_t i = 0; i < NCOLL; i++) {
        int f = (int)(urand() * 6.0f);
        if (f > 5) f = 5;
        float u = urand(), v = urand(), p[3], q[3] = { 0, 0, 0 };
        int k = f / 2, hi = f % 2;
        p[k] = hi ? 1.0f : 0.0f;
        q[k] = hi ? -1.0f : 1.0f;
        p[(k + 1) % 3] = u;
        p[(k + 2) % 3] = v;
        px[i] = p[0], py[i] = p[1], pz[i] = p[2];
        qx[i] = q[0], qy[i] = q[1], qz[i] = q[2];
        w[i] = 0.5f + 0.5f * urand();
    }
    /* warm up, then whole passes over the stream until the time is spent */
    uint64_t evals = 0;
    double t0 = now(), t = t0;
    int passes = 0;
    do {
        for (size_t i = 0; i < NCOLL; i++)
            score(nd, dx, dy, dz, nx, ny, nz, px[i], py[i], pz[i], qx[i], qy[i], qz[i], w[i], g1, g2);
        if (++passes == 1) {
            t0 = now();   /* the first pass warms the caches */
            continue;
        }
        evals += (uint64_t)nd * NCOLL;
        t = now();
    } while (t - t0 < seconds || passes < 3);
    double sum = 0;
    for (size_t d = 0; d < nd; d++) sum += (double)g1[d] + 1e-6 * (double)g2[d];
    double dt = t - t0;
    printf("nd=%zu evals=%llu seconds=%.3f evals_per_second=%.4g ns_per_eval=%.4f checksum=%.6g\n",
           nd, (unsigned long long)evals, dt, (double)evals / dt, 1e9 * dt / (double)evals, sum);
    free(a);
    free(c);
    return 0;
}

int main(int argc, char **argv)
{
    double seconds = 0.5;
    if (argc > 1) {
        char *end;
        seconds = strtod(argv[1], &end);
        if (*end || !(seconds > 0)) {
            fprintf(stderr, "usage: limit [SECONDS] [ND]...\n");
            return 2;
        }
    }
    static const size_t def[] = { 9, 256, 1024, 4096 };
    int rc = 0;
    if (argc <= 2) {
        for (size_t i = 0; i < sizeof def / sizeof *def; i++) rc |= run(def[i], seconds);
        return rc;
    }
    for (int i = 2; i < argc; i++) {
        char *end;
        long nd = strtol(argv[i], &end, 10);
        if (*end || nd < 1 || nd > 1000000) {
            fprintf(stderr, "limit: ND '%s' must be an integer in [1, 1e6]\n", argv[i]);
            return 2;
        }
        rc |= run((size_t)nd, seconds);
    }
    return rc;
}
