#!/bin/bash
# The image series in a run's output:
#   series.sh POLMC JSON_CHECK
# With the deterministic series, order K's part of Δ is reported per detector
# (delta_truncation, delta_truncation_over_se) and a run warns, in the table
# and on stderr, when it exceeds 0.1 SE(Δ): physical Fresnel at a = 1 and
# K = 3 (measured ~100 SE at the centre with 3000 histories), not at K = 8.
# With the stochastic series (the default) there is no truncation: the
# JSON says which series and which q, reports the tail's share of E, and
# nothing warns.  Reference engine, fixed seeds; the margins (100 SE against
# 0.1, and 8 orders for Fresnel, which loses ~0.1 per order) do not depend
# on chance.
set -u
polmc=$(realpath "$1")
json_check=$(realpath "$2")
[ -x "$polmc" ] && [ -x "$json_check" ] || { echo "usage: $0 POLMC JSON_CHECK"; exit 2; }
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"

ref=(run --engine reference --photons 3000 --seed 11 --set materials.paper.specular_fraction=1)
det=(--set estimator.image_series=deterministic)

# deterministic, K = 3: the warning, on stderr and in the table
expect 0 "polmc: warning: delta is truncated: order 3's part of it is" \
  -- "${ref[@]}" "${det[@]}" --json out/d3.json
grep -q "WARNING: delta is truncated" stdout || fail "the table lacks the delta warning"
grep -q "order 3's part of delta: up to" stdout || fail "the table lacks order 3's part of delta"
"$json_check" out/d3.json image_series='"deterministic"' image_order=3 nonull \
  'delta_truncation_over_se>10' 'detectors[4].delta_truncation_over_se>10' \
  'detectors[*].delta_truncation_over_se>0' \
  'detectors[*].image_truncation_share>0' || fail "the JSON of a truncated deterministic run"
# (the scene embedded in the JSON has the key; the run's own must not)
"$json_check" out/d3.json 'image_tail_ratio>-1' 2>/dev/null && fail "a deterministic run reports a tail ratio"

# deterministic, K = 8: reported, and below the threshold: no warning
expect 0 "" -- "${ref[@]}" "${det[@]}" --set estimator.image_order=8 --photons 1000 --json out/d8.json
grep -q "warning" stderr && fail "K = 8 warns: $(cat stderr)"
grep -q "WARNING" stdout && fail "K = 8 warns in the table"
"$json_check" out/d8.json 'delta_truncation_over_se<0.1' 'detectors[*].delta_truncation_over_se<0.1' ||
  fail "the JSON of the deterministic K = 8 run"

# stochastic (the default): which series, q, the tail's share; no truncation, no warning
expect 0 "" -- "${ref[@]}" --json out/s.json
grep -q "warning" stderr && fail "the stochastic series warns: $(cat stderr)"
grep -q "unbiased series" stdout || fail "the table does not say the series is unbiased"
grep -q "WARNING" stdout && fail "the stochastic series warns in the table"
"$json_check" out/s.json image_series='"stochastic"' image_tail_ratio=0.5 nonull \
  'image_tail_share>0' 'detectors[*].image_tail_share>0' || fail "the JSON of a stochastic run"
grep -q -e delta_truncation -e image_truncation_share out/s.json &&
  fail "a stochastic run reports a truncation"

# a q given in the scene is used, and reported
expect 0 "" -- "${ref[@]}" --set estimator.image_tail_ratio=0.8 --json out/q.json
"$json_check" out/q.json image_tail_ratio=0.8 || fail "the given q is not reported"

# polmc scene prints the two keys of the built-in scene
"$polmc" scene >scene.json 2>stderr || fail "polmc scene: $(cat stderr)"
"$json_check" scene.json estimator.image_series='"stochastic"' estimator.image_tail_ratio='"auto"' ||
  fail "polmc scene lacks the series keys"

echo "series: $n cases, $failed failed"
[ "$failed" -eq 0 ]
