#!/bin/sh
# Cost per history against the detector count, the image order and the
# diffuse reflectance, for the OpenCL engine (specialised kernel)
# and the reference, with a fitted cost model and the scoring efficiency
# against the limit loop (bench/limit.c), all measured in one run.
#
#   bench/scaling.sh [BUILD_DIR] [OUT_DIR] [SECONDS]
#
# BUILD_DIR (default build) holds polmc; OUT_DIR (default bench/results)
# gets scaling.csv, scaling_fit.csv, limit.csv and scaling.png (when gnuplot
# is installed); SECONDS (default 1) is each run's --time-limit (a run lasts
# at least its first batch: 1024 histories for OpenCL, 12 for the reference).
# Sweeps, each row one `polmc run --time-limit S --quiet --json F`:
#   rho      paper's room (9 detectors), a = 0, rho_d in RHOS
#   K        paper's room, a = 0.6, image order in KS
#   ndet     NDETS floor detectors on a grid (tests/lib/grid_scene.sh), a = 0
#   ndet_a0.6  NDETS_SPEC floor detectors, a = 0.6, K = 3
# Environment: NDETS (default "1 9 64 256 1024 4096"), NDETS_SPEC (default
# $NDETS; empty skips that sweep), KS (default 0..10), RHOS (default
# 0 0.1 .. 0.9), ENGINES (default "opencl reference"), POLMC_BENCH_ARGS
# (extra polmc options for the OpenCL runs, e.g. "--device NVIDIA"),
# SCALING_BUDGET (seconds: start no run after that; default no limit),
# LIMIT_SECONDS (the limit loop's time per detector count, default 0.3),
# CC (for the limit loop; without a compiler the efficiency is left empty),
# SCALING_REFIT=1 (no runs: fit, summary and plot again from OUT_DIR's
# scaling.csv and limit.csv).
#
# Cost: t_hist = cores/(histories/s) in µs·core (cores: the OpenCL device's
# compute units; 1 for the reference).  Model, least squares on the relative
# residuals, per engine:
#   t_hist = c0 + c1·events + c2·ndet·events + c3·ndet·images·events,
# images = (2K+1)(2K²+2K+3)/3 − 1 when some face is specular (a > 0), else 0
# (both engines skip the image chains then).  Scoring efficiency = (ndet·
# events·histories/s / cores) / (the limit loop's evaluations/s at ndet);
# efficiency_images counts ndet·(1 + images)·events evaluations instead.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/lib.sh disable=SC2154
. "$here/lib.sh"
build=${1:-build}
out_dir=${2:-$here/results}
secs=${3:-1}
polmc=$build/polmc
[ -x "$polmc" ] || { echo "scaling.sh: no polmc in $build (build first)" >&2; exit 2; }
mkdir -p "$out_dir"
ndets=${NDETS-1 9 64 256 1024 4096}
ndets_spec=${NDETS_SPEC-$ndets}
ks=${KS-0 1 2 3 4 5 6 7 8 9 10}
rhos=${RHOS-0 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9}
engines=${ENGINES-opencl reference}
extra=${POLMC_BENCH_ARGS:-}
budget=${SCALING_BUDGET:-0}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
csv=$out_dir/scaling.csv
t_start=$(date +%s)
bench_machine

if [ "${SCALING_REFIT:-0}" = 1 ]; then
    # only the fit, the summary and the plot, from OUT_DIR/scaling.csv
    [ -s "$csv" ] || { echo "scaling.sh: SCALING_REFIT=1 but no $csv" >&2; exit 2; }
    cut -d, -f1-22 "$csv" > "$tmp/raw.csv" && cp "$tmp/raw.csv" "$csv"
    bench_cpu=$(awk -F, 'NR == 2 { print $20 }' "$csv")
    bench_load=$(awk -F, 'NR == 2 { print $21 }' "$csv")
    bench_date=$(awk -F, 'NR == 2 { print $22 }' "$csv")
    bench_cores=?
    cl_cores=$(awk -F, 'NR > 1 && $2 == "opencl" && $4 != "" { print $4; exit }' "$csv")
    limit_ok=0
    [ -s "$out_dir/limit.csv" ] && limit_ok=1
    failures=0
