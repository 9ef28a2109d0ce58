# shellcheck shell=sh disable=SC2034
# Shared by the benchmark scripts (sourced, POSIX sh): JSON fields of polmc
# reports, arithmetic, the machine's description.  Needs only awk and sed;
# uses jq or python3 for JSON when one is installed.

# json_field FILE KEY: a top-level number or string of a polmc JSON report
json_field() {
    if command -v jq > /dev/null 2>&1; then
        jq -r --arg k "$2" '.[$k]' "$1"
    elif command -v python3 > /dev/null 2>&1; then
        python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2"
    else
        # cJSON_Print: a top-level key is on its own line, one tab in
        sed -n "s/^	\"$2\":[	 ]*\"\{0,1\}\([^\",]*\)\"\{0,1\},\{0,1\}\$/\1/p" "$1" | head -1
    fi
}

# calc EXPR: evaluates an awk expression (e.g. calc "1.5 * 2"), %.6g
calc() { awk "BEGIN { printf \"%.6g\\n\", $1 }"; }

# median of the arguments
median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { if (NR % 2) print v[(NR + 1) / 2]; else printf "%.6g\n", (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

# the machine: bench_cpu, bench_cores, bench_load, bench_date (commas removed: CSV fields)
bench_machine() {
    bench_cpu=$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | sed 's/.*: *//; s/,/ /g' || true)
    [ -n "$bench_cpu" ] || bench_cpu=$(uname -m)
    bench_cores=$(getconf _NPROCESSORS_ONLN 2>/dev/null || echo 1)
    bench_load=$(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo '?')
    bench_date=$(date -u +%Y-%m-%dT%H:%M:%SZ)
}

# cl_compute_units POLMC DEVICE_NAME: compute units of that device in
# `polmc devices` (the first device when the name is not found), else 1
cl_compute_units() {
    "$1" devices 2>/dev/null | awk -v want="$2" '
        /^  device [0-9]+:/ { name = $0; sub(/^  device [0-9]+: */, "", name); next }
        / compute units/ {
            cu = $0; sub(/ compute units.*/, "", cu); sub(/.*, */, "", cu)
            if (first == "") first = cu
            if (name == want && found == "") found = cu
        }
        END { print (found != "" ? found : (first != "" ? first : 1)) }'
}

# cl_device_type POLMC DEVICE_NAME: CPU, GPU, ... of that device (else "?")
cl_device_type() {
    "$1" devices 2>/dev/null | awk -v want="$2" '
        /^  device [0-9]+:/ { name = $0; sub(/^  device [0-9]+: */, "", name); next }
        / compute units/ && name == want { t = $1; sub(/,$/, "", t); print t; found = 1; exit }
        END { if (!found) print "?" }'
}

# near_wall_scene POLMC "DISTANCES" [corner]: the built-in scene with floor
# detectors facing up, wall_δ at (δ, 0.5, 0) for each δ of DISTANCES (and
# corner_δ at (δ, δ, 0) with "corner"); needs jq
near_wall_scene() {
    _dets=$(for _d in $2; do
        printf '{"name":"wall_%s","position":[%s,0.5,0],"normal":[0,0,1]}\n' "$_d" "$_d"
        if [ "${3:-}" = corner ]; then
            printf '{"name":"corner_%s","position":[%s,%s,0],"normal":[0,0,1]}\n' "$_d" "$_d" "$_d"
        fi
    done | jq -s .) || return 1
    "$1" scene | jq --argjson d "$_dets" '.detectors = $d'
}
