#!/bin/sh
# Throughput benchmark: histories per second of the current
# build against a baseline commit built from git history, side by side in
# one run on this machine.  Rows (each the median of REPS runs, current and
# baseline interleaved):
#   OpenCL (specialised kernel): the paper's room (9 detectors) at a = 0 and
#   a = 0.6, and a 32 x 32 floor grid (1024 detectors, tests/lib/grid_scene.sh)
#   at a = 0 and a = 0.6; the reference engine on the paper's room at a = 0.
# Writes OUT_DIR/throughput.csv (machine, load average, date in every row)
# and prints a table.
#
#   bench/bench_throughput.sh [--baseline COMMIT | --no-baseline] [--baseline-build DIR]
#                             [--reps N] [BUILD_DIR] [SECONDS] [OUT_DIR]
#
# BUILD_DIR (default build) holds the current polmc; SECONDS (default 4) is
# each run's --time-limit (a run lasts at least its first batch); OUT_DIR
# defaults to bench/results.  --baseline COMMIT (default c1a5769, main before
# the throughput work): `git archive` of that commit into a temporary
# directory, configured with the current build's CMAKE_BUILD_TYPE and built
# (target polmc only); --baseline-build DIR keeps that build in DIR and
# reuses it on the next run (DIR/.commit records the commit);
# --no-baseline measures the current build only.  Without git, or when the
# commit is unknown or does not build, the baseline is skipped with a
# message.  The runs use only options every polmc version has (run,
# --engine, --set, --photons, --time-limit, --quiet, --json) and compute
# histories/s as photons/seconds from the JSON.  OpenCL: each configuration
# is first run once with an empty PoCL kernel cache (POCL_CACHE_DIR, its own
# per binary and configuration) to measure the cold start (kernel build plus
# a 16-history run, which also compiles PoCL's work-group function); the
# timed runs then find that cache warm.  Kernel builds are not in the timed
# runs (the timer starts after the engine is created).  POLMC_BENCH_ARGS
# adds polmc options to the OpenCL runs of both builds (e.g. "--device 1");
# CURRENT_ARGS to the current build's runs only (default: the deterministic
# image series, which is what the baseline computes).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/lib.sh disable=SC2154
. "$here/lib.sh"
usage() {
    echo "usage: bench/bench_throughput.sh [--baseline COMMIT | --no-baseline] [--baseline-build DIR]"
    echo "                                 [--reps N] [BUILD_DIR] [SECONDS] [OUT_DIR]"
}
baseline=c1a5769
bdir=
reps=3
while [ $# -gt 0 ]; do
    case $1 in
        --baseline) [ $# -ge 2 ] || { usage >&2; exit 2; }; baseline=$2; shift 2 ;;
        --baseline=*) baseline=${1#--baseline=}; shift ;;
        --no-baseline) baseline=; shift ;;
        --baseline-build) [ $# -ge 2 ] || { usage >&2; exit 2; }; bdir=$2; shift 2 ;;
        --reps) [ $# -ge 2 ] || { usage >&2; exit 2; }; reps=$2; shift 2 ;;
        -h|--help) usage; exit 0 ;;
        --) shift; break ;;
        -*) echo "bench_throughput: unknown option $1" >&2; usage >&2; exit 2 ;;
        *) break ;;
    esac
done
case $reps in ''|*[!0-9]*|0) echo "bench_throughput: --reps must be a positive integer" >&2; exit 2 ;; esac
build=${1:-build}
secs=${2:-4}
out_dir=${3:-$here/results}
polmc=$build/polmc
[ -x "$polmc" ] || { echo "bench_throughput: no polmc in $build (build first)" >&2; exit 2; }
polmc=$(cd "$(dirname "$polmc")" && pwd)/polmc
mkdir -p "$out_dir"
csv=$out_dir/throughput.csv
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
extra=${POLMC_BENCH_ARGS:-}
# Arguments for the current build only: the same estimator as the baseline
# (which has no stochastic image tail) unless CURRENT_ARGS says otherwise.
current_args=${CURRENT_ARGS-"--set estimator.image_series=deterministic"}
bench_machine

