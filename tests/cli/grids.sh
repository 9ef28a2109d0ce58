#!/bin/bash
# Grids on the command line:
#   grids.sh POLMC JSON_CHECK
# * `polmc scene` prints the grids with their defaults; --set reaches them;
# * the table: a block per grid, the points of a large grid not listed;
#   the JSON's grids[];
# * --plot DIR: the PNGs (signature, size by the rule of host/output/plot.h), the
#   matrices (one row per j, one column per i), DIR created with its
#   parents, no temporary left; a bad DIR refused before the run, in one line;
# * --target-delta-se S: stop_reason target_delta_se and every SE(Δ) ≤ S;
#   bad values refused.
# Deterministic (fixed seeds); it fails only when polmc does something else.
set -u
polmc=$(realpath "$1")
json_check=$(realpath "$2")
[ -x "$polmc" ] && [ -x "$json_check" ] || { echo "usage: $0 POLMC JSON_CHECK"; exit 2; }
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"

cat > room.json <<'EOF'
{"room": {"size": [6, 4, 3]},
 "materials": {"w": {"diffuse_reflectance": 0.5, "specular_fraction": 0.3}},
 "faces": {"all": "w"},
 "source": {"center": [3, 2, 3], "radius": 0.3, "flux": 3000},
 "grids": [{"name": "wp", "plane": {"axis": "z", "offset": 0.8}, "spacing": [0.5, 0.5], "margin": 0.5},
           {"name": "w", "face": "wall_x0", "count": [2, 3]}],
 "estimator": {"image_order": 1}}
EOF
ref=(run room.json --engine reference)

# ---- the effective scene and --set ---------------------------------------------
n=$((n + 1))
"$polmc" scene room.json > s.json 2> s.err || fail "polmc scene: exit $?: $(cat s.err)"
"$json_check" s.json 'grids#=2' 'grids[0].margin=0.5' 'grids[0].normal=[0,0,1]' 'grids[1].margin=0' \
  'grids[1].normal=[1,0,0]' 'grids[1].name="w"' 'grids[0].spacing=[0.5,0.5]' ||
  fail "polmc scene: the grids are not printed back with their defaults"
n=$((n + 1))
"$polmc" scene room.json --set 'grids[0].spacing=[0.25,0.25]' > s2.json || fail "scene --set: exit $?"
"$json_check" s2.json 'grids[0].spacing=[0.25,0.25]' || fail "scene --set: the spacing is not changed"
n=$((n + 1))
"$polmc" "${ref[@]}" --photons 200 --quiet --set 'grids[0].spacing=[0.25,0.25]' --json r.json ||
  fail "run --set grids[0].spacing: exit $?"
"$json_check" r.json 'grids[0].count=[20,12]' 'grids[0].points=240' 'grids[1].first_detector=240' \
  'detectors#=246' || fail "--set grids[0].spacing does not reach the run"
expect 2 "--set grids[2].count: index 2 out of range (grids has 2 elements)" \
  -- "${ref[@]}" --photons 10 --set 'grids[2].count=[2,2]'
expect 2 "grids[0].count: not allowed together with \"spacing\"" \
  -- "${ref[@]}" --photons 10 --set 'grids[0].count=[2,2]'
n=$((n + 1))
"$polmc" "${ref[@]}" --photons 200 --quiet --set 'grids[0].spacing=null' --set 'grids[0].count=[3,2]' \
  --json r.json || fail "--set spacing=null, count: exit $?"
"$json_check" r.json 'grids[0].count=[3,2]' 'scene.grids[0].count=[3,2]' ||
  fail "spacing=null and a count: not the count form"
grep -q '"spacing"' r.json && fail "a null spacing is left in the run's scene"
expect 2 "grids[0].plane.offset: outside the room (z = 3.5 is not in [0, 3])" \
  -- "${ref[@]}" --photons 10 --set 'grids[0].plane.offset=3.5'
expect 2 "grids[0].margin: leaves no area" -- "${ref[@]}" --photons 10 --set 'grids[0].margin=3'

# ---- the table and the JSON ----------------------------------------------------
n=$((n + 1))
"$polmc" "${ref[@]}" --photons 2000 --json r.json > t.out 2> t.err || fail "run: exit $?: $(cat t.err)"
grep -q '^grid wp: 10 x 6 points on the plane z = 0.8 m, normal (0, 0, 1)$' t.out ||
  fail "no grid block for wp: $(grep '^grid' t.out)"
