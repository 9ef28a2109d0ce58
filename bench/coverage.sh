#!/bin/bash
# Are polmc's error bars right?  Many independent short runs
# (different seeds) against one long run as the truth: the fraction of short
# runs within 1, 2 and 3 reported SEs of the truth and the standard deviation
# of their z-scores, for E_pol, E_sca and Δ, with the per-history SE (*_se)
# and, where the run reports one, the batch-means SE (*_se_batch).
#
#   bench/coverage.sh [BUILD_DIR]      (default build)
#
# Cases (the default OpenCL engine, the default estimator: stochastic image
# series, K = 3):
#   paper_a0, paper_a0.6, paper_a1   the paper's room (built-in scene) at
#       specular fraction a = 0, 0.6, 1 (--set materials.paper.specular_fraction,
#       as bench/paper.sh), detectors x0.1 (0.1 m from a wall), x0.3 and x0.5
#       (the centre); at a = 0 Δ = 0 exactly (delta_zero_by_construction) and
#       is left out.
#   near_wall_eps0, near_wall_eps0.02   the paper's room at a = 0.6 with one
#       floor detector 10⁻⁴ m from the wall x = 0, (1e-4, 0.5, 0) facing up
#       (bench/near_wall.sh's wall_0.0001), with the ordinary local estimate
#       and with the remedy estimator.near_wall_radius = 0.02 (10⁻⁴ m from
#       the face it sees: a floor detector facing up at 10⁻⁴ m above the
#       floor would not see the floor at all, cos_d < 0).  The truth of
#       BOTH is the long run of the remedied estimator: the ordinary
#       estimator's own long run misses the collisions within a few 10⁻⁴ m of
#       the detector's foot, from which the wall's light is scored, just as the
#       short runs do (README "Near walls"), so it is no truth; it is written
#       beside it (truth_ordinary.csv) for comparison.  The remedy's bias is
#       bounded (README) but not zero: the z of the ordinary runs includes it.
#
# Sizes (environment): N_SMALL (default 1000) histories in each of RUNS_SMALL
# (300) runs, N_LARGE (10000) in each of RUNS_LARGE (100) runs, the truth
# TRUTH_FACTOR (100) × N_LARGE histories: its variance is 1/100 of a large
# short run's, so leaving it out would inflate z by sqrt(1.01) − 1 = 0.5 %;
# it is folded in all the same, z = (x − truth)/sqrt(se² + se_truth²).
# Seeds: 100000 + i (small runs), 200000 + i (large), 7 (truth).  CASES
# (default all five) picks cases; OUT (default bench/results).
# Writes $OUT/coverage.csv (tests/lib/coverage_stats.awk's columns, then
# cpu,cores,load_average,date) and keeps the runs' values in
# $OUT/coverage_runs/ (runs.csv, truth.csv, truth_ordinary.csv).  Needs jq
# and awk.  474 s on this project's 2-core machine at load 0.6–3 (README,
# "Are the error bars right? Coverage").
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
POLMC=$BUILD/polmc
N_SMALL=${N_SMALL:-1000}
RUNS_SMALL=${RUNS_SMALL:-300}
N_LARGE=${N_LARGE:-10000}
RUNS_LARGE=${RUNS_LARGE:-100}
TRUTH_FACTOR=${TRUTH_FACTOR:-100}
CASES=${CASES:-paper_a0 paper_a0.6 paper_a1 near_wall_eps0 near_wall_eps0.02}
OUT=${OUT:-bench/results}
for tool in jq awk; do
    command -v $tool >/dev/null || { echo "coverage.sh: needs $tool (apt-get install jq gawk)" >&2; exit 2; }
done
[ -x "$POLMC" ] || { echo "coverage.sh: $POLMC not built (cmake --build $BUILD)" >&2; exit 2; }
# shellcheck source=bench/lib.sh
. bench/lib.sh
bench_machine
RUNS=$OUT/coverage_runs
mkdir -p "$RUNS"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$POLMC" scene | jq '.detectors |= map(select(.name == "x0.1" or .name == "x0.3" or .name == "x0.5"))' > "$tmp/paper.json"
"$POLMC" scene | jq '.detectors = [{"name": "wall_1e-4", "position": [0.0001, 0.5, 0], "normal": [0, 0, 1]}]' > "$tmp/near_wall.json"

