#!/bin/bash
# What a run writes, and where:
#   output.sh POLMC JSON_CHECK
# "-" is standard output for --json, --csv and --convergence (and then the
# table goes to stderr); a FIFO is written in place; a symlink to a regular
# file stays a symlink and its target is replaced.  All in a scratch folder.
set -u
polmc=$(realpath "$1")
json_check=$(realpath "$2")
[ -x "$polmc" ] && [ -x "$json_check" ] || { echo "usage: $0 POLMC JSON_CHECK"; exit 2; }
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"
ref=(run --engine reference --photons 200)

# ---- item 1: "-" is standard output; FIFOs and symlinks -----------------------
n=$((n + 1))
"$polmc" "${ref[@]}" --json - >j.out 2>j.err || fail "--json -: exit $?"
"$json_check" j.out photons=200 'detectors#=9' || fail "--json -: stdout is not the JSON alone: $(head -c 200 j.out)"
grep -q "E polarized" j.err || fail "--json -: the table is not on stderr"
[ ! -e ./- ] || fail "--json - created a file named '-'"
n=$((n + 1))
"$polmc" "${ref[@]}" --csv - >c.out 2>c.err || fail "--csv -: exit $?"
grep -q '^detector,' c.out || fail "--csv -: no CSV header on stdout"
grep -q "E polarized" c.out && fail "--csv -: the table is on stdout"
[ ! -e ./- ] || fail "--csv - created a file named '-'"
n=$((n + 1))
"$polmc" "${ref[@]}" --quiet --convergence - >v.out 2>/dev/null || fail "--convergence -: exit $?"
grep -q '^histories,seconds,detector' v.out || fail "--convergence -: no log on stdout"
[ ! -e ./- ] || fail "--convergence - created a file named '-'"
expect 2 "--csv: '-' (standard output) is already taken by --json" -- "${ref[@]}" --json - --csv -
# two outputs into one file, by name, through ./, a symlink, a symlinked folder: refused before the run
expect 2 "--csv: 'same.json' is the same file as --json ('same.json')" -- "${ref[@]}" --json same.json --csv same.json
expect 2 "--csv: './same.json' is the same file as --json ('same.json')" -- "${ref[@]}" --json same.json --csv ./same.json
: >same_target.json
ln -s same_target.json same_link.json
expect 2 "--faces-csv: 'same_link.json' is the same file as --json ('same_target.json')" \
  -- "${ref[@]}" --json same_target.json --faces-csv same_link.json
mkdir same_dir && ln -s same_dir same_dir_link
expect 2 "--convergence: 'same_dir_link/c' is the same file as --csv ('same_dir/c')" \
  -- "${ref[@]}" --csv same_dir/c --convergence same_dir_link/c
expect 2 "--checkpoint: 'same.json' is the same file as --json ('same.json')" \
  -- "${ref[@]}" --json same.json --checkpoint same.json
[ ! -s same.json ] && [ ! -s same_target.json ] || fail "a refused clash wrote a file"
n=$((n + 1))
mkfifo fifo
timeout 20 cat fifo >fifo.out &
reader=$!
"$polmc" "${ref[@]}" --quiet --json fifo 2>fifo.err || fail "--json FIFO: exit $?: $(cat fifo.err)"
# replaced by a file, nobody writes the FIFO: do not wait for the reader
if [ -p fifo ]; then wait "$reader"; else kill "$reader" 2>/dev/null; wait "$reader" 2>/dev/null; fi
[ -p fifo ] || fail "--json FIFO: the FIFO was replaced"
"$json_check" fifo.out photons=200 || fail "--json FIFO: the reader got no valid JSON"
[ ! -e fifo.tmp ] || fail "--json FIFO: left fifo.tmp"
n=$((n + 1))
mkdir target
echo old >target/real.json
ln -s target/real.json link.json
"$polmc" "${ref[@]}" --quiet --json link.json 2>l.err || fail "--json SYMLINK: exit $?: $(cat l.err)"
[ -L link.json ] || fail "--json SYMLINK: the symlink was replaced by a regular file"
"$json_check" target/real.json photons=200 || fail "--json SYMLINK: the target was not updated"
[ -z "$(ls target | grep '\.tmp$')" ] && [ ! -e link.json.tmp ] || fail "--json SYMLINK: temporary left"

