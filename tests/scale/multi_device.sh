#!/bin/bash
# Several OpenCL devices in one process:
#   multi_device.sh POLMC JSON_TALLIES GRID_SCENE_SH
# PoCL made to show two CPU devices (POCL_DEVICES="pthread pthread", one
# thread each): --device all, --device 0,1 and --device 1,0 on the paper's
# room and on 64 floor detectors (the records path) have bitwise the tallies
# of one device (json_tallies: every number but the clock's), and so does
# one device listed twice (--device 0,0, any OpenCL); the JSON names the
# devices; a list with an empty entry is bad input (2), an index out of
# range no device (3).
set -u
polmc=$(realpath "$1")
tallies=$(realpath "$2")
grid=$(realpath "$3")
if ! "$polmc" devices >/dev/null 2>&1; then
  echo "SKIP: no OpenCL device ('polmc devices' fails); install pocl-opencl-icd"
  exit 77
fi
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"

tails=0   # non-zero tail counts compared
same() {  # same A.json B.json WHAT
  "$tallies" "$1" >a.tallies && "$tallies" "$2" >b.tallies || { fail "$3: unreadable JSON"; return; }
  cmp -s a.tallies b.tallies || fail "$3: tallies differ: $(diff a.tallies b.tallies | head -4 | tr '\n' ' ')"
  # the high-score tail's counts are among the numbers compared (METHOD §8.4)
  tails=$((tails + $(grep -c '\.tail\.\(pol\|sca\)\[[0-9]*\] [1-9]' a.tallies)))
  n=$((n + 1))
}

sh "$grid" 64 >grid64.json
two=0
POCL_DEVICES="pthread pthread" "$polmc" devices | grep -q "device 1:" && two=1
for case in "builtin|40000|--seed 3" "grid64|3000|grid64.json --seed 4"; do
  IFS='|' read -r name N args <<<"$case"
  # shellcheck disable=SC2086
  "$polmc" run $args --photons "$N" --quiet --json one.json || fail "$name: one device"
  # shellcheck disable=SC2086
  "$polmc" run $args --photons "$N" --quiet --json twice.json --device 0,0 || fail "$name: --device 0,0"
  same one.json twice.json "$name: --device 0,0"
  if [ "$two" -eq 1 ]; then
    for list in all 0,1 1,0; do
      # shellcheck disable=SC2086
      POCL_DEVICES="pthread pthread" POCL_MAX_PTHREAD_COUNT=1 "$polmc" run $args --photons "$N" \
        --quiet --json two.json --device "$list" || fail "$name: --device $list"
      same one.json two.json "$name: --device $list"
    done
    grep -q '"device":.*(2 devices)' two.json || fail "$name: the JSON does not name 2 devices"
    echo "$name: $N histories on two PoCL devices (all, 0,1, 1,0) and 0,0: bitwise equal to one"
  else
    echo "note: POCL_DEVICES gives no second device here (not PoCL?); only --device 0,0 tried"
  fi
done
expect 2 "--device '0,': an empty entry in the list" -- run --photons 10 --quiet --device 0,
expect 2 "--device ',0': an empty entry in the list" -- run --photons 10 --quiet --device ,0
expect 3 "--device 9: no such device index" -- run --photons 10 --quiet --device 0,9
[ "$tails" -gt 0 ] || fail "no non-zero tail count was compared"
echo "cli_multi_device: $n checks, $failed failed"
[ "$failed" -eq 0 ]
