/* polmc: the command line, a client of libpolmc's public API
 * (include/polmc/polmc.h): argument parsing, the table, the files, the
 * signals.  `check` and `analog` are in cmd_check.c and cmd_analog.c, clients of the same API.
 *
 * Exit codes: 0 success; 1 the run or check failed (engine error, engines
 * disagree); 2 bad input (command line, scene, output path); 3 no usable
 * OpenCL device or kernel build failure; 130 interrupted (partial results written).
 */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "polmc/polmc.h"
#include "cli/cmd_analog.h"
#include "cli/args.h"
#include "cli/cmd_check.h"

enum { EXIT_RUN = 1, EXIT_INPUT = 2, EXIT_DEVICE = 3, EXIT_INTERRUPTED = 130 };

#define MAX_PHOTONS POLMC_MAX_PHOTONS

static const char *usage =
    "usage: polmc run [SCENE.json] [options]   trace photons, print illuminance\n"
    "       polmc scene [SCENE.json] [--set PATH=VALUE]...  print the scene as JSON\n"
    "       polmc check [SCENE.json] [--photons N] [--seed S] [--set ...] [--device D]\n"
    "                                          cross-check the OpenCL engine against the reference\n"
    "       polmc run [SCENE.json] --validate-analog R [--photons N] [--analog-photons M] [--csv FILE]\n"
    "                                          analog estimator on floor disks of radius R beside\n"
    "                                          the local estimate averaged over them (reference engine)\n"
    "       polmc devices                      list OpenCL platforms and devices\n"
    "       polmc --help, polmc --version, polmc COMMAND --help\n"
    "run options:\n"
    "  --engine reference|opencl  (default: opencl)\n"
    "  --photons N                histories (default 100000; with --target-rse,\n"
    "                             --target-delta-se or --time-limit: no limit unless given)\n"
    "  --seed S                   random stream (default 1)\n"
    "  --set PATH=VALUE           override a scene value, e.g. materials.paper.specular_fraction=0.3\n"
    "  --json FILE, --csv FILE    write results ('-': standard output; the table then goes\n"
    "                             to stderr)\n"
    "  --faces-csv FILE           write the faces (E_avg, absorbed flux) as CSV\n"
    "  --convergence FILE         CSV log of estimates and errors at increasing N ('-': stdout)\n"
    "  --plot DIR                 per grid: NAME_E.png, NAME_delta.png and the matrices\n"
    "                             NAME.csv, NAME_delta.csv, NAME_se.csv (DIR is created)\n"
    "  --target-rse R             stop when every detector's relative SE <= R\n"
    "  --target-delta-se S        stop when every detector's SE of delta (a fraction) <= S\n"
    "                             (with --target-rse: when both hold)\n"
    "  --time-limit SECONDS       stop after this time (within one batch)\n"
    "  --device D                 OpenCL device: index or name substring; 'all' or a\n"
    "                             comma list (0,1) for several devices at once\n"
    "  --generic                  OpenCL: the unspecialised kernel\n"
    "  --precision float|double   OpenCL arithmetic (double needs cl_khr_fp64)\n"
    "  --checkpoint FILE          save the run's state to FILE every few seconds and at\n"
    "                             its end (also when a signal stops it)\n"
    "  --checkpoint-every S       seconds between checkpoints (default 5)\n"
    "  --resume FILE              continue the run saved in FILE (its scene and options)\n"
    "  --components               the table also gives the direct, image-chain and\n"
    "                             diffuse-collision parts of E\n"
    "  --quiet                    no table on stdout\n"
    "Without SCENE.json the built-in scene (the paper's room) is used.\n"
    "Under mpirun (or srun) the ranks share the histories; rank 0 writes the results.\n";

static const char *usage_scene =
    "usage: polmc scene [SCENE.json] [--set PATH=VALUE]...\n"
    "  prints the scene as JSON with every default filled in (the scene a run uses);\n"
    "  without SCENE.json the built-in scene (the paper's room)\n";