else
# ---- the limit loop, at every detector count used below ----
limit_nds=$(printf '%s\n' 9 $ndets $ndets_spec | sort -n -u | tr '\n' ' ')
limit_ok=0
# shellcheck disable=SC2086
if "$here/limit.sh" "$tmp/limit" "${LIMIT_SECONDS:-0.3}" $limit_nds > "$tmp/limit.out" 2> "$tmp/limit.err"; then
    cp "$tmp/limit/limit.csv" "$out_dir/limit.csv"
    limit_ok=1
    echo "limit loop (one core, evaluations/s):" $(sed 's/.*nd=\([0-9]*\).*evals_per_second=\([^ ]*\).*/\1:\2/' "$tmp/limit.out")
else
    echo "scaling.sh: the limit loop did not build or run (efficiency left empty):" >&2
    sed 's/^/  /' "$tmp/limit.err" >&2
fi
limit_rate() {
    [ "$limit_ok" = 1 ] || { echo; return; }
    awk -F, -v nd="$1" 'NR > 1 && $1 == nd { print $2; exit }' "$out_dir/limit.csv"
}

# ---- scenes ----
for n in $(printf '%s\n' $ndets $ndets_spec | sort -n -u); do
    "$here/../tests/lib/grid_scene.sh" "$n" > "$tmp/grid$n.json"
done

echo "sweep,engine,device,cores,ndet,K,a,rho_d,images,photons,seconds,histories_per_second,events_per_history,us_core_per_history,evals_per_s_core,limit_evals_per_s,scoring_efficiency,efficiency_images,status,cpu,load_average,date" > "$csv"
printf '%-10s %-9s %5s %3s %4s %5s %10s %12s %8s %12s %8s\n' sweep engine ndet K a rho_d photons "hist/s" events "us.core/h" "eff"
cl_cores=
failures=0
# one SWEEP ENGINE SCENE NDET K A RHO
one() {
    sw=$1 eng=$2 scene=$3 nd=$4 K=$5 a=$6 rho=$7
    if [ "$budget" -gt 0 ] && [ $(( $(date +%s) - t_start )) -ge "$budget" ]; then
        echo "scaling.sh: budget of $budget s spent; skipping $sw $eng ndet=$nd K=$K a=$a rho_d=$rho" >&2
        echo "$sw,$eng,,,$nd,$K,$a,$rho,,,,,,,,,,,skipped (budget),$bench_cpu,$bench_load,$bench_date" >> "$csv"
        return 0
    fi
    set -- --engine "$eng" --set "materials.paper.specular_fraction=$a" \
        --set "materials.paper.diffuse_reflectance=$rho" --set "estimator.image_order=$K"
    [ -n "$scene" ] && set -- "$scene" "$@"
    rm -f "$tmp/r.json"
    # OpenCL: a 16-history run first, so that PoCL's first-launch compile of
    # the work-group function (~0.5 s) is not timed (the kernel build is not:
    # the timer starts after the engine is created)
    if [ "$eng" = opencl ]; then
        # shellcheck disable=SC2086
        "$polmc" run "$@" $extra --photons 16 --quiet > /dev/null 2>&1 || true
    fi
    # shellcheck disable=SC2086
    if ! "$polmc" run "$@" $([ "$eng" = opencl ] && echo "$extra") --time-limit "$secs" --quiet \
            --json "$tmp/r.json" > /dev/null 2> "$tmp/err" || [ ! -s "$tmp/r.json" ]; then
        failures=$((failures + 1))
        why=$(grep -v 'warning' "$tmp/err" | head -1 | tr ',' ';')
        echo "scaling.sh: FAILED $sw $eng ndet=$nd K=$K a=$a rho_d=$rho: $why" >&2
        echo "$sw,$eng,,,$nd,$K,$a,$rho,,,,,,,,,,,failed: $why,$bench_cpu,$bench_load,$bench_date" >> "$csv"
        return 0
    fi
    photons=$(json_field "$tmp/r.json" photons)
    seconds=$(json_field "$tmp/r.json" seconds)
    events=$(json_field "$tmp/r.json" events_per_history)
    device=$(json_field "$tmp/r.json" device | tr ',' ' ')
    if [ "$eng" = opencl ]; then
        [ -n "$cl_cores" ] || cl_cores=$(cl_compute_units "$polmc" "$device")
        cores=$cl_cores
    else
        cores=1
    fi
    lim=$(limit_rate "$nd")
    awk -v sw="$sw" -v eng="$eng" -v dev="$device" -v cores="$cores" -v nd="$nd" -v K="$K" \
        -v a="$a" -v rho="$rho" -v ph="$photons" -v s="$seconds" -v ev="$events" -v lim="$lim" \
        -v cpu="$bench_cpu" -v load="$bench_load" -v date="$bench_date" 'BEGIN {
        img = (a > 0 && K > 0) ? (2 * K + 1) * (2 * K * K + 2 * K + 3) / 3 - 1 : 0
        hs = ph / s
        t = 1e6 * cores / hs
        e1 = nd * ev * hs / cores
        e2 = nd * (1 + img) * ev * hs / cores
        eff = lim > 0 ? sprintf("%.4g", e1 / lim) : ""
        eff2 = lim > 0 ? sprintf("%.4g", e2 / lim) : ""
        printf "%s,%s,%s,%s,%s,%s,%s,%s,%d,%s,%s,%.6g,%.6g,%.6g,%.4g,%s,%s,%s,ok,%s,%s,%s\n",
               sw, eng, dev, cores, nd, K, a, rho, img, ph, s, hs, ev, t, e1, lim, eff, eff2, cpu, load, date
    }' >> "$csv"
    tail -1 "$csv" | awk -F, '{ printf "%-10s %-9s %5s %3s %4s %5s %10s %12.6g %8.3f %12.4g %8s\n",
                                $1, $2, $5, $6, $7, $8, $10, $12, $13, $14, $17 }'
}

