/* Scene geometry helpers (SPEC §1). */
#include <stdlib.h>
#include "polmc/scene.h"

const char *const polmc_face_names[POLMC_NFACES] = {
    "wall_x0", "wall_x1", "wall_y0", "wall_y1", "floor", "ceiling"
};

double polmc_face_area(const polmc_scene *s, int f)
{
    int k = polmc_face_axis(f);
    return s->size[(k + 1) % 3] * s->size[(k + 2) % 3];
}

int polmc_scene_has_specular(const polmc_scene *s)
{
    for (int f = 0; f < POLMC_NFACES; f++)
        if (s->face[f].a > 0) return 1;
    return 0;
}

void polmc_scene_free(polmc_scene *s)
{
    free(s->det);
    s->det = NULL;
    s->ndet = 0;
}
