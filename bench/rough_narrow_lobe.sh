#!/bin/sh
# The narrow-lobe limit of rough faces (METHOD §3.4): in the paper's room
# (a = 0.6, physical Fresnel) with every face rough at α, the reference
# engine's E and its RSE at x = 0.5 and how many of the nine detectors fail
# the statistical checks (METHOD §8.5), for α from 0.001 up and α = 0 (the
# smooth mirror, scored by the image chains).  Same seed and history count
# for every α.
#
#   bench/rough_narrow_lobe.sh [BUILD_DIR] [HISTORIES] [SEED]
set -eu
build=${1:-build}
n=${2:-40000}
seed=${3:-2}
command -v jq >/dev/null || { echo "rough_narrow_lobe: needs jq" >&2; exit 2; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo "# paper room, a = 0.6, every face rough at alpha; reference engine, $n histories, seed $seed; $(nproc) cores; $(date -u +%Y-%m-%d)"
echo "alpha,E_x0.5,E_se,rse_percent,fom_ratio_to_smooth,detectors_failing_checks,vov_x0.5"
for al in 0 0.2 0.1 0.05 0.03 0.01 0.003 0.001; do
    "$build/polmc" run --engine reference --set materials.paper.roughness=$al --photons "$n" --seed "$seed" \
        --quiet --json "$tmp/r.json" 2>/dev/null
    jq -r --arg a "$al" '[$a, .detectors[4].E_pol, .detectors[4].E_pol_se,
        100 * .detectors[4].E_pol_se / .detectors[4].E_pol, .checks.detectors_failed,
        .detectors[4].checks.E_pol.vov] | @csv' "$tmp/r.json" | tr -d '"' > "$tmp/row"
    [ "$al" = 0 ] && rse0=$(cut -d, -f4 "$tmp/row")
    awk -F, -v r0="$rse0" '{ printf "%s,%.6f,%.6f,%.3f,%.3f,%s,%.4g\n", $1, $2, $3, $4, (r0 / $4)^2, $5, $6 }' "$tmp/row"
done
