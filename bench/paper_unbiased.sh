#!/bin/bash
# The paper's room with the unbiased image series: Δ = E_pol/E_sca − 1
# at the centre detector x0.5 and at x0.1 for both specular models (physical
# fresnel n = 1.5; fresnel-normalized rho_s = 0.5) and a = 0.6, 0.8, 1, with
# the default estimator (orders 1..3 exact, the rest sampled, q auto), OpenCL
# engine, seed 2019, SECONDS of wall time per run.  No truncation, no
# extrapolation.
#
#   bench/paper_unbiased.sh [BUILD_DIR] [SECONDS] [OUT_DIR]
#
# Defaults: build, 60, bench/results.  Writes OUT_DIR/paper_unbiased.csv and
# prints a table (Δ in %, ± one SE).  Needs python3.  POLMC_BENCH_ARGS adds
# polmc options (e.g. "--device 1").
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/lib.sh disable=SC2154
. "$here/lib.sh"
build=${1:-build}
secs=${2:-60}
out_dir=${3:-$here/results}
polmc=$build/polmc
[ -x "$polmc" ] || { echo "paper_unbiased: no polmc in $build (build first)" >&2; exit 2; }
command -v python3 > /dev/null || { echo "paper_unbiased: needs python3" >&2; exit 2; }
mkdir -p "$out_dir"
csv=$out_dir/paper_unbiased.csv
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
bench_machine
echo "model,a,image_order,image_tail_ratio,detector,E_pol,E_pol_se,E_sca,E_sca_se,rel_diff,rel_diff_se,histories,seconds,cpu,cores,load_average,date" > "$csv"
printf '%-19s %4s %6s %24s %24s %10s\n' model a q "delta x0.5 [%]" "delta x0.1 [%]" histories
for model in fresnel fresnel-normalized; do
    for a in 0.6 0.8 1; do
        sets=(--set "materials.paper.specular_fraction=$a" --set "materials.paper.specular_model=\"$model\"")
        [ $model = fresnel-normalized ] && sets+=(--set materials.paper.specular_reflectance=0.5)
        json=$tmp/$model$a.json
        # shellcheck disable=SC2086
        "$polmc" run --quiet --seed 2019 --time-limit "$secs" "${sets[@]}" ${POLMC_BENCH_ARGS:-} \
            --json "$json" > /dev/null
        python3 - "$json" "$model" "$a" "$csv" "$bench_cpu" "$bench_cores" "$bench_load" "$bench_date" <<'EOF'
import json, sys
f, model, a, csv = sys.argv[1:5]
r = json.load(open(f))
d5, d1 = r["detectors"][4], r["detectors"][0]
print("%-19s %4s %6.3f %12.5f ± %-9.5f %12.5f ± %-9.5f %10d" % (
    model, a, r["image_tail_ratio"], 100 * d5["rel_diff"], 100 * d5["rel_diff_se"],
    100 * d1["rel_diff"], 100 * d1["rel_diff_se"], r["photons"]))
with open(csv, "a") as out:
    for d in (d5, d1):
        out.write(",".join(str(v) for v in (
            model, a, r["image_order"], r["image_tail_ratio"], d["name"], d["E_pol"], d["E_pol_se"],
            d["E_sca"], d["E_sca_se"], d["rel_diff"], d["rel_diff_se"], r["photons"], r["seconds"])
            + tuple(sys.argv[5:9])) + "\n")
EOF
    done
done
echo "paper_unbiased: wrote $csv ($bench_cpu, $bench_cores cores, load $bench_load at the start)"
