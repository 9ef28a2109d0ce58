#!/bin/bash
# MPI ranks, registered only when CMake found MPI:
#   mpi.sh bitwise|failures POLMC JSON_TALLIES GRID_SCENE_SH MPIEXEC [MPIEXEC_FLAGS...]
#
# bitwise: `mpiexec -np 1, 2, 3 polmc run` on the built-in paper room and on
#   256 floor detectors (tests/lib/grid_scene.sh 256: two or more chunks, the
#   records path), the reference engine on 2 ranks, two devices per rank,
#   and a run stopped on 2 ranks and resumed on 3: every tally
#   (json_tallies: every number but the clock's) bitwise equal to the
#   single-process run with the same seed and histories.
# failures: a bad --device on rank 1 only, an injected error on rank 2, a
#   rank that exits mid-run, ranks started with different seeds, a bad
#   option on every rank: each ends the run with a non-zero exit within
#   `timeout` (never a hang) and, where polmc itself reports, one message
#   naming the rank.
set -u
mode=$1
polmc=$(realpath "$2")
tallies=$(realpath "$3")
grid=$(realpath "$4")
shift 4
mpi=("$@")
# the sanitizer build: Open MPI's leaks must be attributable to its own
# libraries (tests/sanitizer/lsan.supp), which needs its plugins loaded at
# exit and full stacks
export OMPI_MCA_mca_base_component_disable_dlclose=1
[ -n "${LSAN_OPTIONS:-}" ] && export LSAN_OPTIONS="$LSAN_OPTIONS:fast_unwind_on_malloc=0"
if ! "$polmc" devices >/dev/null 2>&1; then
  echo "SKIP: no OpenCL device ('polmc devices' fails); install pocl-opencl-icd"
  exit 77
fi
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"
# the ranks of a run on a loaded 2-core machine: a generous bound, still
# far from a hang
limit=240
mkdir -p out

tails=0   # non-zero tail counts compared
same() {  # same A.json B.json WHAT
  "$tallies" "$1" >a.tallies && "$tallies" "$2" >b.tallies || { fail "$3: unreadable JSON"; return; }
  cmp -s a.tallies b.tallies || fail "$3: tallies differ: $(diff a.tallies b.tallies | head -4 | tr '\n' ' ')"
  # the high-score tail's counts are among the numbers compared (METHOD §8.4)
  tails=$((tails + $(grep -c '\.tail\.\(pol\|sca\)\[[0-9]*\] [1-9]' a.tallies)))
  n=$((n + 1))
}

ranks() {  # ranks NP OUT.json ARGS...: mpiexec -np NP polmc run ARGS --json OUT.json
  local np=$1 out=$2
  shift 2
  timeout "$limit" "${mpi[@]}" -np "$np" "$polmc" run "$@" --quiet --json "$out" >mpi.out 2>&1 ||
    { fail "-np $np run $*: exit $?: $(tail -c 400 mpi.out)"; return 1; }
}

