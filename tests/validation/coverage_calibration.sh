#!/bin/bash
# The calibration of polmc's standard errors, scaled down
# (bench/coverage.sh is the full version): M = 100 runs of the paper's room
# (built-in scene, a = 0.6, the default OpenCL engine and estimator) of
# N = 1000 histories each, seeds 300001 … 300100, against a truth from one
# run of 100·N = 10⁵ histories (seed 11), at the detectors x0.3 and x0.5
# (the centre), for E_pol, E_sca and Δ with the per-history SE (runs this
# short report no batch-means SE).  Not x0.1: 0.1 m from a wall its score is
# heavy-tailed, and at N = 1000 its SE under-covers for a correct engine
# (bench/coverage.sh: 89 % within 2 SE, SD of z 1.23, excess kurtosis 2.0;
# at N = 10⁴ it is fine) — a property of the estimator at small N that
# this test would report as a failure half the time, not a bug.
#
#   coverage_calibration.sh all POLMC DIR      the runs (into DIR), then check
#   coverage_calibration.sh check DIR [SCALE]  check DIR's runs, the short runs'
#                                              SEs multiplied by SCALE (default 1)
#   coverage_calibration.sh expect-fail DIR SCALE
#                                              the same check, which must fail by
#                                              the statistics (exit 10): then 0
#   coverage_calibration.sh selftest           tests/lib/coverage_stats.awk on a
#                                              made-up input with a known answer
#
# z = (x − truth)/sqrt(se² + se_truth²) for each run (tests/lib/coverage_stats.awk).
# For each of the 6 pairs (detector, quantity) two criteria, 12 checks, each
# with a two-sided chance failure rate α = 10⁻⁵ for a correct SE:
#
#  * k, the number of runs with |z| ≤ 2, in the central 1 − α band of
#    Binomial(M, p = 0.9545) (P(k < lo) ≤ α/2, P(k > hi) ≤ α/2, summed
#    exactly below).  M = 100: k ∈ [84, 100] (mean 95.4, SD 2.1).  hi = M:
#    the fraction cannot show an SE that is too large (the SD of z does).
#  * s, the sample SD of z, in the band of its sampling distribution for a
#    normal z: (M − 1)s² ~ χ²(M − 1), quantiles at α/2 and 1 − α/2 by
#    Wilson–Hilferty, χ²_p(ν) ≈ ν(1 − 2/(9ν) + z_p·sqrt(2/(9ν)))³,
#    z_{1−α/2} = 4.4172.  M = 100: s ∈ [0.700, 1.326].
#
# The chance of any failure is ≤ 12·α = 1.2·10⁻⁴ by the union bound, which
# holds whatever the correlations between the detectors and quantities of
# the same run (E_pol and E_sca of a run are almost the same number at
# a = 0.6, so they are not pooled).  What the derivation assumes, and why it
# holds here:
#  * z normal: a mean of 1000 histories is close to normal, and so is its
#    SE's ratio to the true one at these two detectors.  bench/coverage.sh
#    measured this case with 300 runs of N = 1000 (docs/VALIDATION.md, "Are
#    the error bars right?"): within 2 SE 0.950–0.977, SD of z 0.94–1.00, excess
#    kurtosis κ ≤ 0.54; this test's own 100 runs show κ ≤ 0.9 (Δ; an
#    estimate from 100 runs is itself uncertain by ±0.5).  Excess kurtosis
#    widens the SD's sampling distribution, Var(s²) ≈ (2 + κ)/(M − 1): at
#    κ = 1 the SD band's α is ≈ 3·10⁻⁴ (z_{α/2} 4.42 → 4.42·sqrt(2/3) =
#    3.61), so the test's chance failure rate is ≤ 6·(10⁻⁵ + 3·10⁻⁴) ≈
#    2·10⁻³ at worst.
#  * Runs independent: every run has its own seed (its own Philox key).  The
#    common truth makes the z of different runs correlated, by
#    ρ = se_truth²/(se² + se_truth²) ≈ 1/101: it changes the count k's
#    variance by ≈ M·ρ²·(4φ(2))²/2 ≈ 0.02 %, and E[s²] = 1 − ρ: both
#    negligible against the bands.
#
# It can fail: `check DIR 0.7` (the short runs' SEs understated by 30 %) must
# fail (SD of z ≈ 1.43 > 1.326; k ≈ 84, at the band's edge): the CTest
# coverage_calibration_se_x0.7 runs `expect-fail DIR 0.7`, which passes only
# when the check ran to its end and found pairs outside the bands (exit 10),
# not on an error (a missing tool, a bad argument, malformed or missing runs,
# an awk failure: any other exit status).  Measured with the seeds above:
# SEs × 1: SD of z 1.005–1.084, 92–97 runs within 2 SE, pass; × 0.7: SD
# 1.43–1.54, 80–86 within 2 SE, all 6 pairs fail; × 0.8: Δ at x0.3 fails
# (SD 1.351); × 1.25 and × 1.4 pass (SD ≥ 0.72): an SE overstated by 40 %
# is at the edge of what 100 runs can see (the band's lower end is 0.700).
# Exit status: 0 pass; 10 the statistical check failed (some pair outside
# its bands: the only way to 10); 1 an error (a run failed, runs missing or
# malformed, an awk failure); 2 usage (a bad SCALE) or a missing tool; 77 no
# OpenCL device (check: no runs).  expect-fail: 0 when check gives 10, 1 when
# it passes, check's status otherwise (an error stays an error, 77 a skip).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
stats=$here/../lib/coverage_stats.awk
M=100
N=1000
TRUTH_N=$((100 * N))
for tool in jq awk; do
    command -v $tool >/dev/null || { echo "coverage_calibration.sh: needs $tool (apt-get install jq gawk)" >&2; exit 2; }
