/* Pictures and matrices of the grids; see plot.h.  Drawn with cairo; the
 * colour maps are in colormap.c, the isolux lines in contour.c. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <cairo.h>
#include <fontconfig/fontconfig.h>
#include "stats/grid.h"
#include "output/plot.h"
#include "output/plot_internal.h"
#include "output/report.h"
#include "util/files.h"

#define PI 3.14159265358979323846

/* ---- numbers ---------------------------------------------------------------- */

/* 1, 2, 2.5 or 5 × 10^k: about `target` steps over range. */
static double nice_step(double range, int target)
{
    double raw = range / target, p = pow(10, floor(log10(raw))), f = raw / p;
    return p * (f < 1.5 ? 1 : f < 2.25 ? 2 : f < 3.5 ? 2.5 : f < 7.5 ? 5 : 10);
}

/* A leading '-' as the typographic minus, which a tick's dash does not
 * swallow. */
static void minus_sign(char *b, size_t n)
{
    size_t len = strlen(b);
    if (b[0] != '-' || len + 3 > n) return;
    memmove(b + 3, b + 1, len);   /* with the NUL */
    memcpy(b, "\xe2\x88\x92", 3);
}

/* v on a scale of steps `step`: as many decimals as the step needs. */
static void fmt_tick(char *b, size_t n, double v, double step)
{
    if (fabs(v) < 1e-9 * step) v = 0;   /* no "-0" */
    double l = log10(step);
    if (step >= 1e-4 && step < 1e6) {
        int dec = (int)fmax(0, -floor(l + 1e-9));
        double lead = step / pow(10, floor(l + 1e-9));
        if (fabs(lead - 2.5) < 1e-6 && step < 10) dec++;
        snprintf(b, n, "%.*f", dec, v);
    } else {
        snprintf(b, n, "%.3g", v);
    }
    minus_sign(b, n);
}

/* "mean ± se" at two significant digits of the SE (as the table does). */
static void fmt_pm(char *b, size_t n, polmc_estimate e, double scale)
{
    double m = e.mean * scale, se = e.se * scale;
    if (!isfinite(m)) {
        snprintf(b, n, "n/a");
        return;
    }
    if (!(se > 0) || !isfinite(se)) {
        snprintf(b, n, "%.4g", m);
        return;
    }
    int dec = (int)fmax(0, fmin(12, 1 - floor(log10(se))));
    snprintf(b, n, "%.*f ± %.*f", dec, m, dec, se);
    minus_sign(b, n);
}

/* ---- text ------------------------------------------------------------------- */

#define FONT "DejaVu Sans"

static void font(cairo_t *cr, double size, int bold)
{
    cairo_select_font_face(cr, FONT, CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
}

/* Text where "_{...}" is set as a subscript (E_{avg}); drawn at the current
 * point when draw; returns the width. */
static double rich(cairo_t *cr, const char *t, double size, int draw)
{
    double w = 0, x0 = 0, y0 = 0;
    if (draw && cairo_has_current_point(cr)) cairo_get_current_point(cr, &x0, &y0);
    char buf[512];
    while (*t) {
        int sub = t[0] == '_' && t[1] == '{' && strchr(t, '}');
        if (sub) t += 2;
        size_t len = sub ? strcspn(t, "}") : strcspn(t, "_");
        if (!sub && len == 0) len = 1;   /* a "_" that starts no subscript */
        if (len >= sizeof buf) len = sizeof buf - 1;
        memcpy(buf, t, len);
        buf[len] = '\0';
        t += len;
        if (sub && *t == '}') t++;
        cairo_set_font_size(cr, sub ? 0.72 * size : size);
        cairo_text_extents_t ex;
        cairo_text_extents(cr, buf, &ex);
        if (draw) {
            cairo_move_to(cr, x0 + w, y0 + (sub ? 0.28 * size : 0));
            cairo_show_text(cr, buf);
        }
        w += ex.x_advance;
    }
    cairo_set_font_size(cr, size);
    if (draw) cairo_move_to(cr, x0 + w, y0);
    return w;
}

/* One line at (x, y), anchored left (ax = 0), centred (0.5) or right (1);
 * the font is shrunk until the line fits in maxw (if > 0). */
static void text_at(cairo_t *cr, const char *t, double x, double y, double ax, double size,
                    double maxw)
{
    while (maxw > 0 && size > 7 && rich(cr, t, size, 0) > maxw) size *= 0.94;
    double w = rich(cr, t, size, 0);
    cairo_move_to(cr, x - ax * w, y);
    rich(cr, t, size, 1);
    cairo_new_path(cr);
}

/* ---- layout ----------------------------------------------------------------- */

#define ML 80.0    /* left of the map: the v ticks and label */
#define MT 96.0    /* above: three title lines */
#define MB 64.0    /* below: the u ticks and label */
#define MR 160.0   /* right: the colour bar, its ticks and label */

typedef struct {
    int W, H;
    double mw, mh;     /* the plane's extent, px; it starts at (ML, MT) */
    double Lu, Lv;     /* and in m */
    double bx, by, bh; /* the colour bar */
} layout;

static layout make_layout(const polmc_scene *s, const polmc_grid *g)
{
    layout l;
    l.Lu = s->size[g->u];
    l.Lv = s->size[g->v];
    l.mw = 660;
    l.mh = round(660 * l.Lv / l.Lu);
    if (l.mh > 600) {
        l.mh = 600;
        l.mw = round(600 * l.Lu / l.Lv);
    }
    if (l.mw < 1) l.mw = 1;
    if (l.mh < 1) l.mh = 1;
    double area = fmax(l.mh, 240);
    l.W = (int)fmax(l.mw + ML + MR, 640);
    l.H = (int)(area + MT + MB);
    l.bx = ML + l.mw + 28;
    l.by = MT;
    l.bh = area;
    return l;
}

static double px_u(const layout *l, double u) { return ML + u / l->Lu * l->mw; }
static double px_v(const layout *l, double v) { return MT + l->mh - v / l->Lv * l->mh; }

/* The plane's outline, the grid's rectangle (dashed) and the axes in m. */
/* A white picture with the plane's extent in the room pale grey (the
 * margin's part stays grey; the grid's rectangle is painted over it). */
static cairo_t *new_canvas(const layout *l, cairo_surface_t **sf)
{
    *sf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, l->W, l->H);
    cairo_t *cr = cairo_create(*sf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_source_rgb(cr, 0.93, 0.93, 0.93);
    cairo_rectangle(cr, ML, MT, l->mw, l->mh);
    cairo_fill(cr);
    return cr;
}

static void draw_frame(cairo_t *cr, const layout *l, const polmc_grid *g)
{
    static const char axis[] = "xyz";
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.5);
    cairo_rectangle(cr, ML, MT, l->mw, l->mh);
    cairo_stroke(cr);
    if (g->margin > 0) {
        double d[2] = { 4, 3 };
        cairo_set_dash(cr, d, 2, 0);
        cairo_set_line_width(cr, 0.8);
        cairo_rectangle(cr, px_u(l, g->lo[0]), px_v(l, g->hi[1]),
                        px_u(l, g->hi[0]) - px_u(l, g->lo[0]), px_v(l, g->lo[1]) - px_v(l, g->hi[1]));
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
    }
    font(cr, 12, 0);
    cairo_set_line_width(cr, 1);
    for (int k = 0; k < 2; k++) {
        double L = k ? l->Lv : l->Lu, len = k ? l->mh : l->mw;
        double step = nice_step(L, len > 300 ? 6 : 3);
        for (double x = 0; x <= L * (1 + 1e-9); x += step) {
            char b[32];
            fmt_tick(b, sizeof b, x, step);
            if (!k) {
                double p = px_u(l, x);
                cairo_move_to(cr, p, MT + l->mh);
                cairo_line_to(cr, p, MT + l->mh + 5);
                cairo_stroke(cr);
                text_at(cr, b, p, MT + l->mh + 19, 0.5, 12, 0);
            } else {
                double p = px_v(l, x);
                cairo_move_to(cr, ML, p);
                cairo_line_to(cr, ML - 5, p);
                cairo_stroke(cr);
                text_at(cr, b, ML - 8, p + 4, 1, 12, 0);
            }
        }
    }
    char lab[16];
    font(cr, 13, 0);
    snprintf(lab, sizeof lab, "%c [m]", axis[g->u]);
    text_at(cr, lab, ML + l->mw / 2, MT + l->mh + 42, 0.5, 13, 0);
    snprintf(lab, sizeof lab, "%c [m]", axis[g->v]);
    cairo_save(cr);
    cairo_translate(cr, 22, MT + l->mh / 2);
    cairo_rotate(cr, -PI / 2);
    text_at(cr, lab, 0, 0, 0.5, 13, 0);
    cairo_restore(cr);
}