# case -> scene file and --set options
setup() {
    case $1 in
        paper_a*) scene=$tmp/paper.json; sets=(--set "materials.paper.specular_fraction=${1#paper_a}") ;;
        near_wall_eps*) scene=$tmp/near_wall.json; sets=(--set "estimator.near_wall_radius=${1#near_wall_eps}") ;;
        *) echo "coverage.sh: unknown case $1" >&2; exit 2 ;;
    esac
}

# extract CASE FILE...: one line per run, detector and quantity:
# case,histories,seed,detector,quantity,x,se,se_batch (Δ left out where it is 0 by construction)
extract() {
    local c=$1; shift
    jq -r --arg c "$c" '. as $r | .detectors[] | . as $d |
        ("E_pol", "E_sca", (if $r.delta_zero_by_construction then empty else "rel_diff" end)) as $q |
        [$c, $r.photons, $r.seed, $d.name, $q, $d[$q], $d[$q + "_se"], $d[$q + "_se_batch"]] | @csv' "$@" | tr -d '"'
}

# run CASE N SEED JSON
run() {
    setup "$1"
    "$POLMC" run "$scene" --quiet --seed "$3" --photons "$2" "${sets[@]}" --json "$4"
}

: > "$RUNS/runs.csv.tmp"; : > "$RUNS/truth.csv.tmp"; : > "$RUNS/truth_ordinary.csv.tmp"
N_TRUTH=$((TRUTH_FACTOR * N_LARGE))
start=$(date +%s)
for c in $CASES; do
    t0=$(date +%s)
    truth_case=$c
    [ "${c#near_wall}" != "$c" ] && truth_case=near_wall_eps0.02
    if [ ! -f "$tmp/truth_$truth_case.json" ]; then
        echo "coverage.sh: $truth_case: truth, $N_TRUTH histories" >&2
        run "$truth_case" "$N_TRUTH" 7 "$tmp/truth_$truth_case.json"
    fi
    # the truth, under this case's name
    extract "$c" "$tmp/truth_$truth_case.json" | awk -F, -v OFS=, '{ print $1, $4, $5, $6, $7 }' >> "$RUNS/truth.csv.tmp"
    if [ "$c" != "$truth_case" ]; then
        echo "coverage.sh: $c: its own long run, $N_TRUTH histories (for comparison)" >&2
        run "$c" "$N_TRUTH" 7 "$tmp/own_$c.json"
        extract "$c" "$tmp/own_$c.json" | awk -F, -v OFS=, '{ print $1, $4, $5, $6, $7 }' >> "$RUNS/truth_ordinary.csv.tmp"
    fi
    for size in small large; do
        if [ $size = small ]; then n=$N_SMALL; m=$RUNS_SMALL; base=100000; else n=$N_LARGE; m=$RUNS_LARGE; base=200000; fi
        [ "$m" -gt 0 ] || continue
        echo "coverage.sh: $c: $m runs of $n histories" >&2
        mkdir -p "$tmp/$c/$size"
        for ((i = 1; i <= m; i++)); do
            run "$c" "$n" $((base + i)) "$tmp/$c/$size/$i.json"
        done
        extract "$c" "$tmp/$c/$size"/*.json >> "$RUNS/runs.csv.tmp"
        rm -rf "${tmp:?}/$c/$size"
    done
    echo "coverage.sh: $c: $(( $(date +%s) - t0 )) s" >&2
done
for f in runs truth truth_ordinary; do mv "$RUNS/$f.csv.tmp" "$RUNS/$f.csv"; done
awk -F, -f tests/lib/coverage_stats.awk "$RUNS/truth.csv" "$RUNS/runs.csv" |
    awk -v cpu="$bench_cpu" -v cores="$bench_cores" -v load="$bench_load" -v date="$bench_date" \
        'NR == 1 { print $0 ",cpu,cores,load_average,date"; next } { print $0 "," cpu "," cores "," load "," date }' \
        > "$OUT/coverage.csv.tmp"
mv "$OUT/coverage.csv.tmp" "$OUT/coverage.csv"
echo "coverage.sh: wrote $OUT/coverage.csv in $(( $(date +%s) - start )) s ($bench_cpu, $bench_cores cores, load $bench_load at the start)" >&2
