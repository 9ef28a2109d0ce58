/* `mpirun -np N polmc run …` (docs/USER_GUIDE.md "MPI"): rank 0 runs the ordinary batch
 * loop (runner.c) — every decision, stopping rules and signals included, is
 * its own — through an engine whose every batch is a collective step:
 *
 *   1. rank 0 broadcasts the batch [first, first+count) (or the end);
 *   2. every rank runs its consecutive share (count/N, the remainder to the
 *      first ranks) on its own engine;
 *   3. the ranks' exact states (host/engines/xengine.h: normalised digits, added
 *      word by word without carries) are summed onto rank 0 by MPI_Reduce
 *      with MPI_SUM over MPI_INT64_T, which is exact integer addition in
 *      any order, together with a failure count; the workers clear theirs;
 *   4. rank 0 adds the sum into its engine, converts it into its tally, and
 *      closes batch means, logs, checks the stopping rules and writes
 *      checkpoints exactly as a single process does.
 *
 * The tallies are therefore bitwise those of one process running every
 * history, for any N.  A failure on any rank is counted in step 3; rank 0
 * then broadcasts it, gathers the messages and reports the first failing
 * rank's, and every rank exits non-zero: no rank is left waiting.  Failures
 * before the run (options, scene, device) are agreed on once, the same way
 * (polmc_mpi_startup).
 *
 * Built without MPI (CMake did not find it), every function here is a
 * stub: one process, polmc_mpi_active() = 0. */
#ifndef POLMC_MPI_RUN_H
#define POLMC_MPI_RUN_H

#include <stdint.h>
#include "engines/xengine.h"

/* MPI_Init when started by an MPI launcher (mpirun, srun: their environment
 * says so); a plain start stays a single process even in an MPI build.
 * Ranks > 0 ignore SIGINT and SIGTERM from here on: rank 0 stops the run. */
void polmc_mpi_begin(int *argc, char ***argv);
int polmc_mpi_active(void);
int polmc_mpi_rank(void);
int polmc_mpi_size(void);
/* MPI_Finalize (when begun). */
void polmc_mpi_finish(void);

/* Before the run, every rank calls this exactly once, with its exit code so
 * far (0: ready) and message, and its configuration's fingerprint (ranks
 * must agree on scene and options; ignored when code ≠ 0).  Returns the run's
 * exit code, the same on every rank; rank 0 has printed the one message
 * ("polmc: rank R: …" when it came from another rank).  Without MPI: code. */
int polmc_mpi_startup(int code, const char *msg, uint64_t fingerprint);
/* 1 between polmc_mpi_begin and polmc_mpi_startup. */
int polmc_mpi_startup_pending(void);

/* Rank 0: an engine running every batch over all ranks on top of inner
 * (which must outlive it).  Its statistics (POLMC_MPI_STATS=1) go to stderr
 * at polmc_mpi_end. */
polmc_xengine polmc_mpi_engine(const polmc_xengine *inner);
/* Rank 0, after the run (whatever its outcome): releases the workers. */
void polmc_mpi_end(void);
/* Ranks > 0: serve rank 0's batches on inner until it ends the run;
 * returns the exit code. */
int polmc_mpi_serve(const polmc_xengine *inner);

#endif