/* The light sources over a horizontal grid (a plane of constant z): each
 * luminaire's position, each disk its outline, as seen from above, with its
 * name; nothing for a vertical plane, where they would be seen edge-on. */
static void draw_sources(cairo_t *cr, const layout *l, const polmc_scene *s, const polmc_grid *g)
{
    if (g->axis != 2) return;
    int n = s->nsources > 0 ? s->nsources : 1;
    for (int i = 0; i < n; i++) {
        const polmc_source *src = s->nsources > 0 ? &s->sources[i] : NULL;
        int disk = !src || src->type == POLMC_SOURCE_DISK;
        const double *c = !src ? s->source.center : disk ? src->center : src->pos;
        double R = !src ? s->source.radius : disk ? src->radius : 0;
        double x = px_u(l, c[g->u]), y = px_v(l, c[g->v]), r = fmax(R / l->Lu * l->mw, 4);
        cairo_new_sub_path(cr);
        cairo_arc(cr, x, y, r, 0, 2 * PI);
        cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
        cairo_fill_preserve(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_set_line_width(cr, 1.2);
        cairo_stroke(cr);
        if (!disk) {   /* a luminaire: a cross in its circle */
            cairo_move_to(cr, x - r, y), cairo_line_to(cr, x + r, y);
            cairo_move_to(cr, x, y - r), cairo_line_to(cr, x, y + r);
            cairo_stroke(cr);
        }
        if (src) {
            font(cr, 10, 0);
            text_at(cr, src->name, x + r + 3, y - r - 2, 0, 10, 0);
        }
    }
}

static double luminance(rgb c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; }

/* The grid points: a dot, or a ring where filled[k] is 0 (filled NULL: all
 * dots), black on a light colour under the point and white on a dark one
 * (under[k]), so that dot and ring read the same over the whole map. */
static void draw_points(cairo_t *cr, const layout *l, const polmc_scene *s, const polmc_grid *g,
                        const int *filled, const rgb *under)
{
    int n = g->nx * g->ny;
    double r = n > 1000 ? 1.3 : n > 200 ? 2 : 2.8;
    cairo_set_line_width(cr, r > 2 ? 1.1 : 0.8);
    for (int k = 0; k < n; k++) {
        const double *p = s->det[g->first + k].pos;
        double ink = luminance(under[k]) < 0.35 ? 1 : 0;
        cairo_set_source_rgb(cr, ink, ink, ink);
        cairo_new_sub_path(cr);
        if (!filled || filled[k]) {
            cairo_arc(cr, px_u(l, p[g->u]), px_v(l, p[g->v]), r, 0, 2 * PI);
            cairo_fill(cr);
        } else {
            cairo_arc(cr, px_u(l, p[g->u]), px_v(l, p[g->v]), r + 0.6, 0, 2 * PI);
            cairo_stroke(cr);
        }
    }
}

/* The colour bar over [lo, hi] with ticks every step (and, for E, the isolux
 * levels across it); label along its right side. */
static void draw_bar(cairo_t *cr, const layout *l, cmap m, double lo, double hi, double step,
                     const char *label, int lines)
{
    const double bw = 22;
    cairo_pattern_t *p = cairo_pattern_create_linear(0, l->by + l->bh, 0, l->by);
    for (int k = 0; k < cmap_nstops(m); k++) {
        rgb c = cmap_stop(m, k);
        cairo_pattern_add_color_stop_rgb(p, cmap_pos(m, k), c.r, c.g, c.b);
    }
    cairo_rectangle(cr, l->bx, l->by, bw, l->bh);
    cairo_set_source(cr, p);
    cairo_fill(cr);
    cairo_pattern_destroy(p);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, l->bx, l->by, bw, l->bh);
    cairo_stroke(cr);
    font(cr, 12, 0);
    /* by an integer count of steps: a sum of steps could stall on a value
     * whose ulp is larger than the step */
    double k0 = ceil(lo / step - 1e-9), k1 = floor(hi / step + 1e-9);
    for (int i = 0; i < 1000 && k0 + i <= k1; i++) {
        double v = (k0 + i) * step;
        double y = l->by + l->bh - (v - lo) / (hi - lo) * l->bh;
        cairo_move_to(cr, lines ? l->bx : l->bx + bw - 5, y);
        cairo_line_to(cr, l->bx + bw + 4, y);
        cairo_stroke(cr);
        char b[32];
        fmt_tick(b, sizeof b, v, step);
        text_at(cr, b, l->bx + bw + 8, y + 4, 0, 12, 0);
    }
    cairo_save(cr);
    cairo_translate(cr, l->bx + bw + 100, l->by + l->bh / 2);
    cairo_rotate(cr, -PI / 2);
    text_at(cr, label, 0, 0, 0.5, 13, l->bh);
    cairo_restore(cr);
}

