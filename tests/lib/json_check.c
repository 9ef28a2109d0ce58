/* json_check FILE [CHECK]... : exit 0 when FILE is valid JSON (strict RFC
 * 8259, the same recogniser as scene files) and every CHECK holds.
 *   PATH=JSON    the value at PATH equals JSON (e.g. partial=true, engine="reference")
 *   PATH>NUM     the number at PATH is greater than NUM (also PATH<NUM)
 *   PATH#=N      the array at PATH has N elements
 *   nonull       no null anywhere (cJSON prints NaN and Inf as null)
 * PATH is dotted with [i] for array elements, "detectors[0].E_pol"; "*" as
 * an index applies the check to every element.  Tests use it because they
 * must not depend on python. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "scene/scene_json.h"

static int has_null(const cJSON *v)
{
    if (cJSON_IsNull(v)) return 1;
    for (const cJSON *c = v->child; c; c = c->next)
        if (has_null(c)) return 1;
    return 0;
}

/* Applies check op/arg to the node at path (recursing on "*"); 0 when it holds. */
static int check_at(const cJSON *node, const char *path, const char *full, char op,
                    const char *arg)
{
    if (!node) {
        fprintf(stderr, "json_check: %s: no such path\n", full);
        return 1;
    }
    if (*path == '\0') {
        if (op == '=') {
            cJSON *want = cJSON_Parse(arg);
            int ok = want && cJSON_Compare(node, want, 1);
            if (!ok) {
                char *got = cJSON_PrintUnformatted(node);
                fprintf(stderr, "json_check: %s is %s, expected %s\n", full, got ? got : "?", arg);
                free(got);
            }
            cJSON_Delete(want);
            return !ok;
        }
        if (op == '#') {
            int n = cJSON_IsArray(node) ? cJSON_GetArraySize(node) : -1;
            if (n != atoi(arg)) {
                fprintf(stderr, "json_check: %s has %d elements, expected %s\n", full, n, arg);
                return 1;
            }
            return 0;
        }
        double x = atof(arg);
        if (!cJSON_IsNumber(node) || (op == '>' ? !(node->valuedouble > x) : !(node->valuedouble < x))) {
            char *got = cJSON_PrintUnformatted(node);
            fprintf(stderr, "json_check: %s is %s, expected %c %s\n", full, got ? got : "?", op, arg);
            free(got);
            return 1;
        }
        return 0;
    }
    if (*path == '[') {
        const char *close = strchr(path, ']');
        if (!close) return fprintf(stderr, "json_check: bad path %s\n", full), 1;
        if (path[1] == '*') {
            if (!cJSON_IsArray(node) || cJSON_GetArraySize(node) == 0) {
                fprintf(stderr, "json_check: %s: not a non-empty array\n", full);
                return 1;
            }
            int bad = 0;
            for (const cJSON *c = node->child; c; c = c->next)
                bad |= check_at(c, close + 1, full, op, arg);
            return bad;
        }
        return check_at(cJSON_GetArrayItem(node, atoi(path + 1)), close + 1, full, op, arg);
    }
    if (*path == '.') path++;
    char key[256];
    size_t n = strcspn(path, ".[");
    if (n >= sizeof key) return 1;
    memcpy(key, path, n);
    key[n] = '\0';
    return check_at(cJSON_GetObjectItemCaseSensitive(node, key), path + n, full, op, arg);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: json_check FILE [PATH=JSON|PATH>NUM|PATH<NUM|PATH#=N|nonull]...\n");
        return 2;
    }
    char err[512];
    cJSON *root = polmc_scene_read_file(argv[1], err, sizeof err);
    if (!root) {
        fprintf(stderr, "json_check: %s\n", err);
        return 1;
    }
    int bad = 0;
    for (int i = 2; i < argc; i++) {
        const char *c = argv[i];
        if (!strcmp(c, "nonull")) {
            if (has_null(root)) {
                fprintf(stderr, "json_check: %s contains null (a NaN or Inf?)\n", argv[1]);
                bad = 1;
            }
            continue;
        }
        size_t n = strcspn(c, "=<>#");
        if (!c[n]) {
            fprintf(stderr, "json_check: bad check '%s'\n", c);
            return 2;
        }
        char path[256];
        if (n >= sizeof path) return 2;
        memcpy(path, c, n);
        path[n] = '\0';
        char op = c[n];
        const char *arg = c + n + 1;
        if (op == '#') {
            if (*arg != '=') return 2;
            arg++;
        }
        bad |= check_at(root, path, c, op, arg);
    }
    cJSON_Delete(root);
    return bad;
}
