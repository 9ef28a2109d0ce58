#!/bin/sh
# Does polarization change the illuminance in a room built of real surfaces?
# (METHOD §3.4–3.5; the table in docs/USER_GUIDE.md "Real surfaces".)  Every
# face of the paper's room, and every material of the office example
# (docs/examples/office.json, keeping its diffuse reflectances), takes the
# surface of each row; the engine (reference by default: the stored results
# are its) gives Δ = E_pol/E_sca − 1 and the DoP at the paper room's x = 0.1
# and x = 0.5, and Δ of the office work plane's E_avg, each with its SE.
#
#   bench/surfaces.sh [BUILD_DIR] [PAPER_HISTORIES] [OFFICE_HISTORIES] [SEED] [ENGINE]
set -eu
build=${1:-build}
np=${2:-200000}
no=${3:-20000}
seed=${4:-1}
engine=${5:-reference}
root=$(cd "$(dirname "$0")/.." && pwd)
command -v jq >/dev/null || { echo "surfaces: needs jq" >&2; exit 2; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
# name | specular_fraction | ior | roughness | diffuse_model
rows='smooth_fresnel_paper|0.6|1.5|0|lambert
matte_paint|0|1.5|0|fresnel
satin_paint|0.3|1.5|0.3|fresnel
gloss_paint|0.3|1.5|0.07|fresnel
polished_stone|0.3|1.6|0|fresnel
brushed_aluminium|1|[0.96,6.69]|0.2|lambert
anodised_aluminium|1|[0.96,6.69]|0.3|lambert'
sets() {  # sets MATERIAL A IOR ALPHA MODEL
    echo "--set materials.$1.specular_fraction=$2 --set materials.$1.ior=$3 --set materials.$1.roughness=$4 --set materials.$1.diffuse_model=$5"
}
echo "# $engine engine; paper room $np histories, office $no histories, seed $seed; $(nproc) cores; $(date -u +%Y-%m-%d)"
echo "surface,a,ior,roughness,diffuse_model,delta_x0.1,se,delta_x0.5,se,dop_x0.1,se,dop_x0.5,se,office_delta_E_avg,se,office_E_avg,se"
echo "$rows" | while IFS='|' read -r name a ior al model; do
    # shellcheck disable=SC2046
    "$build/polmc" run --engine "$engine" --photons "$np" --seed "$seed" --quiet --json "$tmp/p.json" \
        $(sets paper "$a" "$ior" "$al" "$model") 2>/dev/null
    # shellcheck disable=SC2046
    "$build/polmc" run --engine "$engine" "$root/docs/examples/office.json" --photons "$no" --seed "$seed" \
        --quiet --json "$tmp/o.json" $(sets ceiling "$a" "$ior" "$al" "$model") \
        $(sets walls "$a" "$ior" "$al" "$model") $(sets floor "$a" "$ior" "$al" "$model") 2>/dev/null
    p=$(jq -r '[.detectors[0].rel_diff, .detectors[0].rel_diff_se, .detectors[4].rel_diff, .detectors[4].rel_diff_se,
                .detectors[0].dop, .detectors[0].dop_se, .detectors[4].dop, .detectors[4].dop_se] | @csv' "$tmp/p.json")
    o=$(jq -r '[.grids[0].rel_diff, .grids[0].rel_diff_se, .grids[0].E_avg, .grids[0].E_avg_se] | @csv' "$tmp/o.json")
    echo "$name,$a,\"$ior\",$al,$model,$p,$o"
done
