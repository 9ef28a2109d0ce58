#!/bin/bash
# The truth of a floor detector 10⁻⁴ m from a wall (README "The truth near
# the wall"), from the detectors farther out, where the ordinary local
# estimate can be trusted.  The paper's room (the built-in scene: a = 0.6,
# fresnel n = 1.5, K = 3 with the stochastic tail), floor detectors at
# (δ, 0.5, 0) for δ in DISTANCES, all in one run per estimator: the ordinary
# local estimate (ε = 0) and the remedy estimator.near_wall_radius = ε for
# each ε in EPSILONS.
#
#   bench/near_wall_truth.sh [BUILD_DIR] [OUT_DIR]
#
# Why: at δ = 10⁻⁴ the wall's light comes from wall points within a few δ of
# the detector's foot (∫ G dA = π/2 over the wall, half of it from within
# ~δ of the foot), which a run of N histories meets ~0.4·N·δ² times: runs of
# 10⁶ histories meet it ~0.004 times and miss that light altogether, while
# their sample SE does not show it.  At δ >= ~3·10⁻³ a run of 2·10⁷
# histories meets the near part of the wall hundreds of times, so the
# ordinary estimate is right there, and E(δ) is smooth in δ: its diffuse
# part, fitted as c0 + c1·δ over δ in FIT_MIN … FIT_MAX (weighted least
# squares, one run, so the points are correlated and the fit's SE is only
# indicative), extrapolates to δ = 10⁻⁴.  The direct and image parts have
# no near-wall singularity and are taken at δ = 10⁻⁴ itself.
#
# Environment: N (histories per run, default 2e7), SEED (11), EPSILONS
# ("0.02 0.005"), FIT_MIN (0.002), FIT_MAX (0.02).  Writes
# OUT_DIR/near_wall_truth.csv (every detector of every run) and prints the
# extrapolation beside each run's value at δ = 10⁻⁴.  Needs jq.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/lib.sh disable=SC2154
. bench/lib.sh
BUILD=${1:-build}
OUT=${2:-bench/results}
POLMC=$BUILD/polmc
N=${N:-2e7}
SEED=${SEED:-11}
EPSILONS=${EPSILONS:-0.02 0.005}
FIT_MIN=${FIT_MIN:-0.002}
FIT_MAX=${FIT_MAX:-0.02}
command -v jq > /dev/null || { echo "near_wall_truth.sh: needs jq (apt-get install jq)" >&2; exit 2; }
[ -x "$POLMC" ] || { echo "near_wall_truth.sh: $POLMC not built (cmake --build $BUILD)" >&2; exit 2; }
mkdir -p "$OUT"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

DISTANCES="0.1 0.05 0.03 0.02 0.015 0.01 0.007 0.005 0.003 0.002 0.001 0.0001"
near_wall_scene "$POLMC" "$DISTANCES" > "$tmp/scene.json"

CSV=$OUT/near_wall_truth.csv
echo "eps,distance,E_pol,E_pol_se,E_direct,E_direct_se,E_images,E_images_se,E_diffuse,E_diffuse_se,photons,seed,seconds" > "$CSV.tmp"
for eps in 0 $EPSILONS; do
    echo "near_wall_truth.sh: eps $eps, $N histories" >&2
    "$POLMC" run "$tmp/scene.json" --quiet --seed "$SEED" --photons "$N" \
        --set estimator.near_wall_radius="$eps" --json "$tmp/eps$eps.json" 2> "$tmp/err" ||
        { cat "$tmp/err" >&2; exit 1; }
    jq -r --arg eps "$eps" '. as $r | .detectors[] |
        [($eps | tonumber), (.name | ltrimstr("wall_") | tonumber), .E_pol, .E_pol_se, .E_direct,
         .E_direct_se, .E_images, .E_images_se, .E_diffuse, .E_diffuse_se, $r.photons, $r.seed,
         $r.seconds] | @csv' "$tmp/eps$eps.json" >> "$CSV.tmp"
done
mv "$CSV.tmp" "$CSV"
echo "near_wall_truth.sh: wrote $CSV" >&2

# the extrapolation from the ordinary run, then every run's value at 1e-4
awk -F, -v lo="$FIT_MIN" -v hi="$FIT_MAX" '
NR == 1 { next }
$1 == 0 && $2 >= lo && $2 <= hi {
    w = 1 / ($10 * $10); sw += w; sx += w * $2; sy += w * $9; sxx += w * $2 * $2; sxy += w * $2 * $9
}
$2 == 0.0001 { at[$1] = $3; se[$1] = $4; dir[$1] = $5; img[$1] = $7; imgse[$1] = $8; eps[++n] = $1 }
END {
    d = sw * sxx - sx * sx
    c1 = (sw * sxy - sx * sy) / d; c0 = (sxx * sy - sx * sxy) / d
    c0se = sqrt(sxx / d)
    dif = c0 + c1 * 0.0001
    truth = dir[0] + img[0] + dif
    printf "diffuse part fitted over %g <= delta <= %g (ordinary run): %.5f + %.4f*delta (intercept SE %.5f)\n", lo, hi, c0, c1, c0se
    printf "extrapolated truth at 1e-4: direct %.5f + images %.5f + diffuse %.5f = %.5f (+- %.5f)\n", dir[0], img[0], dif, truth, sqrt(c0se * c0se + imgse[0] * imgse[0])
    for (i = 1; i <= n; i++)
        printf "run eps %-6s at 1e-4: %.5f +- %.5f  (%+.1f SE from the extrapolation)\n", eps[i], at[eps[i]], se[eps[i]], (at[eps[i]] - truth) / se[eps[i]]
}' "$CSV"