# ---- what ran, in every output: precision, kernel, the effective scene's hash ---
n=$((n + 1))
"$polmc" "${ref[@]}" --quiet --json w1.json --csv w1.csv 2>/dev/null || fail "what ran: exit $?"
"$polmc" "${ref[@]}" --quiet --json w2.json --set materials.paper.specular_fraction=0.6 2>/dev/null || fail "what ran: exit $?"
"$polmc" "${ref[@]}" --quiet --json w3.json --set materials.paper.specular_fraction=0.5 2>/dev/null || fail "what ran: exit $?"
"$polmc" "${ref[@]}" >w4.txt 2>/dev/null --set materials.paper.specular_fraction=0.5 || fail "what ran: exit $?"
"$json_check" w1.json 'precision="double"' 'kernel="none"' || fail "the JSON does not say what ran (precision, kernel)"
h1=$(jq -r .scene_hash w1.json) h2=$(jq -r .scene_hash w2.json) h3=$(jq -r .scene_hash w3.json)
[[ $h1 == fnv1a64:???????????????? ]] || fail "scene_hash: '$h1'"
# the built-in scene has a = 0.6: the same effective scene, the same hash; an edit, another
[ "$h1" = "$h2" ] && [ "$h1" != "$h3" ] || fail "scene_hash: $h1 / $h2 (the same scene) / $h3 (edited)"
grep -q "^# .*precision double; kernel none; scene $h1" w1.csv || fail "the CSV does not say what ran: $(head -1 w1.csv)"
grep -q "^scene $h3 " w4.txt && grep -q "^polmc: reference engine on host CPU (serial, double)" w4.txt ||
  fail "the table does not say what ran: $(head -2 w4.txt)"

# ---- item 6: --version, per-command --help, version in the JSON ---------------
n=$((n + 1))
"$polmc" --version >ver.out 2>ver.err || fail "polmc --version: exit $?: $(cat ver.err)"
grep -Eq '^polmc [0-9]+\.[0-9]+\.[0-9]+ \(commit [^)]+\)$' ver.out || fail "polmc --version: $(cat ver.out)"
for c in run check scene kernel-source; do
  n=$((n + 1))
  "$polmc" $c --help >h.out 2>h.err || fail "polmc $c --help: exit $?: $(cat h.err)"
  grep -q "usage: polmc $c" h.out || fail "polmc $c --help: no usage of '$c' on stdout: $(head -c 200 h.out)"
  [ -s h.err ] && fail "polmc $c --help: wrote on stderr: $(cat h.err)"
done
n=$((n + 1))
"$json_check" j.out 'version="'"$(sed 's/^polmc \([^ ]*\) .*/\1/' ver.out)"'"' \
  'commit="'"$(sed 's/.*(commit \(.*\))$/\1/' ver.out)"'"' || fail "the run JSON lacks version and commit"

# ---- item 7: polmc scene prints every default ---------------------------------
cat >min.json <<'JSON'
{"room": {"size": [1, 1, 1]}, "materials": {"p": {"diffuse_reflectance": 0.5}},
 "faces": {"all": "p"}, "source": {"center": [0.5, 0.5, 1], "radius": 0.05},
 "detectors": [{"position": [0.5, 0.5, 0], "normal": [0, 0, 1]}]}
JSON
n=$((n + 1))
"$polmc" scene min.json >eff.json 2>eff.err || fail "polmc scene min.json: exit $?: $(cat eff.err)"
"$json_check" eff.json materials.p.specular_fraction=0 materials.p.ior=1.5 \
  'materials.p.specular_model="fresnel"' source.flux=1 source.absorbing=false \
  'detectors[0].name="d1"' estimator.image_order=3 'estimator.image_series="stochastic"' \
  'estimator.image_tail_ratio="auto"' estimator.roulette_threshold=0.001 \
  estimator.max_events=100000 estimator.near_wall_radius=0 || fail "polmc scene: defaults not filled in"
