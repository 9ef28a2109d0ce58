#!/bin/bash
# Checkpoint and resume:
#   checkpoint.sh POLMC JSON_TALLIES CKPT_TOOL
#
# 1. Interrupted at points drawn at random (three per chain, seeds 1 and 2;
#    OpenCL on the paper's room and the reference engine): a SIGTERM that
#    polmc sends itself once the run passes the point (POLMC_TEST_STOP_AT:
#    the ordinary signal path, at a point the test chose, so each stop is
#    certain and no timing decides it), then resumed, again and again; every
#    stop must exit 130 and the last run's tallies must equal the
#    uninterrupted run's bitwise (json_tallies: every number but the clock's).
# 2. Real signals, SIGINT and SIGTERM alternating, sent from here at random
#    moments (up to four per chain, drawn from the uninterrupted run's wall
#    time); whether each lands mid-run depends on the machine, the equality
#    must hold whatever happens (a signal before the checkpoint exists
#    simply means a fresh start).
# 3. Resuming a finished run reproduces it; a resumed run may run on under
#    another time limit.
# 4. Refused with exit 2 and one line: a flipped byte, a truncated file, an
#    empty file, not a checkpoint, a missing file, another scene, seed,
#    count, precision, engine, kernel, version (ckpt_tool rewrites it with a
#    valid checksum), and bad option values.
set -u
polmc=$(realpath "$1")
tallies=$(realpath "$2")
tool=$(realpath "$3")
if ! "$polmc" devices >/dev/null 2>&1; then
  echo "SKIP: no OpenCL device ('polmc devices' fails); install pocl-opencl-icd"
  exit 77
fi
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"
RANDOM=14   # the points are drawn reproducibly

tails=0   # non-zero tail counts compared
same() {  # same A.json B.json WHAT
  "$tallies" "$1" >a.tallies && "$tallies" "$2" >b.tallies || { fail "$3: unreadable JSON"; return; }
  cmp -s a.tallies b.tallies || fail "$3: tallies differ: $(diff a.tallies b.tallies | head -4 | tr '\n' ' ')"
  # the high-score tail's counts are among the numbers compared (METHOD §8.4)
  tails=$((tails + $(grep -c '\.tail\.\(pol\|sca\)\[[0-9]*\] [1-9]' a.tallies)))
}

# --- 1. stops at chosen points ------------------------------------------------
chain() {  # chain NAME PHOTONS ARGS...
  local name=$1 N=$2
  shift 2
  "$polmc" run "$@" --photons "$N" --quiet --json ref.json || { fail "$name: plain run"; return; }
  local pts=() i
  for i in 1 2 3; do pts+=($((N / 10 + (RANDOM * 32768 + RANDOM) % (8 * N / 10)))); done
  IFS=$'\n' pts=($(sort -n <<<"${pts[*]}")); unset IFS
  rm -f ck ck.tmp
  local stops=0 rc from=""
  for p in "${pts[@]}"; do
    POLMC_TEST_STOP_AT=$p "$polmc" run "$@" --photons "$N" --quiet --json part.json \
      --checkpoint ck $from 2>err.txt
    rc=$?
    n=$((n + 1))
    [ "$rc" -eq 130 ] || fail "$name: stop at $p exited $rc, expected 130: $(head -c 300 err.txt)"
    stops=$((stops + 1))
    from="--resume ck"
  done
  "$polmc" run "$@" --photons "$N" --quiet --json out.json --resume ck 2>err.txt ||
    fail "$name: the last resume failed: $(head -c 300 err.txt)"
  n=$((n + 1))
  same ref.json out.json "$name: stopped at ${pts[*]}"
  echo "$name: $N histories, stopped at ${pts[*]} ($stops stops), resumed: bitwise equal"
}
chain "opencl seed 1" 40000 --seed 1
chain "opencl seed 2" 40000 --seed 2 --set estimator.image_order=1
chain "reference seed 1" 1500 --engine reference --seed 1
chain "reference seed 2" 1500 --engine reference --seed 2 --set materials.paper.specular_fraction=0