static const char *usage_kernel_source =
    "usage: polmc kernel-source [SCENE.json] [--set PATH=VALUE]... [--generic]\n"
    "                           [--precision float|double] [--constant-limit BYTES]\n"
    "                           [--device-type gpu|cpu]\n"
    "  prints the complete OpenCL C source the engine would build for the scene\n"
    "  (generated prelude + kernel) on a device of that kind (default gpu) whose\n"
    "  constant memory holds BYTES (default 65536), without a device: for offline\n"
    "  compile checks\n";

static const char *usage_check =
    "usage: polmc check [SCENE.json] [options]\n"
    "  runs the OpenCL engine and the reference on the same histories and compares\n"
    "  them history by history; exit 1 if they disagree, 3 without an OpenCL device\n"
    "  --photons N                histories (default 10000, at most 1e8)\n"
    "  --seed S                   random stream (default 1)\n"
    "  --set PATH=VALUE           override a scene value\n"
    "  --device D                 OpenCL device: index or name substring\n"
    "  --generic                  the unspecialised kernel\n"
    "  --precision float|double   OpenCL arithmetic\n"
    "  --tolerance T              relative tolerance (default 1e-4)\n";

static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig)
{
    static const char msg[] =
        "\npolmc: stopping after the batch in flight; signal again to abort at once\n";
    if (stop_requested) {
        signal(sig, SIG_DFL);
        raise(sig);           /* a second signal aborts at once (delivered on return) */
        return;
    }
    stop_requested = 1;
    ssize_t ignored = write(STDERR_FILENO, msg, sizeof msg - 1);
    (void)ignored;
}

/* sigaction, not signal(): with strict POSIX, glibc's signal() resets the
 * handler on delivery (System V semantics). */
