/* libpolmc: the public C API of polmc.
 *
 * polmc computes the illuminance at points of a room counting every
 * reflection, once with the light's polarization (Stokes vectors, Mueller
 * matrices: E_pol) and once without (the scalar twin: E_sca), and their
 * relative difference Δ = E_pol/E_sca − 1, by the local estimates of the
 * Monte Carlo method (docs/METHOD.md).  Every number comes with its standard
 * error.
 *
 * The life of a run:
 *
 *     polmc_error err;
 *     polmc_scene_doc *doc = polmc_scene_doc_read("room.json", &err);
 *     if (!doc || polmc_scene_doc_set(doc, "materials.paper.specular_fraction=0.3", &err))
 *         ... err.message is one line naming the field, err.code is POLMC_ERR_INPUT
 *     polmc_run_options o;
 *     polmc_run_options_init(&o);
 *     o.photons = 1000000;
 *     polmc_result *r = polmc_run_scene(doc, &o, &err);
 *     const polmc_detector_values *d = polmc_result_detector(r, 0);
 *     printf("%g +- %g\n", d->E_pol.value, d->E_pol.se);
 *     char *json = polmc_result_json(r);     (the document `polmc run --json` writes)
 *     polmc_free(json);
 *     polmc_result_free(r);
 *     polmc_scene_doc_free(doc);
 *
 * Conventions: lengths in the scene's unit (metres in the examples), E in
 * flux units per area (lm and m give lx), Δ as a fraction, angles in
 * degrees.  Strings returned as `char *` are malloc'd: free them with
 * polmc_free.  Pointers into a result (names, detector values) live as long
 * as the result.
 *
 * Errors: a function that fails returns NULL or a non-zero code and fills
 * the caller's polmc_error with one line (the same line the `polmc` command
 * prints after "polmc: "; empty when MPI ranks agreed on it and rank 0 has
 * printed it) and a code: POLMC_ERR_INPUT for bad input (a
 * scene, an option, an output path), POLMC_ERR_DEVICE when no OpenCL device
 * is usable or the kernel does not build, POLMC_ERR_RUN for a failure during
 * the run.  The library never prints; warnings and notes reach the caller
 * through polmc_message_fn.  (The kernel build log on a failed build, and
 * the diagnostics asked for by POLMC_CL_VERBOSE and POLMC_MPI_STATS, go to
 * standard error: docs/ENVIRONMENT.md.)
 *
 * Threads: the library holds no global state.  Two runs may go on at once
 * in two threads of one process (each with its own scene document and
 * result; a document may be shared between runs once no thread edits it).
 * The one exception is a run with `mpi` set, which uses the process's MPI.
 */
#ifndef POLMC_POLMC_H
#define POLMC_POLMC_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#define POLMC_API __attribute__((visibility("default")))
#else
#define POLMC_API
#endif

/* The version of this header's interface: raised when a function or a
 * struct field changes meaning or is removed (fields are only appended). */
#define POLMC_API_VERSION 1

/* "MAJOR.MINOR.PATCH" of the library, and the commit it was built from
 * (git describe; "unknown" outside a git checkout). */
POLMC_API const char *polmc_version(void);
POLMC_API const char *polmc_commit(void);
/* POLMC_API_VERSION as the library was built (compare with the header's). */
POLMC_API int polmc_api_version(void);

/* The most histories a run may ask for (1e14: beyond that a run takes
 * years); a run with a stopping rule and no count runs up to it. */
#define POLMC_MAX_PHOTONS 100000000000000ULL

/* ---- errors and messages ---------------------------------------------------- */

enum polmc_status {
    POLMC_OK = 0,
    POLMC_ERR_RUN = 1,     /* the run failed (an engine error, engines disagree) */
    POLMC_ERR_INPUT = 2,   /* bad input: scene, option, output path */
    POLMC_ERR_DEVICE = 3   /* no usable OpenCL device, or the kernel build failed */
};

