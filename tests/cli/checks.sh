#!/bin/bash
# The statistical checks on the command line (METHOD §8.5):
#   checks.sh POLMC
# * the paper room's nine detectors pass at 10^5 histories (table "ok", JSON
#   detectors_failed 0, every verdict true or n/a);
# * a detector 10^-4 m from a wall fails them without the remedy (with the
#   cause near_wall named in the JSON and on stderr), and passes them with
#   estimator.near_wall_radius = 0.02, at 4·10^5 histories;
# * --target-rse stops on the target only once the checks pass: the paper
#   room stops by target_rse after the 32 batches the trends need, with no
#   detector failing; a run bounded below those 32 batches reaches its count
#   and says that it met the SE target alone;
# * a detector that too few histories reach is "not yet enough histories to
#   judge", not "error bars may be too small".
# Deterministic (fixed seeds and counts: the checks are functions of the exact
# tallies, bitwise reproducible); it fails only when polmc does something
# else.  How often the underlying criteria fail by chance on well-behaved
# scores: tests/unit/test_checks.c (none in 5000 replicates).
set -u
polmc=$(realpath "$1")
[ -x "$polmc" ] || { echo "usage: $0 POLMC"; exit 2; }
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"
command -v jq >/dev/null || { echo "checks.sh: needs jq"; exit 2; }

n=1
"$polmc" run --photons 100000 --seed 1 --json paper.json > paper.txt 2> paper.err ||
  fail "paper room: exit $?: $(head -c 300 paper.err)"
[ "$(jq '.checks.detectors_failed' paper.json)" = 0 ] || fail "paper room: detectors fail: $(cat paper.err)"
[ "$(jq '[.detectors[].checks | .E_pol.pass, .E_sca.pass | .[] | select(. != true)] | length' paper.json)" = 0 ] ||
  fail "paper room: a verdict that is not true"
[ "$(jq '[.detectors[].checks.E_pol.pass | keys | length] | min' paper.json)" -ge 6 ] ||
  fail "paper room: fewer than 6 checks applied: $(jq -c '.detectors[0].checks.E_pol' paper.json)"
[ "$(grep -c ' ok$' paper.txt)" = 9 ] || fail "paper room: the table's checks column is not ok nine times"
grep -q "statistical checks" paper.err && fail "paper room: a checks warning: $(cat paper.err)"

n=2
dets='[{"name":"mid","position":[0.5,0.5,0],"normal":[0,0,1]},
       {"name":"wall","position":[0.0001,0.5,0],"normal":[0,0,1]}]'
"$polmc" scene | jq --argjson d "$dets" '.detectors = $d' > nw.json
"$polmc" run nw.json --photons 400000 --seed 1 --json nw0.json > nw0.txt 2> nw0.err ||
  fail "near wall: exit $?: $(head -c 300 nw0.err)"
[ "$(jq -r '.detectors[1].checks.passed' nw0.json)" = false ] ||
  fail "near wall without the remedy: passes: $(jq -c '.detectors[1].checks' nw0.json)"
[ "$(jq -r '.detectors[1].checks.causes[0]' nw0.json)" = near_wall ] || fail "near wall: cause not named"
[ "$(jq -r '.detectors[0].checks.passed' nw0.json)" = true ] || fail "near wall: the mid-room detector fails"
grep -q "wall: .*likely cause: 0.0001 m from the wall_x0 face without estimator.near_wall_radius" nw0.err ||
  fail "near wall: no warning naming the cause: $(cat nw0.err)"
grep -q "^wall .*FAIL [0-9]" nw0.txt || fail "near wall: the table does not say FAIL"

n=3
"$polmc" run nw.json --photons 400000 --seed 1 --set estimator.near_wall_radius=0.02 --json nw2.json \
  > nw2.txt 2> nw2.err || fail "near wall, remedied: exit $?: $(head -c 300 nw2.err)"
[ "$(jq -r '.detectors[1].checks.passed' nw2.json)" = true ] ||
  fail "near wall with the remedy: fails: $(jq -c '.detectors[1].checks' nw2.json)"

n=4
"$polmc" run --target-rse 0.01 --seed 2 --json t.json > t.txt 2> t.err || fail "--target-rse: exit $?"
[ "$(jq -r '.stop_reason' t.json)" = target_rse ] || fail "--target-rse: stopped by $(jq -r .stop_reason t.json)"
[ "$(jq '.batches' t.json)" -ge 32 ] || fail "--target-rse: stopped with $(jq .batches t.json) batches"
[ "$(jq '.checks.detectors_failed' t.json)" = 0 ] || fail "--target-rse: stopped with detectors failing"

n=5
"$polmc" run --target-rse 0.5 --photons 5000 --seed 2 --json u.json > u.txt 2> u.err || fail "bounded: exit $?"
[ "$(jq -r '.stop_reason' u.json)" = histories ] || fail "bounded: stopped by $(jq -r .stop_reason u.json)"
[ "$(jq -r '.checks.target_met_with_checks_failing' u.json)" = true ] || fail "bounded: the JSON does not say so"
grep -q "the SE target was met, but the statistical checks did not pass" u.err ||
  fail "bounded: no warning: $(cat u.err)"

n=6
# 60 histories: the detector at x = 0.9 fails the RSE bound with ~50
# effective histories; the warning says it cannot judge yet, not that the
# error bars are too small
"$polmc" run --photons 60 --seed 3 --json few.json > few.txt 2> few.err || fail "few: exit $?"
grep -q "not yet enough histories to judge the error bars at 1 of 9 detectors" few.err ||
  fail "few histories: not said so: $(cat few.err)"
grep -q "may be too small" few.err && fail "few histories: said the error bars may be too small: $(cat few.err)"

n=7
# a rough lobe too narrow for the local estimate (METHOD §3.4): at α = 0.01
# the checks fail at every detector (bench/results/rough_narrow_lobe-*)
"$polmc" run --engine reference --set materials.paper.roughness=0.01 --photons 40000 --seed 2 \
  --json lobe.json > lobe.txt 2> lobe.err || fail "narrow lobe: exit $?"
[ "$(jq '.checks.detectors_failed' lobe.json)" = 9 ] ||
  fail "narrow lobe: $(jq '.checks.detectors_failed' lobe.json) detectors fail, not 9"
[ "$(jq '.checks.detectors_failed' lobe.json)" -gt 0 ] && grep -q "may be too small" lobe.err ||
  fail "narrow lobe: no warning"

echo "checks: $n cases, $failed failed"
[ "$failed" -eq 0 ]