static void draw_title(cairo_t *cr, const layout *l, const char *const lines[3])
{
    cairo_set_source_rgb(cr, 0, 0, 0);
    font(cr, 17, 1);
    text_at(cr, lines[0], 14, 26, 0, 17, l->W - 28);
    font(cr, 14, 0);
    text_at(cr, lines[1], 14, 50, 0, 14, l->W - 28);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    font(cr, 12, 0);
    text_at(cr, lines[2], 14, 72, 0, 12, l->W - 28);
    cairo_set_source_rgb(cr, 0, 0, 0);
}

/* ---- the pictures ----------------------------------------------------------- */

typedef struct {
    unsigned char *data;
    size_t len, cap;
    int failed;
} membuf;

static cairo_status_t png_sink(void *closure, const unsigned char *data, unsigned int len)
{
    membuf *m = closure;
    if (m->len + len > m->cap) {
        size_t cap = m->cap ? m->cap : 65536;
        while (cap < m->len + len) cap *= 2;
        unsigned char *d = realloc(m->data, cap);
        if (!d) {
            m->failed = 1;
            return CAIRO_STATUS_WRITE_ERROR;
        }
        m->data = d, m->cap = cap;
    }
    memcpy(m->data + m->len, data, len);
    m->len += len;
    return CAIRO_STATUS_SUCCESS;
}

/* PNG's CRC-32 (ISO 3309, the polynomial 0xEDB88320 reflected) of n bytes. */
static uint32_t png_crc(const unsigned char *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

static void put_be32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v >> 24), p[1] = (unsigned char)(v >> 16);
    p[2] = (unsigned char)(v >> 8), p[3] = (unsigned char)v;
}

/* The PNG in m with an iTXt chunk (UTF-8, uncompressed) "key: text" after
 * its IHDR: the picture's title, for image viewers and searches.  m is left
 * as it is when out of memory (the text is a courtesy). */
static void png_add_text(membuf *m, const char *key, const char *text)
{
    const size_t ihdr_end = 8 + 4 + 4 + 13 + 4;
    if (m->len < ihdr_end) return;
    size_t kl = strlen(key), tl = strlen(text), dl = kl + 5 + tl;   /* key\0, flag, method, lang\0, tkey\0 */
    size_t cl = 12 + dl;
    unsigned char *d = malloc(m->len + cl);
    if (!d) return;
    memcpy(d, m->data, ihdr_end);
    unsigned char *c = d + ihdr_end;
    put_be32(c, (uint32_t)dl);
    memcpy(c + 4, "iTXt", 4);
    unsigned char *q = c + 8;
    memcpy(q, key, kl), q += kl;
    *q++ = 0, *q++ = 0, *q++ = 0, *q++ = 0, *q++ = 0;
    memcpy(q, text, tl), q += tl;
    put_be32(q, png_crc(c + 4, 4 + dl));
    memcpy(d + ihdr_end + cl, m->data + ihdr_end, m->len - ihdr_end);
    free(m->data);
    m->data = d, m->len += cl, m->cap = m->len;
}

static int write_png(cairo_surface_t *sf, const char *path, const char *const title[3], char *err,
                     size_t errlen)
{
    membuf m = { NULL, 0, 0, 0 };
    cairo_status_t st = cairo_surface_write_to_png_stream(sf, png_sink, &m);
    int rc;
    if (st != CAIRO_STATUS_SUCCESS) {
        snprintf(err, errlen, "%s: cannot draw: %s", path, cairo_status_to_string(st));
        rc = -1;
    } else {
        char desc[700];
        snprintf(desc, sizeof desc, "%s\n%s", title[1], title[2]);
        png_add_text(&m, "Description", desc);
        png_add_text(&m, "Title", title[0]);
        rc = polmc_write_bytes_atomic(path, m.data, m.len, err, errlen);
    }
    free(m.data);
    return rc;
}

/* The unit of E as the table says it. */
static const char *e_unit(const polmc_scene *s) { return s->source.flux == 1 ? "lx/lm" : "lx"; }

static void e_bar_label(char *b, size_t n, const polmc_scene *s)
{
    if (s->source.flux == 1)
        snprintf(b, n, "E polarized [lx per lm of source flux: source.flux = 1]");
    else
        snprintf(b, n, "E polarized [lx]");
}

