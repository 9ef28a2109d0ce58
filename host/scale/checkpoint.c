/* Checkpoint and resume; see checkpoint.h. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <cjson/cJSON.h>
#include "scale/checkpoint.h"
#include "stats/exact_sum.h"
#include "util/clock.h"
#include "util/files.h"

#define MAGIC "POLMC-CK"
#define FORMAT 1u
#define HEADER 32   /* magic, format, reserved, payload length, checksum */

struct polmc_checkpoint {
    char *write_path, *resume_path;
    double every, last_write;
    /* this run */
    char *scene_json, *engine, *precision;
    uint64_t seed, photons;
    int generic;
    char kind[32], device[128];   /* polmc_checkpoint_bind */
    /* the resumed checkpoint (resumed = 0: a fresh run) */
    int resumed;
    char ck_kind[32], ck_device[128];
    uint64_t next;
    double seconds;
    uint64_t nwords, signature;
    int64_t *words;
    uint32_t nchan, nbatch;
    uint64_t bsize, blast_histories;
    uint64_t *bn;
    double *bsum, *blast;
    /* the test hook (POLMC_TEST_STOP_AT) */
    uint64_t stop_at;
    int stop_raised;
    polmc_message_fn message;     /* polmc_checkpoint_run's */
    void *message_ctx;
};

/* ---- the byte buffer ------------------------------------------------------------- */

typedef struct {
    unsigned char *p;
    size_t len, cap;
    int oom;
} wbuf;

static void put(wbuf *b, const void *src, size_t n)
{
    if (b->oom) return;
    if (b->len + n > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->len + n) cap *= 2;
        unsigned char *q = realloc(b->p, cap);
        if (!q) {
            b->oom = 1;
            return;
        }
        b->p = q, b->cap = cap;
    }
    memcpy(b->p + b->len, src, n);
    b->len += n;
}

/* little-endian, whatever the host */
static void put_u64(wbuf *b, uint64_t v)
{
    unsigned char x[8];
    for (int i = 0; i < 8; i++) x[i] = (unsigned char)(v >> (8 * i));
    put(b, x, 8);
}

static void put_u32(wbuf *b, uint32_t v)
{
    unsigned char x[4];
    for (int i = 0; i < 4; i++) x[i] = (unsigned char)(v >> (8 * i));
    put(b, x, 4);
}

static void put_f64(wbuf *b, double v)
{
    uint64_t u;
    memcpy(&u, &v, 8);
    put_u64(b, u);
}

static void put_str(wbuf *b, const char *s)
{
    size_t n = strlen(s);
    put_u32(b, (uint32_t)n);
    put(b, s, n);
}

typedef struct {
    const unsigned char *p;
    size_t len, at;
    int bad;
} rbuf;

static const unsigned char *take(rbuf *r, size_t n)
{
    if (r->bad || n > r->len - r->at) {
        r->bad = 1;
        return NULL;
    }
    const unsigned char *q = r->p + r->at;
    r->at += n;
    return q;
}

static uint64_t get_u64(rbuf *r)
{
    const unsigned char *x = take(r, 8);
    uint64_t v = 0;
    if (x)
        for (int i = 0; i < 8; i++) v |= (uint64_t)x[i] << (8 * i);
    return v;
}

static uint32_t get_u32(rbuf *r)
{
    const unsigned char *x = take(r, 4);
    uint32_t v = 0;
    if (x)
        for (int i = 0; i < 4; i++) v |= (uint32_t)x[i] << (8 * i);
    return v;
}

static double get_f64(rbuf *r)
{
    uint64_t u = get_u64(r);
    double v;
    memcpy(&v, &u, 8);
    return v;
}

/* A malloc'd copy of a length-prefixed string, or NULL (r->bad set). */
static char *get_str(rbuf *r)
{
    uint32_t n = get_u32(r);
    const unsigned char *x = take(r, n);
    char *s = x ? malloc((size_t)n + 1) : NULL;
    if (!s) {
        r->bad = 1;
        return NULL;
    }
    memcpy(s, x, n);
    s[n] = '\0';
    return s;
}

