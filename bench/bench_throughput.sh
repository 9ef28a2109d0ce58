#!/bin/sh
# Throughput benchmark (issue 3): histories per second of the reference
# engine and of the OpenCL engine, specialised and generic kernels, on the
# paper's room (the built-in scene) at a = 0, 0.6 and 1, measured side by
# side in one run on this machine.  Writes bench/results/throughput.csv and
# prints a table.
#
#   bench/bench_throughput.sh [BUILD_DIR] [SECONDS]
#
# BUILD_DIR (default: build) holds the polmc binary; SECONDS (default 4) is
# the run time per measurement (polmc --time-limit; the last batch may run
# over by up to a quarter).  Each OpenCL configuration is first run once with
# an empty PoCL kernel cache (POCL_CACHE_DIR) to measure the cold start
# (kernel build plus a 1000-history run); the timed runs then use the warm
# cache.  Kernel builds are not part of the timed runs (the timer starts
# after the engine is created).  Extra arguments for polmc can be given in
# POLMC_BENCH_ARGS (e.g. "--device 1").
set -eu
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-build}
secs=${2:-4}
polmc=$build/polmc
[ -x "$polmc" ] || { echo "bench_throughput: no polmc in $build (build first)" >&2; exit 2; }
out_dir=$here/results
mkdir -p "$out_dir"
csv=$out_dir/throughput.csv
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
extra=${POLMC_BENCH_ARGS:-}

cpu=$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | sed 's/.*: *//; s/,/ /g' || echo unknown)
cores=$(getconf _NPROCESSORS_ONLN 2>/dev/null || echo '?')
load=$(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo '?')
stamp=$(date -u +%Y-%m-%dT%H:%M:%SZ)

# field FILE KEY: a top-level number or string of a polmc JSON report
field() {
    python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2"
}

echo "a,engine,kernel,device,photons,seconds,histories_per_second,speedup_vs_reference,cold_start_seconds,build_seconds,cpu,cores,load_average,date" > "$csv"
printf '%-4s %-10s %-12s %10s %8s %14s %8s %8s\n' a engine kernel photons seconds "histories/s" speedup "cold(s)"
for a in 0 0.6 1; do
    # The deterministic series (image orders 1..K): what the committed results used; the
    # OpenCL kernel does not draw the stochastic tail yet (README "The image series").
    set_a="--set materials.paper.specular_fraction=$a --set estimator.image_series=deterministic"
    ref_rate=
    for cfg in reference opencl:specialised opencl:generic; do
        engine=${cfg%%:*}
        kernel=-
        flags="--engine $engine"
        cold=
        build_s=
        if [ "$engine" = opencl ]; then
            kernel=${cfg#*:}
            [ "$kernel" = generic ] && flags="$flags --generic"
            # cold start: an empty kernel cache
            mkdir -p "$tmp/cache_${a}_$kernel"
            t0=$(date +%s.%N)
            # shellcheck disable=SC2086
            POCL_CACHE_DIR="$tmp/cache_${a}_$kernel" POLMC_CL_VERBOSE=1 \
                "$polmc" run $set_a $flags $extra --photons 1000 --quiet 2> "$tmp/cold.err" > /dev/null
            t1=$(date +%s.%N)
            cold=$(python3 -c "print('%.2f' % ($t1 - $t0))")
            build_s=$(sed -n 's/.* built in \([0-9.]*\) s.*/\1/p' "$tmp/cold.err" | head -1)
        else
            # shellcheck disable=SC2086
            "$polmc" run $set_a $flags --photons 200 --quiet > /dev/null
        fi
        # shellcheck disable=SC2086
        "$polmc" run $set_a $flags $extra --photons 1e12 --time-limit "$secs" --quiet \
            --json "$tmp/r.json" > /dev/null
        photons=$(field "$tmp/r.json" photons)
        seconds=$(field "$tmp/r.json" seconds)
        device=$(field "$tmp/r.json" device | sed 's/,/ /g')
        rate=$(python3 -c "print('%.1f' % ($photons / $seconds))")
        if [ "$engine" = reference ]; then
            ref_rate=$rate
            speed=1
        else
            speed=$(python3 -c "print('%.1f' % ($rate / $ref_rate))")
        fi
        echo "$a,$engine,$kernel,$device,$photons,$seconds,$rate,$speed,${cold:-},${build_s:-},$cpu,$cores,$load,$stamp" >> "$csv"
        printf '%-4s %-10s %-12s %10s %8.2f %14s %8s %8s\n' "$a" "$engine" "$kernel" "$photons" \
            "$seconds" "$rate" "$speed" "${cold:--}"
    done
done
echo "machine: $cpu, $cores cores online, load average $load at the start"
echo "written: $csv"