static void geometry_line(char *b, size_t n, const polmc_grid *g, const polmc_results *r,
                          const char *what)
{
    static const char axis[] = "xyz";
    char where[64];
    if (g->face >= 0)
        snprintf(where, sizeof where, "on the %s", polmc_face_names[g->face]);
    else
        snprintf(where, sizeof where, "on the plane %c = %.4g m", axis[g->axis], g->offset);
    /* what ran: the scene's hash tells an edited scene (--set) from its file */
    const char *h = strchr(r->scene_hash, ':');
    snprintf(b, n, "%d × %d points at the centres of %.3g × %.3g m cells %s; %s; %llu histories, %s; scene %.8s",
             g->nx, g->ny, (g->hi[0] - g->lo[0]) / g->nx, (g->hi[1] - g->lo[1]) / g->ny, where,
             what, (unsigned long long)r->photons, r->precision, h ? h + 1 : r->scene_hash);
}

/* The name of the grid that g is a per_source copy of ("L1:floor" → "floor"),
 * or g's own. */
static const char *grid_base_name(const polmc_scene *s, const polmc_grid *g)
{
    if (!g->source) return g->name;
    size_t k = strlen(s->sources[g->source - 1].name);
    return strlen(g->name) > k ? g->name + k + 1 : g->name;
}

/* The grid coordinate of lattice coordinate t of the padded lattice
 * (draw_e): node 0 on the rectangle's low edge lo, node i (1..n) at point
 * i − 1's centre lo + (i − ½)·c, node n + 1 on the high edge. */
static double padded_coord(double t, double lo, double c, int n)
{
    if (t <= 1) return lo + t * 0.5 * c;
    if (t >= n) return lo + (n - 0.5) * c + (t - n) * 0.5 * c;
    return lo + (t - 0.5) * c;
}