# --- 2. signals from outside --------------------------------------------------
signals() {  # signals NAME PHOTONS ARGS...
  local name=$1 N=$2
  shift 2
  local t0=$SECONDS
  "$polmc" run "$@" --photons "$N" --quiet --json ref.json || { fail "$name: plain run"; return; }
  local T=$(( (SECONDS - t0) * 1000 + 500 ))   # ms, at least half a second
  rm -f ck ck.tmp
  local round rc landed=0 sig
  for round in 1 2 3 4 5 6 7 8; do
    local from=""
    [ -f ck ] && from="--resume ck"
    "$polmc" run "$@" --photons "$N" --quiet --json out.json --checkpoint ck $from 2>err.txt &
    local pid=$!
    if [ "$round" -le 4 ]; then
      local ms=$(( (RANDOM % 800 + 100) * T / 1000 ))   # 10 % … 90 % of T
      sleep "$(printf '%d.%03d' $((ms / 1000)) $((ms % 1000)))"
      sig=INT; [ $((round % 2)) -eq 0 ] && sig=TERM
      kill -s "$sig" "$pid" 2>/dev/null
    fi
    wait "$pid"
    rc=$?
    n=$((n + 1))
    case $rc in
      0) break ;;
      130) landed=$((landed + 1)) ;;
      $((128 + 2)) | $((128 + 15))) ;;   # killed before its handler was installed
      *) fail "$name: round $round exited $rc: $(head -c 300 err.txt)"; return ;;
    esac
  done
  [ "$rc" -eq 0 ] || { fail "$name: never finished"; return; }
  same ref.json out.json "$name: $landed signals landed"
  echo "$name: $landed of 4 signals landed mid-run, resumed: bitwise equal"
}
signals "signals opencl" 3000000 --seed 3 --set materials.paper.specular_fraction=0
signals "signals reference" 3000 --engine reference --seed 4

# --- 3. a finished run, a new time limit -------------------------------------
"$polmc" run --photons 20000 --seed 5 --quiet --json ref.json || fail "plain run"
"$polmc" run --photons 20000 --seed 5 --quiet --json a.json --checkpoint done.ck || fail "run with a checkpoint"
same ref.json a.json "a checkpointed run against a plain one"
"$polmc" run --photons 20000 --seed 5 --quiet --json b.json --resume done.ck || fail "resume a finished run"
same ref.json b.json "a finished run resumed"
"$polmc" run --photons 20000 --seed 5 --quiet --json c.json --resume done.ck --time-limit 100 ||
  fail "resume under a time limit"
same ref.json c.json "resumed under a time limit"
n=$((n + 4))

# --- 4. refusals ----------------------------------------------------------------
good=$work/good.ck
POLMC_TEST_STOP_AT=8000 "$polmc" run --photons 20000 --seed 5 --quiet --checkpoint "$good" 2>/dev/null
[ -s "$good" ] || fail "no checkpoint to corrupt"
cp "$good" "$work/pristine.ck"
size=$(stat -c %s "$good")
bad=$work/bad.ck
for at in 40 200 $((size / 2)) $((size - 1)); do
  cp "$good" "$bad"
  b=$(od -An -tu1 -j "$at" -N1 "$bad" | tr -d ' ')
  printf "\\$(printf %03o $(((b + 1) % 256)))" | dd of="$bad" bs=1 seek="$at" conv=notrunc 2>/dev/null
  expect 2 "corrupted (checksum mismatch)" -- run --photons 20000 --seed 5 --quiet --resume "$bad"