/* ---- comparing scenes ------------------------------------------------------------ */

/* The first path at which two JSON trees differ ("" when the roots do). */
static int json_diff(const cJSON *a, const cJSON *b, char *path, size_t n)
{
    if (cJSON_IsObject(a) && cJSON_IsObject(b)) {
        size_t len = strlen(path);
        for (const cJSON *x = a->child; x; x = x->next) {
            const cJSON *y = cJSON_GetObjectItemCaseSensitive(b, x->string);
            snprintf(path + len, n - len, "%s%s", len ? "." : "", x->string);
            if (!y || json_diff(x, y, path, n)) return 1;
        }
        for (const cJSON *y = b->child; y; y = y->next)
            if (!cJSON_GetObjectItemCaseSensitive(a, y->string)) {
                snprintf(path + len, n - len, "%s%s", len ? "." : "", y->string);
                return 1;
            }
        path[len] = '\0';
        return 0;
    }
    if (cJSON_IsArray(a) && cJSON_IsArray(b)) {
        size_t len = strlen(path);
        int na = cJSON_GetArraySize(a), nb = cJSON_GetArraySize(b);
        for (int i = 0; i < na && i < nb; i++) {
            snprintf(path + len, n - len, "[%d]", i);
            if (json_diff(cJSON_GetArrayItem(a, i), cJSON_GetArrayItem(b, i), path, n)) return 1;
        }
        path[len] = '\0';
        return na != nb;
    }
    return !cJSON_Compare(a, b, 1);
}

static void describe_scene_diff(const char *was, const char *now, char *out, size_t n)
{
    cJSON *a = cJSON_Parse(was), *b = cJSON_Parse(now);
    char path[256] = "";
    if (a && b && json_diff(a, b, path, sizeof path) && path[0])
        snprintf(out, n, " (first at %s)", path);
    else
        out[0] = '\0';
    cJSON_Delete(a);
    cJSON_Delete(b);
}

/* ---- reading ----------------------------------------------------------------------- */

static char *dupstr(const char *s)
{
    char *d = malloc(strlen(s) + 1);
    if (d) strcpy(d, s);
    return d;
}

/* The whole file, or NULL with the message. */
static unsigned char *read_all(const char *path, size_t *len, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, errlen, "--resume %s: cannot read: %s", path, strerror(errno));
        return NULL;
    }
    size_t cap = 1 << 16, n = 0;
    unsigned char *p = malloc(cap);
    while (p) {
        n += fread(p + n, 1, cap - n, f);
        if (n < cap) break;
        unsigned char *q = cap < ((size_t)1 << 40) ? realloc(p, cap * 2) : NULL;
        if (!q) {
            free(p);
            p = NULL;
            break;
        }
        p = q, cap *= 2;
    }
    int bad = ferror(f);
    fclose(f);
    if (!p || bad) {
        snprintf(err, errlen, "--resume %s: cannot read: %s", path, p ? strerror(EIO) : "out of memory");
        free(p);
        return NULL;
    }
    *len = n;
    return p;
}