#define POLMC_ERROR_MAX 1024
typedef struct {
    int code;                          /* enum polmc_status */
    char message[POLMC_ERROR_MAX];     /* one line, no "polmc: " prefix, no newline */
} polmc_error;

/* A warning or a note, one line as the command line prints it (with its
 * "polmc: warning: " or "polmc: note: " prefix, without the newline). */
typedef void (*polmc_message_fn)(void *ctx, const char *line);

/* Frees what the library returned as char * (JSON, CSV, tables). */
POLMC_API void polmc_free(void *p);

/* ---- scenes ------------------------------------------------------------------ */

/* A scene document: the JSON scene as the user wrote it (docs/SCENE_FORMAT.md),
 * every default filled in, with the edits made to it. */
typedef struct polmc_scene_doc polmc_scene_doc;

/* The built-in scene: the paper's room (docs/METHOD.md §1), a = 0.6, nine
 * floor detectors. */
POLMC_API polmc_scene_doc *polmc_scene_doc_builtin(polmc_error *err);
/* From JSON text[0, len); `name` labels the "name:line:col" of a syntax
 * error (NULL: "scene"). */
POLMC_API polmc_scene_doc *polmc_scene_doc_parse(const char *text, size_t len, const char *name,
                                                 polmc_error *err);
/* From a file. */
POLMC_API polmc_scene_doc *polmc_scene_doc_read(const char *path, polmc_error *err);
/* A copy (to edit one document in two ways). */
POLMC_API polmc_scene_doc *polmc_scene_doc_copy(const polmc_scene_doc *doc, polmc_error *err);
POLMC_API void polmc_scene_doc_free(polmc_scene_doc *doc);

/* Edits one value by its dotted path, "PATH=VALUE" (VALUE is JSON; a bare
 * word is a string), e.g. "materials.paper.ior=[0.96, 6.69]" or
 * "detectors.0.position.2=0.8" — what `polmc run --set` takes.  The path
 * must exist.  0, or POLMC_ERR_INPUT.  The scene is validated as a whole
 * when it is used (json, warnings, run), so that edits that only make sense
 * together can be made one by one. */
POLMC_API int polmc_scene_doc_set(polmc_scene_doc *doc, const char *assignment, polmc_error *err);

/* Validates the scene (every key, strictly); 0, or POLMC_ERR_INPUT with the
 * first problem, naming the field by its dotted path. */
POLMC_API int polmc_scene_doc_check(const polmc_scene_doc *doc, polmc_error *err);

/* The effective scene as JSON text, every default written out (what
 * `polmc scene` prints; pretty: indented, else one line). */
POLMC_API char *polmc_scene_doc_json(const polmc_scene_doc *doc, int pretty, polmc_error *err);

/* Warnings about the scene (a detector that faces out of the room, ...),
 * one call of fn per line; returns their number. */
POLMC_API int polmc_scene_doc_warnings(const polmc_scene_doc *doc, polmc_message_fn fn, void *ctx);

/* Can the pictures of the scene's grids be written into dir (--plot)?
 * Creates dir; 0, or POLMC_ERR_INPUT. */
POLMC_API int polmc_scene_doc_check_plot(const polmc_scene_doc *doc, const char *dir,
                                         polmc_error *err);

/* The complete OpenCL C source the engine would build for the scene on a
 * device of the kind given (gpu 1, cpu 0) whose constant memory holds
 * constant_limit bytes (0: 65536, OpenCL's minimum) — for offline compile
 * checks; no device is needed. */
POLMC_API char *polmc_scene_doc_kernel_source(const polmc_scene_doc *doc, int generic,
                                              int double_precision, size_t constant_limit,
                                              int gpu, polmc_error *err);

/* Detectors (the scene's, then every grid's points) and grids; -1 for a
 * scene that does not validate. */
POLMC_API int polmc_scene_doc_detector_count(const polmc_scene_doc *doc);
POLMC_API int polmc_scene_doc_grid_count(const polmc_scene_doc *doc);

