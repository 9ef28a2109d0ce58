#!/bin/bash
# The paper's experiment: the paper's room with nine floor
# detectors, specular_fraction a = 0, 0.1, ..., 1, for both specular models —
# physical `fresnel` (n = 1.5) and `fresnel-normalized` with
# specular_reflectance 0.5 — polarized and scalar in the same correlated run.
#
#   bench/paper.sh [BUILD_DIR]      (default build)
#
# Environment: ENGINE (opencl|reference, default opencl), SCALE (multiplies
# the histories of every run, default 1), SECONDS_PER_RUN (a guard on each of
# the 22 runs, default 120), OUT (default bench/results).
# Writes $OUT/paper.csv (one row per model, a, detector), $OUT/paper.png
# (E along the detector line, polarized solid, scalar dashed, and Δ(a) with
# error bars) and $OUT/paper_runs/*.json.  Needs jq; gnuplot (Debian:
# gnuplot-nox) only for the figure: without it the CSV and the JSON are
# still written and the plot is skipped with a note.  Installs nothing.
#
# Image order and run length per point (fixed, so that the figures are
# reproducible; SECONDS_PER_RUN only guards against a slow device):
# physical Fresnel at n = 1.5 converges by K = 3 (the share of order 3 is
# ~6e-5 of E), 10^6 histories.  fresnel-normalized decays slowly (METHOD §5):
# the order-K share of E is kept ≲ 3e-4 with K = 5 (a ≤ 0.3), 8 (≤ 0.6),
# 12 (≤ 0.8), 20 (0.9), 30 (1); the per-order ratio measured at a = 1 is
# 0.87, so the tail beyond K is ≈ share·0.87/0.13 (README).  Higher orders
# cost ~K⁴ per history but carry almost no variance, so fewer histories
# suffice there.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
POLMC=$BUILD/polmc
ENGINE=${ENGINE:-opencl}
SECONDS_PER_RUN=${SECONDS_PER_RUN:-120}
SCALE=${SCALE:-1}   # multiplies every run's histories (e.g. 0.01 for a smoke test)
OUT=${OUT:-bench/results}
command -v jq >/dev/null || { echo "paper.sh: needs jq (apt-get install jq)" >&2; exit 2; }
have_gnuplot=1
command -v gnuplot >/dev/null || {
    have_gnuplot=0
    echo "paper.sh: note: no gnuplot (apt-get install gnuplot-nox): the CSV is written, the figure is not" >&2
}
[ -x "$POLMC" ] || { echo "paper.sh: $POLMC not built (cmake --build $BUILD)" >&2; exit 2; }
mkdir -p "$OUT/paper_runs"

plan_for() {  # model a -> "K photons"
    if [ "$1" = fresnel ]; then echo "3 1000000"; return; fi
    awk -v a="$2" 'BEGIN { if (a == 0) print 0, 1000000; else if (a <= 0.3) print 5, 200000;
        else if (a <= 0.6) print 8, 30000; else if (a <= 0.8) print 12, 10000;
        else if (a <= 0.9) print 20, 3000; else print 30, 1000 }'
}

CSV=$OUT/paper.csv
echo "model,a,image_order,detector,x,E_pol,E_pol_se,E_sca,E_sca_se,rel_diff,rel_diff_se,rel_diff_se_independent,image_truncation_share,photons,seconds" > "$CSV.tmp"
for model in fresnel fresnel-normalized; do
    for a in 0 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9 1; do
        read -r K N <<< "$(plan_for $model $a)"
        N=$(awk -v n="$N" -v s="$SCALE" 'BEGIN { n = int(n * s); print n < 100 ? 100 : n }')
        sets=(--set "materials.paper.specular_fraction=$a" --set "materials.paper.specular_model=\"$model\""
              --set "estimator.image_order=$K" --set estimator.image_series=deterministic)
        [ $model = fresnel-normalized ] && sets+=(--set "materials.paper.specular_reflectance=0.5")
        json=$OUT/paper_runs/${model}_a$a.json
        echo "paper.sh: $model a=$a K=$K N=$N ($ENGINE)" >&2
        "$POLMC" run --engine "$ENGINE" --quiet --seed 2019 --photons "$N" \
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

if [ $have_gnuplot = 0 ]; then
    echo "paper.sh: wrote $CSV (no figure: gnuplot is missing)" >&2
    exit 0
fi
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
set xlabel "specular fraction a"; set ylabel "Δ = E_{pol}/E_{sca} − 1 [%]"
set key top left
do for [m in "fresnel fresnel-normalized"] {
  set title sprintf("%s: polarization effect Δ(a) ± 1 SE", m)
  plot for [d in "x0.1 x0.3 x0.5"] "$CSV" using (strcol(1) eq m && strcol(4) eq d ? \$2 : 1/0):(strcol(1) eq m ? 100*\$10 : 1/0):(100*\$11) \
         with yerrorbars lw 1.5 pt 7 ps 0.7 title d
}
unset multiplot
EOF
echo "paper.sh: wrote $CSV and $OUT/paper.png" >&2
