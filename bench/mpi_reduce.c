/* mpi_reduce WORDS [REPS]: the cost of the reduction polmc makes after
 * every batch (host/scale/mpi_run.c), alone: MPI_Reduce of WORDS + 1 int64 words
 * with MPI_SUM onto rank 0, REPS times (default 200) after a barrier each;
 * prints the minimum and the median over the repetitions in seconds (rank
 * 0).  On a shared machine the minimum is the cost of the reduction, the
 * median adds the scheduling delays the other jobs cause.  Built and run by
 * bench/mpi_scaling.sh (mpicc). */
#include <mpi.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    MPI_Init(&argc, &argv);
    int rank;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    long words = argc > 1 ? atol(argv[1]) : 1894;
    int reps = argc > 2 ? atoi(argv[2]) : 200;
    if (words < 1 || reps < 1) MPI_Abort(MPI_COMM_WORLD, 2);
    int64_t *buf = calloc((size_t)words + 1, sizeof *buf), *sum = calloc((size_t)words + 1, sizeof *sum);
    double *t = calloc((size_t)reps, sizeof *t);
    if (!buf || !sum || !t) MPI_Abort(MPI_COMM_WORLD, 1);
    for (long i = 0; i <= words; i++) buf[i] = i & 0xffffffff;
    for (int r = 0; r < reps; r++) {
        MPI_Barrier(MPI_COMM_WORLD);
        double t0 = MPI_Wtime();
        MPI_Reduce(buf, sum, (int)(words + 1), MPI_INT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
        t[r] = MPI_Wtime() - t0;
    }
    if (rank == 0) {
        qsort(t, (size_t)reps, sizeof *t, cmp);
        printf("%ld %.9f %.9f\n", words, t[0], t[reps / 2]);
    }
    free(buf), free(sum), free(t);
    MPI_Finalize();
    return 0;
}
