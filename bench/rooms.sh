#!/bin/sh
# Rooms benchmark: histories per second of an office (8 x 6 x 3 m, grey
# walls with a specular part, a 3 x 3 grid at 0.8 m, the default estimator)
# with 0, 1, 4 and 16 obstacles (desks 1.2 x 0.7 x 0.75 m on a 4 x 4 grid,
# one luminaire) and with 1, 4 and 16 photometric luminaires (on a 4 x 4
# grid below the ceiling, no desks), side by side in one run; each row the
# median of REPS runs of SECONDS (--time-limit).  The reference engine, and
# the OpenCL engine where it takes the scene: when it refuses it (rooms are
# not in the kernel yet) or there is no device, its column says "-" and the
# reason is printed once below the table.
#
#   bench/rooms.sh [--reps N] [BUILD_DIR] [OUT] [SECONDS]
#
# BUILD_DIR defaults to build, SECONDS to 2, REPS to 3; the table goes to
# stdout and to OUT (default bench/results/rooms-DATE.txt) with the machine
# (nproc, the CPU model).  Needs jq or python3 (bench/lib.sh json_field).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/lib.sh disable=SC2154
. "$here/lib.sh"
reps=3
if [ "${1:-}" = --reps ]; then
    [ $# -ge 2 ] || { echo "usage: bench/rooms.sh [--reps N] [BUILD_DIR] [OUT] [SECONDS]" >&2; exit 2; }
    reps=$2
    shift 2
fi
case $reps in ''|*[!0-9]*|0) echo "rooms.sh: --reps must be a positive integer" >&2; exit 2 ;; esac
build=${1:-build}
polmc=$build/polmc
[ -x "$polmc" ] || { echo "rooms.sh: no polmc in $build (build it first)" >&2; exit 2; }
out=${2:-$here/results/rooms-$(date -u +%Y-%m-%d).txt}
secs=${3:-2}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM

# a downlight: rotational, 0..90°, 1000 lm lamp
cat > "$tmp/downlight.ies" <<'EOF'
IESNA:LM-63-2002
[TEST] polmc bench/rooms.sh downlight
TILT=NONE
1 1000 1 10 1 1 2 0 0 0
1 1 20
0 10 20 30 40 50 60 70 80 90
0
900 880 830 740 610 460 310 180 80 25
EOF

# scene NOBSTACLES NSOURCES > FILE
scene() {
    printf '{"room": {"size": [8, 6, 3]},\n'
    printf ' "materials": {"wall": {"diffuse_reflectance": 0.5, "specular_fraction": 0.3},\n'
    printf '               "floor": {"diffuse_reflectance": 0.3}, "wood": {"diffuse_reflectance": 0.4}},\n'
    printf ' "faces": {"all": "wall", "floor": "floor"},\n "sources": ['
    k=0
    for j in 0 1 2 3; do for i in 0 1 2 3; do
        [ $k -lt "$2" ] || continue
        [ $k -eq 0 ] || printf ', '
        printf '{"name": "L%d", "type": "photometric", "file": "downlight.ies", "position": [%s, %s, 2.9]}' \
            "$k" "$(calc "1 + 2 * $i")" "$(calc "0.75 + 1.5 * $j")"
        k=$((k + 1))
    done; done
    printf ']'
    if [ "$1" -gt 0 ]; then
        printf ',\n "obstacles": ['
        k=0
        for j in 0 1 2 3; do for i in 0 1 2 3; do
            [ $k -lt "$1" ] || continue
            [ $k -eq 0 ] || printf ', '
            x=$(calc "0.4 + 2 * $i"); y=$(calc "0.4 + 1.5 * $j")
            printf '{"name": "desk%d", "min": [%s, %s, 0], "max": [%s, %s, 0.75], "material": "wood"}' \
                "$k" "$x" "$y" "$(calc "$x + 1.2")" "$(calc "$y + 0.7")"
            k=$((k + 1))
        done; done
        printf ']'
    fi
    printf ',\n "grids": [{"name": "wp", "plane": {"axis": "z", "offset": 0.8}, "count": [3, 3], "margin": 0.5}]}\n'
}

# rate ENGINE FILE: the median histories/s of REPS runs, or "-" (the reason in $tmp/why.ENGINE)
rate() {
    rates=
    for _r in $(seq "$reps"); do
        if ! "$polmc" run "$2" --engine "$1" --time-limit "$secs" --quiet --json "$tmp/r.json" \
            > /dev/null 2> "$tmp/err"; then
            [ -s "$tmp/why.$1" ] || head -1 "$tmp/err" > "$tmp/why.$1"
            echo -
            return 0
        fi
        rates="$rates $(json_field "$tmp/r.json" histories_per_second)"
    done
    # shellcheck disable=SC2086
    calc "$(median $rates)"
}

bench_machine
{
    echo "polmc bench/rooms.sh: $(git -C "$here/.." rev-parse --short HEAD 2>/dev/null || echo '?') $bench_date"
    echo "machine: nproc $(nproc 2>/dev/null || echo "$bench_cores"), $bench_cpu, load $bench_load"
    echo "office 8 x 6 x 3 m, walls rho 0.5 a 0.3, 9 work-plane points, default estimator;"
    echo "histories/s, median of $reps runs of $secs s each"
    echo
    printf '%-10s %-8s %14s %14s\n' obstacles sources reference opencl
    for cfg in "0 1" "1 1" "4 1" "16 1" "0 4" "0 16"; do
        # shellcheck disable=SC2086
        set -- $cfg
        f=$tmp/room_$1_$2.json
        scene "$1" "$2" > "$f"
        printf '%-10s %-8s %14s %14s\n' "$1" "$2" "$(rate reference "$f")" "$(rate opencl "$f")"
    done
    for e in reference opencl; do
        [ ! -s "$tmp/why.$e" ] || echo "$e skipped: $(cat "$tmp/why.$e")"
    done
} | tee "$tmp/table"
mkdir -p "$(dirname "$out")"
cp "$tmp/table" "$out"
echo "(written to $out)" >&2