/* ---- running ----------------------------------------------------------------- */

/* Where a run stands, for a progress display (called after every batch,
 * and once more with final = 1 when the run ends). */
typedef struct {
    uint64_t histories;        /* traced so far */
    uint64_t photons;          /* the count asked for; 0 when only a stopping rule bounds it */
    double seconds;            /* since the run started (a resumed run: this session's) */
    double time_limit;         /* the run's, 0: none */
    double rate;               /* histories per second */
    double worst_rse;          /* the largest relative SE of E over the detectors */
    double target_rse;         /* 0: none */
    double worst_delta_se;     /* the largest SE of Δ (only with a target_delta_se; else NaN) */
    double target_delta_se;    /* 0: none */
    double eta;                /* seconds left to the first rule that stops it; +inf: unknown */
    int checks_failing;        /* > 0: the SE targets are met, but this many detectors fail
                                  the statistical checks, so the run goes on */
    int final;
} polmc_progress;

typedef void (*polmc_progress_fn)(void *ctx, const polmc_progress *p);

typedef struct {
    const char *engine;        /* "opencl" (NULL: the default) or "reference" */
    const char *device;        /* OpenCL device: NULL the first, an index, a name substring,
                                  "all" or a comma list ("0,1") for several at once */
    int generic;               /* OpenCL: the unspecialised kernel */
    const char *precision;     /* OpenCL arithmetic: NULL or "float", "double" (cl_khr_fp64) */
    uint64_t photons;          /* histories; 0: 100000, or no limit when a stopping rule is set */
    uint64_t seed;             /* the random stream (polmc_run_options_init: 1) */
    double target_rse;         /* stop when every detector's relative SE of E ≤ this; 0: off */
    double target_delta_se;    /* stop when every detector's SE of Δ ≤ this; 0: off (with
                                  target_rse: when both hold) */
    double time_limit;         /* seconds of wall time from the call, the setup (the
                                  kernel's compilation) included; 0: none */
    const char *checkpoint;    /* save the run's state to this file every checkpoint_every
                                  seconds and at its end; NULL: none */
    const char *resume;        /* continue the run saved in this file; NULL: a new run */
    double checkpoint_every;   /* seconds (polmc_run_options_init: 5) */
    FILE *convergence;         /* a CSV log of the estimates at increasing N; NULL: none */
    volatile sig_atomic_t *cancel;  /* set (from a signal handler or another thread) to stop
                                       after the batch in flight: the result is then partial */
    polmc_progress_fn progress;     /* NULL: none */
    void *progress_ctx;
    polmc_message_fn message;       /* warnings and notes; NULL: dropped */
    void *message_ctx;
    int mpi;                   /* under mpirun: the ranks share the histories; rank 0 gets the
                                  result, the others NULL with code POLMC_OK (a build with MPI) */
    /* The OpenCL engine's developer options, "NAME=VALUE" each (tuning knobs
     * and test handles; none changes a result: docs/ENVIRONMENT.md), applied
     * in order; an unknown name or a bad value fails the run before it
     * starts with POLMC_ERR_INPUT.  NULL / 0: none. */
    const char *const *engine_options;
    size_t n_engine_options;
} polmc_run_options;

/* The defaults: opencl, the first device, float, 100000 histories, seed 1,
 * no stopping rule, checkpoints every 5 s. */
POLMC_API void polmc_run_options_init(polmc_run_options *o);

typedef struct polmc_result polmc_result;

/* Traces the scene.  The result, or NULL with err filled.  A run stopped
 * through `cancel` returns its partial result (polmc_run_summary.partial). */
POLMC_API polmc_result *polmc_run_scene(const polmc_scene_doc *doc, const polmc_run_options *o,
                                        polmc_error *err);

/* ---- results ----------------------------------------------------------------- */

typedef struct { double value, se; } polmc_value;   /* se: NaN where it cannot be estimated */

