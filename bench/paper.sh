#!/bin/bash
# The paper's experiment (issue 4): the paper's room with nine floor
# detectors, specular_fraction a = 0, 0.1, ..., 1, for both specular models —
# physical `fresnel` (n = 1.5) and `fresnel-normalized` with
# specular_reflectance 0.5 — polarized and scalar in the same correlated run.
#
#   bench/paper.sh [BUILD_DIR]      (default build)
#
# Environment: ENGINE (opencl|reference, default opencl), SECONDS_PER_RUN
# (time limit of each of the 22 runs, default 20), MAX_PHOTONS (default 1e8),
# OUT (default bench/results).
# Writes $OUT/paper.csv (one row per model, a, detector), $OUT/paper.png
# (E along the detector line, polarized solid, scalar dashed, and Δ(a) with
# error bars) and $OUT/paper_runs/*.json.  Needs jq and gnuplot (Debian:
# jq gnuplot-nox); installs nothing.
#
# Image order: physical Fresnel at n = 1.5 converges by K = 3 (the share of
# order 3 is reported per run).  fresnel-normalized decays ~0.87·a per order
# (polarized), so K = ceil(log 1e-4 / log(0.87 a)), capped at 30; the share of
# the last order is in the CSV, and the tail beyond K is at most
# share·q/(1−q) with q = 0.87·a (README).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
POLMC=$BUILD/polmc
ENGINE=${ENGINE:-opencl}
SECONDS_PER_RUN=${SECONDS_PER_RUN:-20}
MAX_PHOTONS=${MAX_PHOTONS:-1e8}
OUT=${OUT:-bench/results}
for tool in jq gnuplot; do
    command -v $tool >/dev/null || { echo "paper.sh: needs $tool (apt-get install jq gnuplot-nox)" >&2; exit 2; }
done
[ -x "$POLMC" ] || { echo "paper.sh: $POLMC not built (cmake --build $BUILD)" >&2; exit 2; }
mkdir -p "$OUT/paper_runs"

order_for() {  # model a -> K
    if [ "$1" = fresnel ]; then echo 3; return; fi
    awk -v a="$2" 'BEGIN { if (a == 0) { print 0; exit }
        q = 0.87 * a; k = log(1e-4) / log(q); k = (k == int(k)) ? k : int(k) + 1;
        if (k < 3) k = 3; if (k > 30) k = 30; print k }'
}

CSV=$OUT/paper.csv
echo "model,a,image_order,detector,x,E_pol,E_pol_se,E_sca,E_sca_se,rel_diff,rel_diff_se,rel_diff_se_independent,image_truncation_share,photons,seconds" > "$CSV.tmp"
for model in fresnel fresnel-normalized; do
    for a in 0 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9 1; do
        K=$(order_for $model $a)
        sets=(--set "materials.paper.specular_fraction=$a" --set "materials.paper.specular_model=\"$model\""
              --set "estimator.image_order=$K")
        [ $model = fresnel-normalized ] && sets+=(--set "materials.paper.specular_reflectance=0.5")
        json=$OUT/paper_runs/${model}_a$a.json
        echo "paper.sh: $model a=$a K=$K ($ENGINE, ${SECONDS_PER_RUN}s)" >&2
        "$POLMC" run --engine "$ENGINE" --quiet --seed 2019 --photons "$MAX_PHOTONS" \
            --time-limit "$SECONDS_PER_RUN" "${sets[@]}" --json "$json"
        # SE of Δ that two independent runs (polarized, scalar) of the same
        # total cost would give: each gets half the histories, so each RSE
        # grows by √2: (1+Δ)·sqrt(2·(rse_pol² + rse_sca²)).
        jq -r --arg m $model --arg a $a '. as $r | .detectors[] |
            [$m, $a, $r.image_order, .name, .position[0], .E_pol, .E_pol_se, .E_sca, .E_sca_se,
             .rel_diff, .rel_diff_se,
             ((1 + .rel_diff) * (2 * ((.E_pol_se / .E_pol) * (.E_pol_se / .E_pol)
                                    + (.E_sca_se / .E_sca) * (.E_sca_se / .E_sca))) | sqrt),
             $r.image_truncation_share, $r.photons, $r.seconds] | @csv' "$json" | tr -d '"' >> "$CSV.tmp"
    done
done
mv "$CSV.tmp" "$CSV"

gnuplot <<EOF
set terminal pngcairo size 1400,1000 font "sans,11"
set output "$OUT/paper.png"
set datafile separator ","
set multiplot layout 2,2 title "polmc: the paper's room (1×1×1, ρ_d = 0.5, R = 0.05), nine floor detectors (x, 0.5, 0)"
set key top center horizontal font ",9"
set xlabel "detector x [m]"; set ylabel "E / Φ [lx/lm]"
do for [m in "fresnel fresnel-normalized"] {
  set title sprintf("%s: E along the line (polarized solid, scalar dashed)", m)
  plot for [a in "0 0.3 0.6 1"] "$CSV" using (strcol(1) eq m && \$2 == a+0 ? \$5 : 1/0):6 \
         with linespoints lw 2 pt 7 ps 0.6 lc (a*10+1) title sprintf("a = %s", a), \
       for [a in "0 0.3 0.6 1"] "$CSV" using (strcol(1) eq m && \$2 == a+0 ? \$5 : 1/0):8 \
         with lines dt 2 lw 2 lc (a*10+1) notitle
}
set xlabel "specular fraction a"; set ylabel "Δ = E_pol/E_sca − 1 [%]"
set key top left
do for [m in "fresnel fresnel-normalized"] {
  set title sprintf("%s: polarization effect Δ(a) ± 1 SE", m)
  plot for [d in "x0.1 x0.3 x0.5"] "$CSV" using (strcol(1) eq m && strcol(4) eq d ? \$2 : 1/0):(100*\$10):(100*\$11) \
         with yerrorlines lw 2 pt 7 ps 0.6 title d
}
unset multiplot
EOF
echo "paper.sh: wrote $CSV and $OUT/paper.png" >&2
