/* Interrupted runs: test_sigint POLMC WORKDIR
 *
 * 1. SIGINT, then 2. SIGTERM, to `polmc run --engine reference` in the
 *    middle of a long run: it must finish the batch in flight, exit 130,
 *    say how many histories it completed, and write valid JSON (and CSV)
 *    marked "partial": true with finite results for exactly those histories;
 *    no temporary file may be left.
 * 3. Two signals: a scene whose first batch takes a minute (image chains of
 *    order 40 at a = 1); after the first SIGINT has been acknowledged on
 *    stderr, a second one must kill polmc at once (by the signal), before
 *    any output file exists.
 * 4. With an OpenCL device: SIGINT while the kernel is being built (PoCL's
 *    cache off): exit 130 and valid partial JSON (0 histories if the signal
 *    came before the first batch).  Skipped, and said so, without a device.
 * Timings are printed; the bounds are loose because CI machines are shared.
 */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include "check.h"
#include "scene/scene_json.h"

static const char *polmc, *workdir;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sleep_s(double s)
{
    struct timespec ts = { (time_t)s, (long)((s - (double)(time_t)s) * 1e9) };
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {}
}

typedef struct {
    pid_t pid;
    int err_fd;      /* the child's stderr, non-blocking */
    char err[8192];  /* what it wrote so far */
    size_t nerr;
} child;

static const char *child_env;  /* a variable set to "0" for the next child, or NULL */

static int start(child *c, char *const argv[])
{
    int fds[2];
    memset(c, 0, sizeof *c);
    if (pipe(fds) != 0) return -1;
    c->pid = fork();
    if (c->pid < 0) return -1;
    if (c->pid == 0) {
        int devnull = open("/dev/null", O_WRONLY);
        dup2(devnull, STDOUT_FILENO);
        dup2(fds[1], STDERR_FILENO);
        close(fds[0]);
        close(fds[1]);
        /* a shell may have started us with SIGINT ignored; polmc installs its
         * own handler anyway, but start from the defaults */
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        if (child_env) {
            /* PoCL without its cache builds in CACHE_DIR/uncached, shared by
             * every such process of the user: a private one, so that another
             * suite running at the same time cannot rename under us */
            char dir[700];
            snprintf(dir, sizeof dir, "%s/pocl-cache", workdir);
            mkdir(dir, 0700);
            setenv(child_env, "0", 1);
            setenv("POCL_CACHE_DIR", dir, 1);
        }
        execv(argv[0], argv);
        _exit(127);
    }
    close(fds[1]);
    c->err_fd = fds[0];
    fcntl(c->err_fd, F_SETFL, O_NONBLOCK);
    return 0;
}

/* Reads what is available on the child's stderr, waiting up to timeout s. */
static void drain(child *c, double timeout)
{
    struct pollfd p = { c->err_fd, POLLIN, 0 };
    if (poll(&p, 1, (int)(timeout * 1000)) <= 0) return;
    for (;;) {
        ssize_t n = read(c->err_fd, c->err + c->nerr, sizeof c->err - 1 - c->nerr);
        if (n <= 0) break;
        c->nerr += (size_t)n;
    }
    c->err[c->nerr] = '\0';
}

/* Waits for stderr to contain text; 0 when it does within timeout s. */
static int wait_for_text(child *c, const char *text, double timeout)
{
    double t0 = now();
    while (!strstr(c->err, text)) {
        if (now() - t0 > timeout) return -1;
        drain(c, 0.05);
    }
    return 0;
}

