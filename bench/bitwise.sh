#!/bin/sh
# The run JSONs that a refactoring must leave bitwise the same: the paper
# room, a 256-detector floor grid and a metal (aluminium) room, each with
# the OpenCL engine and the reference, fixed seeds, minus the fields that
# vary from run to run (timings, the commit, the device name).
#
#   bench/bitwise.sh BUILD_DIR OUT_DIR     then: diff -r OUT_A OUT_B
set -eu
build=${1:?usage: bitwise.sh BUILD_DIR OUT_DIR}
out=${2:?usage: bitwise.sh BUILD_DIR OUT_DIR}
here=$(cd "$(dirname "$0")" && pwd)
polmc=$build/polmc
[ -x "$polmc" ] || { echo "bitwise: no polmc in $build" >&2; exit 2; }
mkdir -p "$out"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$here/../tests/lib/grid_scene.sh" 256 > "$tmp/grid256_scene.json"
strip='del(.seconds, .setup_seconds, .histories_per_second, .commit, .version, .device)
       | walk(if type == "object" then del(.figure_of_merit) else . end)'
run() {  # NAME ENGINE PHOTONS [polmc args...]
    name=$1 engine=$2 n=$3; shift 3
    "$polmc" run "$@" --engine "$engine" --photons "$n" --seed 7 --quiet \
        --json "$tmp/$name.json" 2> "$tmp/$name.err" || { cat "$tmp/$name.err" >&2; exit 1; }
    jq -S "$strip" "$tmp/$name.json" > "$out/$name.$engine.json"
}
for e in opencl reference; do
    run paper "$e" 20000
    run paper_a06 "$e" 5000 --set materials.paper.specular_fraction=0.6
    run grid256 "$e" 2000 "$tmp/grid256_scene.json"
    run metal "$e" 5000 --set materials.paper.specular_fraction=0.6 \
        --set 'materials.paper.ior=[0.96, 6.69]'
done
echo "bitwise: wrote $(ls "$out" | wc -l) JSONs to $out"