# ---- the baseline build ----
base_polmc=
base_commit=
if [ -n "$baseline" ]; then
    repo=$(cd "$here/.." && git rev-parse --show-toplevel 2>/dev/null || true)
    if [ -z "$repo" ]; then
        echo "bench_throughput: not in a git repository; no baseline" >&2
    elif ! base_commit=$(git -C "$repo" rev-parse --verify --quiet "$baseline^{commit}"); then
        echo "bench_throughput: commit $baseline is not in this repository's history; no baseline" >&2
        base_commit=
    else
        bb=${bdir:-$tmp/baseline}
        mkdir -p "$bb"
        bb=$(cd "$bb" && pwd)
        if [ -x "$bb/build/polmc" ] && [ "$(cat "$bb/.commit" 2>/dev/null)" = "$base_commit" ]; then
            echo "bench_throughput: baseline $baseline ($base_commit) already built in $bb" >&2
            base_polmc=$bb/build/polmc
        else
            btype=$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$build/CMakeCache.txt" 2>/dev/null || true)
            echo "bench_throughput: building baseline $baseline ($base_commit, ${btype:-project default} build) in $bb" >&2
            rm -rf "$bb/src" "$bb/build" "$bb/.commit"
            mkdir -p "$bb/src"
            if git -C "$repo" archive "$base_commit" | tar -x -C "$bb/src" &&
               cmake -S "$bb/src" -B "$bb/build" ${btype:+-DCMAKE_BUILD_TYPE=$btype} > "$bb/build.log" 2>&1 &&
               cmake --build "$bb/build" --target polmc -j "$bench_cores" >> "$bb/build.log" 2>&1; then
                echo "$base_commit" > "$bb/.commit"
                base_polmc=$bb/build/polmc
            else
                echo "bench_throughput: the baseline did not build (log: $bb/build.log); no baseline" >&2
                tail -5 "$bb/build.log" >&2 2>/dev/null || true
                [ -n "$bdir" ] || cp "$bb/build.log" "$out_dir/throughput_baseline_build.log" 2>/dev/null || true
            fi
        fi
    fi
fi
cur_commit=$(git -C "$here/.." rev-parse --short HEAD 2>/dev/null || echo unknown)
if [ -n "$(git -C "$here/.." status --porcelain --untracked-files=no 2>/dev/null || true)" ]; then
    cur_commit="$cur_commit+changes"
fi
[ -n "$base_commit" ] && base_commit=$(printf '%.12s' "$base_commit")

"$here/../tests/lib/grid_scene.sh" 1024 > "$tmp/grid1024.json"

# measure VERSION BINARY TAG ENGINE SCENE A: REPS timed runs -> $tmp/TAG.VERSION (one rate per line)
measure() {
    ver=$1 bin=$2 tag=$3 eng=$4 scene=$5 a=$6
    set -- --engine "$eng" --set "materials.paper.specular_fraction=$a"
    [ -n "$scene" ] && set -- "$scene" "$@"
    # shellcheck disable=SC2086
    [ "$ver" = current ] && set -- "$@" $current_args
    : > "$tmp/$tag.$ver"
    if [ "$eng" = opencl ]; then
        cache=$tmp/pocl_${tag}_$ver
        mkdir -p "$cache"
        t0=$(date +%s.%N)
        # shellcheck disable=SC2086
        if ! POCL_CACHE_DIR=$cache POLMC_CL_VERBOSE=1 "$bin" run "$@" $extra --photons 16 --quiet \
                > /dev/null 2> "$tmp/cold.err"; then
            echo "bench_throughput: $ver $tag: $(grep -v warning "$tmp/cold.err" | head -1)" >&2
            echo "failed" > "$tmp/$tag.$ver.cold"
            return 0
        fi
        t1=$(date +%s.%N)
        b=$(sed -n 's/.* built in \([0-9.]*\) s.*/\1/p' "$tmp/cold.err" | head -1)
        echo "$(calc "$t1 - $t0") ${b:-}" > "$tmp/$tag.$ver.cold"
    else
        "$bin" run "$@" --photons 200 --quiet > /dev/null 2>&1 || true
        echo "" > "$tmp/$tag.$ver.cold"
    fi
}
# rep VERSION BINARY TAG ENGINE SCENE A: one timed run, appends its rate
rep() {
    ver=$1 bin=$2 tag=$3 eng=$4 scene=$5 a=$6
    [ "$(cat "$tmp/$tag.$ver.cold" 2>/dev/null)" = failed ] && return 0
    set -- --engine "$eng" --set "materials.paper.specular_fraction=$a"
    [ -n "$scene" ] && set -- "$scene" "$@"
    # shellcheck disable=SC2086
    [ "$ver" = current ] && set -- "$@" $current_args
    rm -f "$tmp/r.json"
    # shellcheck disable=SC2086
    if POCL_CACHE_DIR=$tmp/pocl_${tag}_$ver "$bin" run "$@" $([ "$eng" = opencl ] && echo "$extra") \
            --photons 1e12 --time-limit "$secs" --quiet --json "$tmp/r.json" > /dev/null 2> "$tmp/err" &&
       [ -s "$tmp/r.json" ]; then
        ph=$(json_field "$tmp/r.json" photons)
        s=$(json_field "$tmp/r.json" seconds)
        echo "$(calc "$ph / $s") $ph $s $(json_field "$tmp/r.json" device | tr ',' ' ')" >> "$tmp/$tag.$ver"
    else
        echo "bench_throughput: $ver $tag run failed: $(grep -v warning "$tmp/err" | head -1)" >&2
    fi
}