done

# extract CASE FILE...: case,histories,seed,detector,quantity,x,se,se_batch
extract() {
    local c=$1; shift
    jq -r --arg c "$c" '. as $r | .detectors[] | . as $d | ("E_pol", "E_sca", "rel_diff") as $q |
        [$c, $r.photons, $r.seed, $d.name, $q, $d[$q], $d[$q + "_se"], $d[$q + "_se_batch"]] | @csv' "$@" | tr -d '"'
}

runs() {  # POLMC DIR
    local polmc=$1 dir=$2 i rc
    rm -rf "$dir"
    mkdir -p "$dir/json"
    "$polmc" scene | jq '.detectors |= map(select(.name == "x0.3" or .name == "x0.5"))' > "$dir/scene.json"
    rc=0
    "$polmc" run "$dir/scene.json" --quiet --seed 11 --photons $TRUTH_N --json "$dir/json/truth.json" || rc=$?
    if [ $rc -eq 3 ]; then echo "coverage_calibration.sh: no usable OpenCL device: skipped" >&2; exit 77; fi
    [ $rc -eq 0 ] || { echo "coverage_calibration.sh: the truth run failed (exit $rc)" >&2; exit 1; }
    extract paper_a0.6 "$dir/json/truth.json" | awk -F, -v OFS=, '{ print $1, $4, $5, $6, $7 }' > "$dir/truth.csv"
    for ((i = 1; i <= M; i++)); do
        "$polmc" run "$dir/scene.json" --quiet --seed $((300000 + i)) --photons $N --json "$dir/json/$i.json"
    done
    extract paper_a0.6 "$dir/json"/[0-9]*.json > "$dir/runs.csv.tmp"
    mv "$dir/runs.csv.tmp" "$dir/runs.csv"
    rm -rf "$dir/json"
}

check() {  # DIR SCALE
    local dir=$1 scale=$2
    # a positive number (awk would read anything else as 0 or its prefix)
    if ! [[ $scale =~ ^([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?$ ]] ||
       ! awk -v s="$scale" 'BEGIN { exit !(s + 0 > 0) }'; then
        echo "coverage_calibration.sh: SCALE '$scale' is not a positive number" >&2; exit 2
    fi
    # no runs: `all` was skipped (no OpenCL device) or failed; skip (77), do not pass
    if [ ! -f "$dir/runs.csv" ] || [ ! -f "$dir/truth.csv" ]; then
        echo "coverage_calibration.sh: no runs in $dir: skipped" >&2; exit 77
    fi
    awk -F, -v se_scale="$scale" -f "$stats" "$dir/truth.csv" "$dir/runs.csv" > "$dir/coverage_$scale.csv"
    awk -F, -v M=$M -v alpha=1e-5 -v zq=4.4172 -v scale="$scale" '
        BEGIN {
            # binomial band for k = #{|z| ≤ 2}: P(k < lo) ≤ α/2, P(k > hi) ≤ α/2
            p = 0.9545; pk = (1 - p) ^ M; cum = 0
            for (k = 0; k <= M; k++) { pmf[k] = pk; pk *= (M - k) / (k + 1) * p / (1 - p) }
            lo = 0; cum = 0
            while (cum + pmf[lo] <= alpha / 2) { cum += pmf[lo]; lo++ }
            hi = M; cum = 0
            while (cum + pmf[hi] <= alpha / 2) { cum += pmf[hi]; hi-- }
            # SD band: (M − 1)s² ~ χ²(M − 1), Wilson–Hilferty
            nu = M - 1; c = 2 / (9 * nu)
            s_lo = sqrt((1 - c - zq * sqrt(c)) ^ 3); s_hi = sqrt((1 - c + zq * sqrt(c)) ^ 3)
            printf "coverage_calibration: M = %d runs, SEs x %s; bands (alpha = %g each): runs within 2 SE in [%d, %d], SD of z in [%.3f, %.3f]\n", M, scale, alpha, lo, hi, s_lo, s_hi
            printf "%-6s %-9s %5s %8s %8s %8s %7s %7s %6s\n", "det", "quantity", "runs", "w1se", "w2se", "w3se", "sd_z", "mean_z", "kurt"
        }
        NR == 1 { next }
        {
            checks++
            # fewer runs than M, or no SD: missing data, an error, not a statistical failure
            if ($6 != M || $13 == "") { print "coverage_calibration: " $3 " " $4 ": " $6 " runs with a z-score, want " M; err = 1; next }
            k = int($11 * $6 + 0.5)
            ok = k >= lo && k <= hi && $13 >= s_lo && $13 <= s_hi
            printf "%-6s %-9s %5d %8.3f %8.3f %8.3f %7.3f %7.3f %6s %s\n", $3, $4, $6, $10, $11, $12, $13, $14, $16, ok ? "ok" : "FAIL"
            if (!ok) failed++
        }
        END {
            if (checks != 6) { print "coverage_calibration: want 6 (detector, quantity) pairs, got " checks; exit 1 }
            if (err) exit 1
            if (failed) { print "coverage_calibration: " failed " of 6 pairs outside the bands (statistical failure)"; exit 10 }
            print "coverage_calibration: all 6 pairs within the bands"
        }' "$dir/coverage_$scale.csv"
}

expect_fail() {  # DIR SCALE: check, in a process of its own (set -e holds there)
    local rc=0
    bash "$0" check "$1" "$2" || rc=$?
    case $rc in
        10) echo "coverage_calibration.sh: SEs x $2 fail the check by the statistics, as they must" ;;
        0) echo "coverage_calibration.sh: SEs x $2 pass the check: it cannot see them" >&2; exit 1 ;;
        77) exit 77 ;;
        *) echo "coverage_calibration.sh: the check stopped with an error (exit $rc), not by the statistics" >&2; exit "$rc" ;;
    esac
}

