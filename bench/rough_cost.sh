#!/bin/sh
# What rough and polarizing diffuse faces cost (METHOD §3.4–3.5), OpenCL:
#  1. today's scenes must keep today's speed: the build BASE (before the
#     rough code) against NEW, interleaved pairs, on the paper room at a = 0
#     and a = 0.6, the 256-point floor grid at a = 0.6 and the office example;
#  2. the cost of a rough lobe's local estimate per detector and collision
#     against a Lambertian one: the 256-point grid, fused path without
#     history lanes (the path every extended scene takes), for a = 0
#     (Lambert), a polarizing diffuse a = 0, and rough α = 0.3 at a = 0.6
#     and a = 1: seconds per (history × collisions × detectors).
# Each cell is the median of REPS runs; "seconds" is the run's own clock
# (the JSON's), which leaves out the kernel build.
#
#   bench/rough_cost.sh BASE_BUILD NEW_BUILD [REPS]
set -eu
base=${1:?usage: rough_cost.sh BASE_BUILD NEW_BUILD [REPS]}
new=${2:?usage: rough_cost.sh BASE_BUILD NEW_BUILD [REPS]}
reps=${3:-5}
here=$(cd "$(dirname "$0")" && pwd)
command -v jq >/dev/null || { echo "rough_cost: needs jq" >&2; exit 2; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$here/../tests/lib/grid_scene.sh" 256 > "$tmp/grid.json"
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
secs() {  # BUILD PHOTONS ARGS... -> seconds and events per history
    b=$1 n=$2; shift 2
    "$b/polmc" run "$@" --photons "$n" --seed 3 --quiet --json "$tmp/r.json" 2>/dev/null
    jq -r '"\(.seconds) \(.events_per_history)"' "$tmp/r.json"
}
echo "# bench/rough_cost.sh, $reps interleaved runs per cell; $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); $(date -u +%Y-%m-%d)"
echo "# 1. today's scenes: seconds, median; ratio new/base (the pairs' median ratio)"
echo "scene,histories,base_s,new_s,ratio"
row1() {  # NAME PHOTONS ARGS...
    name=$1 n=$2; shift 2
    : > "$tmp/b" ; : > "$tmp/n"; : > "$tmp/q"
    i=0
    while [ $i -lt "$reps" ]; do
        tb=$(secs "$base" "$n" "$@" | cut -d' ' -f1); tn=$(secs "$new" "$n" "$@" | cut -d' ' -f1)
        echo "$tb" >> "$tmp/b"; echo "$tn" >> "$tmp/n"; echo "$tn $tb" | awk '{ print $1 / $2 }' >> "$tmp/q"
        i=$((i + 1))
    done
    echo "$name,$n,$(median < "$tmp/b"),$(median < "$tmp/n"),$(median < "$tmp/q")"
}
row1 paper_a0 400000 --set materials.paper.specular_fraction=0
row1 paper_a0.6 100000 --set materials.paper.specular_fraction=0.6
row1 grid256_a0.6 5000 "$tmp/grid.json" --set materials.paper.specular_fraction=0.6
row1 office 50000 "$here/../docs/examples/office.json"
echo "# 2. the local estimate's cost per history x collision x detector (256 detectors, fused, no lanes)"
echo "surface,histories,seconds,events_per_history,ns_per_detector_event,ratio_to_lambert"
fused="--engine-option path=fused --engine-option no_lanes=1"
lam=""
row2() {  # NAME PHOTONS ARGS...
    name=$1 n=$2; shift 2
    : > "$tmp/t"
    i=0
    while [ $i -lt "$reps" ]; do
        # shellcheck disable=SC2086
        secs "$new" "$n" "$tmp/grid.json" $fused "$@" >> "$tmp/t"
        i=$((i + 1))
    done
    t=$(cut -d' ' -f1 "$tmp/t" | median); ev=$(head -1 "$tmp/t" | cut -d' ' -f2)
    ns=$(echo "$t $n $ev" | awk '{ printf "%.3f", 1e9 * $1 / ($2 * $3 * 256) }')
    [ -z "$lam" ] && lam=$ns
    echo "$name,$n,$t,$ev,$ns,$(echo "$ns $lam" | awk '{ printf "%.2f", $1 / $2 }')"
}
row2 lambert_a0 20000 --set materials.paper.specular_fraction=0
row2 polarizing_diffuse_a0 20000 --set materials.paper.specular_fraction=0 --set materials.paper.diffuse_model=fresnel
row2 rough_0.3_a0.6 20000 --set materials.paper.specular_fraction=0.6 --set materials.paper.roughness=0.3
row2 rough_0.3_a1 20000 --set materials.paper.specular_fraction=1 --set materials.paper.roughness=0.3
row2 rough_0.3_a0.6_polarizing_diffuse 20000 --set materials.paper.specular_fraction=0.6 --set materials.paper.roughness=0.3 --set materials.paper.diffuse_model=fresnel
