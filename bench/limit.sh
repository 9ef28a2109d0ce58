#!/bin/sh
# The limit loop (bench/limit.c): compile it for this machine and print the
# rate of local-estimate evaluations per second on one core for each detector
# count; also writes OUT_DIR/limit.csv.
#
#   bench/limit.sh [OUT_DIR] [SECONDS] [ND]...
#
# OUT_DIR default bench/results; SECONDS per detector count default 0.5; ND
# default 9 256 1024 4096.  CC (default cc) and LIMIT_CFLAGS (default
# "-O3 -march=native") choose the compiler; the binary goes to a temporary
# directory (LIMIT_BIN=PATH keeps it there instead).  Not part of the CMake
# build: -march=native binaries are not portable.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out_dir=${1:-$here/results}
secs=${2:-0.5}
[ $# -ge 2 ] && shift 2 || shift $#
mkdir -p "$out_dir"
cc=${CC:-cc}
cflags=${LIMIT_CFLAGS:--O3 -march=native}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
bin=${LIMIT_BIN:-$tmp/limit}
# shellcheck disable=SC2086
"$cc" $cflags -o "$bin" "$here/limit.c" -lm
cpu=$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | sed 's/.*: *//; s/,/ /g' || echo unknown)
load=$(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo '?')
stamp=$(date -u +%Y-%m-%dT%H:%M:%SZ)
"$bin" "$secs" "$@" > "$tmp/out.txt"
cat "$tmp/out.txt"
{
    echo "nd,evals_per_second,ns_per_eval,seconds,cflags,cpu,load_average,date"
    sed 's/[a-z_]*=//g' "$tmp/out.txt" | while read -r nd _evals s rate ns _sum; do
        echo "$nd,$rate,$ns,$s,$cflags,$cpu,$load,$stamp"
    done
} > "$out_dir/limit.csv"
echo "limit.sh: $cpu, load $load; written $out_dir/limit.csv" >&2
