#!/bin/bash
# --seed is an unsigned 64-bit integer, taken and written exactly:
#   seed.sh POLMC
# 2^53 + 1 = 9007199254740993 is the first integer a double cannot hold; read
# through a double it becomes 2^53 and runs 2^53's stream.  So the two seeds
# must give different results, and the JSON and the table must carry them
# digit for digit (a cJSON number would print 9007199254740992 for both).
# Anything but decimal digits in [0, 2^64) is refused (exit 2, one line naming
# --seed), by `run` and by `check` (which parses before looking for a device).
set -u
polmc=$(realpath "$1")
[ -x "$polmc" ] || { echo "usage: $0 POLMC"; exit 2; }
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"

ref=(run --engine reference --photons 200)
for s in 9007199254740992 9007199254740993 18446744073709551615; do
  n=$((n + 1))
  "$polmc" "${ref[@]}" --seed $s --json $s.json >$s.txt 2>stderr || { fail "seed $s: exit $?: $(cat stderr)"; continue; }
  grep -Eq "\"seed\":[[:space:]]*$s,\$" $s.json || fail "seed $s: the JSON has $(grep '"seed"' $s.json)"
  grep -q "seed $s\$" $s.txt || fail "seed $s: the table has $(head -1 $s.txt)"
done
n=$((n + 1))
a=$(grep '"E_pol"' 9007199254740992.json)
b=$(grep '"E_pol"' 9007199254740993.json)
[ -n "$a" ] && [ "$a" != "$b" ] || fail "seeds 2^53 and 2^53 + 1 gave the same E_pol: the seed was rounded"

for cmd in run check; do
  for s in -1 1.5 1e3 18446744073709551616 +7 ' 7' 0x10 ''; do
    expect 2 "--seed: " -- $cmd --photons 10 --seed "$s"
  done
done
expect 2 "--seed: '18446744073709551616' is out of range" -- run --photons 10 --seed 18446744073709551616
expect 2 "--seed: '1e3' is not a non-negative integer" -- check --photons 10 --seed 1e3

echo "seed.sh: $n cases, $failed failed"
[ "$failed" -eq 0 ]