grep -q '^wp\[i,j\]: 60 points, not listed' t.out || fail "the 60 points of wp are not summarised"
grep -q '^wp\[[0-9]' t.out && fail "points of a grid over 25 points are listed"
# in the detector table (the polarization block, when a face is specular,
# lists them again)
[ "$(awk '/^polarization/ { exit } /^w\[/ { n++ } END { print n + 0 }' t.out)" -eq 6 ] ||
  fail "the 6 points of w are not listed"
grep -q '^U0 = E_min/E_avg ' t.out || fail "no U0 row"
grep -q 'biased (E_min' t.out || fail "the note on the bias of E_min is missing"
long=$(awk '{ gsub(/±|§/, "x"); if (length($0) > 100) print }' t.out)   # bytes: one column each
[ -z "$long" ] || fail "table lines over 100 columns: $long"
"$json_check" r.json 'grids#=2' 'grids[0].name="wp"' 'grids[0].count=[10,6]' 'grids[0].E_avg>0' \
  'grids[0].E_avg_se>0' 'grids[0].U0<1' 'grids[0].U0>0' 'grids[0].U0_se>0' 'grids[0].U1_se>0' \
  'grids[0].U0_sca>0' 'grids[0].rel_diff_se>0' 'grids[1].face="wall_x0"' 'grids[1].axes=["y","z"]' \
  'grids[0].extent=[[0.5,5.5],[0.5,3.5]]' 'grids[1].first_detector=60' || fail "grids[] in the JSON"

# ---- --plot --------------------------------------------------------------------
# png_size FILE: "W H" from the IHDR chunk, after checking the signature
png_size() {
  [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || { echo "not a PNG"; return; }
  od -An -tu1 -j16 -N8 "$1" | awk '{ print $1 * 16777216 + $2 * 65536 + $3 * 256 + $4, $5 * 16777216 + $6 * 65536 + $7 * 256 + $8 }'
}
# matrix_shape FILE: "ROWS COLUMNS" of the lines that are not comments (every row the same width)
matrix_shape() {
  grep -v '^#' "$1" | awk -F, '{ if (NR == 1) c = NF; else if (NF != c) c = -1 } END { print NR, c }'
}
n=$((n + 1))
"$polmc" "${ref[@]}" --photons 1000 --quiet --plot out/a/plots 2> p.err || fail "--plot: exit $?: $(cat p.err)"
for f in wp_E.png wp_delta.png wp.csv wp_delta.csv wp_se.csv w_E.png w_delta.png w.csv w_delta.csv w_se.csv; do
  [ -s "out/a/plots/$f" ] || fail "--plot: $f is missing"
done
[ -z "$(ls out/a/plots | grep '\.tmp$')" ] || fail "--plot left temporaries: $(ls out/a/plots)"
# 6 x 4 m: 660 x 440 px -> 900 x 600; wall_x0, 4 x 3 m: 660 x 495 -> 900 x 655
for f in wp_E wp_delta; do
  [ "$(png_size out/a/plots/$f.png)" = "900 600" ] || fail "$f.png: size $(png_size out/a/plots/$f.png), expected 900 600"
done
for f in w_E w_delta; do
  [ "$(png_size out/a/plots/$f.png)" = "900 655" ] || fail "$f.png: size $(png_size out/a/plots/$f.png), expected 900 655"
done
for f in wp wp_delta wp_se; do
  [ "$(matrix_shape out/a/plots/$f.csv)" = "6 10" ] || fail "$f.csv: shape $(matrix_shape out/a/plots/$f.csv), expected 6 rows of 10"
done
for f in w w_delta w_se; do
  [ "$(matrix_shape out/a/plots/$f.csv)" = "3 2" ] || fail "$f.csv: shape $(matrix_shape out/a/plots/$f.csv), expected 3 rows of 2"
done
# the matrix is the detectors' E: wp[3,2] is row j = 2, column i = 3
n=$((n + 1))
"$polmc" "${ref[@]}" --photons 1000 --quiet --plot out/p --csv out/p.csv 2> p.err || fail "--plot --csv: exit $?"
# (a point's name holds a comma: the CSV quotes it)
want=$(grep '^"wp\[3,2\]",' out/p.csv | sed 's/^"[^"]*",//' | cut -d, -f7)
got=$(grep -v '^#' out/p/wp.csv | sed -n 3p | cut -d, -f4)
[ -n "$want" ] && [ "$want" = "$got" ] || fail "wp.csv row 3, column 4 is $got; wp[3,2] in the CSV is $want"
# a bad DIR: refused before the run, one line, nothing left
: > afile
expect 2 "--plot afile: not a directory" -- "${ref[@]}" --photons 10 --plot afile
expect 2 "--plot afile/sub: cannot create afile/sub: Not a directory" -- "${ref[@]}" --photons 10 --plot afile/sub
expect 2 "--plot out/x: the scene has no grids" -- run --engine reference --photons 10 --plot out/x
expect 2 "--plot: missing value" -- "${ref[@]}" --photons 10 --plot
mkdir -p blocked/wp_E.png
expect 2 "blocked/wp_E.png: cannot write: Is a directory" -- "${ref[@]}" --photons 10 --plot blocked
if [ "$(id -u)" -ne 0 ]; then
  mkdir ro && chmod 555 ro
  expect 2 "--plot ro/p: cannot create ro/p: Permission denied" -- "${ref[@]}" --photons 10 --plot ro/p
fi
# the CSV's grid summaries: "#grid," lines after the detectors' rows (comments
# to a CSV reader), the same E_avg, E_min and U0 as the JSON's
n=$((n + 1))
"$polmc" "${ref[@]}" --photons 1000 --quiet --csv gs.csv --json gs.json 2> gs.err || fail "grid CSV: exit $?: $(cat gs.err)"
grep -q '^#grid,name,points,E_avg,E_avg_se,E_min,E_min_se,E_max,E_max_se,U0,' gs.csv || fail "the CSV has no grid summary header"
row=$(grep '^#grid,wp,' gs.csv)
[ -n "$row" ] || fail "the CSV has no summary row for grid wp"
for k in E_avg:4 E_min:6 U0:10; do
  want=$(jq ".grids[0].${k%%:*}" gs.json) got=$(echo "$row" | cut -d, -f"${k##*:}")
  awk -v a="$want" -v b="$got" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-9 * (a < 0 ? -a : a)) }' ||
    fail "grid CSV: ${k%%:*} is $got, the JSON's $want"
