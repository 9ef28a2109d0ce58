/* libFuzzer target: the scene parser, the validator and --set.
 *
 * Input: a scene text, optionally followed by --set assignments, each
 * introduced by a line "@@" :
 *     {"room": ...}
 *     @@
 *     materials.paper.ior=2
 * An empty scene text stands for the built-in scene.  Besides "no crash, no
 * leak, no undefined behaviour", it checks properties of the API and aborts
 * when one fails:
 *   - every error is one non-empty line;
 *   - a failed build leaves no detectors behind, a failed --set leaves the
 *     tree unchanged;
 *   - a scene that builds, printed and parsed again, builds to the same
 *     values (the round trip `polmc scene` promises).
 * Built with clang -fsanitize=fuzzer by tests/fuzz/run.sh, and, with
 * replay_main.c instead of libFuzzer, by CTest to replay the corpus and the
 * regression inputs in tests/fuzz/regressions/.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "scene/scene_json.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void require(int ok, const char *what, const char *detail)
{
    if (ok) return;
    fprintf(stderr, "property violated: %s: %s\n", what, detail ? detail : "");
    abort();
}

static void check_error(const char *err)
{
    require(err[0] != '\0', "an error has a message", NULL);
    require(strchr(err, '\n') == NULL, "an error is one line", err);
}

/* Builds root; on success checks the print/parse round trip. */
static void build_and_check(const cJSON *root)
{
    char err[512];
    polmc_scene s;
    if (polmc_scene_build(root, &s, err, sizeof err) != 0) {
        check_error(err);
        require(s.det == NULL && s.ndet == 0, "a failed build frees its detectors", err);
        return;
    }
    require(s.ndet > 0 && s.det != NULL, "a scene has detectors", NULL);
    char *text = cJSON_PrintUnformatted(root);
    require(text != NULL, "the tree prints", NULL);
    cJSON *back = polmc_scene_parse(text, strlen(text), "printed", err, sizeof err);
    require(back != NULL, "the printed tree parses", err);
    polmc_scene s2;
    require(polmc_scene_build(back, &s2, err, sizeof err) == 0, "the printed tree builds", err);
    require(polmc_scene_equal(&s, &s2), "the round trip keeps every value", text);
    polmc_scene_free(&s2);
    cJSON_Delete(back);
    free(text);
    polmc_scene_free(&s);
}

#define MAX_SETS 8

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *buf = malloc(size + 1);
    if (!buf) return 0;
    memcpy(buf, data, size);
    buf[size] = '\0';

    /* Split off the --set lines. */
    char *sets[MAX_SETS];
    int nsets = 0;
    size_t scene_len = size;
    char *mark = NULL;
    for (size_t i = 0; i + 1 < size; i++)
        if (buf[i] == '@' && buf[i + 1] == '@' && (i == 0 || buf[i - 1] == '\n')) {
            mark = buf + i;
            break;
        }
    if (mark) {
        scene_len = (size_t)(mark - buf);
        char *p = mark;
        while (p && nsets < MAX_SETS) {
            p += 2;                         /* past "@@" */
            if (*p == '\n') p++;
            char *next = strstr(p, "\n@@");
            if (next) *next = '\0';
            sets[nsets++] = p;
            p = next ? next + 1 : NULL;
        }
    }

    char err[512];
    cJSON *root;
    if (scene_len == 0) {
        root = polmc_scene_builtin();
        require(root != NULL, "the built-in scene parses", NULL);
    } else {
        root = polmc_scene_parse(buf, scene_len, "fuzz", err, sizeof err);
        if (!root) {
            check_error(err);
            require(strncmp(err, "fuzz:", 5) == 0, "a parse error names the text", err);
            free(buf);
            return 0;
        }
    }
    build_and_check(root);
    for (int i = 0; i < nsets; i++) {
        char *before = cJSON_PrintUnformatted(root);
        if (polmc_scene_set(root, sets[i], err, sizeof err) != 0) {
            check_error(err);
            char *after = cJSON_PrintUnformatted(root);
            require(before && after && strcmp(before, after) == 0,
                    "a failed --set leaves the tree unchanged", sets[i]);
            free(after);
        }
        free(before);
    }
    if (nsets) build_and_check(root);
    cJSON_Delete(root);
    free(buf);
    return 0;
}
