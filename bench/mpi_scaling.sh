#!/bin/sh
# Scaling over MPI ranks: strong and weak scaling with 1 and 2
# ranks, the cost of one reduction against the time of one batch, and a
# projection to 64 ranks from those measured per-batch costs.
#
#   bench/mpi_scaling.sh [BUILD_DIR] [OUT_DIR] [SECONDS]
#
# BUILD_DIR (default build) holds an MPI build of polmc; OUT_DIR (default
# bench/results) gets mpi_scaling.csv and mpi_projection.csv; SECONDS
# (default 8) is the single rank's share of work per run.  Every process
# gets one core's worth of PoCL threads (POCL_MAX_PTHREAD_COUNT=1), so that
# 1 → 2 ranks is 1 → 2 cores; on a 2-core machine 2 ranks is the most that
# means anything, and a machine shared with other jobs (the load average is
# recorded with every row) bounds what the figures say.
#
# Cases: the paper's room (9 detectors, a = 0.6), 256 floor detectors
# (a = 0.6) and 4096 floor detectors (a = 0: the largest state, 5.7 MB).
# Per case: the histories N one core runs in SECONDS (from a 2-s probe);
# runs: plain (no MPI), 1 rank, 2 ranks with N (strong), 2 ranks with 2N
# (weak); every strong run's tallies must equal the plain run's
# (json_tallies), and the CSV says whether they did.  POLMC_MPI_STATS=1
# makes rank 0 report, per batch, its own compute, the wait for the slowest
# rank (a barrier), the MPI_Reduce of the exact state and the addition of
# the sum into its engine.  The reduction alone is also timed by
# bench/mpi_reduce.c (2 ranks, the state's size, 300 repetitions): its
# minimum is the cost of a reduction, its median adds the scheduling delays
# of a loaded machine.
#
# Projection to P ranks, for a run of T1 core-seconds (PROJECT_T1, default
# 3600: one core-hour): S(P) batches — at least 64 (the batch means cut
# every run into 32–64 batches, and launches end at their boundaries), more
# when a batch would exceed 0.25 s of work (runner.c) — and per batch one
# MPI_Reduce, a binomial tree of ceil(log2 P) hops, plus rank 0's addition:
#   T(P) = T1/P + S(P)·(ceil(log2 P)·t_hop + t_add),  efficiency E(P) = T1/(P·T(P)),
# with t_hop the measured minimum on shared memory (one node), and for a
# cluster t_hop + 5 µs + bytes/(12.5 GB/s) (a 100 Gb/s network: an
# assumption, not a measurement).  Load imbalance, rank start-up and kernel
# builds are left out.
# Needs mpirun and mpicc (Open MPI: --oversubscribe --allow-run-as-root are
# passed; MPIRUN overrides the whole launch command) and jq.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/lib.sh disable=SC2154
. "$here/lib.sh"
build=${1:-build}
out_dir=${2:-$here/results}
secs=${3:-8}
polmc=$(cd "$build" && pwd)/polmc
tallies=$(cd "$build" && pwd)/tests/json_tallies
mpirun=${MPIRUN:-mpirun --oversubscribe --allow-run-as-root}
[ -x "$polmc" ] || { echo "mpi_scaling.sh: no polmc in $build (build first)" >&2; exit 2; }
command -v jq > /dev/null || { echo "mpi_scaling.sh: needs jq" >&2; exit 2; }
command -v mpirun > /dev/null || [ -n "${MPIRUN:-}" ] || { echo "mpi_scaling.sh: needs mpirun" >&2; exit 2; }
mkdir -p "$out_dir"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export POCL_MAX_PTHREAD_COUNT=1
bench_machine
echo "mpi_scaling: $bench_cpu, $bench_cores cores, load $bench_load at the start, $bench_date"
"$here/../tests/lib/grid_scene.sh" 256 > "$tmp/grid256.json"
"$here/../tests/lib/grid_scene.sh" 4096 > "$tmp/grid4096.json"

csv=$out_dir/mpi_scaling.csv
echo "case,ndet,state_words,mode,ranks,histories,seconds,hist_per_s,speedup,efficiency,batches,compute_per_batch,wait_per_batch,reduce_per_batch,add_per_batch,bitwise,load" > "$csv"
proj=$out_dir/mpi_projection.csv
echo "case,state_bytes,t_hop_min,t_hop_median,t_add,T1,P,batches,efficiency_node,efficiency_network" > "$proj"
mpicc -O2 -o "$tmp/mpi_reduce" "$here/mpi_reduce.c" || { echo "mpi_scaling.sh: mpicc failed" >&2; exit 2; }
T1=${PROJECT_T1:-3600}