done
[ "$(grep -v '^#' gs.csv | head -1 | cut -c1-9)" = "detector," ] || fail "the CSV's table no longer starts with its header"

# the pictures carry their titles (PNG iTXt "Title", "Description"); where
# Δ = 0 by construction (fewer than two specular faces) the Δ picture says
# so instead of a map of dots (|0| >= 2·0 drew every point as significant)
n=$((n + 1))
"$polmc" "${ref[@]}" --photons 500 --quiet --set materials.w.specular_fraction=0 --plot out/z 2> z.err ||
  fail "--plot, a = 0: exit $?: $(cat z.err)"
grep -aq "Δ = 0 by construction at every point" out/z/wp_delta.png ||
  fail "--plot, a = 0: the Δ picture does not say Δ = 0 by construction"
grep -aq "dots: |Δ| ≥ 2 SE" out/z/wp_delta.png && fail "--plot, a = 0: the Δ picture still has its map legend"
"$polmc" "${ref[@]}" --photons 500 --quiet --plot out/nz 2> nz.err || fail "--plot: exit $?: $(cat nz.err)"
grep -aq "dots: |Δ| ≥ 2 SE" out/nz/wp_delta.png || fail "--plot: the Δ picture's title is not in the PNG"
grep -aq "grid wp, illuminance E (polarized)" out/nz/wp_E.png || fail "--plot: the E picture's title is not in the PNG"
grep -aq "E_{min} = [0-9.]* ± [0-9.]* lx" out/nz/wp_E.png || fail "--plot: the E picture's title has no E_min ± SE"
# the polarization's picture and matrices (DoP, AoP, V/I) where the light can be polarized, none where not
for f in wp_pol.png wp_dop.csv wp_aop.csv wp_v.csv; do [ -s "out/nz/$f" ] || fail "--plot: $f is missing"; done
grep -aq "DoP up to [0-9.e+-]* \(± [0-9.e+-]* %\|% (± n/a: under 16 batches)\)" out/nz/wp_pol.png ||
  fail "--plot: the polarization picture's largest DoP has no SE (nor says why not)"
