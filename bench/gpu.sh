#!/bin/bash
# One prepared run on a GPU machine (no network; Debian with an OpenCL ICD,
# maybe no PoCL): build polmc (Release), list the devices, cross-check the
# GPU against the reference (`polmc check`), probe kernel builds (9 and 4096
# detectors, specialised and generic, float and double), the offline clang
# portability check (tests/engine/portability.sh) when clang is there, then the throughput
# benchmark (current build only unless BASELINE is set) and the scaling
# benchmark with short runs, all within a wall-clock budget.  Every step's
# output goes to OUT_DIR/<step>.log and its status, exit code and duration
# to OUT_DIR/summary.txt; a failing step is logged and the next one runs.
# Never assumes a GPU: without one it says so and uses the first device.
#
#   bench/gpu.sh [OUT_DIR] [BUDGET_SECONDS]
#
# OUT_DIR default $OUT when set, else bench/results/gpu; BUDGET_SECONDS
# default 480 (the whole script, build included).  Environment: BUILD_DIR
# (default build-gpu), GPU_DEVICE (an index or name substring for --device;
# default: the first device named NVIDIA, else the first GPU), BASELINE (a
# commit for bench_throughput.sh --baseline; default none), TP_SECONDS (per
# throughput run, default 2), TP_REPS (default 3), SC_SECONDS (per scaling
# run, default 0.5), JOBS (build parallelism, default: online CPUs).
set -eu
cd "$(dirname "$0")/.."
T0=$SECONDS
OUT_DIR=${1:-${OUT:-bench/results/gpu}}
BUDGET=${2:-480}
BUILD_DIR=${BUILD_DIR:-build-gpu}
JOBS=${JOBS:-$(getconf _NPROCESSORS_ONLN 2>/dev/null || echo 4)}
TP_SECONDS=${TP_SECONDS:-2}
TP_REPS=${TP_REPS:-3}
SC_SECONDS=${SC_SECONDS:-0.5}
mkdir -p "$OUT_DIR"
OUT_DIR=$(cd "$OUT_DIR" && pwd)
SUMMARY=$OUT_DIR/summary.txt
: > "$SUMMARY"
case $BUILD_DIR in /*) POLMC=$BUILD_DIR/polmc ;; *) POLMC=$PWD/$BUILD_DIR/polmc ;; esac
have_timeout=0
command -v timeout > /dev/null 2>&1 && have_timeout=1

left() { echo $((BUDGET - (SECONDS - T0))); }
note() { echo "gpu.sh: $*" | tee -a "$SUMMARY"; }

# step NAME MAX_SECONDS COMMAND...: runs COMMAND (a shell function or program)
# for at most MAX_SECONDS and what is left of the budget (less a 10 s reserve
# for the summary), output to NAME.log; never fails the script.  The command
# sees its limit in STEP_LIMIT.
step() {
    local name=$1 max=$2 rc=0 t
    shift 2
    t=$(( $(left) - 10 ))
    [ "$t" -lt "$max" ] || t=$max
    if [ "$t" -lt 5 ]; then
        note "SKIP $name: budget spent ($(left) s left)"
        return 0
    fi
    local s0=$SECONDS
    export STEP_LIMIT=$t
    echo "=== $name (at most $t s) ===" >&2
    if [ "$have_timeout" = 1 ]; then
        # exported functions run in a child bash under timeout
        timeout -k 5 "$t" bash -c "$(declare -f); $(printf '%q ' "$@")" > "$OUT_DIR/$name.log" 2>&1 || rc=$?
    else
        ( "$@" ) > "$OUT_DIR/$name.log" 2>&1 || rc=$?
    fi
    local d=$((SECONDS - s0))
    if [ "$rc" = 0 ]; then note "ok   $name (${d} s)"
    elif [ "$rc" = 124 ] || [ "$rc" = 137 ]; then note "TIMEOUT $name after ${d} s (limit $t s); see $name.log"
    else note "FAIL $name (exit $rc, ${d} s); see $name.log"; fi
    tail -n 4 "$OUT_DIR/$name.log" | sed 's/^/    /' >&2
    return 0
}

env_info() {
    set +e
    date -u
    uname -a
    grep -m1 'model name' /proc/cpuinfo
    echo "cpus: $(getconf _NPROCESSORS_ONLN)"
    cat /proc/loadavg
    command -v nvidia-smi > /dev/null && nvidia-smi
    command -v clinfo > /dev/null && clinfo -l
    echo "ICDs:"; ls -l /etc/OpenCL/vendors 2>&1; cat /etc/OpenCL/vendors/*.icd 2>&1
    for t in cmake cc gcc clang jq python3 gnuplot git; do
        printf '%-8s %s\n' "$t" "$(command -v $t > /dev/null && $t --version 2>&1 | head -1 || echo missing)"
    done
    dpkg -l 2>/dev/null | grep -Ei 'opencl|cjson|random123|pocl|nvidia-.*icd' | awk '{ print $2, $3 }'
    git rev-parse HEAD 2>&1
    return 0
}

build() {
    cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release &&
        cmake --build "$BUILD_DIR" --target polmc -j "$JOBS"
}

# pick_device: GPU_DEVICE, else the index of the first NVIDIA device, else of
# the first GPU; empty when there is none
pick_device() {
    if [ -n "${GPU_DEVICE:-}" ]; then echo "$GPU_DEVICE"; return; fi
    "$POLMC" devices 2>/dev/null | awk '
        /^  device [0-9]+:/ { idx = $2; sub(/:$/, "", idx); name = $0; next }
        / compute units/ {
            gpu = ($1 ~ /GPU/)
            if (nv == "" && (name ~ /[Nn][Vv][Ii][Dd][Ii][Aa]/)) nv = idx
            if (first_gpu == "" && gpu) first_gpu = idx
        }
        END { print (nv != "" ? nv : first_gpu) }'
}

check_gpu() {
    local rc=0
    "$POLMC" check --device "$DEV" --photons 20000 || rc=1
    echo "--- a = 0"
    "$POLMC" check --device "$DEV" --photons 20000 --set materials.paper.specular_fraction=0 || rc=1
    echo "--- generic"
    "$POLMC" check --device "$DEV" --photons 20000 --generic || rc=1
    echo "--- double"
    "$POLMC" check --device "$DEV" --photons 20000 --precision double || rc=1
    return $rc
}

# kernel builds and short runs at 9 and 4096 detectors: 4096 puts 96 KB
# (float) / 192 KB (double) of detector table in __constant in today's kernel
probe() {
    local rc=0 scene=$OUT_DIR/grid4096.json
    tests/lib/grid_scene.sh 4096 > "$scene"
    for args in "" "--generic" "--precision double" "$scene" "$scene --generic" "$scene --precision double"; do
        local n=2048
        case $args in "$scene"*) n=256 ;; esac
        echo "--- polmc run $args --device $DEV --photons $n"
        # shellcheck disable=SC2086
        if POLMC_CL_VERBOSE=1 "$POLMC" run $args --device "$DEV" --photons $n --quiet --json "$OUT_DIR/probe.json"; then
            echo "ok: $(grep -m1 '"histories_per_second"' "$OUT_DIR/probe.json")"
        else
            echo "FAILED (exit $?)"
            rc=1
        fi
    done
    return $rc
}

throughput() {
    local b=--no-baseline
    [ -n "${BASELINE:-}" ] && b="--baseline $BASELINE"
    # shellcheck disable=SC2086
    POLMC_BENCH_ARGS="--device $DEV" bench/bench_throughput.sh $b --reps "$TP_REPS" "$BUILD_DIR" "$TP_SECONDS" "$OUT_DIR"
}

scaling() {
    # the step's limit less the fit and plot, and the runs in flight (the
    # budget only stops new runs from starting)
    POLMC_BENCH_ARGS="--device $DEV" SCALING_BUDGET=$(( STEP_LIMIT * 4 / 5 - 15 )) \
        bench/scaling.sh "$BUILD_DIR" "$OUT_DIR" "$SC_SECONDS"
}

note "start $(date -u +%Y-%m-%dT%H:%M:%SZ), budget $BUDGET s, output $OUT_DIR"
step env 20 env_info
step build 240 build
if [ ! -x "$POLMC" ]; then
    note "no polmc was built; nothing else can run"
    exit 0
fi
step devices 30 "$POLMC" devices
DEV=$(pick_device || true)
if [ -z "$DEV" ]; then
    note "no GPU among the OpenCL devices (devices.log); using device 0"
    DEV=0
fi
export DEV POLMC BUILD_DIR OUT_DIR TP_REPS TP_SECONDS SC_SECONDS BASELINE="${BASELINE:-}"
note "device: --device $DEV ($("$POLMC" devices 2>/dev/null | grep -A1 "device $DEV:" | tr -s ' ' | tr '\n' ' '))"
step check 90 check_gpu
step probe 90 probe
if command -v clang > /dev/null 2>&1 || command -v clang-14 > /dev/null 2>&1; then
    step portability 60 sh tests/engine/portability.sh "$POLMC"
fi
step throughput 120 throughput
step scaling 600 scaling
note "end after $((SECONDS - T0)) s"
exit 0