int polmc_checkpoint_peek(const char *path, polmc_checkpoint_about *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    size_t len;
    unsigned char *file = read_all(path, &len, err, errlen);
    if (!file) return -1;
    int rc = -1;
    rbuf h = { file, len, 0, 0 };
    const unsigned char *magic = take(&h, 8);
    uint32_t format = magic ? get_u32(&h) : 0;
    (void)get_u32(&h);
    uint64_t plen = get_u64(&h), sum = get_u64(&h);
    /* the same checks, in the same order and words, as load()'s */
    if (!magic || memcmp(magic, MAGIC, 8) != 0) {
        snprintf(err, errlen, "--resume %s: not a polmc checkpoint", path);
    } else if (h.bad) {
        snprintf(err, errlen, "--resume %s: truncated (%zu bytes, not even a header)", path, len);
    } else if (format != FORMAT) {
        snprintf(err, errlen, "--resume %s: checkpoint format %u, this polmc reads format %u", path,
                 (unsigned)format, FORMAT);
    } else if (plen != len - HEADER) {
        snprintf(err, errlen, "--resume %s: truncated or extended (%zu bytes, the header says %llu)", path,
                 len, (unsigned long long)plen + HEADER);
    } else if (polmc_fnv1a64(POLMC_FNV1A64_INIT, file + HEADER, len - HEADER) != sum) {
        snprintf(err, errlen, "--resume %s: corrupted (checksum mismatch)", path);
    } else {
        rbuf r = { file + HEADER, len - HEADER, 0, 0 };
        char *version = get_str(&r), *commit = get_str(&r), *engine = get_str(&r), *precision = get_str(&r);
        uint32_t generic = get_u32(&r);
        char *kind = get_str(&r), *device = get_str(&r), *scene = get_str(&r);
        uint64_t seed = get_u64(&r), photons = get_u64(&r);
        if (r.bad || !engine || !precision || !scene) {
            snprintf(err, errlen, "--resume %s: malformed checkpoint", path);
            free(scene);
        } else {
            snprintf(out->engine, sizeof out->engine, "%s", engine);
            snprintf(out->precision, sizeof out->precision, "%s", precision);
            out->generic = generic != 0;
            out->scene_json = scene;
            out->seed = seed, out->photons = photons;
            rc = 0;
        }
        free(version), free(commit), free(engine), free(precision), free(kind), free(device);
    }
    free(file);
    return rc;
}

