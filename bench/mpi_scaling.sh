#!/bin/sh
# Scaling over MPI ranks (issue 14): strong and weak scaling with 1 and 2
# ranks, and the cost of one reduction against the time of one batch, with
# a projection to 64 ranks from those measured per-batch costs.
#
#   bench/mpi_scaling.sh [BUILD_DIR] [OUT_DIR] [SECONDS]
#
# BUILD_DIR (default build) holds an MPI build of polmc; OUT_DIR (default
# bench/results) gets mpi_scaling.csv and mpi_projection.csv; SECONDS
# (default 8) is the single rank's share of work per run.  Every process
# gets one core's worth of PoCL threads (POCL_MAX_PTHREAD_COUNT=1), so that
# 1 → 2 ranks is 1 → 2 cores; on a 2-core machine 2 ranks is the most that
# means anything, and a machine shared with other jobs (the load is
# recorded) bounds what the figures say.
#
# Cases: the paper's room (9 detectors, a = 0.6), 256 floor detectors
# (a = 0.6) and 4096 floor detectors (a = 0, the largest state: 5.7 MB).
# Per case: the histories N one rank runs in SECONDS (from a 2-s probe);
# runs: plain (no MPI), 1 rank, 2 ranks with N (strong), 2 ranks with 2N
# (weak); every run's tallies must equal the plain run's (json_tallies) or
# the script says so.  POLMC_MPI_STATS=1 makes rank 0 report, per batch, its
# own compute, the wait for the slowest rank (a barrier) and the
# MPI_Reduce of the exact state.
#
# Projection to P ranks: a run of N histories has S(P) batches — at least
# the batch-means count (the measured S at 2 ranks with N), more when a
# batch would exceed 0.25 s of work (runner.c) — and each batch costs one
# MPI_Reduce, a binomial tree of ceil(log2 P) hops:
#   T(P) = T_1/P + S(P)·ceil(log2 P)·t_hop,   efficiency E(P) = T_1/(P·T(P)),
# with t_hop the reduce time measured at 2 ranks (one hop, shared memory)
# and, for a cluster, t_hop = 5 µs + bytes/(12.5 GB/s) (100 Gb/s; an
# assumption, not a measurement).  Load imbalance, rank start-up and kernel
# builds are left out.
# Needs mpirun (Open MPI: --oversubscribe --allow-run-as-root are passed;
# MPIRUN overrides the whole command) and jq.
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
"$here/grid_scene.sh" 256 > "$tmp/grid256.json"
"$here/grid_scene.sh" 4096 > "$tmp/grid4096.json"

csv=$out_dir/mpi_scaling.csv
echo "case,ndet,state_words,mode,ranks,histories,seconds,hist_per_s,speedup,efficiency,batches,compute_per_batch,wait_per_batch,reduce_per_batch,bitwise,load" > "$csv"
proj=$out_dir/mpi_projection.csv
echo "case,state_bytes,T1,batches,t_hop_measured,P,efficiency_measured_hop,efficiency_network_hop" > "$proj"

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
    speed=$(calc "$rate / $base_rate")
    eff=$(calc "$speed / $ranks")
    echo "$case,$ndet,${words:-},$mode,$ranks,$n,$s,$rate,$speed,$eff,${batches:-},${comp:-},${wait_:-},${red:-},$bit,$(cut -d' ' -f1 /proc/loadavg)" >> "$csv"
    echo "  $mode, $ranks rank(s): $n histories in $s s ($rate /s, speedup $speed, efficiency $eff)${red:+; per batch: compute $comp s, wait $wait_ s, reduce $red s ($words words)} bitwise: $bit"
    last_batches=${batches:-0} last_red=${red:-0} last_words=${words:-0}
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
    base_rate=$rate T1=$s
    # shellcheck disable=SC2086
    run strong 1 "$strong_n" $args
    # shellcheck disable=SC2086
    run strong 2 "$strong_n" $args
    S=$last_batches thop=$last_red bytes=$((last_words * 8))
    # shellcheck disable=SC2086
    run weak 2 $((2 * strong_n)) $args
    for P in 2 4 16 64; do
        awk -v T1="$T1" -v S="$S" -v th="$thop" -v b="$bytes" -v P="$P" -v c="$case" 'BEGIN {
            hops = 0; for (q = 1; q < P; q *= 2) hops++
            steps = S; m = T1 / P / 0.25; if (m > steps) steps = m
            net = 5e-6 + b / 12.5e9
            e1 = (T1 / P) / (T1 / P + steps * hops * th)
            e2 = (T1 / P) / (T1 / P + steps * hops * net)
            printf "%s,%d,%.4g,%d,%.4g,%d,%.4f,%.4f\n", c, b, T1, S, th, P, e1, e2 }' >> "$proj"
    done
    grep "^$case," "$proj" | awk -F, '{ printf "  projection P = %d: efficiency %.1f %% (measured hop), %.1f %% (100 Gb/s hop)\n", $6, 100 * $7, 100 * $8 }'
done
echo "wrote $csv and $proj (load at the end $(cut -d' ' -f1 /proc/loadavg))"