[ "$(matrix_shape out/nz/wp_dop.csv)" = "6 10" ] || fail "wp_dop.csv: shape $(matrix_shape out/nz/wp_dop.csv)"
[ -z "$(ls out/z | grep -e _pol -e _dop -e _aop -e _v.csv)" ] || fail "--plot, a = 0: polarization files: $(ls out/z)"
"$polmc" "${ref[@]}" --photons 500 --quiet --csv nz.csv 2>/dev/null || fail "--csv: exit $?"
# the DoP matrix is the detectors' dop: wp[3,2] is row j = 2, column i = 3 (dop: field 26 of the CSV)
want=$(grep '^"wp\[3,2\]",' nz.csv | sed 's/^"[^"]*",//' | cut -d, -f25)
got=$(grep -v '^#' out/nz/wp_dop.csv | sed -n 3p | cut -d, -f4)
[ -n "$want" ] && [ "$want" = "$got" ] || fail "wp_dop.csv row 3, column 4 is $got; wp[3,2]'s dop in the CSV is $want"

# per_source: each source's E picture and matrix beside its grid's, named
# GRID.SOURCE (no ':' in a file name), and the sources' matrices add up to
# the grid's
n=$((n + 1))
"$polmc" "${ref[@]}" --photons 1000 --quiet --set 'source=null' \
  --set 'sources=[{"name": "A", "type": "disk", "center": [2, 2, 3], "radius": 0.3, "flux": 2000},
                  {"name": "B", "type": "disk", "center": [4.5, 2, 3], "radius": 0.2, "flux": 1000}]' \
  --set per_source=true --plot out/ps 2> ps.err || fail "--plot per_source: exit $?: $(cat ps.err)"
for f in wp.A_E.png wp.B_E.png wp.A.csv wp.B.csv w.A_E.png w.B.csv wp_E.png wp_delta.png; do
  [ -s "out/ps/$f" ] || fail "--plot per_source: $f is missing ($(ls out/ps | tr '\n' ' '))"
done
[ -z "$(ls out/ps | grep -e ':' -e 'A_delta' -e 'B_se')" ] || fail "--plot per_source: unexpected files: $(ls out/ps)"
[ "$(matrix_shape out/ps/wp.A.csv)" = "6 10" ] || fail "wp.A.csv: shape $(matrix_shape out/ps/wp.A.csv)"
grep -q 'grid A:wp' out/ps/wp.A.csv || fail "wp.A.csv: its header does not name the copy A:wp"
paste -d, <(grep -v '^#' out/ps/wp.csv | tr ',' '\n') <(grep -v '^#' out/ps/wp.A.csv | tr ',' '\n') \
      <(grep -v '^#' out/ps/wp.B.csv | tr ',' '\n') |
  awk -F, '{ d = $1 - $2 - $3; if (d < 0) d = -d; if (!(d <= 1e-9 * $1)) { print "point " NR ": " $1 " != " $2 " + " $3; bad = 1 } }
           END { exit bad || NR != 60 }' || fail "--plot per_source: wp.A + wp.B != wp"

# ---- --target-delta-se ---------------------------------------------------------
n=$((n + 1))
"$polmc" "${ref[@]}" --quiet --set 'grids[0].spacing=null' --set 'grids[0].count=[3,2]' \
  --target-delta-se 2e-6 --json r.json 2> d.err || fail "--target-delta-se: exit $?: $(cat d.err)"
"$json_check" r.json 'stop_reason="target_delta_se"' 'detectors[*].rel_diff_se<2e-6' 'photons>999' ||
  fail "--target-delta-se 2e-6: not stopped by it, or an SE(delta) above it"
"$polmc" run --help | grep -q -- '--target-delta-se S' || fail "--help does not list --target-delta-se"
expect 2 "--target-delta-se: '0' must be a positive number" -- "${ref[@]}" --target-delta-se 0
expect 2 "--target-delta-se: 'x' must be a positive number" -- "${ref[@]}" --target-delta-se x
expect 2 "--target-delta-se: expects a number" -- "${ref[@]}" --target-delta-se

echo "cli_grids: $n checks, $failed failed"
[ "$failed" -eq 0 ]