configs="paper_a0:opencl::0 paper_a0.6:opencl::0.6 grid1024_a0:opencl:$tmp/grid1024.json:0 grid1024_a0.6:opencl:$tmp/grid1024.json:0.6 paper_a0:reference::0"
versions="current"
[ -n "$base_polmc" ] && versions="current baseline"
binary() { if [ "$1" = current ]; then echo "$polmc"; else echo "$base_polmc"; fi; }

echo "version,commit,scene,detectors,a,engine,kernel,device,reps,histories_per_second_median,histories_per_second_min,histories_per_second_max,photons_median,seconds_median,speedup_vs_baseline,cold_start_seconds,build_seconds,cpu,cores,load_average,date" > "$csv"
printf '%-9s %-14s %-9s %5s %14s %14s %9s %8s\n' version config engine reps "hist/s median" "min..max%" speedup "cold(s)"
for c in $configs; do
    name=${c%%:*}; rest=${c#*:}
    eng=${rest%%:*}; rest=${rest#*:}
    scene=${rest%:*}; a=${rest##*:}
    tag=${name}_$eng
    for v in $versions; do measure "$v" "$(binary "$v")" "$tag" "$eng" "$scene" "$a"; done
    i=0
    while [ "$i" -lt "$reps" ]; do
        for v in $versions; do rep "$v" "$(binary "$v")" "$tag" "$eng" "$scene" "$a"; done
        i=$((i + 1))
    done
    base_med=
    for v in baseline current; do
        f=$tmp/$tag.$v
        [ -s "$f" ] || continue
        # shellcheck disable=SC2046
        med=$(median $(cut -d' ' -f1 "$f"))
        lo=$(cut -d' ' -f1 "$f" | sort -g | head -1)
        hi=$(cut -d' ' -f1 "$f" | sort -g | tail -1)
        # shellcheck disable=SC2046
        phm=$(median $(cut -d' ' -f2 "$f"))
        # shellcheck disable=SC2046
        sm=$(median $(cut -d' ' -f3 "$f"))
        dev=$(head -1 "$f" | cut -d' ' -f4-)
        n=$(wc -l < "$f" | tr -d ' ')
        cold=$(cut -d' ' -f1 "$tmp/$tag.$v.cold" 2>/dev/null || true)
        bld=$(cut -s -d' ' -f2 "$tmp/$tag.$v.cold" 2>/dev/null || true)
        if [ "$v" = baseline ]; then base_med=$med; speed=1; commit=$base_commit
        else commit=$cur_commit; speed=${base_med:+$(calc "$med / $base_med")}; fi
        nd=9; case $name in grid1024*) nd=1024 ;; esac
        kernel=-; [ "$eng" = opencl ] && kernel=specialised
        echo "$v,$commit,${name%_a*},$nd,$a,$eng,$kernel,$dev,$n,$med,$lo,$hi,$phm,$sm,${speed:-},${cold:-},${bld:-},$bench_cpu,$bench_cores,$bench_load,$bench_date" >> "$csv"
        spread=$(awk -v lo="$lo" -v hi="$hi" -v m="$med" 'BEGIN { printf "-%.0f..+%.0f", 100 * (m - lo) / m, 100 * (hi - m) / m }')
        printf '%-9s %-14s %-9s %5s %14.6g %14s %9s %8s\n' "$v" "$name" "$eng" "$n" "$med" "$spread" "${speed:--}" "${cold:--}"
    done
done
echo "machine: $bench_cpu, $bench_cores cores online, load average $bench_load at the start ($bench_date)"
echo "current: $polmc ($cur_commit)${base_polmc:+; baseline: $base_polmc ($base_commit)}"
echo "written: $csv"
