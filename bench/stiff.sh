#!/bin/bash
# The stiff and extreme scenes as a report: runs every case
# of the test_stiff CTest binary (both engines; the OpenCL part is skipped
# without a device) and keeps every figure it prints — per case: escapes and
# the watch's extremes (furthest raw flight end outside the box, smallest
# incidence cosine, smallest |l_k|, grazing flights), the worst pull of
# OpenCL against the reference, the history-by-history difference and where
# it is, exact answers, enclosure sums, timings.
#
#   bench/stiff.sh [BUILD_DIR]      (default build)
#
# Writes $OUT/stiff.txt (default OUT=bench/results) and prints a one-line
# summary per case.  Exit status: the number of failing cases.
set -uo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
BIN=$BUILD/tests/test_stiff
OUT=${OUT:-bench/results}
[ -x "$BIN" ] || { echo "stiff.sh: $BIN not built (cmake --build $BUILD)" >&2; exit 2; }
mkdir -p "$OUT"
REPORT=$OUT/stiff.txt
fails=0
{
    echo "# test_stiff, $(date -u +%Y-%m-%dT%H:%MZ), $(uname -n)"
    for c in grazing normal brewster ior reflectance a1_K10 tiny_source long_room thin_room detectors; do
        echo
        echo "## $c"
        "$BIN" "$c" 2>&1 | grep -v '^KNOWN ISSUE'
        rc=${PIPESTATUS[0]}
        echo "## $c: exit $rc"
    done
} > "$REPORT.tmp"
mv "$REPORT.tmp" "$REPORT"
awk '/^## .*: exit/ { c = $2; sub(":", "", c); r = $4; if (r != 0 && r != 77) bad++;
                      printf "%-12s %s\n", c, r == 0 ? "passed" : (r == 77 ? "passed (no OpenCL device)" : "FAILED") }
     /: [0-9]+ checks failed by the known issue/ { print "             " $0 }
     END { exit bad }' "$REPORT"
fails=$?
echo "stiff.sh: wrote $REPORT" >&2
exit $fails