static int draw_e(const char *path, const char *label, const polmc_scene *s,
                  const polmc_results *r, int gi, char *err, size_t errlen)
{
    const polmc_grid *g = &s->grid[gi];
    layout l = make_layout(s, g);
    int nx = g->nx, ny = g->ny, n = nx * ny, rc = 0;
    double *z = malloc((size_t)n * sizeof *z);
    segs lines = { NULL, 0, 0 };
    if (!z) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    double lo = INFINITY, hi = -INFINITY;
    for (int k = 0; k < n; k++) {
        z[k] = r->det[g->first + k].E_pol.mean;
        lo = fmin(lo, z[k]);
        hi = fmax(hi, z[k]);
    }
    int flat = !(hi > lo);
    if (flat) {   /* one value: a bar around it */
        double d = hi != 0 ? 0.01 * fabs(hi) : 1;
        lo -= d, hi += d;
    }
    double step = nice_step(hi - lo, 7);
    cairo_surface_t *sf;
    cairo_t *cr = new_canvas(&l, &sf);
    /* the grid's rectangle in colour, bilinear between the points and
     * constant out to the rectangle's edge */
    int x0 = (int)floor(px_u(&l, g->lo[0])), x1 = (int)ceil(px_u(&l, g->hi[0]));
    int y0 = (int)floor(px_v(&l, g->hi[1])), y1 = (int)ceil(px_v(&l, g->lo[1]));
    int iw = x1 - x0 > 0 ? x1 - x0 : 1, ih = y1 - y0 > 0 ? y1 - y0 : 1;
    cairo_surface_t *img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, iw, ih);
    cairo_surface_flush(img);
    unsigned char *px = cairo_image_surface_get_data(img);
    int stride = cairo_image_surface_get_stride(img);
    double cu = (g->hi[0] - g->lo[0]) / nx, cv = (g->hi[1] - g->lo[1]) / ny;
    for (int y = 0; px && y < ih; y++)
        for (int x = 0; x < iw; x++) {
            double u = (x0 + x + 0.5 - ML) / l.mw * l.Lu, v = (MT + l.mh - (y0 + y + 0.5)) / l.mh * l.Lv;
            double fi = fmin(fmax((u - g->lo[0]) / cu - 0.5, 0), nx - 1);
            double fj = fmin(fmax((v - g->lo[1]) / cv - 0.5, 0), ny - 1);
            int i = (int)fmin(floor(fi), nx - 2 < 0 ? 0 : nx - 2);
            int j = (int)fmin(floor(fj), ny - 2 < 0 ? 0 : ny - 2);
            double a = fi - i, b = fj - j;
            int i1 = nx > 1 ? i + 1 : i, j1 = ny > 1 ? j + 1 : j;
            double val = (1 - a) * (1 - b) * z[j * nx + i] + a * (1 - b) * z[j * nx + i1] +
                         (1 - a) * b * z[j1 * nx + i] + a * b * z[j1 * nx + i1];
            rgb c = cmap_at(MAP_VIRIDIS, (val - lo) / (hi - lo));
            uint32_t *p = (uint32_t *)(void *)(px + (size_t)y * (size_t)stride) + x;
            *p = (uint32_t)lround(c.r * 255) << 16 | (uint32_t)lround(c.g * 255) << 8 |
                 (uint32_t)lround(c.b * 255);
        }
    cairo_surface_mark_dirty(img);
    cairo_save(cr);
    cairo_rectangle(cr, px_u(&l, g->lo[0]), px_v(&l, g->hi[1]),
                    px_u(&l, g->hi[0]) - px_u(&l, g->lo[0]), px_v(&l, g->lo[1]) - px_v(&l, g->hi[1]));
    cairo_clip(cr);
    cairo_set_source_surface(cr, img, x0, y0);
    cairo_paint(cr);
    cairo_restore(cr);
    cairo_surface_destroy(img);

    /* The points first: the lines and their labels go over them. */
    rgb *under = malloc((size_t)n * sizeof *under);
    for (int k = 0; under && k < n; k++) under[k] = cmap_at(MAP_VIRIDIS, (z[k] - lo) / (hi - lo));
    if (under) draw_points(cr, &l, s, g, NULL, under);
    free(under);
    /* isolux lines at the colour bar's ticks, each labelled once where it is
     * farthest from the labels placed before.  They are drawn on the
     * lattice of the points padded with a ring at the rectangle's edges
     * holding the nearest point's value — the colour fill's "constant out
     * to the edge" — so that a line reaches the edge as its colour does. */
    const int pnx = nx + 2, pny = ny + 2;
    double *zp = malloc((size_t)pnx * (size_t)pny * sizeof *zp);
    if (!zp) {
        snprintf(err, errlen, "%s: out of memory", path);
        rc = -1;
    }
    for (int j = 0; zp && j < pny; j++)
        for (int i = 0; i < pnx; i++) {
            int ii = i == 0 ? 0 : i > nx ? nx - 1 : i - 1, jj = j == 0 ? 0 : j > ny ? ny - 1 : j - 1;
            zp[j * pnx + i] = z[jj * nx + ii];
        }
    double placed[64][2];
    int nplaced = 0;
    double k0 = ceil(lo / step - 1e-9), k1 = floor(hi / step + 1e-9);
    for (int i = 0; zp && !flat && i < 1000 && k0 + i <= k1; i++) {
        double level = (k0 + i) * step;
        if (level <= lo || level >= hi) continue;
        lines.n = 0;
        if (contour(zp, pnx, pny, level, &lines)) {
            snprintf(err, errlen, "%s: out of memory", path);
            rc = -1;
            break;
        }
        if (lines.n == 0) continue;
        /* an isoline lies on the colour of its own level: white on the dark
         * part of the map, black on the light part */
        rgb bg = cmap_at(MAP_VIRIDIS, (level - lo) / (hi - lo));
        double ink = luminance(bg) < 0.3 ? 1 : 0;
        cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
        cairo_set_source_rgb(cr, ink, ink, ink);
        cairo_set_line_width(cr, 1.2);
        for (int k = 0; k < lines.n; k++) {
            const seg *q = &lines.s[k];
            cairo_move_to(cr, px_u(&l, padded_coord(q->x0, g->lo[0], cu, nx)),
                          px_v(&l, padded_coord(q->y0, g->lo[1], cv, ny)));
            cairo_line_to(cr, px_u(&l, padded_coord(q->x1, g->lo[0], cu, nx)),
                          px_v(&l, padded_coord(q->y1, g->lo[1], cv, ny)));
        }
        cairo_stroke(cr);
        double best = -1, bx = 0, by = 0;
        for (int k = 0; k < lines.n; k++) {
            const seg *q = &lines.s[k];
            double mx = px_u(&l, padded_coord((q->x0 + q->x1) / 2, g->lo[0], cu, nx));
            double my = px_v(&l, padded_coord((q->y0 + q->y1) / 2, g->lo[1], cv, ny));
            if (mx < ML + 24 || mx > ML + l.mw - 24 || my < MT + 12 || my > MT + l.mh - 12)
                continue;
            double dmin = 1e9;
            for (int p = 0; p < nplaced; p++)
                dmin = fmin(dmin, hypot((mx - placed[p][0]) / 2, my - placed[p][1]));
            if (dmin > best) best = dmin, bx = mx, by = my;
        }
        if (best < 22 || nplaced == 64) continue;   /* no room for a label that reads */
        placed[nplaced][0] = bx, placed[nplaced][1] = by, nplaced++;
        char b[32];
        fmt_tick(b, sizeof b, level, step);
        font(cr, 11, 0);
        cairo_text_extents_t ex;
        cairo_text_extents(cr, b, &ex);
        cairo_set_source_rgba(cr, 1, 1, 1, 0.8);
        cairo_rectangle(cr, bx - ex.x_advance / 2 - 3, by - 8, ex.x_advance + 6, 15);
        cairo_fill(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        text_at(cr, b, bx, by + 4, 0.5, 11, 0);
    }
    free(lines.s);
    free(zp);
    free(z);
    draw_sources(cr, &l, s, g);
    draw_frame(cr, &l, g);
    char bar[96];
    e_bar_label(bar, sizeof bar, s);
    draw_bar(cr, &l, MAP_VIRIDIS, lo, hi, step, bar, 1);
    polmc_grid_summary m;
    polmc_grid_summarize(s, r, gi, &m);
    char t[3][480], a[3][80];
    if (g->source)
        snprintf(t[0], sizeof t[0], "%s: grid %s, illuminance E from source %s alone (polarized)", label,
                 grid_base_name(s, g), s->sources[g->source - 1].name);
    else
        snprintf(t[0], sizeof t[0], "%s: grid %s, illuminance E (polarized)", label, g->name);
    char amin[80];
    fmt_pm(a[0], sizeof a[0], m.pol.avg, 1);
    fmt_pm(a[1], sizeof a[1], m.pol.u0, 1);
    fmt_pm(a[2], sizeof a[2], m.pol.u1, 1);
    fmt_pm(amin, sizeof amin, m.pol.min, 1);
    snprintf(t[1], sizeof t[1],
             "E_{avg} = %s %s   E_{min} = %s %s   U_{0} = E_{min}/E_{avg} = %s   U_{1} = E_{min}/E_{max} = %s%s",
             a[0], e_unit(s), amin, e_unit(s), a[1], a[2], m.se_bound ? "   (SEs: upper bounds)" : "");
    geometry_line(t[2], sizeof t[2], g, r, "isolux lines at the bar's ticks");
    const char *tl[3] = { t[0], t[1], t[2] };
    draw_title(cr, &l, tl);
    cairo_destroy(cr);
    if (rc == 0) rc = write_png(sf, path, tl, err, errlen);
    cairo_surface_destroy(sf);
    return rc;
}

