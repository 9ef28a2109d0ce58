#!/bin/bash
# Error against run time: both engines on the paper's scene, side by
# side in one invocation, each for the same wall-clock budget, with the
# convergence log; then RSE against seconds, log-log, with the T^-1/2 guide.
#
#   bench/convergence.sh [BUILD_DIR]          (default build)
#
# Environment: SECONDS_PER_RUN (default 30), A (specular_fraction, default
# 0.6), OUT (default bench/results).  Writes $OUT/convergence_<engine>.csv
# (the --convergence logs), $OUT/convergence_<engine>.json,
# $OUT/fom.csv (figure of merit 1/(RSE²·T) per detector and engine, and the
# ratio) and $OUT/convergence.png.  Needs jq and gnuplot (Debian: jq
# gnuplot-nox); installs nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
POLMC=$BUILD/polmc
SECONDS_PER_RUN=${SECONDS_PER_RUN:-30}
A=${A:-0.6}
OUT=${OUT:-bench/results}
for tool in jq gnuplot; do
    command -v $tool >/dev/null || { echo "convergence.sh: needs $tool (apt-get install jq gnuplot-nox)" >&2; exit 2; }
done
[ -x "$POLMC" ] || { echo "convergence.sh: $POLMC not built" >&2; exit 2; }
mkdir -p "$OUT"

for engine in reference opencl; do
    echo "convergence.sh: $engine, ${SECONDS_PER_RUN}s, a=$A" >&2
    "$POLMC" run --engine $engine --quiet --seed 4 --time-limit "$SECONDS_PER_RUN" \
        --set "materials.paper.specular_fraction=$A" --set estimator.image_series=deterministic \
        --convergence "$OUT/convergence_$engine.csv" --json "$OUT/convergence_$engine.json"
done

{
    echo "detector,fom_reference,fom_opencl,ratio,rse_reference,rse_opencl,seconds_reference,seconds_opencl,photons_reference,photons_opencl"
    jq -r -s '.[0] as $r | .[1] as $o | range(0; $r.detectors | length) as $i |
        ($r.detectors[$i]) as $a | ($o.detectors[$i]) as $b |
        [$a.name, $a.figure_of_merit, $b.figure_of_merit, ($b.figure_of_merit / $a.figure_of_merit),
         ($a.E_pol_se / $a.E_pol), ($b.E_pol_se / $b.E_pol), $r.seconds, $o.seconds, $r.photons, $o.photons] | @csv' \
        "$OUT/convergence_reference.json" "$OUT/convergence_opencl.json" | tr -d '"'
} > "$OUT/fom.csv"

# The guide: T^-1/2 through the reference's last point at the centre detector.
last=$(awk -F, '$3 == "x0.5" { t = $2; r = $4 / $5 } END { print t, 1 / r }' "$OUT/convergence_reference.csv")
read -r T0 R0 <<< "$last"
gnuplot <<EOF
set terminal pngcairo size 1000,700 font "sans,11"
set output "$OUT/convergence.png"
set datafile separator ","
set logscale xy
set format y "10^{%L}"
set xlabel "wall-clock seconds"
set ylabel "relative standard error of E_pol"
set title "polmc: RSE against run time, paper's room, a = $A (detectors x0.1 and x0.5)"
set key bottom left
guide(t) = $R0 * sqrt($T0 / t)
plot "$OUT/convergence_reference.csv" using (strcol(3) eq "x0.5" ? \$2 : 1/0):(\$5/\$4) with points pt 7 ps 0.8 lc 1 title "reference x0.5", \
     "$OUT/convergence_reference.csv" using (strcol(3) eq "x0.1" ? \$2 : 1/0):(\$5/\$4) with points pt 6 ps 0.8 lc 1 title "reference x0.1", \
     "$OUT/convergence_opencl.csv" using (strcol(3) eq "x0.5" ? \$2 : 1/0):(\$5/\$4) with points pt 7 ps 0.8 lc 2 title "OpenCL x0.5", \
     "$OUT/convergence_opencl.csv" using (strcol(3) eq "x0.1" ? \$2 : 1/0):(\$5/\$4) with points pt 6 ps 0.8 lc 2 title "OpenCL x0.1", \
     guide(x) with lines dt 2 lc rgb "black" title "T^{-1/2}"
EOF
echo "convergence.sh: wrote $OUT/convergence.png and $OUT/fom.csv" >&2
