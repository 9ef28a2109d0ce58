#!/bin/bash
# A complex index with k = 0 is the real ior, everywhere (METHOD §3.2):
#   ior_k0.sh POLMC
# "ior": [1.5, 0] and {"n": 1.5, "k": 0} against "ior": 1.5 on the built-in
# scene: `polmc scene` prints the same text (the effective ior, 1.5); the
# kernel sources (specialised float and double, generic) are byte for byte
# the same, so no complex arithmetic is compiled in; and runs give bitwise
# the same tallies, JSON and CSV (all but the timings): the reference
# engine, and the OpenCL engine where a device exists (else exit 77 after
# the other checks).  A metal index, for contrast, changes the kernel and
# the results.
set -u
polmc=$(realpath "$1")
[ -x "$polmc" ] || { echo "usage: $0 POLMC"; exit 2; }
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"

k0=('materials.paper.ior=[1.5, 0]' 'materials.paper.ior={"n": 1.5, "k": 0}')
# same CMD... : the output of polmc CMD... with each k = 0 form equals the plain one's
same() {
  n=$((n + 1))
  "$polmc" "$@" >plain.out 2>plain.err || { fail "polmc $*: exit $?: $(head -c 300 plain.err)"; return; }
  for s in "${k0[@]}"; do
    "$polmc" "$@" --set "$s" >k0.out 2>k0.err || { fail "polmc $* --set $s: exit $?"; continue; }
    cmp -s plain.out k0.out || fail "polmc $* --set '$s': output differs from ior 1.5"
  done
}
# runs write JSON/CSV files; compare them without the timing fields
same_run() {
  n=$((n + 1))
  "$polmc" run "$@" --quiet --json a.json --csv a.csv >/dev/null 2>a.err || { fail "run $*: $(head -c 300 a.err)"; return; }
  for s in "${k0[@]}"; do
    "$polmc" run "$@" --quiet --json b.json --csv b.csv --set "$s" >/dev/null 2>b.err ||
      { fail "run $* --set $s: $(head -c 300 b.err)"; continue; }
    for f in json csv; do
      grep -v -i -e second -e figure_of_merit -e histories_per -e '^# ' a.$f >a.txt
      grep -v -i -e second -e figure_of_merit -e histories_per -e '^# ' b.$f >b.txt
      cmp -s a.txt b.txt || fail "run $* --set '$s': the $f differs from ior 1.5: $(diff a.txt b.txt | head -4)"
    done
  done
  grep -q '"E_pol"' a.json || fail "run $*: no E_pol in the JSON"
}

same scene
same kernel-source
same kernel-source --precision double
same kernel-source --generic
same_run --engine reference --photons 300 --seed 5
n=$((n + 1))
"$polmc" kernel-source --set 'materials.paper.ior=[0.96, 6.69]' >metal.cl 2>/dev/null || fail "kernel-source for a metal"
"$polmc" kernel-source >plain.cl
grep -q '#define S_METAL 1' metal.cl && grep -q '#define S_METAL 0' plain.cl ||
  fail "S_METAL: metal $(grep S_METAL metal.cl), plain $(grep S_METAL plain.cl)"

skip=0
if "$polmc" devices >/dev/null 2>&1; then
  same_run --photons 20000 --seed 3
  n=$((n + 1))
  "$polmc" run --photons 20000 --seed 3 --quiet --json m.json --set 'materials.paper.ior=[1.5, 0.2]' 2>/dev/null ||
    fail "run with ior [1.5, 0.2]"
  [ "$(grep '"E_pol"' m.json | head -1)" != "$(grep '"E_pol"' a.json | head -1)" ] ||
    fail "k = 0.2 gave the E_pol of k = 0"
else
  echo "SKIP (OpenCL part): no OpenCL device"
  skip=1
fi

echo "ior_k0.sh: $n cases, $failed failed"
[ "$failed" -eq 0 ] || exit 1
[ "$skip" -eq 0 ] || exit 77
