#!/bin/bash
# The image series at equal error: the stochastic tail (orders
# 1..K exact, one sampled image of order > K per scoring event) against the
# deterministic series truncated at K = 3, 8 and 30, on the paper's room,
# OpenCL engine, side by side in one run.  For each model (physical fresnel
# n = 1.5; fresnel-normalized rho_s = 0.5) and a = 0.6, 0.8, 1, every
# configuration runs SECONDS of wall time; per detector x0.5 and x0.1 it
# reports Δ ± SE, the figure of merit of Δ, 1/(SE(Δ)²·T) (and of E_pol), the
# histories per second, and the deterministic runs' distance from the
# stochastic K = 3 estimate in units of their combined SE (a truncation
# bias shows as many SE).
#
#   bench/image_series.sh [BUILD_DIR] [SECONDS] [OUT_DIR]
#
# Defaults: build, 10, bench/results.  Writes OUT_DIR/image_series.csv and
# prints a table.  Needs python3 (JSON).  Extra polmc options for every run
# in POLMC_BENCH_ARGS (e.g. "--device 1").  CASES overrides the list of
# model:a cases (default "fresnel:0.6 fresnel:1 normalized:0.6 normalized:0.8
# normalized:1"), CONFIGS the series configurations (default "s0 s1 s3 d3 d8
# d30": sK the stochastic series with K exact orders, dK deterministic).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/lib.sh disable=SC2154
. "$here/lib.sh"
build=${1:-build}
secs=${2:-10}
out_dir=${3:-$here/results}
polmc=$build/polmc
[ -x "$polmc" ] || { echo "image_series: no polmc in $build (build first)" >&2; exit 2; }
command -v python3 > /dev/null || { echo "image_series: needs python3" >&2; exit 2; }
mkdir -p "$out_dir"
csv=$out_dir/image_series.csv
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
extra=${POLMC_BENCH_ARGS:-}
cases=${CASES:-"fresnel:0.6 fresnel:1 normalized:0.6 normalized:0.8 normalized:1"}
configs=${CONFIGS:-"s0 s1 s3 d3 d8 d30"}
bench_machine

echo "model,a,series,K,detector,rel_diff,rel_diff_se,fom_delta,E_pol,E_pol_se,fom_E,histories,seconds,histories_per_second,image_tail_ratio,dist_from_s3_in_se,cpu,cores,load_average,date" > "$csv"
printf '%-10s %4s %-6s %-6s %14s %12s %11s %11s %10s %8s\n' model a series det "delta [%]" "SE [%]" "FOM(delta)" "FOM(E)" "hist/s" "vs s3"
for c in $cases; do
    model=${c%%:*} a=${c#*:}
    margs=(--set "materials.paper.specular_fraction=$a")
    [ "$model" = normalized ] && margs+=(--set 'materials.paper.specular_model="fresnel-normalized"'
                                         --set materials.paper.specular_reflectance=0.5)
    for cfg in $configs; do
        K=${cfg#?}
        series=stochastic; [ "${cfg%"$K"}" = d ] && series=deterministic
        # shellcheck disable=SC2086
        "$polmc" run "${margs[@]}" --set estimator.image_series="$series" --set estimator.image_order="$K" \
            --time-limit "$secs" --quiet --json "$tmp/$model$a$cfg.json" $extra > /dev/null 2> "$tmp/err" ||
            { echo "image_series: $model a=$a $cfg failed: $(head -1 "$tmp/err")" >&2; continue; }
    done
    python3 - "$tmp" "$model" "$a" "$csv" "$bench_cpu" "$bench_cores" "$bench_load" "$bench_date" $configs <<'EOF'
import json, math, os, sys
tmp, model, a, csv, cpu, cores, load, date = sys.argv[1:9]
configs = sys.argv[9:]
runs = {}
for cfg in configs:
    f = os.path.join(tmp, model + a + cfg + ".json")
    if os.path.exists(f):
        runs[cfg] = json.load(open(f))
ref = runs.get("s3")
with open(csv, "a") as out:
    for det in (4, 0):
        for cfg, r in runs.items():
            d = r["detectors"][det]
            T = r["seconds"]
            fd = 1 / (d["rel_diff_se"] ** 2 * T) if d["rel_diff_se"] > 0 else float("inf")
            fe = 1 / ((d["E_pol_se"] / d["E_pol"]) ** 2 * T) if d["E_pol_se"] > 0 else float("inf")
            dist = ""
            if ref is not None and cfg != "s3":
                rd = ref["detectors"][det]
                se = math.hypot(d["rel_diff_se"], rd["rel_diff_se"])
                dist = "%.1f" % ((d["rel_diff"] - rd["rel_diff"]) / se) if se > 0 else ""
            q = r.get("image_tail_ratio", "")
            print("%-10s %4s %-6s %-6s %14.6f %12.6f %11.3g %11.3g %10.0f %8s" % (
                model, a, cfg, d["name"], 100 * d["rel_diff"], 100 * d["rel_diff_se"], fd, fe,
                r["photons"] / T, dist))
            out.write(",".join(str(v) for v in (
                model, a, r["image_series"], r["image_order"], d["name"], d["rel_diff"], d["rel_diff_se"],
                fd, d["E_pol"], d["E_pol_se"], fe, r["photons"], T, r["photons"] / T, q, dist,
                cpu, cores, load, date)) + "\n")
EOF
done
echo "image_series: wrote $csv ($bench_cpu, $bench_cores cores, load $bench_load at the start)"