typedef struct {
    const char *engine;        /* "opencl" or "reference" */
    const char *device;        /* what ran it */
    const char *precision;     /* "float" or "double" */
    const char *kernel;        /* "specialised", "generic", or "none" (the reference) */
    const char *scene_hash;    /* "fnv1a64:…" of the effective scene: equal for equal scenes */
    uint64_t photons;          /* histories traced */
    uint64_t seed;
    double seconds;            /* tracing time (summed over the sessions of a resumed run) */
    double setup_seconds;      /* this session's setup before the tracing: the scene's build,
                                  the OpenCL kernel's compilation */
    int partial;               /* stopped before the count or rule asked for (cancelled) */
    const char *stop_reason;   /* "histories", "target_rse", "target_delta_se", "time_limit",
                                  "interrupted" */
    uint64_t truncated_histories;   /* stopped by estimator.max_events */
    polmc_value events_per_history;
    double flux;               /* the source's */
    polmc_value absorbed_total, absorbed_total_sca;   /* = flux in expectation */
    polmc_value absorbed_obstacles, absorbed_obstacles_sca;   /* the part the obstacles absorb (0 without) */
    int detectors, grids, faces;
    int checks_failed;         /* detectors whose statistical checks failed (docs/METHOD.md) */
    int batches;               /* behind the batch-means SEs; 0: none */
} polmc_run_summary;

typedef struct {
    const char *name;          /* grid points: "GRID[i,j]" */
    double position[3], normal[3];
    double reference[3];       /* the first axis of the polarization frame */
    polmc_value E_pol, E_sca;  /* illuminance with and without polarization */
    polmc_value delta;         /* E_pol/E_sca − 1 (NaN where E_sca = 0) */
    polmc_value E_direct;      /* from the source straight to the point */
    polmc_value E_images, E_images_sca;     /* through specular image chains */
    polmc_value E_diffuse, E_diffuse_sca;   /* from diffuse collisions */
    polmc_value S_Q, S_U, S_V; /* Stokes Q, U, V of the irradiance in the detector frame */
    polmc_value dop, aop_deg;  /* degree and angle of polarization (SEs from batch means) */
    double E_pol_batch_se, E_sca_batch_se, delta_batch_se;  /* NaN: too few batches */
    int checks_passed;         /* 1 passed, 0 failed, -1 not judged (too few batches) */
    int grid;                  /* the grid it belongs to, -1: none */
} polmc_detector_values;

typedef struct {
    const char *name;          /* "wall_x0", ..., "floor", "ceiling" */
    polmc_value E_avg_pol, E_avg_sca;       /* the face's average irradiance */
    polmc_value absorbed_pol, absorbed_sca; /* flux absorbed by it */
} polmc_face_values;

typedef struct {
    const char *name;
    int axis;                  /* the plane's normal axis: 0 x, 1 y, 2 z */
    int u_axis, v_axis;        /* its in-plane axes (u < v): point (i, j) lies at u[i], v[j] */
    double offset;             /* the plane x_axis = offset */
    int nu, nv;                /* points along u and along v */
    const double *u, *v;       /* [nu], [nv]: the points' coordinates */
    int first_detector;        /* point (i, j) is detector first_detector + j·nu + i */
    polmc_value E_avg_pol, E_avg_sca, delta_avg;   /* batch-means SEs */
    polmc_value u0_pol, u1_pol;   /* uniformities E_min/E_avg, E_min/E_max */
    polmc_value E_min_pol, E_max_pol;
} polmc_grid_values;

POLMC_API const polmc_run_summary *polmc_result_summary(const polmc_result *r);
/* i in [0, detectors), [0, faces), [0, grids); NULL outside. */
POLMC_API const polmc_detector_values *polmc_result_detector(const polmc_result *r, int i);
POLMC_API const polmc_face_values *polmc_result_face(const polmc_result *r, int i);
POLMC_API const polmc_grid_values *polmc_result_grid(const polmc_result *r, int i);

