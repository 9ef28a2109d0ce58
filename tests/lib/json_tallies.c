/* json_tallies FILE: every number and boolean of a run's JSON, one per line
 * as "path value" (%.17g: equal lines iff equal doubles), except what
 * depends on the clock (seconds, setup_seconds, histories_per_second, figure_of_merit).
 * Two runs have bitwise the same tallies iff their outputs are equal
 * (every detector's E_pol, E_pol_se, E_sca, rel_diff, … the faces, the
 * absorbed flux, the batch means), so the scale-out tests compare them with
 * cmp. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "scene/scene_json.h"

static int timed(const char *key)
{
    static const char *keys[] = { "seconds", "setup_seconds", "histories_per_second", "figure_of_merit" };
    for (size_t i = 0; key && i < sizeof keys / sizeof *keys; i++)
        if (!strcmp(key, keys[i])) return 1;
    return 0;
}

static void walk(const cJSON *v, char *path, size_t n)
{
    size_t len = strlen(path);
    if (cJSON_IsNumber(v)) printf("%s %.17g\n", path, v->valuedouble);
    else if (cJSON_IsBool(v)) printf("%s %s\n", path, cJSON_IsTrue(v) ? "true" : "false");
    else if (cJSON_IsNull(v)) printf("%s null\n", path);
    int i = 0;
    for (const cJSON *c = v->child; c; c = c->next, i++) {
        if (cJSON_IsObject(v)) {
            if (timed(c->string)) continue;
            snprintf(path + len, n - len, ".%s", c->string);
        } else {
            snprintf(path + len, n - len, "[%d]", i);
        }
        walk(c, path, n);
        path[len] = '\0';
    }
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: json_tallies FILE\n");
        return 2;
    }
    char err[512];
    cJSON *j = polmc_scene_read_file(argv[1], err, sizeof err);
    if (!j) {
        fprintf(stderr, "json_tallies: %s\n", err);
        return 2;
    }
    char path[4096] = "";
    walk(j, path, sizeof path);
    cJSON_Delete(j);
    return 0;
}