/* Reads, verifies and compares the checkpoint; 0, or −1 with the message. */
static int load(polmc_checkpoint *c, char *err, size_t errlen)
{
    const char *path = c->resume_path;
    size_t len;
    unsigned char *file = read_all(path, &len, err, errlen);
    if (!file) return -1;
    int rc = -1;
    char *version = NULL, *commit = NULL, *engine = NULL, *precision = NULL, *kind = NULL,
         *device = NULL, *scene = NULL;
    rbuf h = { file, len, 0, 0 };
    const unsigned char *magic = take(&h, 8);
    if (!magic || memcmp(magic, MAGIC, 8) != 0) {
        snprintf(err, errlen, "--resume %s: not a polmc checkpoint", path);
        goto out;
    }
    uint32_t format = get_u32(&h);
    (void)get_u32(&h);
    uint64_t plen = get_u64(&h), sum = get_u64(&h);
    if (h.bad) {
        snprintf(err, errlen, "--resume %s: truncated (%zu bytes, not even a header)", path, len);
        goto out;
    }
    if (format != FORMAT) {
        snprintf(err, errlen, "--resume %s: checkpoint format %u, this polmc reads format %u",
                 path, (unsigned)format, FORMAT);
        goto out;
    }
    if (plen != len - HEADER) {
        snprintf(err, errlen, "--resume %s: truncated or extended (%zu bytes, the header says %llu)",
                 path, len, (unsigned long long)plen + HEADER);
        goto out;
    }
    if (polmc_fnv1a64(POLMC_FNV1A64_INIT, file + HEADER, len - HEADER) != sum) {
        snprintf(err, errlen, "--resume %s: corrupted (checksum mismatch)", path);
        goto out;
    }
    rbuf r = { file + HEADER, len - HEADER, 0, 0 };
    version = get_str(&r), commit = get_str(&r), engine = get_str(&r);
    precision = get_str(&r);
    uint32_t generic = get_u32(&r);
    kind = get_str(&r), device = get_str(&r), scene = get_str(&r);
    uint64_t seed = get_u64(&r), photons = get_u64(&r);
    c->next = get_u64(&r);
    c->seconds = get_f64(&r);
    uint64_t signature = get_u64(&r);
    c->nwords = get_u64(&r);
    if (!r.bad && c->nwords > (r.len - r.at) / 8) r.bad = 1;
    if (!r.bad && !(c->words = malloc((c->nwords ? c->nwords : 1) * sizeof *c->words))) r.bad = 1;
    for (uint64_t i = 0; !r.bad && i < c->nwords; i++) c->words[i] = (int64_t)get_u64(&r);
    c->nchan = get_u32(&r);
    c->nbatch = get_u32(&r);
    c->bsize = get_u64(&r);
    c->blast_histories = get_u64(&r);
    if (!r.bad && (c->nbatch > POLMC_BATCH_CAP ||
                   (uint64_t)c->nchan * (c->nbatch + 1) > (r.len - r.at) / 8))
        r.bad = 1;
    if (!r.bad) {
        c->bn = calloc(POLMC_BATCH_CAP, sizeof *c->bn);
        c->bsum = calloc((size_t)(c->nbatch ? c->nbatch : 1) * c->nchan + 1, sizeof *c->bsum);
        c->blast = calloc((size_t)c->nchan + 1, sizeof *c->blast);
        if (!c->bn || !c->bsum || !c->blast) r.bad = 1;
    }
    for (uint32_t i = 0; !r.bad && i < c->nbatch; i++) c->bn[i] = get_u64(&r);
    for (size_t i = 0; !r.bad && i < (size_t)c->nbatch * c->nchan; i++) c->bsum[i] = get_f64(&r);
    for (uint32_t i = 0; !r.bad && i < c->nchan; i++) c->blast[i] = get_f64(&r);
    if (r.bad || r.at != r.len) {
        /* the checksum held: a file of another layout, not a damaged one */
        snprintf(err, errlen, "--resume %s: malformed checkpoint", path);
        goto out;
    }
    /* what must match, in the order a user would look for it */
    char what[512] = "";
    if (strcmp(version, POLMC_VERSION))
        snprintf(what, sizeof what, "written by polmc %s, this is %s", version, POLMC_VERSION);
    else if (strcmp(scene, c->scene_json)) {
        char at[300];
        describe_scene_diff(scene, c->scene_json, at, sizeof at);
        snprintf(what, sizeof what, "the scene differs from the checkpoint's%s", at);
    } else if (seed != c->seed)
        snprintf(what, sizeof what, "--seed %llu here, %llu in the checkpoint",
                 (unsigned long long)c->seed, (unsigned long long)seed);
    else if (photons != c->photons)
        snprintf(what, sizeof what, "--photons %llu here, %llu in the checkpoint (the batch means "
                                    "depend on it)", (unsigned long long)c->photons,
                 (unsigned long long)photons);
    else if (strcmp(engine, c->engine))
        snprintf(what, sizeof what, "--engine %s here, %s in the checkpoint", c->engine, engine);
    else if (strcmp(precision, c->precision))
        snprintf(what, sizeof what, "--precision %s here, %s in the checkpoint", c->precision,
                 precision);
    else if ((int)generic != c->generic)
        snprintf(what, sizeof what, "%s kernel here, %s in the checkpoint",
                 c->generic ? "the generic" : "the specialised",
                 generic ? "the generic" : "the specialised");
    if (what[0]) {
        snprintf(err, errlen, "--resume %s: refused: %s", path, what);
        goto out;
    }
    if (strcmp(commit, POLMC_COMMIT) && c->message) {
        char line[POLMC_ERROR_MAX];
        snprintf(line, sizeof line, "polmc: warning: --resume %s: written by commit %s, this is %s",
                 path, commit, POLMC_COMMIT);
        c->message(c->message_ctx, line);
    }
    snprintf(c->ck_kind, sizeof c->ck_kind, "%s", kind);
    snprintf(c->ck_device, sizeof c->ck_device, "%s", device);
    c->signature = signature;   /* compared with the engine's in polmc_checkpoint_bind */
    c->resumed = 1;
    rc = 0;
out:
    free(version), free(commit), free(engine), free(precision), free(kind), free(device);
    free(scene);
    free(file);
    return rc;
}

/* ---- the run's side -------------------------------------------------------------- */

