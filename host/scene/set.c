/* polmc_scene_set(): `--set PATH=VALUE`, a dotted path walked through the
 * tree and the schema (schema.c) together, so that a path the file leaves
 * out can still be set and a misspelt one gets a suggestion. */
#include "scene/scene_json.h"
#include "scene/schema.h"

#include <ctype.h>
#include <stdlib.h>
#include <string.h>

/* ---- --set ----------------------------------------------------------------------- */

#define MAX_SEGS 32

typedef struct {
    const char *key;  /* NUL-terminated in the work copy; NULL for an index */
    long index;
    size_t end;       /* the path up to and including this segment is path[0, end) */
} segment;

/* One segment at path[*i]: KEY (first), .KEY or [INDEX]; 0 on success. */
static int parse_segment(const char *path, size_t *i, int first, char *work, segment *s)
{
    size_t j = *i;
    if (!first && path[j] == '[') {
        char *stop;
        if (!isdigit((unsigned char)path[j + 1])) return -1;
        s->key = NULL;
        s->index = strtol(path + j + 1, &stop, 10);
        if (*stop != ']' || s->index > 1000000000L) return -1;
        j = (size_t)(stop - path) + 1;
    } else {
        if (!first && path[j++] != '.') return -1;
        size_t start = j;
        j += strcspn(path + j, ".[]");
        if (j == start) return -1;
        s->key = work + start;
    }
    s->end = *i = j;
    return 0;
}

static int parse_path(errbuf *e, const char *path, char *work, segment *segs, int *nseg)
{
    size_t i = 0, n = strlen(path);
    int k = 0;
    do {
        if (k == MAX_SEGS) return fail(e, NULL, "--set %s: path too deep", path);
        if (parse_segment(path, &i, k == 0, work, &segs[k]))
            return fail(e, NULL, "--set %s: malformed path (expected KEY.KEY or KEY[INDEX])",
                        path);
        k++;
    } while (i < n);
    for (int j = 0; j < k; j++)  /* the byte after each key is '.', '[' or the end */
        if (segs[j].key) work[segs[j].end] = '\0';
    *nseg = k;
    return 0;
}

/* Appends ", item" (or "item" first) to a bounded list. */
static void append(char *list, size_t cap, const char *item)
{
    size_t used = strlen(list);
    if (used + 1 < cap) bprintf(list + used, cap - used, "%s%s", used ? ", " : "", item);
}

/* "no such key" for segment key under node (shape sh), with a suggestion. */
static int no_such_key(errbuf *e, const char *path, const cJSON *node, const shape *sh,
                       const char *key)
{
    const char *best = sh->kind == SH_OBJECT ? suggest_field(sh, key) : suggest_key(node, key);
    if (best) return fail(e, NULL, "--set %s: no such key (did you mean '%s'?)", path, best);
    char list[256] = "";
    if (sh->kind == SH_OBJECT) {
        for (const struct field *f = sh->fields; f->name; f++) append(list, sizeof list, f->name);
    } else if (node) {
        const cJSON *c;
        cJSON_ArrayForEach(c, node) append(list, sizeof list, c->string);
    }
    return fail(e, NULL, "--set %s: no such key '%s' (there: %s)", path, key,
                list[0] ? list : "nothing");
}

/* Walks the path.  create = 0: checks only (a missing object along the way is
 * walked in the schema alone); create = 1: creates the missing objects.  On
 * success *parent is the object or array to change and *item the element to
 * replace (NULL: add a new key). */