selftest() {
    local t
    t=$(mktemp -d)
    # truth 10 ± 4; runs with se 3, so z = (x − 10)/5: −2.5 … 3.5, 0, 0, 0 and
    # 0.2 (hand-checked: 6, 8, 10 of 11 within 1, 2, 3; mean 0.3364, SD
    # 1.6895, excess kurtosis −0.29); one run without an SE, one with a batch SE of 0
    echo "c,d,E,10,4" > "$t/truth.csv"
    local i=0 z
    for z in -2.5 -1.5 -0.5 0.5 1.5 2.5 3.5 0 0 0; do
        i=$((i + 1))
        awk -v i=$i -v z=$z 'BEGIN { printf "c,1000,%d,d,E,%.17g,3,\n", i, 10 + 5 * z }'
    done > "$t/runs.csv"
    echo "c,1000,99,d,E,11,," >> "$t/runs.csv"
    echo "c,1000,98,d,E,11,3,0" >> "$t/runs.csv"   # a batch SE of 0: no z
    cat > "$t/want.csv" <<EOF
case,histories,detector,quantity,se_kind,runs,undefined,truth,truth_se,within_1se,within_2se,within_3se,sd_z,mean_z,max_abs_z,kurtosis_z
c,1000,d,E,history,11,1,10,4,0.5455,0.7273,0.9091,1.6895,0.3364,3.500,-0.29
c,1000,d,E,batch,0,1,10,4,,,,,,,
EOF
    awk -F, -f "$stats" "$t/truth.csv" "$t/runs.csv" > "$t/got.csv"
    if ! diff -u "$t/want.csv" "$t/got.csv"; then echo "coverage_calibration.sh selftest: FAIL" >&2; rm -rf "$t"; exit 1; fi
    # se_scale = 0 leaves the truth's SE alone: z = (x − 10)/4
    awk -F, -v se_scale=0 -f "$stats" "$t/truth.csv" "$t/runs.csv" | awk -F, 'NR == 2 && $15 != "4.375" { print "se_scale: max |z| " $15 ", want 4.375"; exit 1 }' ||
        { rm -rf "$t"; exit 1; }
    # a run without a truth is an error
    echo "c,1000,97,other,E,1,1," >> "$t/runs.csv"
    if awk -F, -f "$stats" "$t/truth.csv" "$t/runs.csv" > /dev/null 2>&1; then
        echo "coverage_calibration.sh selftest: a run without a truth was accepted" >&2; rm -rf "$t"; exit 1
    fi
    rm -rf "$t"
    echo "coverage_calibration.sh selftest: ok"
}

case ${1:-} in
    all) [ $# -eq 3 ] || { echo "usage: $0 all POLMC DIR" >&2; exit 2; }; runs "$2" "$3"; check "$3" 1 ;;
    check) [ $# -eq 2 ] || [ $# -eq 3 ] || { echo "usage: $0 check DIR [SCALE]" >&2; exit 2; }; check "$2" "${3:-1}" ;;
    expect-fail) [ $# -eq 3 ] || { echo "usage: $0 expect-fail DIR SCALE" >&2; exit 2; }; expect_fail "$2" "$3" ;;
    selftest) selftest ;;
    *) echo "usage: $0 all POLMC DIR | check DIR [SCALE] | expect-fail DIR SCALE | selftest" >&2; exit 2 ;;
esac