done
cp "$good" "$bad"
printf 'X' | dd of="$bad" bs=1 seek=20 conv=notrunc 2>/dev/null   # the length field
expect 2 "truncated or extended" -- run --photons 20000 --seed 5 --quiet --resume "$bad"
head -c $((size - 1)) "$good" >"$bad"
expect 2 "truncated" -- run --photons 20000 --seed 5 --quiet --resume "$bad"
head -c 20 "$good" >"$bad"
expect 2 "truncated" -- run --photons 20000 --seed 5 --quiet --resume "$bad"
: >"$bad"
expect 2 "not a polmc checkpoint" -- run --photons 20000 --seed 5 --quiet --resume "$bad"
echo '{"room": {}}' >"$bad"
expect 2 "not a polmc checkpoint" -- run --photons 20000 --seed 5 --quiet --resume "$bad"
expect 2 "cannot read" -- run --photons 20000 --seed 5 --quiet --resume "$work/missing.ck"
expect 2 "the scene differs from the checkpoint's (first at materials.paper.specular_fraction)" -- \
  run --photons 20000 --seed 5 --quiet --resume "$good" --set materials.paper.specular_fraction=0.5
expect 2 "the scene differs from the checkpoint's (first at detectors[0].position" -- \
  run --photons 20000 --seed 5 --quiet --resume "$good" --set 'detectors[0].position=[0.2,0.5,0]'
expect 2 "--seed 6 here, 5 in the checkpoint" -- run --photons 20000 --seed 6 --quiet --resume "$good"
expect 2 "--photons 30000 here, 20000 in the checkpoint" -- run --photons 30000 --seed 5 --quiet --resume "$good"
expect 2 "--precision double here, float in the checkpoint" -- \
  run --photons 20000 --seed 5 --quiet --resume "$good" --precision double
expect 2 "--engine reference here, opencl in the checkpoint" -- \
  run --photons 20000 --seed 5 --quiet --resume "$good" --engine reference
expect 2 "the generic kernel here, the specialised in the checkpoint" -- \
  run --photons 20000 --seed 5 --quiet --resume "$good" --generic
"$tool" set-version "$good" "$bad" 0.0.0-test || fail "ckpt_tool"
expect 2 "written by polmc 0.0.0-test" -- run --photons 20000 --seed 5 --quiet --resume "$bad"
expect 2 "--checkpoint-every: 'soon' must be a positive number" -- \
  run --photons 20 --quiet --checkpoint out/x.ck --checkpoint-every soon
# a checkpoint's missing folders are made, as every output's (OUTPUTS.md)
n=$((n + 1))
"$polmc" run --engine reference --photons 20 --quiet --json /dev/null --checkpoint "$work/no/such/dir/x.ck" 2>/dev/null ||
  fail "--checkpoint into new folders: exit $?"
[ -s "$work/no/such/dir/x.ck" ] || fail "--checkpoint into new folders: no checkpoint written"
: > "$work/afile"
expect 2 "cannot create" -- run --photons 20 --quiet --checkpoint "$work/afile/sub/x.ck"
expect 2 "--resume: missing value" -- run --photons 20 --quiet --resume
# the refused checkpoint is left as it was
cmp -s "$good" "$work/pristine.ck" || fail "a refusal touched the checkpoint"
"$polmc" run --photons 20000 --seed 5 --quiet --json d.json --resume "$good" || fail "the good checkpoint"
same ref.json d.json "the checkpoint the refusals were made from"
# --resume FILE alone: the scene, the seed, the count, the engine come from it
cp "$work/pristine.ck" "$work/alone.ck"
n=$((n + 1))
"$polmc" run --quiet --json d2.json --resume "$work/alone.ck" 2> alone.err ||
  fail "--resume FILE alone: exit $?: $(cat alone.err)"
same ref.json d2.json "--resume FILE alone"
# a run stopped by a rule needs its rule again
POLMC_TEST_STOP_AT=3000 "$polmc" run --engine reference --time-limit 30 --seed 2 --quiet \
  --json /dev/null --checkpoint "$work/ruled.ck" 2>/dev/null
expect 2 "the run was stopped by a rule (--target-rse, --target-delta-se or --time-limit): give one again" \
  -- run --quiet --json out/r.json --resume "$work/ruled.ck"

[ "$tails" -gt 0 ] || fail "no non-zero tail count was compared"
echo "cli_checkpoint: $n checks, $failed failed"
[ "$failed" -eq 0 ]
