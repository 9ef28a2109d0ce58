/* Output files; see files.h. */
/* realpath(3) is XSI in glibc's headers */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "util/files.h"

/* Where the text of an output path goes (see files.h). */
typedef enum { OUT_STDOUT, OUT_IN_PLACE, OUT_ATOMIC } out_kind;

/* Classifies path; for OUT_ATOMIC, *target is the file to replace (a
 * symlink's target, resolved, so that the link stays a link; else path
 * itself), malloc'ed.  −1 when a symlink cannot be resolved. */
static int out_classify(const char *path, out_kind *kind, char **target, char *err, size_t errlen)
{
    struct stat st, lst;
    *target = NULL;
    if (!strcmp(path, "-")) { *kind = OUT_STDOUT; return 0; }
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) { *kind = OUT_IN_PLACE; return 0; }
    *kind = OUT_ATOMIC;
    if (lstat(path, &lst) == 0 && S_ISLNK(lst.st_mode)) {
        char *real = realpath(path, NULL);   /* a dangling link: not resolvable */
        if (!real) {
            snprintf(err, errlen, "%s: cannot write: %s", path, strerror(errno));
            return -1;
        }
        *target = real;
        return 0;
    }
    *target = strdup(path);
    if (!*target) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    return 0;
}

/* "TARGET.tmp", malloc'd: where a file is written before its rename. */
static char *tmp_name(const char *target)
{
    size_t n = strlen(target) + 5;
    char *tmp = malloc(n);
    if (tmp) snprintf(tmp, n, "%s.tmp", target);
    return tmp;
}

int polmc_make_dirs(const char *dir, const char *what, char *err, size_t errlen)
{
    char *p = strdup(dir);
    if (!p) {
        snprintf(err, errlen, "%s: out of memory", what);
        return -1;
    }
    for (char *c = p + 1;; c++) {
        if (*c != '/' && *c != '\0') continue;
        char keep = *c;
        *c = '\0';
        struct stat st;
        if (stat(p, &st) != 0 && mkdir(p, 0777) != 0 && errno != EEXIST) {
            snprintf(err, errlen, "%s: cannot create %s: %s", what, p, strerror(errno));
            free(p);
            return -1;
        }
        *c = keep;
        if (!keep) break;
    }
    free(p);
    return 0;
}

/* The folder part of path ("." for none), malloc'd. */
static char *parent_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    if (!slash) return strdup(".");
    if (slash == path) return strdup("/");
    size_t n = (size_t)(slash - path);
    char *d = malloc(n + 1);
    if (d) memcpy(d, path, n), d[n] = '\0';
    return d;
}

/* path with its folder resolved (realpath of the folder + "/" + the last
 * component), malloc'd; NULL where the folder cannot be resolved. */
static char *canonical(const char *path)
{
    char *dir = parent_of(path);
    char *real = dir ? realpath(dir, NULL) : NULL;
    free(dir);
    if (!real) return NULL;
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    size_t n = strlen(real) + strlen(base) + 2;
    char *c = malloc(n);
    if (c) snprintf(c, n, "%s/%s", real, base);
    free(real);
    return c;
}

int polmc_files_same(const char *a, const char *b)
{
    if (!a || !b || !strcmp(a, "-") || !strcmp(b, "-")) return 0;
    struct stat sa, sb;
    if (stat(a, &sa) == 0 && stat(b, &sb) == 0) return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    char *ca = canonical(a), *cb = canonical(b);
    int same = ca && cb ? !strcmp(ca, cb) : !strcmp(a, b);
    free(ca);
    free(cb);
    return same;
}