static void install_signal_handlers(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
#ifdef SA_RESTART
    sa.sa_flags = SA_RESTART;
#endif
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

static int fail(int code, const char *msg)
{
    /* under mpirun, before the run: agreed with the other ranks, said once by rank 0 */
    int agreed = polmc_mpi_agree(code, msg);
    if (agreed >= 0) return agreed;
    if (msg[0]) fprintf(stderr, "polmc: %s\n", msg);
    return code;
}

static int fail_with(const polmc_error *e) { return fail(e->code, e->message); }

/* Warnings and notes from the library: one line each on stderr. */
static void print_line(void *ctx, const char *line)
{
    fprintf((FILE *)ctx, "%s\n", line);
}

/* The progress line, redrawn: elapsed time (against --time-limit), histories
 * (against the count when one was asked for), the rate, the worst RSE
 * (against --target-rse), the worst SE of Δ (with --target-delta-se) and the
 * time left to whichever rule stops first. */
static void print_progress(void *ctx, const polmc_progress *p)
{
    FILE *f = ctx;
    if (p->final) {
        fprintf(f, "\n");
        return;
    }
    fprintf(f, "\r");
    if (p->time_limit > 0) fprintf(f, "%.1f/%.4g s, ", p->seconds, p->time_limit);
    else fprintf(f, "%.1f s, ", p->seconds);
    if (p->photons)
        fprintf(f, "%llu/%llu histories", (unsigned long long)p->histories,
                (unsigned long long)p->photons);
    else
        fprintf(f, "%llu histories", (unsigned long long)p->histories);
    fprintf(f, ", %.3g /s, worst RSE %.3g", p->rate, p->worst_rse);
    if (p->target_rse > 0) fprintf(f, " (target %.3g)", p->target_rse);
    if (p->target_delta_se > 0)
        fprintf(f, ", worst SE(delta) %.3g (target %.3g)", p->worst_delta_se, p->target_delta_se);
    if (p->checks_failing > 0)
        fprintf(f, ", SE target met, waiting for the checks (%d detector%s fail)",
                p->checks_failing, p->checks_failing == 1 ? "" : "s");
    else if (isfinite(p->eta))
        fprintf(f, ", ETA ~%.0f s", p->eta);
    fprintf(f, "   ");
}

/* Parses an unsigned integer option value; 0 on success. */
static int parse_u64(const char *opt, const char *v, uint64_t *out, char *err, size_t n)
{
    char *end;
    errno = 0;
    if (!v || *v == '-' || *v == '\0') {
        snprintf(err, n, "%s: expects a non-negative integer", opt);
        return -1;
    }
    double d = strtod(v, &end);  /* accepts 1e6 */
    if (errno || *end || d != floor(d) || d < 0 || d > 1.8e19) {
        snprintf(err, n, "%s: '%s' is not a non-negative integer", opt, v);
        return -1;
    }
    *out = (uint64_t)d;
    return 0;
}

/* --photons: one rule, one message — a whole number from 1 to MAX_PHOTONS
 * (1e6 and 1e+06 welcome). */
static int parse_photons(const char *opt, const char *v, uint64_t *out, char *err, size_t n)
{
    char *end;
    errno = 0;
    if (!v) {
        snprintf(err, n, "%s: missing value", opt);
        return -1;
    }
    double d = *v && *v != '-' && *v != ' ' ? strtod(v, &end) : -1;  /* accepts 1e6 */
    if (!*v || *v == '-' || *v == ' ' || errno || *end || d != floor(d) || d < 1 || d > (double)MAX_PHOTONS) {
        snprintf(err, n, "%s: '%s' must be a whole number of histories from 1 to 1e14 (for longer runs: "
                         "--target-rse or --time-limit)", opt, v);
        return -1;
    }
    *out = (uint64_t)d;
    return 0;
}

/* The option nearest to o (at most two edits away), or NULL: for "did you mean". */
static const char *nearest_option(const char *o)
{
    static const char *const opts[] = { "--engine", "--photons", "--seed", "--set", "--json", "--csv",
                                        "--faces-csv", "--convergence", "--plot", "--target-rse",
                                        "--target-delta-se", "--time-limit", "--device", "--engine-option",
                                        "--precision", "--checkpoint", "--resume", "--checkpoint-every",
                                        "--generic", "--quiet", "--components", "--help" };
    const char *best = NULL;
    int bd = 3;
    for (size_t i = 0; i < sizeof opts / sizeof *opts; i++) {
        /* Levenshtein distance, two rows (options are short) */
        size_t la = strlen(o), lb = strlen(opts[i]);
        if (la > 40) return NULL;
        int prev[48], cur[48];
        for (size_t j = 0; j <= lb; j++) prev[j] = (int)j;
        for (size_t a = 1; a <= la; a++) {
            cur[0] = (int)a;
            for (size_t b = 1; b <= lb; b++) {
                int c = prev[b - 1] + (o[a - 1] != opts[i][b - 1]);
                if (prev[b] + 1 < c) c = prev[b] + 1;
                if (cur[b - 1] + 1 < c) c = cur[b - 1] + 1;
                cur[b] = c;
            }
            memcpy(prev, cur, (lb + 1) * sizeof *cur);
        }
        if (prev[lb] < bd) bd = prev[lb], best = opts[i];
    }
    return best;
}

static int parse_pos_double(const char *opt, const char *v, double *out, char *err, size_t n)
{
    char *end;
    if (!v) {
        snprintf(err, n, "%s: expects a number", opt);
        return -1;
    }
    double d = strtod(v, &end);
    if (*end || !(d > 0) || !isfinite(d)) {
        snprintf(err, n, "%s: '%s' must be a positive number", opt, v);
        return -1;
    }
    *out = d;
    return 0;
}

typedef struct {
    const char *scene_file;
    const char *engine;
    const char *json, *csv, *faces_csv, *convergence, *plot;
    const char *sets[256];
    int nsets;
    uint64_t photons, seed;
    double time_limit, target_rse, target_delta_se;
    const char *device;
    const char *engine_options[64];   /* --engine-option NAME=VALUE, in order */
    int nengine_options;
    int generic;
    const char *precision;
    int quiet, components;
    const char *checkpoint, *resume;   /* host/scale/checkpoint.h */
    int photons_given, seed_given;
    double checkpoint_every;
} run_args;

static int is_stdout(const char *path) { return path && !strcmp(path, "-"); }

static int parse_run_args(int argc, char **argv, run_args *a, char *err, size_t n)
{
    memset(a, 0, sizeof *a);
    a->photons = 0;   /* 0: not given (see below) */
    a->seed = 1;
    a->checkpoint_every = 5;
    int photons_given = 0;
    for (int i = 1; i < argc; i++) {
        const char *o = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = 1;
        if (!strcmp(o, "--engine")) a->engine = v;
        else if (!strcmp(o, "--photons")) {
            if (parse_photons(o, v, &a->photons, err, n)) return -1;
            photons_given = 1;
            a->photons_given = 1;
        }
        else if (!strcmp(o, "--seed")) {
            if (polmc_parse_seed(o, v, &a->seed, err, n)) return -1;
            a->seed_given = 1;
        }
        else if (!strcmp(o, "--set")) {
            if (a->nsets == 256) { snprintf(err, n, "--set: at most 256"); return -1; }
            a->sets[a->nsets++] = v;
        }
        else if (!strcmp(o, "--json")) a->json = v;
        else if (!strcmp(o, "--csv")) a->csv = v;
        else if (!strcmp(o, "--faces-csv")) a->faces_csv = v;
        else if (!strcmp(o, "--convergence")) a->convergence = v;
        else if (!strcmp(o, "--plot")) a->plot = v;
        else if (!strcmp(o, "--target-rse")) { if (parse_pos_double(o, v, &a->target_rse, err, n)) return -1; }
        else if (!strcmp(o, "--target-delta-se")) {
            if (parse_pos_double(o, v, &a->target_delta_se, err, n)) return -1;
        }
        else if (!strcmp(o, "--time-limit")) { if (parse_pos_double(o, v, &a->time_limit, err, n)) return -1; }
        else if (!strcmp(o, "--device")) a->device = v;
        else if (!strcmp(o, "--engine-option")) {   /* for developers: docs/ENVIRONMENT.md */
            if (a->nengine_options == 64) { snprintf(err, n, "--engine-option: at most 64"); return -1; }
            if (v) a->engine_options[a->nengine_options++] = v;
        }
        else if (!strcmp(o, "--precision")) a->precision = v;
        else if (!strcmp(o, "--checkpoint")) a->checkpoint = v;
        else if (!strcmp(o, "--resume")) a->resume = v;
        else if (!strcmp(o, "--checkpoint-every")) { if (parse_pos_double(o, v, &a->checkpoint_every, err, n)) return -1; }
        else if (!strcmp(o, "--generic")) { a->generic = 1; takes = 0; }
        else if (!strcmp(o, "--quiet")) { a->quiet = 1; takes = 0; }
        else if (!strcmp(o, "--components")) { a->components = 1; takes = 0; }
        else if (o[0] == '-' && o[1] == '-') {
            const char *near = nearest_option(o);
            if (near) snprintf(err, n, "%s: unknown option; did you mean %s? (see polmc --help)", o, near);
            else snprintf(err, n, "%s: unknown option (see polmc --help)", o);
            return -1;
        }
        else if (!a->scene_file) { a->scene_file = o; takes = 0; }
        else { snprintf(err, n, "%s: unexpected argument (one scene file at most)", o); return -1; }
        if (takes) {
            if (!v) { snprintf(err, n, "%s: missing value", o); return -1; }
            i++;
        }
    }
    /* Without --photons a run has 1e5 histories, or, when a stopping rule
     * is given, runs until that rule stops it. */
    if (!photons_given)
        a->photons = (a->target_rse > 0 || a->target_delta_se > 0 || a->time_limit > 0)
                         ? MAX_PHOTONS : 100000;
    if (a->photons > MAX_PHOTONS) {
        snprintf(err, n, "--photons: %llu is absurd (at most 1e14); use --target-rse or --time-limit",
                 (unsigned long long)a->photons);
        return -1;
    }
    {
        const char *names[4] = { "--json", "--csv", "--convergence", "--faces-csv" };
        const char *paths[4] = { a->json, a->csv, a->convergence, a->faces_csv };
        for (int i = 0; i < 4; i++)
            for (int k = 0; k < i; k++)
                if (is_stdout(paths[i]) && is_stdout(paths[k])) {
                    snprintf(err, n, "%s: '-' (standard output) is already taken by %s", names[i],
                             names[k]);
                    return -1;
                }
    }
    if (a->engine && strcmp(a->engine, "reference") && strcmp(a->engine, "opencl")) {
        snprintf(err, n, "--engine: '%s' is not one of reference, opencl", a->engine);
        return -1;
    }
    if (a->precision && strcmp(a->precision, "double") && strcmp(a->precision, "float")) {
        snprintf(err, n, "--precision: '%s' is not one of float, double", a->precision);
        return -1;
    }
    /* the reference engine is serial double precision on the host: the
     * OpenCL options would be silently ignored */
    if (a->engine && !strcmp(a->engine, "reference")) {
        const char *opt = a->device ? "--device" : a->generic ? "--generic"
                        : a->precision && !strcmp(a->precision, "float") ? "--precision float"
                        : a->nengine_options ? "--engine-option" : NULL;
        if (opt) {
            snprintf(err, n, "%s: an OpenCL option; the reference engine runs serially in double on the host "
                             "CPU (leave it out, or use --engine opencl)", opt);
            return -1;
        }
    }
    return 0;
}

/* The scene: a file or the built-in one, with the --set edits applied. */
static polmc_scene_doc *load_scene(const char *file, const char *const *sets, int nsets,
                                   polmc_error *e)
{
    polmc_scene_doc *doc = file ? polmc_scene_doc_read(file, e) : polmc_scene_doc_builtin(e);
    if (!doc) return NULL;
    for (int i = 0; i < nsets; i++)
        if (polmc_scene_doc_set(doc, sets[i], e) != 0) {
            polmc_scene_doc_free(doc);
            return NULL;
        }
    return doc;
}

static int write_text(const char *path, char *text)
{
    polmc_error e;
    if (!text) {
        e.code = EXIT_INPUT;
        snprintf(e.message, sizeof e.message, "%s: out of memory", path);
    }
    int bad = !text || polmc_write_text(path, text, &e) != 0;
    polmc_free(text);
    return bad ? fail_with(&e) : 0;
}

static int write_outputs(const run_args *a, const polmc_result *r)
{
    int rc;
    if (a->json && (rc = write_text(a->json, polmc_result_json(r)))) return rc;
    if (a->csv && (rc = write_text(a->csv, polmc_result_csv(r)))) return rc;
    if (a->faces_csv && (rc = write_text(a->faces_csv, polmc_result_faces_csv(r)))) return rc;
    if (a->plot) {
        char label[80] = "built-in scene";
        if (a->scene_file) {   /* the file's name without its folder and ".json" */
            const char *b = strrchr(a->scene_file, '/');
            b = b ? b + 1 : a->scene_file;
            size_t n = strlen(b);
            if (n > 5 && !strcmp(b + n - 5, ".json")) n -= 5;
            snprintf(label, sizeof label, "%.*s", (int)(n < 64 ? n : 64), b);
        }
        polmc_error e;
        if (polmc_result_plot(r, a->plot, label, &e) != 0) return fail_with(&e);
    }
    return 0;
}

static int uses_stdout(const run_args *a)
{
    return is_stdout(a->json) || is_stdout(a->csv) || is_stdout(a->convergence) ||
           is_stdout(a->faces_csv);
}

static int cmd_run(int argc, char **argv)
{
    char err[1024];
    run_args a;
    /* under mpirun every rank gets here; rank 0 alone speaks and writes */
    int root = polmc_mpi_start() == 0;
    if (parse_run_args(argc, argv, &a, err, sizeof err) != 0) return fail(EXIT_INPUT, err);
    polmc_error e;
    /* --resume FILE alone continues the run: what is not given comes from
     * the checkpoint; what is given must match it (checked on opening) */
    polmc_checkpoint_info ck;
    memset(&ck, 0, sizeof ck);
    if (a.resume) {
        if (polmc_checkpoint_read_info(a.resume, &ck, &e) != 0) return fail_with(&e);
        int ruled = a.target_rse > 0 || a.target_delta_se > 0 || a.time_limit > 0;
        if (!a.photons_given) {
            if (ck.photons >= MAX_PHOTONS && !ruled) {
                polmc_free(ck.scene_json);
                snprintf(err, sizeof err, "--resume %s: the run was stopped by a rule (--target-rse, "
                                          "--target-delta-se or --time-limit): give one again", a.resume);
                return fail(EXIT_INPUT, err);
            }
            a.photons = ck.photons;
        }
        if (!a.seed_given) a.seed = ck.seed;
        if (!a.engine) a.engine = ck.engine;
        if (!a.precision) a.precision = ck.precision;
        if (!a.generic) a.generic = ck.generic;
    }
    polmc_scene_doc *doc = a.resume && !a.scene_file && a.nsets == 0
                               ? polmc_scene_doc_parse(ck.scene_json, strlen(ck.scene_json), "the checkpoint's scene", &e)
                               : load_scene(a.scene_file, a.sets, a.nsets, &e);
    polmc_free(ck.scene_json);
    ck.scene_json = NULL;
    if (!doc) return fail_with(&e);
    int rc = 0;
    FILE *conv = NULL;
    polmc_result *r = NULL;
    /* the scene is validated before anything is opened */
    if (polmc_scene_doc_check(doc, &e) != 0) {
        rc = fail_with(&e);
        goto done;
    }
    /* Output paths are checked before the run, so an hour of work is not lost to a typo. */
    if (root && ((a.json && polmc_check_output(a.json, &e)) ||
                 (a.csv && polmc_check_output(a.csv, &e)) ||
                 (a.faces_csv && polmc_check_output(a.faces_csv, &e)) ||
                 (a.convergence && polmc_check_output(a.convergence, &e)) ||
                 (a.checkpoint && polmc_check_output(a.checkpoint, &e)) ||
                 (a.plot && polmc_scene_doc_check_plot(doc, a.plot, &e)))) {
        rc = fail_with(&e);
        goto done;
    }
    /* two outputs into one file: the second would overwrite the first */
    if (root) {
        const char *names[5] = { "--json", "--csv", "--faces-csv", "--convergence", "--checkpoint" };
        const char *paths[5] = { a.json, a.csv, a.faces_csv, a.convergence, a.checkpoint };
        for (int i = 0; i < 5 && rc == 0; i++)
            for (int k = 0; k < i && rc == 0; k++)
                if (polmc_same_output(paths[i], paths[k])) {
                    snprintf(err, sizeof err, "%s: '%s' is the same file as %s ('%s')", names[i], paths[i],
                             names[k], paths[k]);
                    rc = fail(EXIT_INPUT, err);
                }
        if (rc) goto done;
    }
    if (!root) {
        /* rank 0 writes every output */
    } else if (a.convergence && !strcmp(a.convergence, "-")) {
        conv = stdout;
    } else if (a.convergence && !(conv = fopen(a.convergence, "w"))) {
        snprintf(err, sizeof err, "%s: cannot write: %s", a.convergence, strerror(errno));
        rc = fail(EXIT_INPUT, err);
        goto done;
    }
    /* From here on a signal is remembered, also during a long kernel build
     * (a background job of a shell would otherwise ignore SIGINT until then);
     * the run then stops before its first batch and reports 0 histories. */
    if (root) install_signal_handlers();   /* the other ranks ignore signals */
    polmc_run_options o;
    polmc_run_options_init(&o);
    o.engine = a.engine;
    o.device = a.device;
    o.engine_options = a.engine_options;
    o.n_engine_options = (size_t)a.nengine_options;
    o.generic = a.generic;
    o.precision = a.precision;
    o.photons = a.photons;
    o.seed = a.seed;
    o.target_rse = a.target_rse;
    o.target_delta_se = a.target_delta_se;
    o.time_limit = a.time_limit;
    o.checkpoint = a.checkpoint;
    o.resume = a.resume;
    o.checkpoint_every = a.checkpoint_every;
    o.convergence = conv;
    o.cancel = &stop_requested;
    if (isatty(STDERR_FILENO)) o.progress = print_progress, o.progress_ctx = stderr;
    o.message = print_line;
    o.message_ctx = stderr;
    o.mpi = 1;
    r = polmc_run_scene(doc, &o, &e);
    if (!r) {   /* an MPI worker ends here too, with code 0 when all went well */
        rc = fail_with(&e);
        goto done;
    }
    /* after the run (a failure before it is its one line alone) */
    if (a.quiet && !a.json && !a.csv && !a.faces_csv && !a.convergence && !a.plot)
        fprintf(stderr, "polmc: warning: --quiet without --json, --csv, --faces-csv, "
                        "--convergence or --plot: the results are not printed or written "
                        "anywhere\n");
    /* With an output on standard output ("-"), the table goes to stderr. */
    if (!a.quiet) {
        char *table = polmc_result_table(r, a.components);
        if (table) fputs(table, uses_stdout(&a) ? stderr : stdout);
        polmc_free(table);
    }
    polmc_result_warnings(r, print_line, stderr);
    rc = write_outputs(&a, r);
    const polmc_run_summary *sum = polmc_result_summary(r);
    if (rc == 0 && sum->partial) {
        fprintf(stderr, "polmc: interrupted after %llu histories; results are partial\n",
                (unsigned long long)sum->photons);
        rc = EXIT_INTERRUPTED;
    }
    if (rc == 0 && sum->truncated_histories > 0)
        fprintf(stderr, "polmc: warning: %llu histories hit estimator.max_events\n",
                (unsigned long long)sum->truncated_histories);
done:
    polmc_result_free(r);
    if (conv && conv != stdout) fclose(conv);
    polmc_scene_doc_free(doc);
    return rc;
}

static int cmd_scene(int argc, char **argv)
{
    char err[1024];
    const char *file = NULL;
    const char *sets[256];
    int nsets = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--set") && i + 1 < argc && nsets < 256) sets[nsets++] = argv[++i];
        else if (argv[i][0] != '-' && !file) file = argv[i];
        else {
            snprintf(err, sizeof err, "%s: unexpected argument for 'scene'", argv[i]);
            return fail(EXIT_INPUT, err);
        }
    }
    polmc_error e;
    polmc_scene_doc *doc = load_scene(file, sets, nsets, &e);
    if (!doc) return fail_with(&e);
    int rc = 0;
    char *text = polmc_scene_doc_json(doc, 1, &e);
    if (!text) {
        rc = fail_with(&e);
    } else {
        polmc_scene_doc_warnings(doc, print_line, stderr);
        puts(text);
    }
    polmc_free(text);
    polmc_scene_doc_free(doc);
    return rc;
}