/* Waits for the child to end; the wait status, or -1 after timeout s (then it is killed). */
static int wait_exit(child *c, double timeout)
{
    double t0 = now();
    int status;
    for (;;) {
        pid_t r = waitpid(c->pid, &status, WNOHANG);
        if (r == c->pid) break;
        if (now() - t0 > timeout) {
            kill(c->pid, SIGKILL);
            waitpid(c->pid, &status, 0);
            status = -1;
            break;
        }
        drain(c, 0.01);
    }
    drain(c, 0);
    close(c->err_fd);
    return status;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* Lines that are not '#' comments (the CSV's run metadata). */
static int count_lines(const char *path)
{
    FILE *f = fopen(path, "r");
    int n = 0, ch, start = 1, comment = 0;
    if (!f) return -1;
    while ((ch = fgetc(f)) != EOF) {
        if (start) comment = ch == '#';
        start = ch == '\n';
        n += start && !comment;
    }
    fclose(f);
    return n;
}

/* One graceful interruption by sig after `after` seconds. */
static void graceful(int sig, const char *tag, double after)
{
    char json[512], csv[512], tmp[600];
    snprintf(json, sizeof json, "%s/%s.json", workdir, tag);
    snprintf(csv, sizeof csv, "%s/%s.csv", workdir, tag);
    remove(json);
    remove(csv);
    char *argv[] = { (char *)polmc, "run", "--engine", "reference", "--photons", "100000000",
                     "--seed", "7", "--json", json, "--csv", csv, "--quiet", NULL };
    child c;
    if (start(&c, argv) != 0) {
        CHECK(0, "%s: cannot start %s", tag, polmc);
        return;
    }
    sleep_s(after);
    double t0 = now();
    kill(c.pid, sig);
    int status = wait_exit(&c, 60);
    double latency = now() - t0;
    printf("%s: exit after %.3f s; stderr:\n%s\n", tag, latency, c.err);
    CHECK(status != -1, "%s: polmc did not stop within 60 s of the signal", tag);
    CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 130, "%s: exit status %d, expected 130",
          tag, WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status));
    CHECK(latency < 10, "%s: %.1f s from the signal to the exit (one batch is ~0.25 s)", tag,
          latency);
    CHECK(strstr(c.err, "stopping after the batch in flight") != NULL,
          "%s: the signal is not acknowledged on stderr", tag);
    /* 1e8 histories at a few thousand per second: the cost is said up front */
    CHECK(strstr(c.err, "polmc: note: at ") && strstr(c.err, "100000000 histories take ~"),
          "%s: no note of the cost of 1e8 histories", tag);
    unsigned long long done = 0;
    const char *m = strstr(c.err, "interrupted after ");
    CHECK(m && sscanf(m, "interrupted after %llu histories", &done) == 1,
          "%s: no 'interrupted after N histories' on stderr", tag);
    CHECK(done > 0 && done < 100000000ULL, "%s: %llu histories completed", tag, done);

    char err[512];
    cJSON *root = polmc_scene_read_file(json, err, sizeof err);
    CHECK(root != NULL, "%s: the JSON output is not valid: %s", tag, err);
    if (root) {
        const cJSON *partial = cJSON_GetObjectItem(root, "partial");
        const cJSON *photons = cJSON_GetObjectItem(root, "photons");
        const cJSON *dets = cJSON_GetObjectItem(root, "detectors");
        CHECK(cJSON_IsTrue(partial), "%s: \"partial\" is not true", tag);
        const cJSON *why = cJSON_GetObjectItem(root, "stop_reason");
        CHECK(cJSON_IsString(why) && !strcmp(why->valuestring, "interrupted"),
              "%s: \"stop_reason\" is not \"interrupted\"", tag);
        CHECK(cJSON_IsNumber(photons) && photons->valuedouble == (double)done,
              "%s: \"photons\" is not the %llu histories completed", tag, done);
        CHECK(cJSON_GetArraySize(dets) == 9, "%s: %d detectors", tag, cJSON_GetArraySize(dets));
        const cJSON *d;
        cJSON_ArrayForEach(d, dets) {
            const cJSON *e = cJSON_GetObjectItem(d, "E_pol"), *se = cJSON_GetObjectItem(d, "E_pol_se");
            CHECK(cJSON_IsNumber(e) && e->valuedouble > 0 && cJSON_IsNumber(se) &&
                      se->valuedouble > 0 && se->valuedouble < e->valuedouble,
                  "%s: detector results are not finite and positive", tag);
        }
        const cJSON *abs = cJSON_GetObjectItem(root, "absorbed_total");
        const cJSON *abs_se = cJSON_GetObjectItem(root, "absorbed_total_se");
        CHECK(cJSON_IsNumber(abs) && cJSON_IsNumber(abs_se) &&
                  fabs(abs->valuedouble - 1) < 5 * abs_se->valuedouble + 1e-9,
              "%s: absorbed_total is not the flux within 5 SE", tag);
        printf("%s: %llu histories, partial JSON valid, E_pol[x0.5] = %.5f\n", tag, done,
               cJSON_GetObjectItem(cJSON_GetArrayItem(dets, 4), "E_pol")->valuedouble);
        cJSON_Delete(root);
    }
    CHECK(count_lines(csv) == 10, "%s: the CSV has %d lines, expected 10", tag, count_lines(csv));
    snprintf(tmp, sizeof tmp, "%s.tmp", json);
    CHECK(!exists(tmp), "%s: %s left behind", tag, tmp);
    snprintf(tmp, sizeof tmp, "%s.tmp", csv);
    CHECK(!exists(tmp), "%s: %s left behind", tag, tmp);
}