polmc_checkpoint *polmc_checkpoint_open(const char *write_path, const char *resume_path,
                                        double every, const polmc_checkpoint_run *run, char *err,
                                        size_t errlen)
{
    polmc_checkpoint *c = calloc(1, sizeof *c);
    if (!c) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    const char *wp = write_path ? write_path : resume_path;
    c->write_path = wp ? dupstr(wp) : NULL;
    c->resume_path = resume_path ? dupstr(resume_path) : NULL;
    c->scene_json = dupstr(run->scene_json);
    c->engine = dupstr(run->engine);
    c->precision = dupstr(run->precision);
    c->seed = run->seed;
    c->photons = run->photons;
    c->generic = run->generic;
    c->every = every;
    c->message = run->message;
    c->message_ctx = run->message_ctx;
    c->last_write = polmc_now();
    const char *sa = getenv("POLMC_TEST_STOP_AT");
    c->stop_at = sa && *sa ? strtoull(sa, NULL, 10) : 0;
    if ((wp && !c->write_path) || (resume_path && !c->resume_path) || !c->scene_json ||
        !c->engine || !c->precision) {
        snprintf(err, errlen, "out of memory");
        polmc_checkpoint_free(c);
        return NULL;
    }
    if (c->resume_path && load(c, err, errlen) != 0) {
        polmc_checkpoint_free(c);
        return NULL;
    }
    return c;
}

void polmc_checkpoint_free(polmc_checkpoint *c)
{
    if (!c) return;
    free(c->write_path), free(c->resume_path);
    free(c->scene_json), free(c->engine), free(c->precision);
    free(c->words), free(c->bn), free(c->bsum), free(c->blast);
    free(c);
}

int polmc_checkpoint_bind(polmc_checkpoint *c, const char *device_kind, const char *device,
                          const polmc_xengine *x, char *err, size_t errlen)
{
    snprintf(c->kind, sizeof c->kind, "%s", device_kind);
    snprintf(c->device, sizeof c->device, "%s", device);
    if (!x) {
        snprintf(err, errlen, "--checkpoint: this engine has no exact state to save");
        return -1;
    }
    if (!c->resumed) return 0;
    if (strcmp(c->ck_kind, c->kind)) {
        snprintf(err, errlen, "--resume %s: refused: a %s device here, %s in the checkpoint",
                 c->resume_path, c->kind, c->ck_kind);
        return -1;
    }
    if (c->nwords != x->words || c->signature != x->signature) {
        snprintf(err, errlen, "--resume %s: refused: the engine's exact state here has another "
                              "layout or units than the checkpoint's", c->resume_path);
        return -1;
    }
    if (strcmp(c->ck_device, c->device) && c->message) {
        char line[POLMC_ERROR_MAX];
        snprintf(line, sizeof line,
                 "polmc: warning: --resume %s: written on %s, continued on %s: the tallies "
                 "are those of one run only if both compute alike",
                 c->resume_path, c->ck_device, c->device);
        c->message(c->message_ctx, line);
    }
    return 0;
}

int polmc_checkpoint_restore(polmc_checkpoint *c, const polmc_xengine *x, polmc_tally *t,
                             polmc_batches *b, double *seconds, char *err, size_t errlen)
{
    if (!x) {
        snprintf(err, errlen, "--checkpoint: this engine has no exact state to save");
        return -1;
    }
    if (!c->resumed) return 0;
    if (c->nchan != (uint32_t)b->nchan || c->nwords != x->words) {
        snprintf(err, errlen, "--resume %s: the checkpoint does not fit this run", c->resume_path);
        return -1;
    }
    x->clear(x->ctx);
    if (x->add(x->ctx, c->words, err, errlen) != 0 || x->fill(x->ctx, t, err, errlen) != 0)
        return -1;
    if (t->histories != c->next) {
        snprintf(err, errlen, "--resume %s: the state holds %llu histories, the checkpoint says %llu",
                 c->resume_path, (unsigned long long)t->histories, (unsigned long long)c->next);
        return -1;
    }
    b->nbatch = (int)c->nbatch;
    b->size = c->bsize;
    b->last_histories = c->blast_histories;
    memcpy(b->n, c->bn, POLMC_BATCH_CAP * sizeof *b->n);
    memcpy(b->sum, c->bsum, (size_t)c->nbatch * c->nchan * sizeof *b->sum);
    memcpy(b->last, c->blast, (size_t)c->nchan * sizeof *b->last);
    *seconds = c->seconds;
    return 0;
}

