/* The paper's room through libpolmc: the centre detector's E and Δ at a
 * specular fraction a = 0, 0.3 and 0.6, with their standard errors.
 *
 *   cc -std=c11 api_example.c $(pkg-config --cflags --libs polmc) -o api_example
 *   ./api_example [PHOTONS]
 *
 * (docs/API.md; tests/api/install.sh builds and runs it.) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <polmc/polmc.h>

static void say(void *ctx, const char *line) { fprintf((FILE *)ctx, "%s\n", line); }

int main(int argc, char **argv)
{
    polmc_error err;
    polmc_scene_doc *doc = polmc_scene_doc_builtin(&err);
    if (!doc) return fprintf(stderr, "%s\n", err.message), 2;
    polmc_run_options o;
    polmc_run_options_init(&o);
    o.photons = argc > 1 ? strtoull(argv[1], NULL, 10) : 200000;
    o.seed = 2019;
    o.message = say;             /* warnings, one line each */
    o.message_ctx = stderr;
    printf("polmc %s: the paper's room, detector x0.5\n", polmc_version());
    printf("%4s %24s %26s\n", "a", "E_pol [per unit flux]", "delta [%]");
    const char *a[] = { "0", "0.3", "0.6" };
    for (int i = 0; i < 3; i++) {
        char edit[64];
        snprintf(edit, sizeof edit, "materials.paper.specular_fraction=%s", a[i]);
        if (polmc_scene_doc_set(doc, edit, &err) != 0) {
            fprintf(stderr, "%s\n", err.message);   /* names the field and the problem */
            polmc_scene_doc_free(doc);
            return err.code;
        }
        polmc_result *r = polmc_run_scene(doc, &o, &err);
        if (!r) {
            fprintf(stderr, "%s\n", err.message);
            polmc_scene_doc_free(doc);
            return err.code;
        }
        const polmc_detector_values *d = NULL;
        for (int k = 0; k < polmc_result_summary(r)->detectors; k++)
            if (!strcmp(polmc_result_detector(r, k)->name, "x0.5")) d = polmc_result_detector(r, k);
        if (d)
            printf("%4s %12.6f ± %-9.2g %+13.6f ± %-10.2g\n", a[i], d->E_pol.value, d->E_pol.se,
                   100 * d->delta.value, 100 * d->delta.se);
        polmc_result_free(r);
    }
    polmc_scene_doc_free(doc);
    return 0;
}
