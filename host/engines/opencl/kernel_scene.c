/* The scene as the kernel sees it: the materials (with the specular
 * thresholds), the near-wall rows of the detector table, the image chains
 * worth computing. */
#include <math.h>
#include "engines/opencl/cl_internal.h"
#include "physics/near_wall.h"
#include "physics/draw_threshold.h"

void polmc_ocl_kernel_scene(const polmc_scene *s, kscene *k)
{
    for (int i = 0; i < 3; i++) k->L[i] = s->size[i];
    k->src[0] = s->source.center[0];
    k->src[1] = s->source.center[1];
    k->src[2] = s->source.radius;
    k->wmin = s->roulette_threshold;   /* in units of Φ: the kernel traces Φ = 1 */
    for (int f = 0; f < 6; f++) {
        const polmc_material *m = &s->face[f];
        k->area[f] = polmc_face_area(s, f);
        k->a[f] = m->a;
        k->rho_d[f] = m->rho_d;
        k->dr[f] = (1 - m->a) * m->rho_d;
        k->kd[f] = (1 - m->a) * m->rho_d / PI;
        k->n[f] = m->n;
        k->invn2[f] = 1 / (m->n * m->n);
        k->k[f] = m->k;
        k->metal[f] = m->k > 0;
        k->rho_s[f] = m->model == POLMC_FRESNEL_NORMALIZED ? m->rho_s : 1.0;
        k->model[f] = m->model == POLMC_FRESNEL_NORMALIZED ? POLMC_FRESNEL_NORMALIZED : POLMC_FRESNEL;
        k->T[f] = polmc_draw_threshold(m->a);   /* the specular choice u < a */
        k->alpha[f] = m->roughness;
        k->pdiff[f] = m->diffuse_model == POLMC_DIFFUSE_FRESNEL;
        k->ext[f] = polmc_material_is_extended(m);
        k->am[f] = m->roughness > 0 ? 0 : m->a;
    }
}

/* The bounded local estimate near faces (host/physics/near_wall.h): for every face f
 * and lane l, rows[f·lanes + l] = Ω_f/A_f of detector l's near region on f,
 * or −1 where the region is empty (ε = 0, h >= ε, the detector's own plane,
 * padding lanes).  The kernel scores it instead of G when the collision lies
 * within ε of the detector and the row is >= 0 (engine_reference.c,
 * local_kernel(), computes the same function where it needs it).  Returns
 * whether any region is non-empty. */
int polmc_ocl_near_rows(const polmc_scene *s, size_t lanes, double *rows)
{
    int any = 0;
    for (int f = 0; f < POLMC_NFACES; f++)
        for (size_t l = 0; l < lanes; l++) {
            double v = -1;
            if ((int)l < s->ndet && s->near_wall_radius > 0) {
                polmc_near_region r = polmc_near_region_of(s, &s->det[l], f, s->near_wall_radius);
                if (r.area > 0) v = r.omega / r.area, any = 1;
            }
            rows[(size_t)f * lanes + l] = v;
        }
    return any;
}

/* The image indices on each axis whose chains reflect only on faces with a
 * specular part: an image of index i > 0 on axis k reflects first on the
 * side-1 face (x_k = L_k), then alternately on the side-0 and side-1 faces;
 * i < 0 starts on the side-0 face.  A chain through a face with a = 0 has
 * weight exactly 0 (the factor a), so leaving it out changes no sum
 * (x + 0 = x); `off` keeps every index (the test of that claim). */
void polmc_ocl_chain_index_bounds(const polmc_scene *s, int off, int lo[3], int hi[3])
{
    const int none = 1 << 30;   /* no bound (the image tail goes beyond K) */
    for (int k = 0; k < 3; k++) {
        /* a rough face is no mirror: its chains are 0 too (METHOD §5) */
        int a0 = s->face[2 * k].a > 0 && s->face[2 * k].roughness == 0;
        int a1 = s->face[2 * k + 1].a > 0 && s->face[2 * k + 1].roughness == 0;
        hi[k] = off ? none : (a1 ? (a0 ? none : 1) : 0);
        lo[k] = off ? -none : (a0 ? (a1 ? -none : -1) : 0);
    }
}