n=$((n + 1))
"$polmc" scene min.json --set materials.p.ior=2 --set estimator.image_order=1 >eff2.json 2>eff.err ||
  fail "--set of a key left to its default: $(cat eff.err)"
"$json_check" eff2.json materials.p.ior=2 estimator.image_order=1 estimator.max_events=100000 ||
  fail "--set of a default key"
n=$((n + 1))
"$polmc" run --engine reference --photons 10 --quiet --json r7.json min.json 2>/dev/null || fail "run min.json"
"$json_check" r7.json scene.materials.p.ior=1.5 'scene.estimator.image_series="stochastic"' ||
  fail "the run JSON's scene lacks the defaults"

# ---- item 8: why the run stopped ----------------------------------------------
n=$((n + 1))
"$json_check" j.out 'stop_reason="histories"' || fail "stop_reason of a run of N histories"
grep -q "stopped by: histories" j.err || fail "the table does not say why the run stopped"
n=$((n + 1))
"$polmc" run --engine reference --quiet --time-limit 0.2 --json t8.json 2>/dev/null || fail "--time-limit run"
"$json_check" t8.json 'stop_reason="time_limit"' || fail "stop_reason of a --time-limit run"
n=$((n + 1))
"$polmc" run --engine reference --quiet --target-rse 0.2 --json r8.json 2>/dev/null || fail "--target-rse run"
"$json_check" r8.json 'stop_reason="target_rse"' || fail "stop_reason of a --target-rse run"

# ---- items 3, 5, 9: units, undefined delta, CSV metadata, normals, faces CSV -------
n=$((n + 1))
"$json_check" j.out 'units.E="lx"' 'units.rel_diff="fraction"' 'units.flux="lm"' 'units.length="m"' ||
  fail "the JSON has no units"
grep -q '^# units: .*rel_diff.*fraction' c.out || fail "the CSV does not give the units"
for k in engine device photons seed seconds image_series; do
  grep -q "^#.*$k" c.out || fail "the CSV metadata lacks $k"
done
grep -q "^# polmc [0-9]" c.out || fail "the CSV metadata lacks the version"
grep -q '^detector,x,y,z,nx,ny,nz,E_pol' c.out || fail "the CSV has no normals: $(grep -m1 '^detector' c.out)"
grep -q '^x0.1,0.1,0.5,0,0,0,1,' c.out || fail "the CSV row of x0.1 lacks its normal"
[ "$(grep -vc '^#' c.out)" -eq 10 ] || fail "the CSV has $(grep -vc '^#' c.out) rows, expected 10"
n=$((n + 1))
out_normal=(--set 'detectors[0].normal=[0,0,-1]')
"$polmc" "${ref[@]}" "${out_normal[@]}" --json o5.json --csv o5.csv >o5.out 2>o5.err || fail "run with an outward detector: exit $?"
grep -q "warning: detectors\[0\].normal: detector 'x0.1' lies on the floor (z = 0) and its normal points out of the room" o5.err ||
  fail "no warning for a detector whose normal points out of the room: $(cat o5.err)"
[ "$(grep -c 'detectors\[' o5.err)" -eq 1 ] || fail "more than one warning line: $(cat o5.err)"
"$json_check" o5.json 'detectors[0].rel_diff=null' 'detectors[0].rel_diff_se=null' 'detectors[1].rel_diff<0' ||
  fail "an undefined delta is not null in the JSON"
grep -q '^x0.1,0.1,0.5,0,0,0,-1,0,0,0,0,,,' o5.csv || fail "an undefined delta is not empty in the CSV: $(grep '^x0.1' o5.csv)"
grep -q '^x0.1 .*n/a' o5.out || fail "an undefined delta is not n/a in the table: $(grep '^x0.1' o5.out)"
"$polmc" scene "${out_normal[@]}" >/dev/null 2>o5s.err
grep -q "warning: detectors\[0\].normal" o5s.err || fail "polmc scene does not warn of the outward detector"
n=$((n + 1))
"$polmc" "${ref[@]}" --quiet --faces-csv f9.csv 2>/dev/null || fail "--faces-csv: exit $?"
grep -q '^face,material,E_avg,E_avg_se' f9.csv || fail "--faces-csv: no header"
[ "$(grep -vc '^#' f9.csv)" -eq 7 ] || fail "--faces-csv: $(grep -vc '^#' f9.csv) rows, expected 7"
grep -q '^floor,paper,' f9.csv || fail "--faces-csv: no floor row"