# the engines side by side at every point (a budget cuts the same points of both)
for rho in $rhos; do for eng in $engines; do one rho "$eng" "" 9 3 0 "$rho"; done; done
for K in $ks; do for eng in $engines; do one K "$eng" "" 9 "$K" 0.6 0.5; done; done
for n in $ndets; do for eng in $engines; do one ndet "$eng" "$tmp/grid$n.json" "$n" 3 0 0.5; done; done
for n in $ndets_spec; do for eng in $engines; do one ndet_a0.6 "$eng" "$tmp/grid$n.json" "$n" 3 0.6 0.5; done; done

fi   # SCALING_REFIT

# ---- the fit: least squares on the relative residuals (minimise
# sum((model/t - 1)^2): the design x/t, its columns scaled to unit maximum),
# Gaussian elimination with partial pivoting; a column without data (e.g. no
# a > 0 row) gets 0 ----
fit=$out_dir/scaling_fit.csv
awk -F, -v cpu="$bench_cpu" -v date="$bench_date" '
NR > 1 && $19 == "ok" {
    e = $2; ev = $13
    if (!(e in rows)) order[++ne] = e
    rows[e]++; n++
    en[n] = e; t[n] = $14
    x[n, 1] = 1; x[n, 2] = ev; x[n, 3] = $5 * ev; x[n, 4] = $5 * $9 * ev
    # the weighted design x/t; its columns scaled to unit maximum
    for (j = 1; j <= 4; j++) if (x[n, j] / t[n] > sc[e, j]) sc[e, j] = x[n, j] / t[n]
}
END {
    print "engine,c0_us_core,c1_us_core_per_event,c2_ns_core_per_detector_event,c3_ns_core_per_detector_image_event,rows,rms_rel_residual,cpu,date"
    for (q = 1; q <= ne; q++) {
        e = order[q]
        for (j = 1; j <= 4; j++) if (sc[e, j] == 0) sc[e, j] = 1
        for (j = 1; j <= 4; j++) { b[j] = 0; for (k = 1; k <= 4; k++) A[j, k] = 0 }
        for (i = 1; i <= n; i++) if (en[i] == e) {
            for (j = 1; j <= 4; j++) {
                z = x[i, j] / (t[i] * sc[e, j])
                b[j] += z
                for (k = 1; k <= 4; k++) A[j, k] += z * x[i, k] / (t[i] * sc[e, k])
            }
        }
        # elimination; a pivot ~0 (no data for that column) fixes its coefficient at 0
        for (k = 1; k <= 4; k++) {
            p = k; best = A[k, k] < 0 ? -A[k, k] : A[k, k]
            for (i = k + 1; i <= 4; i++) { m = A[i, k] < 0 ? -A[i, k] : A[i, k]; if (m > best) { best = m; p = i } }
            if (best < 1e-9) {
                for (i = 1; i <= 4; i++) { A[k, i] = (i == k); A[i, k] = (i == k) }
                b[k] = 0
                continue
            }
            if (p != k) {
                for (j = 1; j <= 4; j++) { v = A[k, j]; A[k, j] = A[p, j]; A[p, j] = v }
                v = b[k]; b[k] = b[p]; b[p] = v
            }
            for (i = k + 1; i <= 4; i++) {
                m = A[i, k] / A[k, k]
                for (j = k; j <= 4; j++) A[i, j] -= m * A[k, j]
                b[i] -= m * b[k]
            }
        }
        for (i = 4; i >= 1; i--) {
            s = b[i]
            for (j = i + 1; j <= 4; j++) s -= A[i, j] * cc[j]
            cc[i] = s / A[i, i]
        }
        for (j = 1; j <= 4; j++) cc[j] /= sc[e, j]
        ss = 0
        for (i = 1; i <= n; i++) if (en[i] == e) {
            m = cc[1] * x[i, 1] + cc[2] * x[i, 2] + cc[3] * x[i, 3] + cc[4] * x[i, 4]
            ss += ((m - t[i]) / t[i]) ^ 2
        }
        printf "%s,%.4g,%.4g,%.4g,%.4g,%d,%.3f,%s,%s\n", e, cc[1], cc[2], 1e3 * cc[3], 1e3 * cc[4],
               rows[e], sqrt(ss / rows[e]), cpu, date
    }
}' "$csv" > "$fit"
# the model's value beside every measured row
awk -F, 'BEGIN { OFS = "," }
FNR == NR { if (FNR > 1) { c0[$1] = $2; c1[$1] = $3; c2[$1] = $4 / 1e3; c3[$1] = $5 / 1e3 } next }
FNR == 1 { print $0, "model_us_core_per_history", "model_rel_residual"; next }
$19 == "ok" && ($2 in c0) {
    ev = $13
    m = c0[$2] + c1[$2] * ev + c2[$2] * $5 * ev + c3[$2] * $5 * $9 * ev
    print $0, sprintf("%.6g", m), sprintf("%.4f", (m - $14) / $14)
    next
}
{ print $0, "", "" }' "$fit" "$csv" > "$tmp/fitted.csv"
mv "$tmp/fitted.csv" "$csv"

