#!/bin/bash
# The near-wall singularity of the local estimate: the
# relative standard error at a fixed number of histories of a floor detector
# at distance δ from a wall (series "wall": (δ, 0.5, 0)) and from two walls
# (series "corner": (δ, δ, 0)), δ = 1e-1 ... 1e-4, in the paper's room
# (a = 0.6, fresnel n = 1.5, K = 3), with the ordinary local estimate
# (ε = 0) and with the bounded one (estimator.near_wall_radius = ε = $EPS,
# host/physics/near_wall.h): column eps of the CSV.
#
#   bench/near_wall.sh [BUILD_DIR]      (default build)
#
# Environment: ENGINES (default "reference opencl"; an engine that cannot run
# is skipped), N_REFERENCE (default 100000), N_OPENCL (default 1000000),
# SEED (default 5), EPS (default 0.02), OUT (default bench/results).  Writes $OUT/near_wall.csv
# and $OUT/near_wall.png; needs jq and gnuplot.
#
# Why it blows up: a wall point at distance r from the detector's foot is seen
# at cos_p = δ/r (the wall's normal is horizontal), cos_d = z/r, so the local
# estimate of one collision there is ∝ G = δ·z/r⁴.  Its mean over the wall is
# finite (∫ G dA = π/2, whatever δ) but its second moment is
# ∫ G² dA = π/(24 δ²): the per-history SD, hence RSE·sqrt(N), grows like 1/δ
# (the dashed guide in the plot).  Worse, the light comes from collisions
# within a few δ of the foot, which a run of N histories meets only ~N·δ²
# times: at small δ the *sample* SE misses them and understates the error.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/lib.sh disable=SC2154
. bench/lib.sh
BUILD=${1:-build}
POLMC=$BUILD/polmc
ENGINES=${ENGINES:-reference opencl}
N_REFERENCE=${N_REFERENCE:-100000}
N_OPENCL=${N_OPENCL:-1000000}
SEED=${SEED:-5}
EPS=${EPS:-0.02}
OUT=${OUT:-bench/results}
for tool in jq gnuplot; do
    command -v $tool >/dev/null || { echo "near_wall.sh: needs $tool (apt-get install jq gnuplot-nox)" >&2; exit 2; }
done
[ -x "$POLMC" ] || { echo "near_wall.sh: $POLMC not built (cmake --build $BUILD)" >&2; exit 2; }
mkdir -p "$OUT"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

DISTANCES="0.1 0.03 0.01 0.003 0.001 0.0003 0.0001"
near_wall_scene "$POLMC" "$DISTANCES" corner > "$tmp/scene.json"

CSV=$OUT/near_wall.csv
echo "engine,series,distance,E_pol,E_pol_se,rse,rse_sqrt_n,photons,seconds,eps" > "$CSV.tmp"
for engine in $ENGINES; do
  for eps in 0 "$EPS"; do
    N=$N_REFERENCE
    [ "$engine" = opencl ] && N=$N_OPENCL
    echo "near_wall.sh: $engine, eps $eps, $N histories" >&2
    if ! "$POLMC" run "$tmp/scene.json" --engine "$engine" --quiet --seed "$SEED" --photons "$N" \
            --set estimator.near_wall_radius="$eps" --set estimator.image_series=deterministic \
            --json "$tmp/$engine.json"; then
        echo "near_wall.sh: $engine did not run; skipped" >&2
        continue
    fi
    jq -r --arg e "$engine" --arg eps "$eps" '. as $r | [.detectors[] |
        (.name | split("_")) as $n |
        [$e, $n[0], ($n[1] | tonumber), .E_pol, .E_pol_se, (.E_pol_se / .E_pol),
         (.E_pol_se / .E_pol * ($r.photons | sqrt)), $r.photons, $r.seconds, ($eps | tonumber)]] |
        sort_by(.[1], -.[2]) | .[] | @csv' \
        "$tmp/$engine.json" | tr -d '"' >> "$CSV.tmp"
  done
done
mv "$CSV.tmp" "$CSV"
echo "near_wall.sh: wrote $CSV" >&2

# the 1/δ guide through the reference's wall series at δ = 0.01
guide=$(awk -F, '$1 == "reference" && $2 == "wall" && $3 == 0.01 && $10 == 0 { print $7 * 0.01 }' "$CSV")
[ -n "$guide" ] || guide=$(awk -F, 'NR > 1 && $2 == "wall" && $3 == 0.01 && $10 == 0 { print $7 * 0.01; exit }' "$CSV")
gnuplot <<EOF
set terminal pngcairo size 900,600 enhanced font ",11"
set output "$OUT/near_wall.png"
set datafile separator ","
set logscale xy
set format x "10^{%L}"
set format y "10^{%L}"
set xlabel "distance δ of the floor detector from the wall (m)"
set ylabel "RSE · sqrt(N) of E_{pol}"
set title "Near-wall singularity of the local estimate (paper's room, a = 0.6)\nopen: ordinary; filled, dashed: bounded, ε = $EPS m"
set key top right
set grid
plot "$CSV" using (strcol(1) eq "reference" && strcol(2) eq "wall" && \$10 == 0 ? \$3 : 1/0):7 with linespoints lc 1 pt 6 title "reference, (δ, 0.5, 0)", \
     "$CSV" using (strcol(1) eq "reference" && strcol(2) eq "corner" && \$10 == 0 ? \$3 : 1/0):7 with linespoints lc 2 pt 4 title "reference, (δ, δ, 0)", \
     "$CSV" using (strcol(1) eq "opencl" && strcol(2) eq "wall" && \$10 == 0 ? \$3 : 1/0):7 with linespoints lc 3 pt 6 title "opencl, (δ, 0.5, 0)", \
     "$CSV" using (strcol(1) eq "opencl" && strcol(2) eq "corner" && \$10 == 0 ? \$3 : 1/0):7 with linespoints lc 4 pt 4 title "opencl, (δ, δ, 0)", \
     "$CSV" using (strcol(1) eq "reference" && strcol(2) eq "wall" && \$10 > 0 ? \$3 : 1/0):7 with linespoints lc 1 dt 2 pt 7 title "reference, (δ, 0.5, 0), ε", \
     "$CSV" using (strcol(1) eq "reference" && strcol(2) eq "corner" && \$10 > 0 ? \$3 : 1/0):7 with linespoints lc 2 dt 2 pt 5 title "reference, (δ, δ, 0), ε", \
     "$CSV" using (strcol(1) eq "opencl" && strcol(2) eq "wall" && \$10 > 0 ? \$3 : 1/0):7 with linespoints lc 3 dt 2 pt 7 title "opencl, (δ, 0.5, 0), ε", \
     "$CSV" using (strcol(1) eq "opencl" && strcol(2) eq "corner" && \$10 > 0 ? \$3 : 1/0):7 with linespoints lc 4 dt 2 pt 5 title "opencl, (δ, δ, 0), ε", \
     ${guide:-0} / x with lines dt 2 lc rgb "gray40" title "∝ 1/δ"
EOF
echo "near_wall.sh: wrote $OUT/near_wall.png" >&2