/* Hidden (not in polmc --help; `polmc kernel-source --help` gives its own):
 * `polmc kernel-source [SCENE.json] [--set P=V]...
 * [--generic] [--precision float|double] [--constant-limit BYTES]
 * [--device-type gpu|cpu]` prints the complete OpenCL C source the engine
 * would build for the scene (generated prelude + embedded kernel) on a device
 * of that kind (default gpu: what the portability check compiles for)
 * without a device, for offline compile checks (tests/engine/portability.sh). */
static int cmd_kernel_source(int argc, char **argv)
{
    char err[1024];
    const char *file = NULL;
    const char *sets[256];
    int nsets = 0;
    int generic = 0, double_precision = 0;
    uint64_t climit = 0;
    int gpu = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--set") || !strcmp(a, "--precision") || !strcmp(a, "--constant-limit") ||
            !strcmp(a, "--device-type")) {
            if (!v) {
                snprintf(err, sizeof err, "%s: missing value", a);
                return fail(EXIT_INPUT, err);
            }
            i++;
            if (!strcmp(a, "--set")) {
                if (nsets == 256) return fail(EXIT_INPUT, "--set: at most 256");
                sets[nsets++] = v;
            } else if (!strcmp(a, "--precision")) {
                if (!strcmp(v, "double")) double_precision = 1;
                else if (strcmp(v, "float")) {
                    snprintf(err, sizeof err, "--precision: '%s' is not one of float, double", v);
                    return fail(EXIT_INPUT, err);
                }
            } else if (!strcmp(a, "--device-type")) {
                if (!strcmp(v, "gpu") || !strcmp(v, "cpu")) gpu = !strcmp(v, "gpu");
                else {
                    snprintf(err, sizeof err, "--device-type: '%s' is not one of gpu, cpu", v);
                    return fail(EXIT_INPUT, err);
                }
            } else if (parse_u64(a, v, &climit, err, sizeof err) != 0) {
                return fail(EXIT_INPUT, err);
            }
        } else if (!strcmp(a, "--generic")) {
            generic = 1;
        } else if (a[0] != '-' && !file) {
            file = a;
        } else {
            snprintf(err, sizeof err, "%s: unexpected argument for 'kernel-source'", a);
            return fail(EXIT_INPUT, err);
        }
    }
    polmc_error e;
    polmc_scene_doc *doc = load_scene(file, sets, nsets, &e);
    if (!doc) return fail_with(&e);
    int rc = 0;
    char *src = polmc_scene_doc_kernel_source(doc, generic, double_precision, (size_t)climit, gpu, &e);
    if (!src) rc = fail(e.code == EXIT_INPUT ? EXIT_INPUT : EXIT_RUN, e.message);
    else if (fputs(src, stdout) == EOF || fflush(stdout) != 0) rc = fail(EXIT_INPUT, "stdout: write failed");
    polmc_free(src);
    polmc_scene_doc_free(doc);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fputs(usage, stderr);
        return EXIT_INPUT;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) {
        fputs(usage, stdout);
        return 0;
    }
    if (!strcmp(cmd, "--version")) {
        printf("polmc %s (commit %s)\n", polmc_version(), polmc_commit());
        return 0;
    }
    /* polmc COMMAND --help (or -h) anywhere after the command: its usage */
    for (int i = 2; i < argc; i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            if (!strcmp(cmd, "run")) fputs(usage, stdout);
            else if (!strcmp(cmd, "scene")) fputs(usage_scene, stdout);
            else if (!strcmp(cmd, "check")) fputs(usage_check, stdout);
            else if (!strcmp(cmd, "kernel-source")) fputs(usage_kernel_source, stdout);
            else if (!strcmp(cmd, "devices"))
                fputs("usage: polmc devices\n"
                      "  lists the OpenCL platforms and devices polmc can run on (--device takes an\n"
                      "  index or a part of a name); exit 3 when there is none\n", stdout);
            else break;
            return 0;
        }
    if (!strcmp(cmd, "run") && polmc_cmd_analog_requested(argc - 1, argv + 1))
        return polmc_cmd_analog(argc - 1, argv + 1);
    if (!strcmp(cmd, "run")) {
        int rc = cmd_run(argc - 1, argv + 1);
        polmc_mpi_stop();
        return rc;
    }
    if (!strcmp(cmd, "scene")) return cmd_scene(argc - 1, argv + 1);
    if (!strcmp(cmd, "check")) return polmc_cmd_check(argc - 1, argv + 1);
    if (!strcmp(cmd, "kernel-source")) return cmd_kernel_source(argc - 1, argv + 1);
    if (!strcmp(cmd, "devices")) {
        int n = 0;
        char *text = polmc_devices_text(&n);
        if (text) fputs(text, stdout);
        polmc_free(text);
        return n > 0 ? 0 : EXIT_DEVICE;
    }
    fprintf(stderr, "polmc: '%s' is not a command (run, scene, check, devices, --help)\n", cmd);
    return EXIT_INPUT;
}
