/* MPI ranks; see mpi_run.h. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include "scale/mpi_run.h"

#ifndef POLMC_HAVE_MPI

void polmc_mpi_begin(int *argc, char ***argv) { (void)argc, (void)argv; }
int polmc_mpi_active(void) { return 0; }
int polmc_mpi_rank(void) { return 0; }
int polmc_mpi_size(void) { return 1; }
void polmc_mpi_finish(void) {}
int polmc_mpi_startup(int code, const char *msg, uint64_t fingerprint)
{
    (void)msg, (void)fingerprint;
    return code;
}
int polmc_mpi_startup_pending(void) { return 0; }
polmc_xengine polmc_mpi_engine(const polmc_xengine *inner) { return *inner; }
void polmc_mpi_end(void) {}
int polmc_mpi_serve(const polmc_xengine *inner)
{
    (void)inner;
    return 1;
}

#else

#include <mpi.h>
#include "polmc/groups.h"
#include "util/clock.h"

#define MSG 512
enum { CMD_RUN = 1, CMD_END = 2, CMD_FAIL = 3 };

static int active, pending, rank, size, ended;
static const polmc_xengine *inner_x;   /* rank 0's engine under the MPI one */
static int64_t *buf, *sum;             /* [1 + words]: failures, then the state */

/* POLMC_TEST_MPI_FAIL=RANK:FIRST[:exit] (tests only): rank RANK fails the
 * first batch that starts at history FIRST or later, with an error, or by
 * exiting at once as a crashed process would. */
static int fail_rank = -1, fail_exit;
static uint64_t fail_first;

static struct {
    uint64_t steps, histories;
    double compute, wait, reduce, add;
} stats;