/* A second signal aborts at once. */
static void twice(void)
{
    char json[512], tmp[600];
    snprintf(json, sizeof json, "%s/twice.json", workdir);
    remove(json);
    char *argv[] = { (char *)polmc, "run", "--engine", "reference", "--photons", "1000000",
                     "--set", "estimator.image_order=40",
                     "--set", "materials.paper.specular_fraction=1",
                     "--json", json, "--quiet", NULL };
    child c;
    if (start(&c, argv) != 0) {
        CHECK(0, "twice: cannot start %s", polmc);
        return;
    }
    sleep_s(0.5);
    kill(c.pid, SIGINT);
    CHECK(wait_for_text(&c, "stopping after the batch in flight", 20) == 0,
          "twice: the first SIGINT was not acknowledged");
    double t0 = now();
    kill(c.pid, SIGINT);
    int status = wait_exit(&c, 20);
    double latency = now() - t0;
    printf("twice: killed %.3f s after the second SIGINT; stderr:\n%s\n", latency, c.err);
    CHECK(status != -1 && WIFSIGNALED(status) && WTERMSIG(status) == SIGINT,
          "twice: not killed by the second SIGINT (status %d)", status);
    CHECK(latency < 2, "twice: %.2f s from the second signal to the end", latency);
    CHECK(!strstr(c.err, "interrupted after"), "twice: it went on to write partial results");
    CHECK(!exists(json), "twice: an output file was written");
    snprintf(tmp, sizeof tmp, "%s.tmp", json);
    CHECK(!exists(tmp), "twice: %s left behind", tmp);
}

/* SIGINT during the OpenCL kernel build. */
static void during_build(void)
{
    char json[512], tmp[600];
    snprintf(json, sizeof json, "%s/build.json", workdir);
    remove(json);
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "'%s' devices >/dev/null 2>&1", polmc);
    if (system(cmd) != 0) {
        printf("during_build: SKIPPED (no OpenCL device)\n");
        return;
    }
    char *argv[] = { (char *)polmc, "run", "--engine", "opencl", "--photons", "100000000",
                     "--json", json, "--quiet", NULL };
    child c;
    child_env = "POCL_KERNEL_CACHE";
    int started = start(&c, argv);
    child_env = NULL;
    if (started != 0) {
        CHECK(0, "during_build: cannot start %s", polmc);
        return;
    }
    sleep_s(0.3);
    kill(c.pid, SIGINT);
    int status = wait_exit(&c, 120);
    printf("during_build: stderr:\n%s\n", c.err);
    CHECK(status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 130,
          "during_build: status %d, expected exit 130", status);
    char err[512];
    cJSON *root = polmc_scene_read_file(json, err, sizeof err);
    CHECK(root != NULL, "during_build: the JSON output is not valid: %s", err);
    if (root) {
        const cJSON *photons = cJSON_GetObjectItem(root, "photons");
        CHECK(cJSON_IsTrue(cJSON_GetObjectItem(root, "partial")), "during_build: not partial");
        CHECK(cJSON_IsNumber(photons), "during_build: no photons");
        CHECK(cJSON_GetArraySize(cJSON_GetObjectItem(root, "detectors")) == 9,
              "during_build: detectors missing");
        if (cJSON_IsNumber(photons))
            printf("during_build: %.0f histories before the stop\n", photons->valuedouble);
        cJSON_Delete(root);
    }
    snprintf(tmp, sizeof tmp, "%s.tmp", json);
    CHECK(!exists(tmp), "during_build: %s left behind", tmp);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: test_sigint POLMC WORKDIR\n");
        return 2;
    }
    polmc = argv[1];
    workdir = argv[2];
    mkdir(workdir, 0777);
    graceful(SIGINT, "sigint", 1.5);
    graceful(SIGTERM, "sigterm", 1.0);
    twice();
    during_build();
    return check_finish("test_sigint");
}