int polmc_check_output_path(const char *path, char *err, size_t errlen)
{
    if (!path) return 0;
    out_kind kind;
    char *target;
    if (!path[0]) {
        snprintf(err, errlen, "an output path is empty");
        return -1;
    }
    /* the file's folders are made, as --plot makes its own */
    if (strcmp(path, "-") != 0) {
        char *dir = parent_of(path);
        struct stat st;
        int rc = dir && stat(dir, &st) != 0 ? polmc_make_dirs(dir, path, err, errlen) : 0;
        free(dir);
        if (rc) return -1;
    }
    if (out_classify(path, &kind, &target, err, errlen) != 0) return -1;
    struct stat st;
    int rc = 0;
    if (kind == OUT_STDOUT) return 0;
    if (kind == OUT_IN_PLACE) {
        if (stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
            snprintf(err, errlen, "%s: cannot write: %s", path, strerror(EISDIR));
            return -1;
        }
        /* a device or FIFO: opened only at the end (a FIFO would block here) */
        if (access(path, W_OK) != 0) {
            snprintf(err, errlen, "%s: cannot write: %s", path, strerror(errno));
            return -1;
        }
        return 0;
    }
    char *tmp = tmp_name(target);
    if (!tmp) {
        snprintf(err, errlen, "%s: out of memory", path);
        free(target);
        return -1;
    }
    FILE *f = fopen(tmp, "w");
    if (!f) {
        snprintf(err, errlen, "%s: cannot write: %s", path, strerror(errno));
        rc = -1;
    } else {
        fclose(f);
        remove(tmp);
    }
    free(tmp);
    free(target);
    return rc;
}

static int write_stream(FILE *f, const void *data, size_t len, int sync)
{
    int bad = fwrite(data, 1, len, f) != len;
    bad |= fflush(f) != 0;
    if (sync) bad |= fsync(fileno(f)) != 0;
    return bad;
}

/* Flushes the directory that holds path, so that a rename into it survives
 * a crash; best effort (a read-only directory cannot be opened for it). */
static void sync_parent_dir(const char *path)
{
    char *dir = strdup(path);
    if (!dir) return;
    char *slash = strrchr(dir, '/');
    if (slash) slash[slash == dir ? 1 : 0] = '\0';
    int dfd = open(slash ? dir : ".", O_RDONLY);
    if (dfd >= 0) {
        (void)fsync(dfd);
        close(dfd);
    }
    free(dir);
}

int polmc_write_file_atomic(const char *path, const char *text, char *err, size_t errlen)
{
    return polmc_write_bytes_atomic(path, text, strlen(text), err, errlen);
}

int polmc_write_bytes_atomic(const char *path, const void *data, size_t len, char *err,
                             size_t errlen)
{
    out_kind kind;
    char *target;
    if (out_classify(path, &kind, &target, err, errlen) != 0) return -1;
    if (kind == OUT_STDOUT) {
        if (write_stream(stdout, data, len, 0)) {
            snprintf(err, errlen, "standard output (-): write failed: %s", strerror(errno));
            return -1;
        }
        return 0;
    }
    if (kind == OUT_IN_PLACE) {
        FILE *f = fopen(path, "w");
        int bad = !f;
        if (f) bad = write_stream(f, data, len, 0) | (fclose(f) != 0);
        if (bad) {
            snprintf(err, errlen, "%s: cannot write: %s", path, strerror(errno));
            return -1;
        }
        return 0;
    }
    char *tmp = tmp_name(target);
    if (!tmp) {
        snprintf(err, errlen, "%s: out of memory", path);
        free(target);
        return -1;
    }
    FILE *f = fopen(tmp, "w");
    if (!f) {
        snprintf(err, errlen, "%s: cannot write: %s", path, strerror(errno));
        free(tmp);
        free(target);
        return -1;
    }
    /* flushed to the disk before the rename, so that a crash or a full disk
     * leaves the old file or the new one, never a truncated one */
    int bad = write_stream(f, data, len, 1);
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, target) != 0) {
        snprintf(err, errlen, "%s: cannot write: %s", path, strerror(errno));
        remove(tmp);
        free(tmp);
        free(target);
        return -1;
    }
    free(tmp);
    sync_parent_dir(target);
    free(target);
    return 0;
}
