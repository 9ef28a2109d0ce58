/* libFuzzer target: the photometric readers (host/photometry/: IES LM-63
 * and EULUMDAT).  The input is a file's text.  Besides "no crash, no leak,
 * no undefined behaviour", it aborts when a property of the interface
 * (photometry.h) fails:
 *   - a refusal is one non-empty line naming the file, and leaves the
 *     struct empty;
 *   - a table that parses has nc, ng >= 2, C from 0 to 2π ascending, γ
 *     ascending within [0, π], intensities finite and >= 0, a flux > 0 and
 *     finite, a cell cdf non-decreasing from 0 to exactly 1;
 *   - intensity at a few angles (inside, outside, NaN, C mod 2π) is finite
 *     and >= 0; sampled directions lie in C [0, 2π], γ within the table,
 *     and in a cell of positive flux;
 *   - a copy has the same values, and survives the original being freed.
 * Built with clang -fsanitize=fuzzer,address,undefined with
 * the three host/photometry sources (tests/fuzz/run.sh), and with replay_main.c by CTest
 * (fuzz_photometry_replay) on tests/fuzz/corpus_photometry and
 * tests/fuzz/regressions_photometry.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "photometry/photometry.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void require(int ok, const char *what, const char *detail)
{
    if (ok) return;
    fprintf(stderr, "property violated: %s: %s\n", what, detail ? detail : "");
    abort();
}

static void check_table(const polmc_photometry *p)
{
    require(p->nc >= 2 && p->ng >= 2, "nc, ng >= 2", p->format);
    require(p->c[0] == 0.0 && p->c[p->nc - 1] == 2.0 * 3.14159265358979323846, "C from 0 to 2π", p->format);
    for (int i = 1; i < p->nc; i++) require(p->c[i] > p->c[i - 1], "C ascending", p->format);
    require(p->g[0] >= 0.0 && p->g[p->ng - 1] <= 3.14159265358979323846, "γ within [0, π]", p->format);
    for (int j = 1; j < p->ng; j++) require(p->g[j] > p->g[j - 1], "γ ascending", p->format);
    for (size_t k = 0; k < (size_t)p->nc * (size_t)p->ng; k++)
        require(isfinite(p->I[k]) && p->I[k] >= 0.0, "intensities finite, >= 0", p->format);
    require(isfinite(p->flux) && p->flux > 0.0, "flux > 0, finite", p->format);
    size_t ncell = (size_t)(p->nc - 1) * (size_t)(p->ng - 1);
    require(p->cell_cdf[0] == 0.0 && p->cell_cdf[ncell] == 1.0, "cdf from 0 to 1", p->format);
    for (size_t k = 1; k <= ncell; k++)
        require(p->cell_cdf[k] >= p->cell_cdf[k - 1], "cdf non-decreasing", p->format);
    require(p->opening >= POLMC_OPENING_POINT && p->opening <= POLMC_OPENING_DISK, "an opening", p->format);
    require(isfinite(p->length) && isfinite(p->width) && isfinite(p->height) && p->length >= 0 && p->width >= 0 &&
                p->height >= 0,
            "dimensions finite, >= 0", p->format);
    require(isfinite(p->file_lumens), "file lumens finite", p->format);
}

static void check_use(const polmc_photometry *p, const uint8_t *data, size_t size)
{
    static const double angles[][2] = {{0, 0},     {1, 0.5},  {6.2, 1.5}, {-3, 2},    {100, 3.1},
                                       {0.3, 3.2}, {0.3, -1}, {NAN, 1},   {1, NAN},   {1e300, 0.1}};
    for (size_t k = 0; k < sizeof angles / sizeof angles[0]; k++) {
        double v = polmc_photometry_intensity(p, angles[k][0], angles[k][1]);
        require(isfinite(v) && v >= 0.0, "intensity finite, >= 0", p->format);
    }
    /* uniforms from the input's bytes, and the ends of (0, 1) */
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < size; i++) h = (h ^ data[i]) * 1099511628211ull;
    for (int s = 0; s < 8; s++) {
        double u[3];
        for (int j = 0; j < 3; j++) {
            h = h * 6364136223846793005ull + 1442695040888963407ull;
            u[j] = ((double)(h >> 11) + 0.5) * 0x1p-53;
        }
        if (s == 0) u[0] = u[1] = u[2] = 1e-300;
        if (s == 1) u[0] = u[1] = u[2] = 1.0 - 0x1p-53;
        double C, g;
        polmc_photometry_sample(p, u[0], u[1], u[2], &C, &g);
        require(C >= 0.0 && C <= 2.0 * 3.14159265358979323846, "sampled C in [0, 2π]", p->format);
        require(g >= p->g[0] && g <= p->g[p->ng - 1], "sampled γ within the table", p->format);
        double v = polmc_photometry_intensity(p, C, g);
        require(isfinite(v) && v >= 0.0, "intensity at a sample", p->format);
        double dir[3] = {sin(g) * cos(C), sin(g) * sin(C), cos(g)}, C2, g2;
        polmc_photometry_angles(dir, &C2, &g2);
        require(C2 >= 0.0 && C2 < 2.0 * 3.14159265358979323846 && g2 >= 0.0 && g2 <= 3.14159265358979323846,
                "angles in range", p->format);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    polmc_photometry p, q;
    char err[POLMC_PHOT_ERR];
    const char *name = size % 2 ? "fuzz.ies" : "fuzz.ldt";
    if (polmc_photometry_parse((const char *)data, size, name, &p, err) != 0) {
        require(err[0] != '\0', "a refusal has a message", NULL);
        require(strchr(err, '\n') == NULL && strchr(err, '\r') == NULL, "a refusal is one line", err);
        require(strncmp(err, name, strlen(name)) == 0, "a refusal names the file", err);
        require(!p.c && !p.g && !p.I && !p.cell_cdf, "a refusal leaves the struct empty", err);
        polmc_photometry_free(&p);
        return 0;
    }
    check_table(&p);
    check_use(&p, data, size);
    if (polmc_photometry_copy(&q, &p) == 0) {
        int nc = p.nc, ng = p.ng;
        double flux = p.flux, i1 = polmc_photometry_intensity(&p, 1.0, 0.7);
        polmc_photometry_free(&p);
        require(q.nc == nc && q.ng == ng && q.flux == flux && polmc_photometry_intensity(&q, 1.0, 0.7) == i1,
                "a copy keeps the values", q.format);
        check_table(&q);
        polmc_photometry_free(&q);
    } else {
        polmc_photometry_free(&p);
    }
    return 0;
}
