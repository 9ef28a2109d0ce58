#!/bin/bash
# The paper's room with metal specular parts (METHOD §3.2): Δ =
# E_pol/E_sca − 1 at the nine floor detectors for the specular part of every
# face made of aluminium (N = 0.96 + 6.69i at 550 nm) or silver
# (0.12 + 3.3i), beside glass (n = 1.5) for comparison, at a = 0.6 and 1,
# ρ_d = 0.5 unchanged, physical fresnel, the default estimator (orders 1..3
# exact, the rest sampled, q auto), OpenCL engine, seed 2019, SECONDS of wall
# time per run.
#
#   bench/metals.sh [BUILD_DIR] [SECONDS] [OUT_DIR]
#
# Defaults: build, 15, bench/results.  Writes OUT_DIR/metals.csv (every
# detector) and prints Δ at x0.1 and x0.5 (in %, ± one SE).  Needs python3.
# POLMC_BENCH_ARGS adds polmc options (e.g. "--device 1").  SERIES=1 also
# sums the a = 1 rooms' image series without Monte Carlo
# (bench/metals_series.c, ~10 min on 2 cores) into OUT_DIR/metals_series.csv.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/lib.sh disable=SC2154
. "$here/lib.sh"
build=${1:-build}
secs=${2:-15}
out_dir=${3:-$here/results}
polmc=$build/polmc
[ -x "$polmc" ] || { echo "metals: no polmc in $build (build first)" >&2; exit 2; }
command -v python3 > /dev/null || { echo "metals: needs python3" >&2; exit 2; }
mkdir -p "$out_dir"
csv=$out_dir/metals.csv
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
bench_machine
echo "material,n,k,a,image_tail_ratio,detector,x,E_pol,E_pol_se,E_sca,E_sca_se,rel_diff,rel_diff_se,histories,seconds,device,cpu,cores,load_average,date" > "$csv"
printf '%-10s %-12s %4s %6s %26s %26s %10s %5s\n' material ior a q "delta x0.1 [%]" "delta x0.5 [%]" histories load
for mat in glass aluminium silver; do
    case $mat in
        glass) ior=1.5 ;;
        aluminium) ior='[0.96, 6.69]' ;;
        silver) ior='[0.12, 3.3]' ;;
    esac
    for a in 0.6 1; do
        json=$tmp/$mat$a.json
        load=$(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo '?')
        # shellcheck disable=SC2086
        "$polmc" run --engine opencl --quiet --seed 2019 --time-limit "$secs" \
            --set "materials.paper.specular_fraction=$a" --set "materials.paper.ior=$ior" \
            ${POLMC_BENCH_ARGS:-} --json "$json" > /dev/null
        python3 - "$json" "$mat" "$a" "$csv" "$load" "$bench_cpu" "$bench_cores" "$bench_date" <<'EOF'
import json, sys
f, mat, a, csv, load = sys.argv[1:6]
r = json.load(open(f))
ior = r["scene"]["materials"]["paper"]["ior"]
n, k = (ior[0], ior[1]) if isinstance(ior, list) else (ior, 0)
dets = r["detectors"]
by = {d["name"]: d for d in dets}
print("%-10s %-12s %4s %6.3f %13.6f ± %-10.6f %13.6f ± %-10.6f %10d %5s" % (
    mat, "%g%+gi" % (n, k) if k else "%g" % n, a, r["image_tail_ratio"],
    100 * by["x0.1"]["rel_diff"], 100 * by["x0.1"]["rel_diff_se"],
    100 * by["x0.5"]["rel_diff"], 100 * by["x0.5"]["rel_diff_se"], r["photons"], load))
with open(csv, "a") as out:
    for d in dets:
        out.write(",".join(str(v) for v in (
            mat, n, k, a, r["image_tail_ratio"], d["name"], d["position"][0], d["E_pol"], d["E_pol_se"],
            d["E_sca"], d["E_sca_se"], d["rel_diff"], d["rel_diff_se"], r["photons"], r["seconds"],
            r["device"].replace(",", " "), sys.argv[6], sys.argv[7], load, sys.argv[8])) + "\n")
EOF
    done
done
echo "metals: wrote $csv ($bench_cpu, $bench_cores cores)"
if [ "${SERIES:-0}" = 1 ]; then
    cc=${CC:-cc}
    "$cc" -std=c11 -O2 -I"$here/../host" -I"$here/../include" -o "$tmp/metals_series" \
        "$here/metals_series.c" "$build/libpolmc.a" -lm
    scsv=$out_dir/metals_series.csv
    echo "n,k,nmax,sum_pol,sum_sca,tail_pol,tail_sca,delta" > "$scsv"
    "$tmp/metals_series" 0.96 6.69 160 >> "$scsv"
    "$tmp/metals_series" 0.12 3.3 200 >> "$scsv"
    echo "metals: wrote $scsv"
    cat "$scsv"
fi