# ---- items 2, 11: the table's units, width and alignment -------------------------
n=$((n + 1))
"$polmc" "${ref[@]}" --set source.flux=3000 >t2.out 2>/dev/null || fail "run with flux 3000"
grep -q "E in lx (source flux 3000 lm); absorbed flux in lm" t2.out || fail "the table does not say lx and lm: $(grep -i 'lx' t2.out)"
grep -q "per unit of the source's flux unit" t2.out && fail "the table says 'per unit of flux' for 3000 lm"
grep -q "E in lx per lm of source flux (source.flux = 1: a normalisation)" j.err ||
  fail "with flux 1 the table does not say it is a normalisation"
n=$((n + 1))
wide=$(sed 's/±/+/g' t2.out | awk 'length > 100' | head -3)
[ -z "$wide" ] || fail "the default table is wider than 100 columns: $wide"
grep -q "direct" t2.out && fail "the default table has the components"
"$polmc" "${ref[@]}" --components >t11.out 2>/dev/null || fail "--components: exit $?"
grep -q "image chains (pol)" t11.out || fail "--components: no components in the table"
n=$((n + 1))
"$polmc" "${ref[@]}" --set 'detectors[3].name="a_rather_long_detector_name"' >t11b.out 2>/dev/null || fail "long name run"
# every row's columns start where the header's do
sed 's/±/+/g' t11b.out | awk '
  /^detector .*E scalar/ { h = $0; c1 = index(h, "E scalar"); c2 = index(h, "delta"); next }
  h != "" && NF >= 8 && $0 !~ /^$/ && !/^face/ {
    if (substr($0, c1 - 1, 1) != " " || substr($0, c1, 1) == " " ||
        substr($0, c2 - 1, 1) != " " || substr($0, c2, 1) == " ") { print "misaligned: " $0; bad = 1 }
  }
  /^$/ && h != "" { h = "" }
  END { exit bad }' || fail "the table columns are not aligned with a long detector name"

# ---- item 10: --quiet with no output file warns, and still runs ------------------
n=$((n + 1))
"$polmc" "${ref[@]}" --quiet >q.out 2>q.err || fail "--quiet alone: exit $?"
[ "$(grep -c "warning: --quiet without --json" q.err)" -eq 1 ] || fail "--quiet alone does not warn: $(cat q.err)"
"$polmc" "${ref[@]}" --quiet --json q.json >q.out 2>q.err || fail "--quiet --json: exit $?"
grep -q "warning: --quiet" q.err && fail "--quiet with --json warns"

# ---- item 4: the progress line (on a terminal: script(1) gives one) ----------------
if command -v script >/dev/null && script -qc true /dev/null >/dev/null 2>&1; then
  n=$((n + 1))
  script -qc "'$polmc' run --engine reference --quiet --time-limit 0.5 --json p4.json" /dev/null |
    tr '\r' '\n' >p4.out
  grep -q "100000000000000" p4.out && fail "the progress line shows the internal cap: $(grep -m1 histories p4.out)"
  grep -Eq '^[0-9.]+/0\.5 s, [0-9]+ histories, .* worst RSE .*ETA ~[0-9]+ s' p4.out ||
    fail "the progress line lacks the time against the limit or the ETA: $(grep -m1 histories p4.out)"
  n=$((n + 1))
  script -qc "'$polmc' run --engine reference --quiet --target-rse 0.001 --photons 3000 --json p4.json" /dev/null |
    tr '\r' '\n' >p4b.out
  grep -Eq '[0-9]+/3000 histories, .* worst RSE [0-9.e+-]+ \(target 0\.001\), ETA' p4b.out ||
    fail "the progress line lacks the count, the target or the ETA: $(grep -m1 histories p4b.out)"
else
  echo "note: no script(1): the progress line is not tested"
fi

echo "output: $n cases, $failed failed"
[ "$failed" -eq 0 ]