/* The outputs of `polmc run` (docs/OUTPUTS.md): the JSON document of --json
 * (with the effective scene), the CSV of --csv and --faces-csv, the table
 * (components: the direct, image and diffuse parts too), each as text. */
POLMC_API char *polmc_result_json(const polmc_result *r);
POLMC_API char *polmc_result_csv(const polmc_result *r);
POLMC_API char *polmc_result_faces_csv(const polmc_result *r);
POLMC_API char *polmc_result_table(const polmc_result *r, int components);
/* The warnings a run's results call for (failed statistical checks, a
 * truncated image series), one call of fn per line; returns their number. */
POLMC_API int polmc_result_warnings(const polmc_result *r, polmc_message_fn fn, void *ctx);
/* Per grid: DIR/NAME_E.png, NAME_delta.png, NAME.csv, NAME_delta.csv,
 * NAME_se.csv (--plot; DIR is created); label titles the pictures. */
POLMC_API int polmc_result_plot(const polmc_result *r, const char *dir, const char *label,
                                polmc_error *err);
POLMC_API void polmc_result_free(polmc_result *r);

/* ---- the engines' cross-check (polmc check) ----------------------------------------- */

/* The reference engine and the OpenCL engine trace the same histories of the
 * same stream, and every detector's E_pol, E_sca and components, its Stokes
 * Q, U, V, Δ and its SE, the face and global tallies are compared (the
 * bounds: docs/USER_GUIDE.md, "`polmc check`").  The report's text is
 * what `polmc check` prints. */
typedef struct {
    uint64_t photons;          /* histories (polmc_check_options_init: 10000; at most 1e8) */
    uint64_t seed;             /* (init: 1) */
    double tolerance;          /* the relative bound (init: 1e-4) */
    const char *device;        /* as polmc_run_options.device (one device) */
    int generic;
    const char *precision;     /* NULL or "float", "double" */
    const char *const *engine_options;   /* as polmc_run_options.engine_options */
    size_t n_engine_options;
    /* Tests only: adds B·max(|S_Q|, E_images) of the reference to the OpenCL
     * engine's S_Q at the first detector, a disagreement the check must
     * report (docs/ENVIRONMENT.md, POLMC_TEST_CHECK_PLANT_SQ); 0: none. */
    double test_plant_sq;
    polmc_message_fn message;  /* notes (the planted disagreement); NULL: dropped */
    void *message_ctx;
} polmc_check_options;

POLMC_API void polmc_check_options_init(polmc_check_options *o);

/* One detector's comparison: each field the relative difference |cl − ref| /
 * max(|ref|, |cl|), Δ and its SE on their own scale, S on the image chains'
 * scale (the largest of Q, U, V). */
typedef struct {
    const char *name;
    double E_pol_reference, E_pol_opencl;
    double E_pol, E_sca, direct, images_pol, images_sca, diffuse_pol, diffuse_sca, image_order_K;
    double delta, delta_se, stokes;
    int agree;                 /* 1: every difference within the tolerance */
} polmc_check_detector;

typedef struct polmc_check_report polmc_check_report;

/* Runs the check.  The report (whether or not the engines agree), or NULL
 * with err filled: POLMC_ERR_INPUT (scene, options), POLMC_ERR_DEVICE (no
 * OpenCL device, the kernel does not build), POLMC_ERR_RUN (a run failed). */
POLMC_API polmc_check_report *polmc_check_scene(const polmc_scene_doc *doc,
                                                const polmc_check_options *o, polmc_error *err);
/* 1 when every comparison is within the tolerance, else 0. */
POLMC_API int polmc_check_agree(const polmc_check_report *r);
POLMC_API int polmc_check_detector_count(const polmc_check_report *r);
/* i in [0, count); NULL outside. */
POLMC_API const polmc_check_detector *polmc_check_detector_at(const polmc_check_report *r, int i);
/* The report as `polmc check` prints it (valid as long as the report). */
POLMC_API const char *polmc_check_text(const polmc_check_report *r);
POLMC_API void polmc_check_report_free(polmc_check_report *r);

