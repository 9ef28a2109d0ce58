#!/bin/bash
# The kernels under oclgrind (an OpenCL device simulator): no out-of-bounds
# access, no data race (global and local memory: the work-group reduction's
# barriers), no use of an uninitialised value, on each path the engine can
# take, and the simulator's results equal PoCL's to float rounding (so the
# run really went through the kernels checked).
#
#   tests/engine/oclgrind.sh POLMC
#
# Skips (77) without oclgrind.  Oclgrind 21.10's LLVM does not know the
# noalias intrinsics that inlining Random123's always-inline functions
# inserts, so the kernels are built with -cl-opt-disable and without that
# forced inlining (POLMC_CL_BUILD_OPTIONS); the program is the same.
# Oclgrind is a "GPU", so the engine shapes its kernels for one (4 detector
# lanes, records in structure-of-arrays layout, work-group reduction);
# POLMC_CL_SHAPE=cpu gives the CPU shape (the lanes kernels).  A few
# histories per path: the simulator is far slower than PoCL.
set -u
polmc=${1:?usage: oclgrind.sh POLMC}
command -v oclgrind > /dev/null || { echo "oclgrind not installed: skipped"; exit 77; }
source "$(dirname "$0")/../lib/cli.sh"
export POLMC_CL_BUILD_OPTIONS='-cl-opt-disable -DR123_FORCE_INLINE(decl)=decl'

# one NAME ENV... -- ARGS...: the run under oclgrind and under PoCL
one() {
  local name=$1 envs=()
  shift
  while [ "$1" != "--" ]; do envs+=("$1"); shift; done
  shift
  n=$((n + 1))
  local t0=$SECONDS
  env "${envs[@]}" timeout 600 oclgrind --data-races --uninitialized --max-errors 20 \
      "$polmc" run "$@" --quiet --json "$name.og.json" > "$name.og.txt" 2>&1
  local rc=$?
  env "${envs[@]}" "$polmc" run "$@" --quiet --json "$name.cl.json" > /dev/null 2>&1
  echo "$name: oclgrind exit $rc, $((SECONDS - t0)) s"
  if [ $rc -ne 0 ]; then
    fail "$name: oclgrind run exited $rc"; sed 's/^/  /' "$name.og.txt" | head -20; return
  fi
  # polmc's own warnings (a run this short fails the statistical checks) are
  # not oclgrind's findings
  grep -v '^polmc: warning:' "$name.og.txt" > "$name.og.found" || true
  if [ -s "$name.og.found" ]; then
    fail "$name: oclgrind reported:"; sed 's/^/  /' "$name.og.found" | head -40; return
  fi
  # every detector's E_pol and E_sca, and the absorbed total, to 1e-5
  paste <(jq -r '.detectors[] | .E_pol, .E_sca' "$name.og.json"; jq -r .absorbed_total "$name.og.json") \
        <(jq -r '.detectors[] | .E_pol, .E_sca' "$name.cl.json"; jq -r .absorbed_total "$name.cl.json") |
    awk -v name="$name" '{ d = $1 - $2; if (d < 0) d = -d; m = ($2 < 0 ? -$2 : $2);
           if (!(d <= 1e-5 * m + 1e-30)) { print name ": value " NR ": oclgrind " $1 ", PoCL " $2; bad = 1 } }
           END { exit bad }' || fail "$name: oclgrind and PoCL differ"
}

command -v jq > /dev/null || { echo "jq not installed: skipped"; exit 77; }
"$polmc" devices > /dev/null 2>&1 || { echo "no OpenCL device: skipped"; exit 77; }
# 32 floor detectors: 2 chunks of 16 lanes
awk 'BEGIN { printf "["; for (i = 0; i < 32; i++) printf "%s{\"position\": [%.4f, %.4f, 0], \"normal\": [0, 0, 1]}",
             (i ? "," : ""), 0.0625 + 0.125 * (i % 8), 0.0625 + 0.125 * int(i / 8); print "]" }' > dets.json

# GPU shape, records: polmc_trace, polmc_score, and (capacity 2)
# polmc_histories over the overflow list; the work-group reduction
one records -- --engine-option record_cap=2 \
    --photons 4 --set estimator.image_order=1
# the same with 32 detectors, whose sums are converted per group of 16
# histories: two whole groups, re-walked whole by the overflow fallback
one records_groups -- --engine-option record_cap=2 \
    --photons 32 --set estimator.image_order=1 --set "detectors=$(cat dets.json)"
# Lambertian room, one chunk: polmc_lanes (histories as lanes)
one lanes POLMC_CL_SHAPE=cpu -- --engine-option wg_reduce=on --photons 16 --set materials.paper.specular_fraction=0
# Lambertian room, 2 chunks: polmc_lanes_trace, then polmc_score
one lanes_trace POLMC_CL_SHAPE=cpu -- --photons 16 --set materials.paper.specular_fraction=0 \
    --set "detectors=$(cat dets.json)"
# CPU shape, fused, generic kernel, double, stochastic image tail, near-wall
one fused_generic_double POLMC_CL_SHAPE=cpu -- --photons 2 --generic --precision double \
    --set estimator.image_order=1 --set estimator.image_series='"stochastic"' \
    --set estimator.near_wall_radius=0.01

# a room of luminaires and obstacles (kernels/rooms.cl: the photometric
# tables, the slab tests, the visibility of the image chains' legs),
# records with overflow, per-source copies, a polarized luminaire with a
# circular part (its frame, the direct Q, U, V, V carried without a metal)
one rooms -- --engine-option record_cap=2 --photons 4 \
    "$(cd "$(dirname "$0")/../.." && pwd)/docs/examples/office_luminaires.json" \
    --set 'grids=[{"name": "d", "obstacle": "desk1", "face": "z1", "count": [2, 2]}]' \
    --set 'detectors=[{"position": [5.5, 0.5, 1.9], "normal": [0, 0, 1]}, {"position": [3, 2, 0], "normal": [0, 0, 1]}]' \
    --set per_source=true --set 'sources[0].stokes=[1, 0.5, 0.2, 0.3]'

echo "oclgrind: $n runs, $failed failed"
[ $failed -eq 0 ]