void polmc_mpi_begin(int *argc, char ***argv)
{
    /* Open MPI's mpirun, PMI/PMIx (MPICH's hydra, Slurm's srun) */
    static const char *vars[] = { "OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK" };
    int launched = 0;
    for (size_t i = 0; i < sizeof vars / sizeof *vars; i++) launched |= getenv(vars[i]) != NULL;
    if (!launched || active) return;
    MPI_Init(argc, argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    active = pending = 1;
    /* rank 0 decides when to stop (mpirun passes a SIGINT on as SIGTERM to
     * every rank, srun a SIGTERM): the others finish every batch they are
     * given, from the start, kernel builds included */
    if (rank > 0) {
        signal(SIGINT, SIG_IGN);
        signal(SIGTERM, SIG_IGN);
    }
    const char *f = getenv("POLMC_TEST_MPI_FAIL");
    if (f && *f) {
        unsigned long long first = 0;
        char mode[8] = "";
        if (sscanf(f, "%d:%llu:%7s", &fail_rank, &first, mode) >= 2) {
            fail_first = first;
            fail_exit = !strcmp(mode, "exit");
        } else {
            fail_rank = -1;
        }
    }
}

int polmc_mpi_active(void) { return active; }
int polmc_mpi_rank(void) { return rank; }
int polmc_mpi_size(void) { return active ? size : 1; }
int polmc_mpi_startup_pending(void) { return pending; }

void polmc_mpi_finish(void)
{
    if (!active) return;
    free(buf), free(sum);
    buf = sum = NULL;
    MPI_Finalize();
    active = 0;
}

/* Once the run has failed there is nothing left to save: the SIGTERM that
 * mpirun sends the ranks still running when the first one exits non-zero
 * must not print "stopping after the batch in flight" beside the message. */
static void quiet_signals(void)
{
    signal(SIGINT, SIG_IGN);
    signal(SIGTERM, SIG_IGN);
}

int polmc_mpi_startup(int code, const char *msg, uint64_t fingerprint)
{
    if (!active) return code;
    pending = 0;
    uint64_t head[2] = { (uint64_t)code, fingerprint };
    MPI_Bcast(head, 2, MPI_UINT64_T, 0, MPI_COMM_WORLD);
    char mine[MSG];
    snprintf(mine, sizeof mine, "%s", msg ? msg : "");
    if (code == 0 && rank > 0 && head[0] == 0 && head[1] != fingerprint) {
        code = 2;
        snprintf(mine, sizeof mine, "the scene or the options differ from rank 0's (every rank "
                                    "must be started with the same command line)");
    }
    int worst = 0;
    MPI_Allreduce(&code, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (worst == 0) return 0;
    quiet_signals();
    int *codes = rank == 0 ? calloc((size_t)size, sizeof *codes) : NULL;
    char *msgs = rank == 0 ? calloc((size_t)size, MSG) : NULL;
    if (rank == 0 && (!codes || !msgs)) MPI_Abort(MPI_COMM_WORLD, 1);
    MPI_Gather(&code, 1, MPI_INT, codes, 1, MPI_INT, 0, MPI_COMM_WORLD);
    MPI_Gather(mine, MSG, MPI_CHAR, msgs, MSG, MPI_CHAR, 0, MPI_COMM_WORLD);
    int result = worst;
    if (rank == 0) {
        int pick = 0;
        while (codes[pick] == 0) pick++;
        result = codes[pick];
        /* the same failure on every rank (a bad option) is said once, as
         * a single process would say it */
        int all_same = 1;
        for (int r = 0; r < size; r++)
            all_same &= codes[r] == codes[pick] && !strcmp(msgs + (size_t)r * MSG, msgs + (size_t)pick * MSG);
        if (all_same || pick == 0) fprintf(stderr, "polmc: %s\n", msgs + (size_t)pick * MSG);
        else fprintf(stderr, "polmc: rank %d: %s\n", pick, msgs + (size_t)pick * MSG);
    }
    free(codes);
    free(msgs);
    MPI_Bcast(&result, 1, MPI_INT, 0, MPI_COMM_WORLD);
    return result;
}

/* The start of rank r's share of the batch [first, first+count): N/ranks
 * histories each, the remainder to the first ranks, cut at multiples of
 * POLMC_GROUP (the OpenCL engine's groups: include/polmc/groups.h). */
static uint64_t share_start(uint64_t first, uint64_t count, uint64_t r)
{
    uint64_t q = count / (uint64_t)size, rem = count % (uint64_t)size;
    if (r == 0) return first;
    return polmc_group_cut(first, count, first + r * q + (r < rem ? r : rem));
}

/* Histories [lo, lo + n) of rank r in the batch [first, first+count). */
static void share(uint64_t first, uint64_t count, int r, uint64_t *lo, uint64_t *n)
{
    *lo = share_start(first, count, (uint64_t)r);
    *n = share_start(first, count, (uint64_t)r + 1) - *lo;
}

static int alloc_buffers(size_t words)
{
    if (buf) return 0;
    buf = calloc(words + 1, sizeof *buf);
    sum = calloc(words + 1, sizeof *sum);
    return buf && sum ? 0 : -1;
}

/* This rank's share of the batch; 0, or −1 with the message. */
static int run_share(const polmc_xengine *x, const uint64_t cmd[5], char *err, size_t errlen)
{
    uint64_t lo, n;
    share(cmd[2], cmd[3], rank, &lo, &n);
    if (rank == fail_rank && cmd[2] >= fail_first) {
        if (fail_exit) _exit(1);
        snprintf(err, errlen, "injected failure (POLMC_TEST_MPI_FAIL) in histories %llu..%llu",
                 (unsigned long long)lo, (unsigned long long)(lo + n));
        return -1;
    }
    return n ? x->accumulate(x->ctx, cmd[1], lo, n, err, errlen) : 0;
}

/* After a step with failures: every rank's message to rank 0, which keeps
 * the first failing rank's. */
static void gather_failure(const char *mine, char *err, size_t errlen)
{
    quiet_signals();
    char *msgs = rank == 0 ? calloc((size_t)size, MSG) : NULL;
    char m[MSG];
    snprintf(m, sizeof m, "%s", mine);
    if (rank == 0 && !msgs) MPI_Abort(MPI_COMM_WORLD, 1);
    MPI_Gather(m, MSG, MPI_CHAR, msgs, MSG, MPI_CHAR, 0, MPI_COMM_WORLD);
    if (rank == 0) {
        int pick = 0;
        while (pick < size - 1 && !msgs[(size_t)pick * MSG]) pick++;
        if (pick == 0) snprintf(err, errlen, "%s", msgs);
        else snprintf(err, errlen, "rank %d: %s", pick, msgs + (size_t)pick * MSG);
    }
    free(msgs);
}

static int x_accumulate(void *ctx, uint64_t seed, uint64_t first, uint64_t count, char *err,
                        size_t errlen)
{
    (void)ctx;
    const polmc_xengine *x = inner_x;
    if (ended) {
        snprintf(err, errlen, "MPI: the run has ended");
        return -1;
    }
    static int timing = -1;
    if (timing < 0) timing = getenv("POLMC_MPI_STATS") != NULL;
    /* rank 0's choice travels with the batch: a barrier on some ranks only would hang */
    uint64_t cmd[5] = { CMD_RUN, seed, first, count, (uint64_t)timing };
    MPI_Bcast(cmd, 5, MPI_UINT64_T, 0, MPI_COMM_WORLD);
    double t0 = polmc_now();
    char mine[MSG] = "";
    int bad = run_share(x, cmd, mine, sizeof mine) != 0;
    double t1 = polmc_now();
    /* rank 0 keeps its share in its own engine: its contribution is zero
     * (buf stays as calloc made it, but for the failure count) */
    buf[0] = bad;
    if (timing) MPI_Barrier(MPI_COMM_WORLD);   /* so that the reduce's time is its own */
    double t2 = polmc_now();
    MPI_Reduce(buf, sum, (int)(x->words + 1), MPI_INT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
    double t3 = polmc_now();
    stats.steps++, stats.histories += count;
    stats.compute += t1 - t0, stats.wait += t2 - t1, stats.reduce += t3 - t2;
    if (sum[0] != 0) {
        uint64_t f[5] = { CMD_FAIL, 0, 0, 0, 0 };
        MPI_Bcast(f, 5, MPI_UINT64_T, 0, MPI_COMM_WORLD);
        ended = 1;
        gather_failure(mine, err, errlen);
        return -1;
    }
    int rc = x->add(x->ctx, sum + 1, err, errlen);
    stats.add += polmc_now() - t3;
    return rc;
}

static void x_save(void *ctx, int64_t *w)
{
    (void)ctx;
    inner_x->save(inner_x->ctx, w);
}

static void x_clear(void *ctx)
{
    (void)ctx;
    inner_x->clear(inner_x->ctx);
}

static int x_add(void *ctx, const int64_t *w, char *err, size_t errlen)
{
    (void)ctx;
    return inner_x->add(inner_x->ctx, w, err, errlen);
}

static int x_fill(void *ctx, polmc_tally *t, char *err, size_t errlen)
{
    (void)ctx;
    return inner_x->fill(inner_x->ctx, t, err, errlen);
}

polmc_xengine polmc_mpi_engine(const polmc_xengine *inner)
{
    polmc_xengine x = *inner;
    if (!active) return x;
    inner_x = inner;
    if (inner->words >= 0x7fffffff || alloc_buffers(inner->words) != 0) {
        fprintf(stderr, "polmc: MPI: out of memory\n");
        MPI_Abort(MPI_COMM_WORLD, 1);
    }
    x.ctx = NULL;
    x.accumulate = x_accumulate;
    x.save = x_save;
    x.clear = x_clear;
    x.add = x_add;
    x.fill = x_fill;
    return x;
}

void polmc_mpi_end(void)
{
    if (!active || rank != 0) return;
    if (!ended) {
        uint64_t cmd[5] = { CMD_END, 0, 0, 0, 0 };
        MPI_Bcast(cmd, 5, MPI_UINT64_T, 0, MPI_COMM_WORLD);
        ended = 1;
    }
    if (getenv("POLMC_MPI_STATS") && stats.steps > 0)
        fprintf(stderr, "polmc: mpi: %d ranks, %llu batches, %llu histories, state %zu words; per "
                        "batch: compute %.6f s, wait %.6f s, reduce %.6f s, add %.6f s (rank 0)\n",
                size, (unsigned long long)stats.steps, (unsigned long long)stats.histories,
                inner_x ? inner_x->words : 0, stats.compute / (double)stats.steps,
                stats.wait / (double)stats.steps, stats.reduce / (double)stats.steps,
                stats.add / (double)stats.steps);
}

int polmc_mpi_serve(const polmc_xengine *x)
{
    if (!active || rank == 0) return 1;
    if (x->words >= 0x7fffffff || alloc_buffers(x->words) != 0) {
        fprintf(stderr, "polmc: rank %d: MPI: out of memory\n", rank);
        MPI_Abort(MPI_COMM_WORLD, 1);
    }
    char mine[MSG] = "";
    int failed = 0;
    for (;;) {
        uint64_t cmd[5];
        MPI_Bcast(cmd, 5, MPI_UINT64_T, 0, MPI_COMM_WORLD);
        if (cmd[0] == CMD_END) return failed;
        if (cmd[0] == CMD_FAIL) {
            char unused[8];
            gather_failure(mine, unused, sizeof unused);
            return failed ? 1 : 0;
        }
        int bad = run_share(x, cmd, mine, sizeof mine) != 0;
        if (bad) failed = 1;
        else x->save(x->ctx, buf + 1);
        x->clear(x->ctx);
        buf[0] = bad;
        if (bad) memset(buf + 1, 0, x->words * sizeof *buf);
        if (cmd[4]) MPI_Barrier(MPI_COMM_WORLD);
        MPI_Reduce(buf, NULL, (int)(x->words + 1), MPI_INT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
    }
}

#endif
