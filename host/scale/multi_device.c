/* Several OpenCL devices in one process; see multi_device.h. */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "scale/multi_device.h"
#include "polmc/groups.h"
#include "util/clock.h"

#define MAX_DEVICES 64

typedef struct {
    polmc_cl *cl;
    double rate;          /* histories per second, measured (0: not yet) */
    /* the batch in flight */
    uint64_t seed, first, count;
    int rc;
    double seconds;
    char err[512];
} device;

struct polmc_multi {
    int n;
    device dev[MAX_DEVICES];
    int64_t *buf;         /* [words]: one device's state on its way to device 0 */
    size_t words;
    char name[256], kind[16];
};

int polmc_multi_requested(const char *want)
{
    return want && (!strcmp(want, "all") || strchr(want, ','));
}

polmc_multi *polmc_multi_create(const polmc_scene *s, const polmc_cl_options *o, const char *list,
                                int *input, char *err, size_t errlen)
{
    *input = 0;
    polmc_multi *m = calloc(1, sizeof *m);
    char *copy = malloc(strlen(list) + 1);
    if (!m || !copy) {
        free(m);
        free(copy);
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    strcpy(copy, list);
    char names[MAX_DEVICES][32];
    const char *want[MAX_DEVICES];
    if (!strcmp(list, "all")) {
        int count = polmc_cl_device_count();
        if (count < 1) {
            snprintf(err, errlen, "--device all: no OpenCL device found (see polmc devices)");
            goto fail;
        }
        m->n = count < MAX_DEVICES ? count : MAX_DEVICES;
        for (int i = 0; i < m->n; i++) {
            snprintf(names[i], sizeof names[i], "%d", i);
            want[i] = names[i];
        }
    } else {
        /* "0,1", "0,,1" and "0," alike: every entry must name a device */
        for (char *p = copy;;) {
            char *comma = strchr(p, ',');
            if (comma) *comma = '\0';
            if (!*p) {
                snprintf(err, errlen, "--device '%s': an empty entry in the list", list);
                *input = 1;
                goto fail;
            }
            if (m->n == MAX_DEVICES) {
                snprintf(err, errlen, "--device '%s': at most %d devices", list, MAX_DEVICES);
                *input = 1;
                goto fail;
            }
            want[m->n++] = p;
            if (!comma) break;
            p = comma + 1;
        }
    }
    for (int i = 0; i < m->n; i++) {
        polmc_cl_options oi = *o;
        oi.device = want[i];
        char e1[900];
        m->dev[i].cl = polmc_cl_create(s, &oi, e1, sizeof e1);
        if (!m->dev[i].cl) {
            snprintf(err, errlen, "%s", e1);
            goto fail;
        }
        if (polmc_cl_state_signature(m->dev[i].cl) != polmc_cl_state_signature(m->dev[0].cl)) {
            /* not expected: the units depend on the scene and precision only */
            snprintf(err, errlen, "--device '%s': device %s keeps its tallies in other units than "
                                  "device %s", list, want[i], want[0]);
            goto fail;
        }
    }
    m->words = polmc_cl_state_words(m->dev[0].cl);
    m->buf = malloc(m->words * sizeof *m->buf);
    if (!m->buf) {
        snprintf(err, errlen, "out of memory");
        goto fail;
    }
    const char *k0 = polmc_cl_device_kind(m->dev[0].cl);
    snprintf(m->kind, sizeof m->kind, "%s", k0);
    int same_name = 1;
    for (int i = 1; i < m->n; i++) {
        if (strcmp(polmc_cl_device_kind(m->dev[i].cl), k0)) snprintf(m->kind, sizeof m->kind, "mixed");
        if (strcmp(polmc_cl_device_name(m->dev[i].cl), polmc_cl_device_name(m->dev[0].cl))) same_name = 0;
    }
    snprintf(m->name, sizeof m->name, "%s%s (%d device%s)", polmc_cl_device_name(m->dev[0].cl),
             same_name ? "" : " and others", m->n, m->n == 1 ? "" : "s");
    free(copy);
    return m;
fail:
    free(copy);
    polmc_multi_free(m);
    return NULL;
}

void polmc_multi_free(polmc_multi *m)
{
    if (!m) return;
    for (int i = 0; i < m->n; i++) polmc_cl_free(m->dev[i].cl);
    free(m->buf);
    free(m);
}

const char *polmc_multi_device_name(const polmc_multi *m) { return m->name; }
const char *polmc_multi_device_kind(const polmc_multi *m) { return m->kind; }

static void *run_device(void *arg)
{
    device *d = arg;
    double t0 = polmc_now();
    d->rc = polmc_cl_accumulate(d->cl, d->seed, d->first, d->count, d->err, sizeof d->err);
    d->seconds = polmc_now() - t0;
    return NULL;
}

/* The batch cut by throughput, one thread per device (device 0 in the
 * caller's), then every other device's state added into device 0's. */
static int m_accumulate(void *ctx, uint64_t seed, uint64_t first, uint64_t count, char *err,
                        size_t errlen)
{
    polmc_multi *m = ctx;
    double total = 0;
    for (int i = 0; i < m->n; i++) total += m->dev[i].rate;
    uint64_t at = first, left = count;
    for (int i = 0; i < m->n; i++) {
        device *d = &m->dev[i];
        /* before any measurement, equal shares */
        double share = total > 0 ? d->rate / total : 1.0 / m->n;
        uint64_t k = i == m->n - 1 ? left : (uint64_t)(share * (double)count);
        if (k > left) k = left;
        /* cut at a multiple of POLMC_GROUP (the OpenCL engine's groups) */
        k = polmc_group_cut(first, count, at + k) - at;
        d->seed = seed, d->first = at, d->count = k, d->rc = 0, d->err[0] = '\0';
        at += k, left -= k;
    }
    pthread_t th[MAX_DEVICES];
    int started[MAX_DEVICES] = { 0 };
    for (int i = 1; i < m->n; i++)
        started[i] = m->dev[i].count > 0 && pthread_create(&th[i], NULL, run_device, &m->dev[i]) == 0;
    for (int i = 1; i < m->n; i++)
        if (m->dev[i].count > 0 && !started[i]) run_device(&m->dev[i]);   /* no thread: in turn */
    if (m->dev[0].count > 0) run_device(&m->dev[0]);
    for (int i = 1; i < m->n; i++)
        if (started[i]) pthread_join(th[i], NULL);
    for (int i = 0; i < m->n; i++) {
        device *d = &m->dev[i];
        if (d->rc != 0) {
            snprintf(err, errlen, "device %d (%s): %s", i, polmc_cl_device_name(d->cl), d->err);
            return -1;
        }
        if (d->count == 0) continue;
        /* smoothed: one batch's rate is noisy on a shared machine */
        double r = d->seconds > 0 ? (double)d->count / d->seconds : 0;
        if (r > 0) d->rate = d->rate > 0 ? 0.5 * (d->rate + r) : r;
    }
    for (int i = 1; i < m->n; i++) {
        if (m->dev[i].count == 0) continue;
        polmc_cl_state_save(m->dev[i].cl, m->buf);
        polmc_cl_state_clear(m->dev[i].cl);
        if (polmc_cl_state_add(m->dev[0].cl, m->buf, err, errlen) != 0) return -1;
    }
    return 0;
}

static void m_save(void *ctx, int64_t *w)
{
    polmc_multi *m = ctx;
    polmc_cl_state_save(m->dev[0].cl, w);
}

static void m_clear(void *ctx)
{
    polmc_multi *m = ctx;
    for (int i = 0; i < m->n; i++) polmc_cl_state_clear(m->dev[i].cl);
}

static int m_add(void *ctx, const int64_t *w, char *err, size_t errlen)
{
    polmc_multi *m = ctx;
    return polmc_cl_state_add(m->dev[0].cl, w, err, errlen);
}

static int m_fill(void *ctx, polmc_tally *t, char *err, size_t errlen)
{
    (void)err, (void)errlen;
    polmc_multi *m = ctx;
    polmc_cl_state_fill(m->dev[0].cl, t);
    return 0;
}

polmc_xengine polmc_multi_engine(polmc_multi *m)
{
    polmc_xengine x;
    memset(&x, 0, sizeof x);
    x.ctx = m;
    x.words = m->words;
    x.signature = polmc_cl_state_signature(m->dev[0].cl);
    x.accumulate = m_accumulate;
    x.save = m_save;
    x.clear = m_clear;
    x.add = m_add;
    x.fill = m_fill;
    return x;
}