# run MODE RANKS N ARGS...: one run, a CSV row (speedup against $base_rate)
run() {
    mode=$1 np=$2 n=$3
    shift 3
    if [ "$np" -eq 0 ]; then
        "$polmc" run "$@" --photons "$n" --quiet --json "$tmp/r.json" 2> "$tmp/err" ||
            { cat "$tmp/err" >&2; exit 1; }
    else
        POLMC_MPI_STATS=1 $mpirun -x POLMC_MPI_STATS -x POCL_MAX_PTHREAD_COUNT -np "$np" \
            "$polmc" run "$@" --photons "$n" --quiet --json "$tmp/r.json" > "$tmp/err" 2>&1 ||
            { cat "$tmp/err" >&2; exit 1; }
    fi
    s=$(jq -r .seconds "$tmp/r.json")
    rate=$(calc "$n / $s")
    st=$(grep -m1 '^polmc: mpi:' "$tmp/err" || true)
    words=$(echo "$st" | sed -n 's/.*state \([0-9]*\) words.*/\1/p')
    batches=$(echo "$st" | sed -n 's/.* \([0-9]*\) batches.*/\1/p')
    comp=$(echo "$st" | sed -n 's/.*compute \([0-9.e-]*\) s.*/\1/p')
    wait_=$(echo "$st" | sed -n 's/.*wait \([0-9.e-]*\) s.*/\1/p')
    red=$(echo "$st" | sed -n 's/.*reduce \([0-9.e-]*\) s.*/\1/p')
    add=$(echo "$st" | sed -n 's/.*add \([0-9.e-]*\) s.*/\1/p')
    bit=reference
    if [ "$mode" != plain ]; then
        if [ "$n" -eq "$strong_n" ]; then
            "$tallies" "$tmp/r.json" > "$tmp/b.t"
            if cmp -s "$tmp/plain.t" "$tmp/b.t"; then bit=yes; else bit=NO; fi
        else
            bit=n/a
        fi
    else
        "$tallies" "$tmp/r.json" > "$tmp/plain.t"
    fi
    ranks=$np; [ "$np" -eq 0 ] && ranks=1
    # throughput against the plain single-core run: strong, T_plain/T(P);
    # weak (P·N histories), P·T_plain/T(P); efficiency = that / P
    if [ "$mode" = plain ]; then
        speed=1 eff=1
    else
        speed=$(calc "$rate / $base_rate")
        eff=$(calc "$speed / $ranks")
    fi
    echo "$case,$ndet,${words:-},$mode,$ranks,$n,$s,$rate,$speed,$eff,${batches:-},${comp:-},${wait_:-},${red:-},${add:-},$bit,$(cut -d' ' -f1 /proc/loadavg)" >> "$csv"
    echo "  $mode, $ranks rank(s): $n histories in $s s ($rate /s, speedup $speed, efficiency $eff)${red:+; per batch: compute $comp s, wait $wait_ s, reduce $red s, add $add s ($words words)} bitwise: $bit"
    last_add=${add:-0} last_words=${words:-0}
}

for case in builtin grid256 grid4096; do
    case $case in
        builtin) args="" ndet=9 ;;
        grid256) args="$tmp/grid256.json" ndet=256 ;;
        grid4096) args="$tmp/grid4096.json --set materials.paper.specular_fraction=0" ndet=4096 ;;
    esac
    echo "$case:"
    # shellcheck disable=SC2086
    "$polmc" run $args --time-limit 2 --quiet --json "$tmp/p.json"
    probe=$(jq -r '.photons / .seconds' "$tmp/p.json")
    strong_n=$(awk -v r="$probe" -v s="$secs" 'BEGIN { n = int(r * s); print n < 1000 ? 1000 : n }')
    base_rate=1
    # shellcheck disable=SC2086
    run plain 0 "$strong_n" $args
    # a short probe underestimates the rate (small first batches): rescale once
    if awk -v s="$s" -v t="$secs" 'BEGIN { exit !(s < t / 2) }'; then
        strong_n=$(awk -v n="$strong_n" -v s="$s" -v t="$secs" 'BEGIN { print int(n * t / s) }')
        sed -i '$d' "$csv"
        # shellcheck disable=SC2086
        run plain 0 "$strong_n" $args
    fi
    base_rate=$rate
    # shellcheck disable=SC2086
    run strong 1 "$strong_n" $args
    # shellcheck disable=SC2086
    run strong 2 "$strong_n" $args
    tadd=$last_add bytes=$((last_words * 8))
    # shellcheck disable=SC2086
    run weak 2 $((2 * strong_n)) $args
    set -- $($mpirun -np 2 "$tmp/mpi_reduce" "$last_words" 300)
    hmin=$2 hmed=$3
    echo "  MPI_Reduce of $last_words words on 2 ranks: min $hmin s, median $hmed s"
    for P in 2 4 16 64; do
        awk -v T1="$T1" -v hmin="$hmin" -v hmed="$hmed" -v ta="$tadd" -v b="$bytes" -v P="$P" -v c="$case" 'BEGIN {
            hops = 0; for (q = 1; q < P; q *= 2) hops++
            S = 64; m = T1 / P / 0.25; if (m > S) S = m
            net = hmin + 5e-6 + b / 12.5e9
            e1 = (T1 / P) / (T1 / P + S * (hops * hmin + ta))
            e2 = (T1 / P) / (T1 / P + S * (hops * net + ta))
            printf "%s,%d,%.4g,%.4g,%.4g,%g,%d,%d,%.4f,%.4f\n", c, b, hmin, hmed, ta, T1, P, S, e1, e2 }' >> "$proj"
    done
    grep "^$case," "$proj" | awk -F, '{ printf "  projection P = %d (T1 = %g s, %d batches): efficiency %.1f %% on one node, %.1f %% over 100 Gb/s\n", $7, $6, $8, 100 * $9, 100 * $10 }'
done
echo "wrote $csv and $proj (load at the end $(cut -d' ' -f1 /proc/loadavg))"