/* ---- the analog validation (polmc run --validate-analog R) --------------------------- */

/* The reference engine scores the floor detectors twice, on disjoint
 * history ranges of one stream: the local estimate at points jittered over
 * disks of radius R around them, and the analog estimate (floor hits inside
 * the disks); both are unbiased for the disk average, so they must agree
 * within their errors (docs/VALIDATION.md). */
typedef struct {
    double radius;             /* R, the disks' radius in the scene's unit (> 0) */
    uint64_t photons;          /* local pass (polmc_analog_options_init: 20000) */
    uint64_t analog_photons;   /* analog pass; 0: as many as take the local pass's time */
    uint64_t seed;             /* (init: 1) */
} polmc_analog_options;

POLMC_API void polmc_analog_options_init(polmc_analog_options *o);

typedef struct polmc_analog_report polmc_analog_report;

POLMC_API polmc_analog_report *polmc_analog_scene(const polmc_scene_doc *doc,
                                                  const polmc_analog_options *o, polmc_error *err);
/* The table `polmc run --validate-analog` prints, and the CSV of its --csv
 * (valid as long as the report). */
POLMC_API const char *polmc_analog_text(const polmc_analog_report *r);
POLMC_API const char *polmc_analog_csv(const polmc_analog_report *r);
/* The comparisons (two per floor detector: polarized, scalar), those beyond
 * 4 combined SEs, and the histories that hit estimator.max_events. */
POLMC_API int polmc_analog_comparisons(const polmc_analog_report *r);
POLMC_API int polmc_analog_beyond(const polmc_analog_report *r);
POLMC_API uint64_t polmc_analog_truncated(const polmc_analog_report *r);
POLMC_API void polmc_analog_report_free(polmc_analog_report *r);

/* ---- files and devices -------------------------------------------------------- */

/* Writes text to path atomically (FILE.tmp, flushed, renamed; "-" is
 * standard output); 0, or POLMC_ERR_INPUT. */
POLMC_API int polmc_write_text(const char *path, const char *text, polmc_error *err);
/* What the checkpoint at path holds of its run, for `--resume FILE` alone:
 * the effective scene (JSON text; free it with polmc_free), the seed, the
 * count, the engine, the precision and the kernel. */
typedef struct {
    char *scene_json;
    uint64_t seed, photons;
    char engine[16], precision[8];
    int generic;
} polmc_checkpoint_info;
POLMC_API int polmc_checkpoint_read_info(const char *path, polmc_checkpoint_info *info, polmc_error *err);

/* Can path be written so (checked before a long run)?  Its missing folders
 * are created.  0, or POLMC_ERR_INPUT. */
POLMC_API int polmc_check_output(const char *path, polmc_error *err);
/* 1 when the output paths a and b name one file (the same file, also through
 * a symlink, or the same path once their folders are resolved: ./F and F);
 * "-" (standard output) is no file. */
POLMC_API int polmc_same_output(const char *a, const char *b);

/* The OpenCL platforms and devices with the indices `device` takes, as
 * text; the number of devices in *count. */
POLMC_API char *polmc_devices_text(int *count);

/* ---- MPI (mpirun -np N polmc run ...) --------------------------------------------- */

/* Joins MPI when the process was started by an MPI launcher (mpirun, srun);
 * returns this process's rank (0 for a plain start or a build without MPI).
 * Call before reading the scene and options, so that a failure there can
 * be agreed on. */
POLMC_API int polmc_mpi_start(void);
/* Before the run: agrees on a failure of this rank (code, message) with the
 * others; rank 0 prints the one message.  Returns the code every rank
 * exits with, or −1 when no agreement is pending (then say it yourself). */
POLMC_API int polmc_mpi_agree(int code, const char *message);
/* MPI_Finalize, when begun. */
POLMC_API void polmc_mpi_stop(void);

#ifdef __cplusplus
}
#endif

#endif