if [ "$mode" = bitwise ]; then
  sh "$grid" 256 >grid256.json
  for case in "builtin|30000|--seed 7" "grid256|1500|grid256.json --seed 8"; do
    IFS='|' read -r name N args <<<"$case"
    # shellcheck disable=SC2086
    "$polmc" run $args --photons "$N" --quiet --json plain.json || fail "$name: plain run"
    for np in 1 2 3; do
      # shellcheck disable=SC2086
      ranks "$np" "np$np.json" $args --photons "$N" && same plain.json "np$np.json" "$name, $np ranks"
    done
    echo "$name: $N histories on 1, 2, 3 ranks: bitwise equal to the plain run"
  done
  "$polmc" run --engine reference --photons 1200 --seed 9 --quiet --json plain.json || fail "reference"
  ranks 2 ref2.json --engine reference --photons 1200 --seed 9 && same plain.json ref2.json "reference, 2 ranks"
  ranks 3 ref3.json --engine reference --photons 1200 --seed 9 && same plain.json ref3.json "reference, 3 ranks"
  echo "reference engine: 2 and 3 ranks bitwise equal to the plain run"
  # two PoCL devices on each of two ranks
  "$polmc" run --photons 30000 --seed 7 --quiet --json plain.json || fail "plain run"
  if POCL_DEVICES="pthread pthread" "$polmc" devices | grep -q "device 1:"; then
    POCL_DEVICES="pthread pthread" ranks 2 dev.json --photons 30000 --seed 7 --device all &&
      same plain.json dev.json "2 ranks x 2 devices"
    echo "2 ranks x 2 devices: bitwise equal"
  else
    echo "note: POCL_DEVICES gives no second device here; 2 ranks x 2 devices not tried"
  fi
  # stopped on 2 ranks (rank 0 signals itself past 12000 histories), resumed on 3
  rm -f ck
  POLMC_TEST_STOP_AT=12000 timeout "$limit" "${mpi[@]}" -x POLMC_TEST_STOP_AT -np 2 "$polmc" run \
    --photons 30000 --seed 7 --quiet --checkpoint ck >mpi.out 2>&1
  rc=$?
  [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ] && [ -s ck ] ||
    fail "stop on 2 ranks: exit $rc, checkpoint $(ls -l ck 2>&1): $(tail -c 300 mpi.out)"
  grep -q "interrupted after" mpi.out || fail "stop on 2 ranks: not interrupted: $(tail -c 300 mpi.out)"
  ranks 3 resumed.json --photons 30000 --seed 7 --resume ck && same plain.json resumed.json \
    "stopped on 2 ranks, resumed on 3"
  echo "stopped on 2 ranks, resumed on 3: bitwise equal"
else
  # runs that must fail: exit code, time, and polmc's one message
  failing() {  # failing WANT ARGS... (ARGS: what follows mpiexec)
    local want=$1 t0=$SECONDS
    shift
    timeout "$limit" "${mpi[@]}" "$@" >mpi.out 2>&1
    local rc=$?
    n=$((n + 1))
    if [ "$rc" -eq 0 ] || [ "$rc" -eq 124 ]; then
      fail "$*: exit $rc (0: not failed, 124: hung): $(tail -c 400 mpi.out)"
      return
    fi
    if [ -n "$want" ]; then
      local got
      got=$(grep -c '^polmc: ' mpi.out)
      grep -q "^polmc: .*$want" mpi.out || fail "$*: no 'polmc: …$want': $(tail -c 400 mpi.out)"
      [ "$got" -eq 1 ] || fail "$*: $got messages from polmc, expected one: $(grep '^polmc' mpi.out)"
    fi
    echo "ok: exit $rc after $((SECONDS - t0)) s: $(grep -m1 '^polmc: ' mpi.out)"
  }
  rank_sh='if [ "${OMPI_COMM_WORLD_RANK:-${PMI_RANK:-0}}" = 1 ]; then set -- "$@" --device 99; fi; exec "$@"'
  failing "rank 1: --device 99: no such device index" -np 2 sh -c "$rank_sh" sh "$polmc" run \
    --photons 20000 --quiet --json out/x.json
  failing "rank 2: injected failure" -x POLMC_TEST_MPI_FAIL=2:10000 -np 3 "$polmc" run \
    --photons 100000 --quiet --json out/x.json
  # a rank that dies: mpiexec ends the job (its own report; polmc has none)
  failing "" -x POLMC_TEST_MPI_FAIL=1:10000:exit -np 3 "$polmc" run --photons 100000 --quiet \
    --json out/x.json
  seed_sh='exec "$@" --seed $((${OMPI_COMM_WORLD_RANK:-${PMI_RANK:-0}} + 1))'
  failing "rank 1: the scene or the options differ from rank 0's" -np 2 sh -c "$seed_sh" sh \
    "$polmc" run --photons 20000 --quiet --json out/x.json
  failing "--photons: 'lots' must be a whole number of histories from 1 to 1e14" -np 3 "$polmc" run --photons lots
  failing "--resume $work/none.ck: cannot read" -np 2 "$polmc" run --photons 100 --resume "$work/none.ck"
  [ -z "$(ls -A out)" ] || fail "a failed run left files: $(ls -A out)"
fi
[ "$mode" != bitwise ] || [ "$tails" -gt 0 ] || fail "no non-zero tail count was compared"
echo "mpi $mode: $n checks, $failed failed"
[ "$failed" -eq 0 ]