static int walk(errbuf *e, cJSON *root, const char *path, const segment *segs, int nseg,
                int create, cJSON **parent, cJSON **item)
{
    cJSON *node = root;
    const shape *sh = &ROOT;
    for (int i = 0; i < nseg; i++) {
        const segment *s = &segs[i];
        int here = i ? (int)segs[i - 1].end : 0;  /* length of the parent's path */
        const char *what = i ? "" : "the scene";
        cJSON *c;
        const shape *csh;
        if (s->key) {
            if ((sh->kind != SH_OBJECT && sh->kind != SH_MAP) || (node && !cJSON_IsObject(node)))
                return fail(e, NULL, "--set %s: %s%.*s is not an object", path, what, here, path);
            c = node ? cJSON_GetObjectItemCaseSensitive(node, s->key) : NULL;
            if (sh->kind == SH_OBJECT) {
                const struct field *f = find_field(sh, s->key);
                if (!f) return no_such_key(e, path, node, sh, s->key);
                csh = f->sh;
            } else {
                /* a map (materials) takes a new name as its last key: a new
                 * material; a path through a missing name is a typo */
                if (!c && i + 1 < nseg) return no_such_key(e, path, node, sh, s->key);
                csh = sh->elem;
            }
            if (!c && i + 1 < nseg && csh->kind != SH_OBJECT && csh->kind != SH_MAP)
                return fail(e, NULL, "--set %s: %.*s does not exist", path, (int)s->end, path);
            if (!c && i + 1 < nseg && create) {
                c = cJSON_AddObjectToObject(node, s->key);
                if (!c) return fail(e, NULL, "--set %s: out of memory", path);
            }
        } else {
            if (sh->kind != SH_ARRAY || (node && !cJSON_IsArray(node)))
                return fail(e, NULL, "--set %s: %.*s is not an array", path, here, path);
            if (!node) return fail(e, NULL, "--set %s: %.*s does not exist", path, here, path);
            int n = cJSON_GetArraySize(node);
            if (s->index >= n)
                return fail(e, NULL, "--set %s: index %ld out of range (%.*s has %d element%s)",
                            path, s->index, here, path, n, n == 1 ? "" : "s");
            c = cJSON_GetArrayItem(node, (int)s->index);
            csh = sh->elem;
        }
        *parent = node;
        *item = c;
        node = c;
        sh = csh;
    }
    return 0;
}

/* VALUE as JSON; text that is not JSON is taken as a string, unless it looks
 * like an attempt at an array, object or quoted string. */
static cJSON *parse_value(const char *text)
{
    cJSON *v = cJSON_ParseWithOpts(text, NULL, 1);
    if (v) return v;
    while (isspace((unsigned char)*text)) text++;
    if (*text && strchr("[{\"", *text)) return NULL;
    size_t n = strlen(text);
    while (n && isspace((unsigned char)text[n - 1])) n--;
    char *s = malloc(n + 1);
    if (!s) return NULL;
    memcpy(s, text, n);
    s[n] = '\0';
    v = cJSON_CreateString(s);
    free(s);
    return v;
}

static int put(cJSON *parent, cJSON *item, const char *key, cJSON *value)
{
    if (cJSON_IsArray(parent)) return cJSON_ReplaceItemViaPointer(parent, item, value) ? 0 : -1;
    if (item) return cJSON_ReplaceItemInObjectCaseSensitive(parent, key, value) ? 0 : -1;
    return cJSON_AddItemToObject(parent, key, value) ? 0 : -1;
}

/* path (trimmed, in work) = value. */
static int set_path(errbuf *e, cJSON *root, char *path, const char *value)
{
    char *work = malloc(strlen(path) + 1);
    segment segs[MAX_SEGS];
    int nseg = 0, rc = -1;
    cJSON *parent = NULL, *item = NULL, *v = NULL;
    if (!work) return fail(e, NULL, "--set %s: out of memory", path);
    strcpy(work, path);
    if (parse_path(e, path, work, segs, &nseg) ||
        walk(e, root, path, segs, nseg, 0, &parent, &item))
        goto done;
    v = parse_value(value);
    if (!v) {
        fail(e, NULL, "--set %s: the value is not valid JSON: %s", path, value);
        goto done;
    }
    if (walk(e, root, path, segs, nseg, 1, &parent, &item)) goto done;
    if (put(parent, item, segs[nseg - 1].key, v)) {
        fail(e, NULL, "--set %s: out of memory", path);
        goto done;
    }
    v = NULL;
    rc = 0;
done:
    cJSON_Delete(v);
    free(work);
    return rc;
}

int polmc_scene_set(cJSON *root, const char *assignment, char *err, size_t errlen)
{
    errbuf e = { err, errlen };
    if (err && errlen) err[0] = '\0';
    const char *eq = strchr(assignment, '=');
    if (!eq) return fail(&e, NULL, "--set %s: missing '=' (expected PATH=VALUE)", assignment);
    while (assignment < eq && isspace((unsigned char)*assignment)) assignment++;
    size_t n = (size_t)(eq - assignment);
    while (n && isspace((unsigned char)assignment[n - 1])) n--;
    char *path = malloc(n + 1);
    if (!path) return fail(&e, NULL, "--set: out of memory");
    memcpy(path, assignment, n);
    path[n] = '\0';
    int rc = root ? set_path(&e, root, path, eq + 1) : fail(&e, NULL, "--set %s: no scene", path);
    free(path);
    return rc;
}
