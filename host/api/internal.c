/* The API's shared internals (api_internal.h). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "api/api_internal.h"
#include "scene/scene_json.h"

void *polmc_api_error(polmc_error *e, int code, const char *fmt, ...)
{
    if (!e) return NULL;
    e->code = code;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->message, sizeof e->message, fmt, ap);
    va_end(ap);
    return NULL;
}

void polmc_api_clear(polmc_error *e)
{
    if (e) e->code = POLMC_OK, e->message[0] = '\0';
}

/* The library speaks through polmc_message_fn; the modules that write
 * their lines to a FILE (scene and result warnings, the table) write into
 * memory, and the lines are handed on one by one. */
int polmc_api_forward(char *text, polmc_message_fn fn, void *ctx)
{
    int n = 0;
    for (char *line = text; line && *line;) {
        char *nl = strchr(line, '\n');
        if (nl) *nl = '\0';
        if (fn) fn(ctx, line);
        n++;
        line = nl ? nl + 1 : NULL;
    }
    return n;
}

/* The validated scene of a document and its effective tree (every default
 * written out, again: an edit may have replaced a whole object). */
int polmc_api_build(const polmc_scene_doc *doc, polmc_scene *s, cJSON **tree, polmc_error *err)
{
    char msg[POLMC_ERROR_MAX];
    if (!doc) {
        polmc_api_error(err, POLMC_ERR_INPUT, "scene: none given");
        return POLMC_ERR_INPUT;
    }
    if (polmc_scene_build_at(doc->tree, doc->base, s, msg, sizeof msg) != 0) {
        polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
        return POLMC_ERR_INPUT;
    }
    if (!tree) return 0;
    *tree = cJSON_Duplicate(doc->tree, 1);
    if (!*tree) {
        polmc_scene_free(s);
        polmc_api_error(err, POLMC_ERR_RUN, "out of memory");
        return POLMC_ERR_RUN;
    }
    polmc_scene_fill_defaults(*tree);
    polmc_scene_effective_ior(*tree);
    polmc_scene_fill_references(*tree, s);
    return 0;
}

/* Lines a module writes to a FILE, captured. */

FILE *polmc_api_capture_open(polmc_api_capture *c)
{
    c->text = NULL, c->len = 0;
    c->f = open_memstream(&c->text, &c->len);
    return c->f;
}

/* Closes the stream; the text (malloc'd, possibly empty) or NULL. */
char *polmc_api_capture_close(polmc_api_capture *c)
{
    if (!c->f) return NULL;
    if (fclose(c->f) != 0) {
        free(c->text);
        return NULL;
    }
    return c->text;
}


int polmc_api_engine_options(polmc_cl_options *cl, const char *const *opts, size_t n,
                             polmc_error *err)
{
    for (size_t i = 0; i < n; i++) {
        char msg[POLMC_ERROR_MAX];
        if (!opts || !opts[i]) {
            polmc_api_error(err, POLMC_ERR_INPUT, "engine_options[%zu]: missing", i);
            return POLMC_ERR_INPUT;
        }
        if (polmc_cl_options_set(cl, opts[i], msg, sizeof msg) != 0) {
            polmc_api_error(err, POLMC_ERR_INPUT, "%s", msg);
            return POLMC_ERR_INPUT;
        }
    }
    return 0;
}
