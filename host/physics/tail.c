/* The tail's thresholds and the host's bin rule; see tail.h and METHOD §8.4.
 *
 * The thresholds need only be right to a factor of two or so (a threshold
 * sits a few times above the mean so that a few % of histories pass it; the
 * tail fit chooses its own floor above it), but they must be the same in
 * every process that ever counts into the same tallies, without any of them
 * telling the others: so only arithmetic and sqrt (correctly rounded
 * everywhere), no libm function whose last bit may differ between
 * machines, and the exponent taken with frexp (exact). */
#include <math.h>
#include "physics/images.h"
#include "physics/tail.h"

/* the bin rule below (first significand bit) is that of two bins per octave */
_Static_assert(POLMC_TAIL_SUB == 2, "polmc_tail_bin: two bins per octave");

static const double PI = 3.14159265358979323846;

/* The quadrature of the direct term over the source disk: the centres of a
 * QN × QN grid of squares over the disk's bounding square, those inside the
 * disk (QN even: the four central ones always are). */
#define QN 16

/* G(p→d) from a point p of the source (normal −z) to detector d, 0 unless
 * both cosines are positive (METHOD §5). */
static double source_G(const double p[3], const polmc_detector *d)
{
    double u[3] = { d->pos[0] - p[0], d->pos[1] - p[1], d->pos[2] - p[2] };
    double r2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    if (!(r2 > 0)) return 0;
    double r = sqrt(r2);
    double cos_p = -u[2] / r;
    double cos_d = -(d->normal[0] * u[0] + d->normal[1] * u[1] + d->normal[2] * u[2]) / r;
    if (!(cos_p > 0) || !(cos_d > 0)) return 0;
    return cos_p * cos_d / r2;
}

/* The mean of the direct estimate w0·G/π per unit w0 over the uniform
 * emission points of the disk (METHOD §4 step 1, §5 "Direct"). */
static double disk_mean(const polmc_scene *s, double R, const double centre[3],
                        const polmc_detector *d)
{
    double c[2] = { centre[0], centre[1] };
    double p[3] = { c[0], c[1], s->size[2] };
    if (!(R > 0)) return source_G(p, d) / PI;
    double sum = 0;
    int n = 0;
    for (int i = 0; i < QN; i++)
        for (int j = 0; j < QN; j++) {
            double x = -R + (2 * i + 1) * R / QN, y = -R + (2 * j + 1) * R / QN;
            if (x * x + y * y > R * R) continue;
            p[0] = c[0] + x, p[1] = c[1] + y;
            sum += source_G(p, d);
            n++;
        }
    return sum / n / PI;
}

/* For the sources[] form: Σ_s (Φ_s/Φ)·(the source's mean), a luminaire's
 * taken at the centre of its opening, Î(u)·cos_d/r², without obstacles (the
 * thresholds are a-priori scales, not estimates). */
static double direct_mean(const polmc_scene *s, const polmc_detector *d)
{
    if (s->nsources == 0) return disk_mean(s, s->source.radius, s->source.center, d);
    double sum = 0;
    for (int i = 0; i < s->nsources; i++) {
        const polmc_source *src = &s->sources[i];
        double m = 0;
        if (src->type == POLMC_SOURCE_DISK) {
            m = disk_mean(s, src->radius, src->center, d);
        } else {
            double u[3] = { d->pos[0] - src->pos[0], d->pos[1] - src->pos[1], d->pos[2] - src->pos[2] };
            double r2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
            if (r2 > 0) {
                double r = sqrt(r2);
                for (int k = 0; k < 3; k++) u[k] /= r;
                double cos_d = -(d->normal[0] * u[0] + d->normal[1] * u[1] + d->normal[2] * u[2]);
                if (cos_d > 0) m = polmc_source_pi_intensity(src, u) / PI * cos_d / r2;
            }
        }
        sum += src->flux / s->source.flux * m;
    }
    return sum;
}

/* A face's reflectance at normal incidence: the mixture of METHOD §3,
 * (1 − a)·ρ_d + a·R_spec(0), R_spec(0) = ((n − 1)² + κ²)/((n + 1)² + κ²)
 * for Fresnel (§3.2) and ρ_s for fresnel-normalized (§3.3). */
static double face_reflectance(const polmc_material *m)
{
    double Rs = m->model == POLMC_FRESNEL_NORMALIZED
                    ? m->rho_s
                    : ((m->n - 1) * (m->n - 1) + m->k * m->k) / ((m->n + 1) * (m->n + 1) + m->k * m->k);
    return (1 - m->a) * m->rho_d + m->a * Rs;
}

void polmc_tail_thresholds(const polmc_scene *s, int *e)
{
    /* The reflected part as in an integrating sphere of the room's area A
     * and mean reflectance ρ̄: Φρ̄ leaves the first reflection and is
     * reflected again and again, uniformly, so E = Φ·ρ̄/(1 − ρ̄)/A. */
    double A = 0, rA = 0;
    for (int f = 0; f < POLMC_NFACES; f++) {
        double Af = polmc_face_area(s, f);
        A += Af;
        rA += Af * face_reflectance(&s->face[f]);
    }
    double rho = A > 0 ? rA / A : 0;
    if (rho > 0.99) rho = 0.99;
    double reflected = A > 0 && rho > 0 ? rho / (1 - rho) / A : 0;
    for (int d = 0; d < s->ndet; d++) {
        double E = direct_mean(s, &s->det[d]) + reflected;
        e[d] = POLMC_TAIL_OFF;
        if (!(E > 0) || !isfinite(4 * E)) continue;
        int ex;
        frexp(4 * E, &ex);   /* 4E = m·2^ex, m in [0.5, 1): floor(log2 4E) = ex − 1 */
        if (ex - 1 >= -126 && ex - 1 <= 127) e[d] = ex - 1;
    }
}

/* One frexp (exact, also for subnormals), no comparison with 2^e: x >= 2^e
 * iff floor(log2 x) >= e for x > 0.  Called for every detector and history
 * by the reference engine, so it is kept to that. */
int polmc_tail_bin(double x, int e)
{
    if (e == POLMC_TAIL_OFF || !(x > 0)) return -1;   /* NaN too */
    if (isinf(x)) return POLMC_TAIL_BINS - 1;
    int ex;
    double m = frexp(x, &ex);   /* x = m·2^ex: floor(log2 x) = ex − 1, significand 2m */
    long o = (long)ex - 1 - e;
    if (o < 0) return -1;
    long j = (long)POLMC_TAIL_SUB * o + (m >= 0.75);
    return j < POLMC_TAIL_BINS - 1 ? (int)j : POLMC_TAIL_BINS - 1;
}
