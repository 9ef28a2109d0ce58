#!/bin/bash
# Analog (direct-simulation) estimator against the local estimate, full size,
# on the paper's room: `polmc run --validate-analog R` for disk radii
# R = r_v in $RADII and the cases in $CASES.  Per floor
# detector: the analog estimate of the disk-average illuminance, the local
# estimate at a point jittered uniformly over the same disk (unbiased for the
# same average), their difference in combined SEs, and the gain in figure of
# merit 1/(RSE²·T) of the local estimate over the analog one, each with the
# time of its own pass (the analog pass traces the histories without
# detectors: only the walk).  Both run on the reference engine; the analog
# pass is given the same time as the local one.
#
#   bench/analog.sh [BUILD_DIR]      (default build)
#
# Environment: RADII (default "0.02 0.05 0.1"), N_LOCAL (histories of the
# local pass at K = 3, default 20000; deeper K gets fewer, see plan), SEED
# (default 7), OUT (default bench/results).  Writes $OUT/analog.csv (one row
# per case, r_v, detector) and prints a summary.  Needs awk.
#
# At r_v = 0.1 the disks of x0.1 and x0.9 touch the walls: the jittered local
# estimate then samples points arbitrarily close to a wall, where its
# variance grows like 1/δ² (bench/near_wall.sh) and is not integrable over
# the disk — their FOM and SE there mean nothing.
set -uo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
POLMC=$BUILD/polmc
RADII=${RADII:-0.02 0.05 0.1}
N_LOCAL=${N_LOCAL:-20000}
SEED=${SEED:-7}
OUT=${OUT:-bench/results}
[ -x "$POLMC" ] || { echo "analog.sh: $POLMC not built (cmake --build $BUILD)" >&2; exit 2; }
mkdir -p "$OUT"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# case label, --set arguments, local histories
CASES=(
    "fresnel_a0.6|materials.paper.specular_fraction=0.6|$N_LOCAL"
    "fresnel_a0|materials.paper.specular_fraction=0 estimator.image_order=0|$((N_LOCAL * 4))"
    "fresnel_a1|materials.paper.specular_fraction=1|$((N_LOCAL * 4))"
    "normalized0.5_a0.6_K8|materials.paper.specular_fraction=0.6 materials.paper.specular_model=\"fresnel-normalized\" materials.paper.specular_reflectance=0.5 estimator.image_order=8|$((N_LOCAL / 20))"
)

CSV=$OUT/analog.csv
first=1
for c in "${CASES[@]}"; do
    IFS='|' read -r label sets n <<< "$c"
    # The deterministic series (image orders 1..K): what the committed results used.
    args=(--set estimator.image_series=deterministic)
    for s in $sets; do args+=(--set "$s"); done
    for r in $RADII; do
        echo "analog.sh: $label r_v=$r, local $n histories" >&2
        "$POLMC" run --validate-analog "$r" --photons "$n" --seed "$SEED" "${args[@]}" \
            --csv "$tmp/run.csv" > "$tmp/run.txt"
        rc=$?
        cat "$tmp/run.txt" >&2
        [ $rc -le 1 ] || { echo "analog.sh: polmc failed ($rc)" >&2; exit 1; }
        if [ $first = 1 ]; then
            echo "case,$(head -1 "$tmp/run.csv")" > "$CSV.tmp"
            first=0
        fi
        tail -n +2 "$tmp/run.csv" | sed "s/^/$label,/" >> "$CSV.tmp"
    done
done
mv "$CSV.tmp" "$CSV"
echo "analog.sh: wrote $CSV" >&2

# summary: per case and r_v, the largest |diff|/SE and the FOM gain at the
# centre (x0.5) and over x0.2..x0.8
awk -F, 'NR > 1 {
    k = $1 " r_v=" $5; z = ($10 < 0 ? -$10 : $10); zs = ($15 < 0 ? -$15 : $15);
    if (z > zmax[k]) zmax[k] = z; if (zs > zmax[k]) zmax[k] = zs;
    if ($2 == "x0.5") centre[k] = $20;
    if ($2 != "x0.1" && $2 != "x0.9") { if (!(k in lo) || $20 < lo[k]) lo[k] = $20; if ($20 > hi[k]) hi[k] = $20 }
    if (!(k in order)) { order[k] = ++n; keys[n] = k }
  } END {
    printf "%-34s %12s %16s %22s\n", "case", "max|diff|/SE", "FOM gain x0.5", "FOM gain x0.2..x0.8";
    for (i = 1; i <= n; i++) { k = keys[i]; printf "%-34s %12.2f %16.3g %10.3g .. %-10.3g\n", k, zmax[k], centre[k], lo[k], hi[k] }
  }' "$CSV"
