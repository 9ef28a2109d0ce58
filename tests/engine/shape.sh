#!/bin/bash
# The kernels shaped for a GPU (4 detector lanes per work-item, records in
# structure-of-arrays layout, exact sums reduced per work group in local
# memory, local size 64) and for a CPU (16 lanes, the fused walk or
# histories as lanes, per-work-item flush) give bitwise the same tallies:
# POLMC_CL_SHAPE=gpu runs the GPU shape on PoCL, so a GPU-only path is
# tested here, not first on a user's GPU.  Every number of the run JSON
# except the timings and the device's name must be identical.  Likewise the
# CPU shape with and without the piecewise sums (the engine option pieces).
#
#   tests/engine/shape.sh POLMC
set -u
polmc=${1:?usage: shape.sh POLMC}
source "$(dirname "$0")/../lib/cli.sh"
command -v jq > /dev/null || { echo "jq not installed: skipped"; exit 77; }
"$polmc" devices > /dev/null 2>&1 || { echo "no OpenCL device: skipped"; exit 77; }
awk 'BEGIN { printf "["; for (i = 0; i < 40; i++) printf "%s{\"position\": [%.4f, %.4f, 0], \"normal\": [0, 0, 1]}",
             (i ? "," : ""), 0.05 + 0.1 * (i % 10), 0.05 + 0.2 * int(i / 10); print "]" }' > dets.json

# both NAME ARGS...: one run per shape, the JSONs compared
both() {
  local name=$1
  shift
  n=$((n + 1))
  for sh in cpu gpu; do
    POLMC_CL_SHAPE=$sh "$polmc" run "$@" --quiet --json "$name.$sh.json" 2> "$name.$sh.err" ||
      { fail "$name: the $sh shape failed: $(head -1 "$name.$sh.err")"; return; }
  done
  local f='del(.seconds, .setup_seconds, .histories_per_second, .device) | del(.detectors[].figure_of_merit)'
  if ! cmp -s <(jq -S "$f" "$name.cpu.json") <(jq -S "$f" "$name.gpu.json"); then
    fail "$name: the shapes differ:"
    diff <(jq -S "$f" "$name.cpu.json") <(jq -S "$f" "$name.gpu.json") | head -10
  fi
}

# paper room, a = 0.6, stochastic image tail (CPU: fused walk, one chunk)
both paper --photons 20000
# a = 0, 40 detectors (CPU: histories as lanes, trace then score)
both lambertian --photons 20000 --set materials.paper.specular_fraction=0 --set "detectors=$(cat dets.json)"
# double precision, deterministic series, black disk, near-wall estimate
both double --photons 5000 --precision double --set estimator.image_series='"deterministic"' \
    --set source.absorbing=true --set estimator.near_wall_radius=0.01
# pieces NAME ARGS...: the CPU shape with the detector lanes' sums added as
# 24-bit pieces (pieces=on, the default there) and by the 64-bit
# conversions (off, the GPU shape's way): the same integers, so the same JSON
pieces() {
  local name=$1
  shift
  n=$((n + 1))
  for pc in off on; do
    "$polmc" run --engine-option pieces=$pc "$@" --quiet --json "$name.$pc.json" 2> "$name.$pc.err" ||
      { fail "$name: pieces=$pc failed: $(head -1 "$name.$pc.err")"; return; }
  done
  local f='del(.seconds, .setup_seconds, .histories_per_second) | del(.detectors[].figure_of_merit)'
  if ! cmp -s <(jq -S "$f" "$name.off.json") <(jq -S "$f" "$name.on.json"); then
    fail "$name: pieces and 64-bit conversions differ:"
    diff <(jq -S "$f" "$name.off.json") <(jq -S "$f" "$name.on.json") | head -10
  fi
}
# 40 detectors at a = 0.6: records, Stokes channels of both signs
pieces stokes40 --photons 5000 --set "detectors=$(cat dets.json)"
# 40 detectors 10^-4 m above the floor's edge line, no remedy: the largest
# scores of the room, near the top of the range (four and five pieces)
awk 'BEGIN { printf "["; for (i = 0; i < 40; i++) printf "%s{\"position\": [%.6f, 0.0001, 0.0001], \"normal\": [0, 1, 0]}",
             (i ? "," : ""), 0.0125 + 0.025 * i; print "]" }' > edge.json
pieces edge40 --photons 20000 --set materials.paper.specular_fraction=0 --set "detectors=$(cat edge.json)"
# the same with rint as two additions (compilers without clang's
# __builtin_elementwise_roundeven), on the detector and the history lanes
POLMC_CL_BUILD_OPTIONS=-DPOLMC_NO_ROUNDEVEN pieces edge40_sel --photons 20000 \
    --set materials.paper.specular_fraction=0 --set "detectors=$(cat edge.json)"
POLMC_CL_BUILD_OPTIONS=-DPOLMC_NO_ROUNDEVEN pieces lanes9_sel --photons 50000 \
    --set materials.paper.specular_fraction=0
# a Lambertian room: histories as lanes, one chunk (polmc_lanes, whose
# history lanes add pieces too) and 40 detectors (polmc_lanes_trace, then
# polmc_score)
pieces lanes9 --photons 50000 --set materials.paper.specular_fraction=0
pieces lanes40 --photons 20000 --set materials.paper.specular_fraction=0 --set "detectors=$(cat dets.json)"
pieces lanes9_double --photons 20000 --precision double --set materials.paper.specular_fraction=0
# most squares through the coarse range; double precision
pieces coarse40 --engine-option test_sq_fine=70 --photons 5000 --set "detectors=$(cat dets.json)"
pieces double40 --photons 3000 --precision double --set "detectors=$(cat dets.json)"

# blocks NAME ARGS...: the CPU shape's scoring work-items with blocks of 1,
# 7 and the default 256 histories (score_block; work groups of a
# block's chunks): integer sums, so the same JSON
blocks() {
  local name=$1
  shift
  n=$((n + 1))
  for b in 1 7 256; do
    "$polmc" run --engine-option score_block=$b "$@" --quiet --json "$name.b$b.json" 2> "$name.b$b.err" ||
      { fail "$name: score_block=$b failed: $(head -1 "$name.b$b.err")"; return; }
  done
  local f='del(.seconds, .setup_seconds, .histories_per_second) | del(.detectors[].figure_of_merit)'
  for b in 1 7; do
    if ! cmp -s <(jq -S "$f" "$name.b$b.json") <(jq -S "$f" "$name.b256.json"); then
      fail "$name: blocks of $b and 256 histories differ:"
      diff <(jq -S "$f" "$name.b$b.json") <(jq -S "$f" "$name.b256.json") | head -10
    fi
  done
}
# 40 detectors (3 chunks: groups of 3), a = 0.6 with the records path and a = 0 with the lanes trace
blocks block40 --photons 3000 --set "detectors=$(cat dets.json)"
blocks block40_a0 --photons 20000 --set materials.paper.specular_fraction=0 --set "detectors=$(cat dets.json)"
# an unknown shape is refused
n=$((n + 1))
POLMC_CL_SHAPE=tpu "$polmc" run --photons 10 --quiet --json x.json 2> bad.err
rc=$?
[ $rc -eq 3 ] && grep -q "POLMC_CL_SHAPE" bad.err || fail "POLMC_CL_SHAPE=tpu: exit $rc, $(head -1 bad.err)"

echo "shape: $n cases, $failed failed"
[ $failed -eq 0 ]
