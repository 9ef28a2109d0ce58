/* What the files of the public API (host/api/) share and no client sees:
 * the scene document, errors, and the capture of lines that the modules
 * write to a FILE. */
#ifndef POLMC_API_INTERNAL_H
#define POLMC_API_INTERNAL_H

#include <stdio.h>
#include <cjson/cJSON.h>
#include "polmc/polmc.h"
#include "polmc/scene.h"
#include "engines/opencl/engine_opencl.h"

struct polmc_scene_doc {
    cJSON *tree;   /* every default filled in, so that an edit can reach a key the file omits */
    char *base;    /* folder of the scene file (photometric files are relative to it), or NULL: the working directory */
};

/* Fills e (if any) with code and the formatted one-line message; NULL. */
void *polmc_api_error(polmc_error *e, int code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
void polmc_api_clear(polmc_error *e);

/* Hands text on line by line (modifying it); the number of lines. */
int polmc_api_forward(char *text, polmc_message_fn fn, void *ctx);

/* The validated scene of a document and, if tree is given, its effective
 * tree (every default written out).  0, or the error's code. */
int polmc_api_build(const polmc_scene_doc *doc, polmc_scene *s, cJSON **tree, polmc_error *err);

/* Applies the developer options "NAME=VALUE" opts[0, n) to cl in order
 * (polmc_run_options.engine_options); 0, or POLMC_ERR_INPUT with the
 * option's one-line message. */
int polmc_api_engine_options(polmc_cl_options *cl, const char *const *opts, size_t n,
                             polmc_error *err);

/* Lines a module writes to a FILE, captured in memory. */
typedef struct {
    char *text;
    size_t len;
    FILE *f;
} polmc_api_capture;

FILE *polmc_api_capture_open(polmc_api_capture *c);
/* Closes the stream; the text (malloc'd, possibly empty) or NULL. */
char *polmc_api_capture_close(polmc_api_capture *c);

#endif
