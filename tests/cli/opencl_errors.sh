#!/bin/bash
# OpenCL failure modes of the command line:
#   opencl_errors.sh POLMC JSON_CHECK
# A device index out of range or a name that matches nothing, and a kernel
# that fails to build (forced through PoCL's POCL_EXTRA_BUILD_FLAGS: the
# build log must be shown), each exit 3 with the message; then one good
# OpenCL run whose JSON must be valid.  Needs an OpenCL device: without one
# it exits 77, which CTest reports as skipped (never as passed).
set -u
polmc=$(realpath "$1")
json_check=$(realpath "$2")
[ -x "$polmc" ] && [ -x "$json_check" ] || { echo "usage: $0 POLMC JSON_CHECK"; exit 2; }
if ! "$polmc" devices >/dev/null 2>&1; then
  echo "SKIP: no OpenCL device ('polmc devices' fails); install pocl-opencl-icd"
  exit 77
fi
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"

expect 3 "99" -- run --engine opencl --device 99 --photons 10 --quiet --json out/r.json
expect 3 "polmc-no-such-device" -- run --device polmc-no-such-device --photons 10 --quiet
expect 3 "99" -- check --device 99 --photons 10
# rough and polarizing diffuse faces: the specialised kernel, not the generic one
expect 0 "" -- run --set materials.paper.roughness=0.3 --photons 100 --quiet --json out/rough.json
expect 3 "--generic: the generic kernel does not take rough (roughness > 0) or polarizing diffuse" -- run --generic --set materials.paper.diffuse_model=fresnel --photons 10 --quiet
if "$polmc" devices 2>/dev/null | grep -qi "portable computing language\|pocl"; then
  # PoCL appends these flags to every kernel build: the kernel calls a
  # function that does not exist, and the build fails
  expect POCL_EXTRA_BUILD_FLAGS=-Dget_global_id=polmc_forced_build_error POCL_KERNEL_CACHE=0 \
    3 "polmc_forced_build_error" lines=any -- run --photons 10 --quiet --json out/r.json
  # a fresh build (no kernel cache) of a kernel of 16-wide lanes, about which
  # PoCL's compiler warns (the ABI of float16 arguments): nothing on stderr
  # ("N warnings generated." was the first thing a newcomer saw); with
  # POLMC_CL_VERBOSE=1 the warnings and the build log are shown
  grid='grids=[{"name": "g", "plane": {"axis": "z", "offset": 0.5}, "count": [4, 4]}]'
  n=$((n + 1))
  POCL_KERNEL_CACHE=0 "$polmc" run --photons 2000 --quiet --json r.json --set "$grid" 2> quiet.err ||
    fail "a fresh 16-lane build: exit $?"
  [ ! -s quiet.err ] || fail "a fresh 16-lane build wrote on stderr: $(head -c 300 quiet.err)"
  n=$((n + 1))
  POCL_KERNEL_CACHE=0 POLMC_CL_VERBOSE=1 "$polmc" run --photons 2000 --quiet --json r.json --set "$grid" \
    2> verbose.err || fail "POLMC_CL_VERBOSE=1: exit $?"
  grep -q "^polmc: OpenCL kernel build log" verbose.err && grep -q "warning" verbose.err ||
    fail "POLMC_CL_VERBOSE=1: no build log with the compiler's warnings: $(head -c 300 verbose.err)"
  # --time-limit is wall time, the kernel's build included: a fresh build
  # longer than the limit leaves the run its first batch alone (it used to
  # trace for the whole limit after the build)
  n=$((n + 1))
  "$polmc" run --time-limit 0.000001 --quiet --json first.json 2>/dev/null || fail "--time-limit 1e-6: exit $?"
  POCL_KERNEL_CACHE=0 "$polmc" run --time-limit 1 --quiet --json tl.json 2>/dev/null || fail "--time-limit 1: exit $?"
  first=$(jq .photons first.json) got=$(jq .photons tl.json) setup=$(jq .setup_seconds tl.json)
  if awk -v s="$setup" 'BEGIN { exit !(s > 1.2) }'; then
    [ "$got" = "$first" ] && [ "$(jq -r .stop_reason tl.json)" = time_limit ] ||
      fail "--time-limit 1 after a build of $setup s: $got histories, not the first batch's $first"
  else
    echo "note: the kernel built in $setup s (< 1.2 s): the time limit's share of the build is not tried"
  fi
else
  echo "note: not PoCL; the forced kernel build failure is not tried"
fi
nbad=$n

expect 0 "" -- run --engine opencl --photons 20000 --seed 5 --quiet --json out/r.json
"$json_check" out/r.json engine='"opencl"' photons=20000 partial=false nonull 'detectors#=9' \
  'detectors[*].E_pol>0' image_series='"stochastic"' || fail "the JSON of an OpenCL run"
expect 0 "" -- run --engine opencl --photons 2000 --quiet --set materials.paper.specular_fraction=0 \
  --json out/r.json
"$json_check" out/r.json image_series='"stochastic"' 'detectors[*].E_pol>0' ||
  fail "a stochastic scene without specular faces runs on OpenCL"

# what ran: the precision and the kernel in the JSON, the table and the CSV
n=$((n + 1))
"$polmc" run --photons 2000 --quiet --precision double --generic --json g.json --csv g.csv 2>/dev/null ||
  fail "--precision double --generic: exit $?"
"$json_check" g.json 'precision="double"' 'kernel="generic"' engine='"opencl"' ||
  fail "the JSON does not say double, generic"
grep -q "precision double; kernel generic" g.csv || fail "the CSV does not say double, generic: $(head -1 g.csv)"
"$polmc" run --photons 2000 2>/dev/null | head -1 | grep -q "(float, kernel specialised)" ||
  fail "the table's first line does not say float, specialised"

# a grid's SEs early on (fewer than 16 batches): upper bounds from its points'
# own SEs, stated as such, never "n/a" (SE(E_avg) = the mean of the points' SEs)
n=$((n + 1))
here=$(cd "$(dirname "$(realpath "$0")")/../.." && pwd)
"$polmc" run "$here/docs/examples/office.json" --photons 2000 --quiet --json early.json 2>/dev/null ||
  fail "office, 2000 histories: exit $?"
[ "$(jq -r '.grids[0].se_method' early.json)" = bound_from_points ] ||
  fail "a grid after $(jq .batches early.json) batches: se_method $(jq -r '.grids[0].se_method' early.json)"
jq -e '.grids[0] as $g | ([.detectors[$g.first_detector:($g.first_detector + $g.points)][].E_pol_se] | add / length) as $b
       | ($g.E_avg_se - $b | fabs) <= 1e-9 * $b and ($g.U0_se > 0) and ($g.rel_diff_se > 0)' early.json >/dev/null ||
  fail "a grid's early SE(E_avg) is not the mean of its points' SEs"
"$polmc" run "$here/docs/examples/office.json" --photons 60000 --quiet --json later.json 2>/dev/null ||
  fail "office, 60000 histories: exit $?"
[ "$(jq -r '.grids[0].se_method' later.json)" = batch_means ] || fail "a grid after 60000 histories: not batch means"

echo "opencl_errors: $nbad bad inputs, $n cases in all, $failed failed"
[ "$failed" -eq 0 ]
