#!/bin/sh
# How often the statistical checks (METHOD §8.5) warn on a healthy run:
# SEEDS runs of a scene at each history count, OpenCL, and per count the
# share of runs with a warning, the share of detectors failing, and which
# criteria failed (the JSON's "checks").  Docs: docs/VALIDATION.md.
#
#   bench/check_false_alarms.sh [BUILD_DIR] [SCENE] [SEEDS] [COUNTS...]
#   (defaults: build docs/examples/office.json 10 10000 100000)
set -eu
build=${1:-build}
scene=${2:-docs/examples/office.json}
seeds=${3:-10}
shift 3 2>/dev/null || shift $#
counts=${*:-10000 100000}
for tool in jq; do command -v $tool >/dev/null || { echo "check_false_alarms: needs $tool" >&2; exit 2; }; done
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo "# scene $scene; $seeds seeds per count; $(nproc) cores; $(date -u +%Y-%m-%d)"
echo "histories,runs_warned,runs,detectors_failed,detectors,rse,rse_trend,vov,vov_trend,fom,batch_se,tail"
for n in $counts; do
    warned=0 dfail=0 dall=0
    : > "$tmp/crit"
    s=1
    while [ "$s" -le "$seeds" ]; do
        "$build/polmc" run "$scene" --photons "$n" --seed "$s" --quiet --json "$tmp/r.json" 2>/dev/null
        f=$(jq '.checks.detectors_failed' "$tmp/r.json")
        [ "$f" -gt 0 ] && warned=$((warned + 1))
        dfail=$((dfail + f)) dall=$((dall + $(jq '.detectors | length' "$tmp/r.json")))
        jq -r '.detectors[] | select(.checks.passed == false) | .checks
               | ([.E_pol.pass, .E_sca.pass] | map(to_entries[] | select(.value == false) | .key) | unique)[]' \
            "$tmp/r.json" >> "$tmp/crit"
        s=$((s + 1))
    done
    c() { grep -cx "$1" "$tmp/crit" || true; }
    echo "$n,$warned,$seeds,$dfail,$dall,$(c rse),$(c rse_trend),$(c vov),$(c vov_trend),$(c fom),$(c batch_se),$(c tail)"
done