static int draw_delta(const char *path, const char *label, const polmc_scene *s,
                      const polmc_results *r, int gi, char *err, size_t errlen)
{
    const polmc_grid *g = &s->grid[gi];
    layout l = make_layout(s, g);
    int n = g->nx * g->ny;
    int *sig = malloc((size_t)n * sizeof *sig);
    double *se = malloc((size_t)n * sizeof *se);
    rgb *under = malloc((size_t)n * sizeof *under);
    if (!sig || !se || !under) {
        free(sig), free(se), free(under);
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    /* Δ = 0 exactly by construction (METHOD §6): no map, which would show
     * every point as significant (|0| >= 2·0), but the reason */
    const int zero = polmc_scene_delta_zero(s);
    double amax = 0;
    int nse = 0;
    for (int k = 0; k < n; k++) {
        const polmc_det_result *o = &r->det[g->first + k];
        if (o->E_sca.mean == 0) continue;
        amax = fmax(amax, fabs(o->rel_diff.mean) * 100);
        se[nse++] = o->rel_diff.se * 100;
    }
    if (!(amax > 0)) amax = 1e-6;
    double step = nice_step(2 * amax, 6);
    amax = ceil(amax / step - 1e-9) * step;   /* the bar ends on ticks */
    cairo_surface_t *sf;
    cairo_t *cr = new_canvas(&l, &sf);
    /* one cell per point, not interpolated: Δ is as noisy as it is */
    double cu = (g->hi[0] - g->lo[0]) / g->nx, cv = (g->hi[1] - g->lo[1]) / g->ny;
    for (int j = 0; j < g->ny; j++)
        for (int i = 0; i < g->nx; i++) {
            int k = j * g->nx + i;
            const polmc_det_result *o = &r->det[g->first + k];
            rgb c = { 0.6, 0.6, 0.6 };   /* undefined: E scalar = 0 */
            if (o->E_sca.mean != 0) c = cmap_at(MAP_DIVERGING, 0.5 + o->rel_diff.mean * 100 / (2 * amax));
            if (zero) c = cmap_at(MAP_DIVERGING, 0.5);
            sig[k] = o->E_sca.mean != 0 && fabs(o->rel_diff.mean) >= 2 * o->rel_diff.se && o->rel_diff.se > 0;
            under[k] = c;
            double u0 = px_u(&l, g->lo[0] + i * cu), u1 = px_u(&l, g->lo[0] + (i + 1) * cu);
            double v0 = px_v(&l, g->lo[1] + (j + 1) * cv), v1 = px_v(&l, g->lo[1] + j * cv);
            cairo_rectangle(cr, floor(u0), floor(v0), ceil(u1) - floor(u0), ceil(v1) - floor(v0));
            cairo_set_source_rgb(cr, c.r, c.g, c.b);
            cairo_fill(cr);
        }
    if (zero) {
        double cx = 0.5 * (px_u(&l, g->lo[0]) + px_u(&l, g->hi[0]));
        double cy = 0.5 * (px_v(&l, g->lo[1]) + px_v(&l, g->hi[1]));
        double mw = px_u(&l, g->hi[0]) - px_u(&l, g->lo[0]) - 16;
        cairo_set_source_rgb(cr, 0, 0, 0);
        font(cr, 15, 1);
        text_at(cr, "Δ = 0 exactly, by construction", cx, cy - 4, 0.5, 15, mw);
        font(cr, 11, 0);
        text_at(cr, "fewer than two faces are specular (METHOD §6)", cx, cy + 16, 0.5, 11, mw);
    } else {
        draw_points(cr, &l, s, g, sig, under);
    }
    draw_frame(cr, &l, g);
    if (!zero) draw_bar(cr, &l, MAP_DIVERGING, -amax, amax, step, "Δ = E_{pol}/E_{sca} − 1 [%]", 0);
    polmc_grid_summary m;
    polmc_grid_summarize(s, r, gi, &m);
    /* the median SE, to read the map's noise by */
    for (int a = 1; a < nse; a++)
        for (int b = a; b > 0 && se[b - 1] > se[b]; b--) {
            double x = se[b];
            se[b] = se[b - 1], se[b - 1] = x;
        }
    double med = nse ? se[nse / 2] : NAN;
    char t[3][320], a[80], b[40];
    if (med > 0 && isfinite(med))
        snprintf(b, sizeof b, "%.*f", (int)fmax(0, fmin(12, 1 - floor(log10(med)))), med);
    else
        snprintf(b, sizeof b, "n/a");
    snprintf(t[0], sizeof t[0], "%s: grid %s, polarization's effect Δ = E_{pol}/E_{sca} − 1",
             label, g->name);
    fmt_pm(a, sizeof a, m.delta, 100);
    if (zero)
        snprintf(t[1], sizeof t[1], "Δ = 0 by construction at every point: fewer than two faces are "
                                    "specular, so E_{pol} = E_{sca} exactly");
    else
        snprintf(t[1], sizeof t[1], "Δ of E_{avg} = %s %%     median SE of a point's Δ: %s %%     "
                                    "dots: |Δ| ≥ 2 SE, rings: less", a, b);
    geometry_line(t[2], sizeof t[2], g, r,
                  nse < n ? "grey: Δ undefined (E scalar = 0)" : "one cell per point");
    const char *tl[3] = { t[0], t[1], t[2] };
    draw_title(cr, &l, tl);
    cairo_destroy(cr);
    int rc = write_png(sf, path, tl, err, errlen);
    cairo_surface_destroy(sf);
    free(sig);
    free(se);
    free(under);
    return rc;
}

/* Whether a scene's light can be polarized at the detectors (a specular
 * face, or a polarized source): then the grids get their polarization
 * pictures and matrices. */
static int scene_polarizes(const polmc_scene *s)
{
    return polmc_scene_has_specular(s) || polmc_scene_polarized_sources(s) > 0;
}

/* The polarization at a grid (METHOD §5.1): DoP in % per cell (viridis,
 * one cell per point, not interpolated), and at each point a tick along
 * the polarization direction, cos(AoP)·r + sin(AoP)·(r × n) in the plane's
 * axes, its length proportional to the DoP; V/I in the title. */
static int draw_pol(const char *path, const char *label, const polmc_scene *s,
                    const polmc_results *r, int gi, char *err, size_t errlen)
{
    const polmc_grid *g = &s->grid[gi];
    layout l = make_layout(s, g);
    int n = g->nx * g->ny;
    /* the largest DoP and |V/I| are given with the SE of the point that has them */
    double dmax = 0, vmax = 0, dmax_se = NAN, vmax_se = NAN;
    for (int k = 0; k < n; k++) {
        const polmc_det_result *o = &r->det[g->first + k];
        if (isfinite(o->dop.mean) && o->dop.mean * 100 > dmax) dmax = o->dop.mean * 100, dmax_se = o->dop.se * 100;
        if (isfinite(o->v_over_i.mean) && fabs(o->v_over_i.mean) * 100 > vmax)
            vmax = fabs(o->v_over_i.mean) * 100, vmax_se = o->v_over_i.se * 100;
    }
    double top = dmax > 0 ? dmax : 1e-6, step = nice_step(top, 6);
    top = ceil(top / step - 1e-9) * step;
    cairo_surface_t *sf;
    cairo_t *cr = new_canvas(&l, &sf);
    double cu = (g->hi[0] - g->lo[0]) / g->nx, cv = (g->hi[1] - g->lo[1]) / g->ny;
    for (int j = 0; j < g->ny; j++)
        for (int i = 0; i < g->nx; i++) {
            const polmc_det_result *o = &r->det[g->first + j * g->nx + i];
            rgb c = { 0.6, 0.6, 0.6 };   /* undefined: E = 0 */
            if (isfinite(o->dop.mean)) c = cmap_at(MAP_VIRIDIS, o->dop.mean * 100 / top);
            double u0 = px_u(&l, g->lo[0] + i * cu), u1 = px_u(&l, g->lo[0] + (i + 1) * cu);
            double v0 = px_v(&l, g->lo[1] + (j + 1) * cv), v1 = px_v(&l, g->lo[1] + j * cv);
            cairo_rectangle(cr, floor(u0), floor(v0), ceil(u1) - floor(u0), ceil(v1) - floor(v0));
            cairo_set_source_rgb(cr, c.r, c.g, c.b);
            cairo_fill(cr);
            if (!isfinite(o->aop_deg.mean) || !(dmax > 0)) continue;
            const polmc_detector *d = &s->det[g->first + j * g->nx + i];
            double rr[3], rn[3], a = o->aop_deg.mean * PI / 180;
            polmc_detector_reference(d, rr);
            rn[0] = rr[1] * d->normal[2] - rr[2] * d->normal[1];
            rn[1] = rr[2] * d->normal[0] - rr[0] * d->normal[2];
            rn[2] = rr[0] * d->normal[1] - rr[1] * d->normal[0];
            double du = cos(a) * rr[g->u] + sin(a) * rn[g->u], dv = cos(a) * rr[g->v] + sin(a) * rn[g->v];
            double half = 0.42 * fmin(fabs(u1 - u0), fabs(v1 - v0)) * fmax(o->dop.mean * 100 / dmax, 0.15);
            double cx = 0.5 * (u0 + u1), cy = 0.5 * (v0 + v1), ink = luminance(c) < 0.3 ? 1 : 0;
            cairo_set_source_rgb(cr, ink, ink, ink);
            cairo_set_line_width(cr, 1.6);
            cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
            cairo_move_to(cr, cx - half * du, cy + half * dv);   /* the picture's v runs upward */
            cairo_line_to(cr, cx + half * du, cy - half * dv);
            cairo_stroke(cr);
        }
    draw_frame(cr, &l, g);
    draw_bar(cr, &l, MAP_VIRIDIS, 0, top, step, "degree of polarization DoP [%]", 0);
    char t[3][480], vb[96], db[96];
    snprintf(t[0], sizeof t[0], "%s: grid %s, polarization: DoP (colour) and AoP (ticks)", label, g->name);
    if (vmax > 0 && isfinite(vmax_se)) snprintf(vb, sizeof vb, "largest |V/I| = %.3g ± %.2g %%", vmax, vmax_se);
    else if (vmax > 0) snprintf(vb, sizeof vb, "largest |V/I| = %.3g %% (± n/a: under 16 batches)", vmax);
    else snprintf(vb, sizeof vb, "V = 0 (no circular part)");
    if (isfinite(dmax_se)) snprintf(db, sizeof db, "%.3g ± %.2g %%", dmax, dmax_se);
    else snprintf(db, sizeof db, "%.3g %% (± n/a: under 16 batches)", dmax);
    snprintf(t[1], sizeof t[1], "DoP up to %s; a tick along the polarization direction, its length "
                                "∝ DoP; %s", dmax > 0 ? db : "0", vb);
    geometry_line(t[2], sizeof t[2], g, r, "one cell per point");
    const char *tl[3] = { t[0], t[1], t[2] };
    draw_title(cr, &l, tl);
    cairo_destroy(cr);
    int rc = write_png(sf, path, tl, err, errlen);
    cairo_surface_destroy(sf);
    return rc;
}

/* ---- the matrices ----------------------------------------------------------- */

enum { MAT_E, MAT_DELTA, MAT_SE, MAT_DOP, MAT_AOP, MAT_V };

static char *matrix_csv(const polmc_scene *s, const polmc_results *r, const polmc_grid *g,
                        int what)
{
    static const char axis[] = "xyz";
    static const char *const title[] = { "E polarized", "delta = E_pol/E_sca - 1 (a fraction, "
                                         "nan where E_sca = 0)", "the standard error of E polarized",
                                         "the degree of polarization DoP (a fraction)",
                                         "the angle of polarization AoP in degrees, (-90, 90], from the "
                                         "detector's reference axis towards r x n (nan where Q = U = 0)",
                                         "V/I, the circular part (a fraction)" };
    size_t cap = 4096 + (size_t)g->nx * g->ny * 24 + (size_t)(g->nx + g->ny) * 24, len = 0;
    char *b = malloc(cap);
    if (!b) return NULL;
    double cu = (g->hi[0] - g->lo[0]) / g->nx, cv = (g->hi[1] - g->lo[1]) / g->ny;
    len += (size_t)snprintf(b + len, cap - len,
                            "# polmc %s (commit %s); grid %s: %s; E in lx (source.flux %.6g, in lm)"
                            "; %llu histories\n"
                            "# %d rows j = 0..%d (the first row j = 0: the smallest %c), %d columns "
                            "i = 0..%d; point (i, j) is detector %s[i,j]\n# %c of the columns:",
                            POLMC_VERSION, POLMC_COMMIT, g->name, title[what], s->source.flux,
                            (unsigned long long)r->photons, g->ny, g->ny - 1, axis[g->v], g->nx,
                            g->nx - 1, g->name, axis[g->u]);
    for (int i = 0; i < g->nx; i++)
        len += (size_t)snprintf(b + len, cap - len, " %.9g", g->lo[0] + (i + 0.5) * cu);
    len += (size_t)snprintf(b + len, cap - len, "\n# %c of the rows:", axis[g->v]);
    for (int j = 0; j < g->ny; j++)
        len += (size_t)snprintf(b + len, cap - len, " %.9g", g->lo[1] + (j + 0.5) * cv);
    len += (size_t)snprintf(b + len, cap - len, "\n");
    for (int j = 0; j < g->ny; j++)
        for (int i = 0; i < g->nx; i++) {
            const polmc_det_result *o = &r->det[g->first + j * g->nx + i];
            double v = what == MAT_E     ? o->E_pol.mean
                       : what == MAT_SE  ? o->E_pol.se
                       : what == MAT_DOP ? o->dop.mean
                       : what == MAT_AOP ? o->aop_deg.mean
                       : what == MAT_V   ? o->v_over_i.mean
                       : o->E_sca.mean != 0 ? o->rel_diff.mean : NAN;
            const char *sep = i + 1 < g->nx ? "," : "\n";
            if (isfinite(v)) len += (size_t)snprintf(b + len, cap - len, "%.10g%s", v, sep);
            else len += (size_t)snprintf(b + len, cap - len, "nan%s", sep);
        }
    return b;
}

/* ---- files ------------------------------------------------------------------ */

#define NFILES 9
static const char *const suffix[NFILES] = { "_E.png", "_delta.png", ".csv", "_delta.csv", "_se.csv",
                                            "_pol.png", "_dop.csv", "_aop.csv", "_v.csv" };

/* DIR/NAME SFX; a per_source copy "L1:floor" writes floor.L1 SFX, beside
 * its grid's files (and no ':' in a file name). */
static char *file_path(const char *dir, const polmc_scene *s, const polmc_grid *g, const char *sfx)
{
    const char *base = grid_base_name(s, g);
    size_t n = strlen(dir) + strlen(g->name) + strlen(sfx) + 3;
    char *p = malloc(n);
    if (p && g->source)
        snprintf(p, n, "%s/%s.%s%s", dir, base, s->sources[g->source - 1].name, sfx);
    else if (p)
        snprintf(p, n, "%s/%s%s", dir, base, sfx);
    return p;
}

/* The files of grid g: E and Δ, and the polarization's where the scene's
 * light can be polarized; a per_source copy its E picture and E matrix (a
 * contribution has no Δ of its own worth a map). */
static int plot_file_wanted(const polmc_scene *s, const polmc_grid *g, int k)
{
    if (k >= 5) return !g->source && scene_polarizes(s);   /* the polarization's files */
    return !g->source || k == 0 || k == 2;
}

int polmc_plot_prepare(const char *dir, const polmc_scene *s, char *err, size_t errlen)
{
    struct stat st;
    if (s->ngrid == 0) {
        snprintf(err, errlen, "--plot %s: the scene has no grids (see docs/SCENE_FORMAT.md, \"grids\")", dir);
        return -1;
    }
    if (!dir[0]) {
        snprintf(err, errlen, "--plot: the directory name is empty");
        return -1;
    }
    if (stat(dir, &st) == 0 && !S_ISDIR(st.st_mode)) {
        snprintf(err, errlen, "--plot %s: not a directory", dir);
        return -1;
    }
    char what[4200];
    snprintf(what, sizeof what, "--plot %s", dir);
    if (polmc_make_dirs(dir, what, err, errlen)) return -1;
    for (int g = 0; g < s->ngrid; g++)
        for (int k = 0; k < NFILES; k++) {
            if (!plot_file_wanted(s, &s->grid[g], k)) continue;
            char *p = file_path(dir, s, &s->grid[g], suffix[k]);
            int bad = !p || polmc_check_output_path(p, err, errlen) != 0;
            if (!p) snprintf(err, errlen, "--plot %s: out of memory", dir);
            free(p);
            if (bad) return -1;
        }
    return 0;
}

int polmc_plot_write(const char *dir, const char *label, const polmc_scene *s,
                     const polmc_results *r, char *err, size_t errlen)
{
    for (int g = 0; g < s->ngrid; g++) {
        for (int k = 0; k < NFILES; k++) {
            if (!plot_file_wanted(s, &s->grid[g], k)) continue;
            char *p = file_path(dir, s, &s->grid[g], suffix[k]);
            int rc;
            if (!p) {
                snprintf(err, errlen, "--plot %s: out of memory", dir);
                return -1;
            }
            if (k == 0) rc = draw_e(p, label, s, r, g, err, errlen);
            else if (k == 1) rc = draw_delta(p, label, s, r, g, err, errlen);
            else if (k == 5) rc = draw_pol(p, label, s, r, g, err, errlen);
            else {
                static const int mat[NFILES] = { 0, 0, MAT_E, MAT_DELTA, MAT_SE, 0, MAT_DOP, MAT_AOP, MAT_V };
                char *text = matrix_csv(s, r, &s->grid[g], mat[k]);
                rc = text ? polmc_write_file_atomic(p, text, err, errlen) : -1;
                if (!text) snprintf(err, errlen, "%s: out of memory", p);
                free(text);
            }
            free(p);
            if (rc) return -1;
        }
    }
    /* cairo's and fontconfig's caches, released so that a leak check sees
     * only ours (fontconfig starts again if it is needed again) */
    cairo_debug_reset_static_data();
    FcFini();
    return 0;
}