echo
echo "machine: $bench_cpu, $bench_cores cores online, load average $bench_load at the start;" \
     "OpenCL device: ${cl_cores:-?} compute units"
echo "cost model (us.core per history) t_hist = c0 + c1*events + c2*ndet*events + c3*ndet*images*events:"
awk -F, 'NR > 1 { printf "  %-9s c0 = %.4g us.core, c1 = %.4g us.core/event, c2 = %.4g ns.core/(detector.event), c3 = %.4g ns.core/(detector.image.event); %d rows, rms relative residual %.3f\n", $1, $2, $3, $4, $5, $6, $7 }' "$fit"
if [ "$limit_ok" = 1 ]; then
    echo "scoring efficiency (evaluations/s/core over the limit loop at the same ndet), sweep ndet (a = 0):"
    awk -F, 'NR > 1 && $1 == "ndet" && $19 == "ok" { printf "  %-9s ndet %5s: %.3g evaluations/s/core, limit %.3g, efficiency %s\n", $2, $5, $15, $16, $17 }' "$csv"
fi

# ---- the plot (optional) ----
# plot_pair SWEEP ENGINE XCOL TITLE POINTTYPE COLOUR DASH: measured points and the model line
plot_pair() {
    printf '"%s" using (strcol(1) eq "%s" && strcol(2) eq "%s" ? $%s : 1/0):14 with points pt %s lc %s title "%s", ' \
        "$plot_csv" "$1" "$2" "$3" "$5" "$6" "$4"
    printf '"%s" using (strcol(1) eq "%s" && strcol(2) eq "%s" ? $%s : 1/0):23 with lines lc %s dt %s notitle' \
        "$plot_csv" "$1" "$2" "$3" "$6" "$7"
}
if command -v gnuplot > /dev/null 2>&1; then
    # one engine's rows of a sweep consecutive (gnuplot breaks lines at skipped rows)
    plot_csv=$tmp/plot.csv
    { head -1 "$csv"; tail -n +2 "$csv" | sort -t, -k1,1 -k2,2 -s; } > "$plot_csv"
    {
        echo 'set terminal pngcairo size 1400,1000 font "sans,10"'
        echo "set output \"$out_dir/scaling.png\""
        echo 'set datafile separator ","'
        echo "set multiplot layout 2,2 title \"polmc cost per history: $bench_cpu, load $bench_load, $bench_date (points measured, lines the fitted model)\""
        echo 'set logscale y'
        echo 'set ylabel "us.core per history"'
        echo 'set key top left'
        echo 'set logscale x 2'
        echo 'set xlabel "floor detectors (K = 3)"'
        echo "plot $(plot_pair ndet opencl 5 'OpenCL, a = 0' 7 1 1), $(plot_pair ndet_a0.6 opencl 5 'OpenCL, a = 0.6' 5 1 2), $(plot_pair ndet reference 5 'reference, a = 0' 7 2 1), $(plot_pair ndet_a0.6 reference 5 'reference, a = 0.6' 5 2 2)"
        echo 'unset logscale x'
        echo 'set xlabel "image order K (9 detectors, a = 0.6)"'
        echo "plot $(plot_pair K opencl 6 OpenCL 7 1 1), $(plot_pair K reference 6 reference 7 2 1)"
        echo 'set xlabel "events per history (rho_d = 0 .. 0.9; 9 detectors, a = 0)"'
        echo "plot $(plot_pair rho opencl 13 OpenCL 7 1 1), $(plot_pair rho reference 13 reference 7 2 1)"
        echo "set logscale y"
        echo 'set logscale x 2'
        echo 'set xlabel "floor detectors (a = 0)"'
        echo 'set ylabel "scoring efficiency (evaluations/s/core over the limit loop)"'
        echo "plot \"$plot_csv\" using (strcol(1) eq \"ndet\" && strcol(2) eq \"opencl\" ? \$5 : 1/0):17 with linespoints pt 7 lc 1 title \"OpenCL\", \"$plot_csv\" using (strcol(1) eq \"ndet\" && strcol(2) eq \"reference\" ? \$5 : 1/0):17 with linespoints pt 7 lc 2 title \"reference\""
        echo 'unset multiplot'
    } > "$tmp/plot.gp"
    if gnuplot "$tmp/plot.gp" > "$tmp/gp.log" 2>&1; then
        echo "written: $out_dir/scaling.png"
    else
        echo "scaling.sh: gnuplot failed (no plot):" >&2
        sed 's/^/  /' "$tmp/gp.log" >&2
    fi
else
    echo "scaling.sh: no gnuplot (Debian: gnuplot-nox); no plot" >&2
fi
echo "written: $csv, $fit"
[ "$failures" -eq 0 ] || echo "scaling.sh: $failures run(s) failed (see the status column)" >&2
exit 0