static int write_checkpoint(polmc_checkpoint *c, const polmc_xengine *x, const polmc_tally *t,
                            const polmc_batches *b, double seconds, char *err, size_t errlen)
{
    wbuf w = { NULL, 0, 0, 0 };
    int64_t *words = malloc((x->words ? x->words : 1) * sizeof *words);
    if (!words) {
        snprintf(err, errlen, "--checkpoint %s: out of memory", c->write_path);
        return -1;
    }
    x->save(x->ctx, words);
    unsigned char head[HEADER] = { 0 };
    put(&w, head, HEADER);
    put_str(&w, POLMC_VERSION);
    put_str(&w, POLMC_COMMIT);
    put_str(&w, c->engine);
    put_str(&w, c->precision);
    put_u32(&w, (uint32_t)c->generic);
    put_str(&w, c->kind);
    put_str(&w, c->device);
    put_str(&w, c->scene_json);
    put_u64(&w, c->seed);
    put_u64(&w, c->photons);
    put_u64(&w, t->histories);
    put_f64(&w, seconds);
    put_u64(&w, x->signature);
    put_u64(&w, (uint64_t)x->words);
    for (size_t i = 0; i < x->words; i++) put_u64(&w, (uint64_t)words[i]);
    free(words);
    put_u32(&w, (uint32_t)b->nchan);
    put_u32(&w, (uint32_t)b->nbatch);
    put_u64(&w, b->size);
    put_u64(&w, b->last_histories);
    for (int i = 0; i < b->nbatch; i++) put_u64(&w, b->n[i]);
    for (size_t i = 0; i < (size_t)b->nbatch * (size_t)b->nchan; i++) put_f64(&w, b->sum[i]);
    for (int i = 0; i < b->nchan; i++) put_f64(&w, b->last[i]);
    if (w.oom) {
        free(w.p);
        snprintf(err, errlen, "--checkpoint %s: out of memory", c->write_path);
        return -1;
    }
    /* the header, now that the payload is known */
    wbuf h = { NULL, 0, 0, 0 };
    put(&h, MAGIC, 8);
    put_u32(&h, FORMAT);
    put_u32(&h, 0);
    put_u64(&h, (uint64_t)(w.len - HEADER));
    put_u64(&h, polmc_fnv1a64(POLMC_FNV1A64_INIT, w.p + HEADER, w.len - HEADER));
    int rc = -1;
    if (!h.oom) {
        memcpy(w.p, h.p, HEADER);
        char why[512];
        rc = polmc_write_bytes_atomic(c->write_path, w.p, w.len, why, sizeof why);
        if (rc != 0) snprintf(err, errlen, "--checkpoint %s", why);
    } else {
        snprintf(err, errlen, "--checkpoint %s: out of memory", c->write_path);
    }
    free(h.p);
    free(w.p);
    return rc;
}

int polmc_checkpoint_step(polmc_checkpoint *c, const polmc_xengine *x, const polmc_tally *t,
                          const polmc_batches *b, double seconds, int final, char *err,
                          size_t errlen)
{
    /* POLMC_TEST_STOP_AT=N (tests only): a SIGTERM to itself after the
     * first batch that reaches N histories, i.e. an interruption at a
     * point the test chose, through the ordinary signal path */
    if (c->stop_at && !c->stop_raised && t->histories >= c->stop_at) {
        c->stop_raised = 1;
        raise(SIGTERM);
    }
    if (!c->write_path) return 0;
    double now = polmc_now();
    if (!final && now - c->last_write < c->every) return 0;
    if (write_checkpoint(c, x, t, b, seconds, err, errlen) != 0) return -1;
    c->last_write = now;
    return 0;
}
