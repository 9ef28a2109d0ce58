#!/bin/bash
# Bad input to the polmc command line, table-driven:
#   bad_inputs.sh POLMC JSON_CHECK BAD_DIR
# Every case states the exit code and a substring of the message on stderr;
# every failing case must print exactly one line on stderr and leave no file
# (neither the output nor a temporary) in the output folder.  Then a few good
# runs whose JSON output must be valid (checked with json_check, not python).
# The cases that need an OpenCL device are in opencl_errors.sh.
set -u
polmc=$(realpath "$1")
json_check=$(realpath "$2")
bad=$(realpath "$3")
[ -x "$polmc" ] && [ -x "$json_check" ] && [ -d "$bad" ] || { echo "usage: $0 POLMC JSON_CHECK BAD_DIR"; exit 2; }
. "$(dirname "$(realpath "$0")")/../lib/cli.sh"

# ---- the command line ------------------------------------------------------
ref=(run --engine reference --quiet)
expect 2 "usage: polmc run" -- 
expect 2 "'frobnicate' is not a command" -- frobnicate
expect 2 "--bogus: unknown option (see polmc --help)" -- run --bogus
# --photons: one rule (a whole number from 1 to 1e14), one message
for v in 0 -5 1.5 many 10x 1e15 1e20 1e30 nan; do
  expect 2 "--photons: '$v' must be a whole number of histories from 1 to 1e14 (for longer runs: --target-rse or --time-limit)" \
    -- "${ref[@]}" --photons "$v"
done
expect 2 "--photons: missing value" -- "${ref[@]}" --photons
expect 2 "--photon: unknown option; did you mean --photons? (see polmc --help)" -- "${ref[@]}" --photon 10
expect 2 "--jsno: unknown option; did you mean --json?" -- "${ref[@]}" --jsno r.json
# the reference engine refuses the OpenCL options instead of ignoring them
msg="an OpenCL option; the reference engine runs serially in double on the host CPU"
expect 2 "--device: $msg" -- "${ref[@]}" --device 0 --photons 10
expect 2 "--generic: $msg" -- "${ref[@]}" --generic --photons 10
expect 2 "--precision float: $msg" -- "${ref[@]}" --precision float --photons 10
expect 2 "--engine-option: $msg" -- "${ref[@]}" --engine-option vw=4 --photons 10
expect 2 "--seed: 'x' is not a non-negative integer" -- "${ref[@]}" --seed x
expect 2 "--engine: 'gpu' is not one of reference, opencl" -- run --engine gpu
expect 2 "--engine: missing value" -- run --engine
expect 2 "--precision: 'half' is not one of float, double" -- run --precision half
expect 2 "--target-rse: '0' must be a positive number" -- "${ref[@]}" --target-rse 0
expect 2 "--time-limit: '-1' must be a positive number" -- "${ref[@]}" --time-limit -1
expect 2 "--time-limit: 'inf' must be a positive number" -- "${ref[@]}" --time-limit inf
expect 2 "b.json: unexpected argument (one scene file at most)" -- run a.json b.json
expect 2 "nonexistent.json: cannot read: No such file or directory" -- "${ref[@]}" nonexistent.json
expect 2 "--set nosuch: no such key 'nosuch'" -- "${ref[@]}" --set nosuch=1
expect 2 "--set materials.paper.specular_fractoin: no such key (did you mean 'specular_fraction'?)" \
  -- "${ref[@]}" --set materials.paper.specular_fractoin=0.3
expect 2 "--set detectors[9].name: index 9 out of range" -- "${ref[@]}" --set detectors[9].name=x
expect 2 "--set room.size: missing '='" -- "${ref[@]}" --set room.size
expect 2 "--set room.size: the value is not valid JSON: [1,1" -- "${ref[@]}" --set 'room.size=[1,1'
expect 2 "materials.paper.ior: must be > 1 (got 0.5)" -- "${ref[@]}" --set materials.paper.ior=0.5
expect 2 "detectors[0].reference: must be perpendicular to the normal (r·n = 1;" \
  -- "${ref[@]}" --set 'detectors[0].reference=[0,0,1]'
expect 2 "detectors[0].reference: must be a unit vector perpendicular to the normal (|r| = 0.5)" \
  -- "${ref[@]}" --set 'detectors[0].reference=[0.5,0,0]'
expect 2 "materials.paper.specular_fraction: must be <= 1 (got 3)" \
  -- "${ref[@]}" --set materials.paper.specular_fraction=3
expect 2 'estimator.image_series: must be "stochastic" or "deterministic" (got "exact")' \
  -- "${ref[@]}" --set estimator.image_series=exact
expect 2 "estimator.image_tail_ratio: must be <= 0.99 (got 1)" \
  -- "${ref[@]}" --set estimator.image_tail_ratio=1
expect 2 "source: disk of radius 0.05 at (0.99, 0.5) does not fit" \
  -- "${ref[@]}" --set 'source.center=[0.99,0.5,1]'
# implausible for metres and lumens: warned (the run goes on), not for the paper room
n=$((n + 1))
"$polmc" "${ref[@]}" --photons 10 --quiet --json /dev/null --set 'room.size=[6000, 4000, 3000]' \
  --set 'source.center=[3000, 2000, 3000]' --set source.radius=200 2> mm.err || fail "a room in mm: exit $?"
grep -q "^polmc: warning: room.size: 6000 x 4000 x 3000 m is not a room in metres (millimetres? divide by 1000)" mm.err ||
  fail "a room in millimetres is not warned of: $(head -c 300 mm.err)"
"$polmc" "${ref[@]}" --photons 10 --quiet --json /dev/null --set source.flux=1e-7 2> fl.err || fail "flux 1e-7: exit $?"
grep -q "^polmc: warning: the sources emit 1e-07 lm in all, not a luminaire's flux" fl.err ||
  fail "a flux of 1e-7 lm is not warned of: $(head -c 300 fl.err)"
"$polmc" "${ref[@]}" --photons 10 --quiet --json /dev/null 2> ok.err || fail "the paper room: exit $?"
grep -q "not a room in metres\|not a luminaire's flux" ok.err && fail "the paper room is warned of as implausible"

# an output's missing folders are made, for every output alike (as --plot)
n=$((n + 1))
"$polmc" "${ref[@]}" --photons 10 --quiet --json out/no/such/dir/r.json --convergence out/x/c.csv \
  --csv out/y/r.csv 2> mk.err || fail "outputs into new folders: exit $?: $(cat mk.err)"
[ -s out/no/such/dir/r.json ] && [ -s out/x/c.csv ] && [ -s out/y/r.csv ] || fail "outputs into new folders: not written"
: >afile2
expect 2 "afile2/sub/r.json: cannot create afile2/sub: Not a directory" -- "${ref[@]}" --photons 10 --json afile2/sub/r.json
: >afile
expect 2 "afile/r.json: cannot write: Not a directory" -- "${ref[@]}" --photons 10 --json afile/r.json
if [ "$(id -u)" -ne 0 ]; then
  mkdir ro && chmod 555 ro
  expect 2 "ro/r.json: cannot write: Permission denied" -- "${ref[@]}" --photons 10 --json ro/r.json
else
  echo "note: running as root, so a read-only folder is writable; that case is left out"
fi
expect 2 "out: cannot write: Is a directory" -- "${ref[@]}" --photons 10 --csv out
expect 2 "afile/c.csv: cannot write: Not a directory" -- "${ref[@]}" --photons 10 --convergence afile/c.csv
expect 2 "--json: missing value" -- "${ref[@]}" --json
expect 2 "--nope: unexpected argument for 'scene'" -- scene --nope
expect 2 "--set nosuch: no such key" -- scene --set nosuch=1
expect 2 "materials.paper.ior: must be > 1" -- scene --set materials.paper.ior=1
# no OpenCL platform at all: the engine that needs one says so, the reference still runs
noocl=(OCL_ICD_VENDORS=/nonexistent/ OPENCL_VENDOR_PATH=/nonexistent/)
expect "${noocl[@]}" 3 "no OpenCL device found" -- run --photons 10 --quiet --json out/r.json
expect "${noocl[@]}" 3 "no OpenCL device found" -- run --engine opencl --photons 10 --quiet
expect "${noocl[@]}" 3 "--engine reference" -- run --photons 10 --quiet
n=$((n + 1))
env "${noocl[@]}" "$polmc" devices >stdout 2>stderr
got=$?
[ "$got" -eq 3 ] || fail "polmc devices without a platform: exit $got, expected 3"

# ---- bad scene files ----------------------------------------------------------
scene() {  # scene FILE SUBSTRING: polmc run FILE fails with exit 2
  expect 2 "$2" -- "${ref[@]}" --photons 10 --json out/r.json "$bad/$1"
}
scene trailing_comma.json "trailing_comma.json:7:1: malformed JSON: expected a key in double quotes near '}'"
scene missing_comma.json "missing_comma.json:3:3: malformed JSON: expected ',' or '}' near '\"materials\""
scene empty.json "empty.json:1:1: malformed JSON: unexpected end of file"
scene not_an_object.json "scene: must be an object (got an array)"
scene duplicate_key.json "room: duplicate key"
scene wrong_type.json "materials.paper.diffuse_reflectance: must be a number (got a string)"
scene unknown_key.json "estimater: unknown key (did you mean 'estimator'?)"
scene unknown_material_key.json "materials.paper.spec_fraction: unknown key"
scene missing_source.json "source: missing"
scene missing_position.json "detectors[0].position: missing"
scene reflectance_high.json "materials.paper.diffuse_reflectance: must be <= 1 (got 1.2)"
scene ior_low.json "materials.paper.ior: must be > 1 (got 1)"
scene specular_fraction_neg.json "materials.paper.specular_fraction: must be >= 0 (got -0.1)"
scene normalized_high.json "materials.paper.specular_reflectance: must be <= 0.5 (got 0.7)"
scene normalized_missing.json "materials.paper.specular_reflectance: missing (required by"
scene zero_normal.json "detectors[0].normal: must be a unit vector (|n| = 0)"
scene nonunit_normal.json "detectors[0].normal: must be a unit vector (|n| = 1.41421356)"
scene negative_radius.json "source.radius: must be > 0 (got -0.05)"
scene negative_flux.json "source.flux: must be > 0 (got -1)"
scene source_outside.json "source: disk of radius 0.05 at (0.98, 0.5) does not fit inside the ceiling"
scene source_below.json "source.center: must lie on the ceiling plane z = 1 (got z = 0.5)"
scene detector_outside.json "detectors[0].position: outside the room (y = 1.5 is not in [0, 1])"
scene duplicate_names.json "detectors[1].name: duplicate detector name 'p' (also detectors[0])"
scene unknown_face_material.json "faces.floor: unknown material 'carpet'"
scene unknown_face.json "faces.flor: unknown key (did you mean 'floor'?)"
scene image_order_huge.json "estimator.image_order: must be <= 64 (got 1000000)"
scene infinite_value.json "source.flux: must be finite"
scene obstacle_pdiff.json "obstacles[0].material: material 'paint' has \"diffuse_model\": \"fresnel\"; obstacles reflect with a Lambertian diffuse part only"
expect 2 "materials.paper.roughness: must be 0 (a smooth mirror) or at least 0.001" -- "${ref[@]}" --photons 10 --set materials.paper.roughness=1e-5
printf '{"room":\n {"si\0ze": [1,1,1]}}' >nul.json
expect 2 "nul.json:2:6: malformed JSON: NUL byte in the text" -- "${ref[@]}" nul.json
mkdir adir
expect 2 "adir: cannot read: Is a directory" -- "${ref[@]}" adir
# 4097 detectors: over the limit, a clear error (not an allocation of any size)
{
  printf '{"room": {"size": [1, 1, 1]}, "materials": {"p": {"diffuse_reflectance": 0.5}},'
  printf ' "faces": {"all": "p"}, "source": {"center": [0.5, 0.5, 1], "radius": 0.05},'
  printf ' "detectors": ['
  for i in $(seq 1 4097); do
    [ "$i" -gt 1 ] && printf ','
    printf '{"position": [0.5, 0.5, 0], "normal": [0, 0, 1]}'
  done
  printf ']}\n'
} >many.json
expect 2 "detectors: too many detectors (4097; at most 4096)" -- "${ref[@]}" many.json
nbad=$n

# ---- limits that are warnings, with the cost ----------------------------------
expect 0 "warning: estimator.image_order 20 with 9 detectors: 1.04e+05 image paths at every collision" \
  -- "${ref[@]}" --photons 1 --set estimator.image_order=20
expect 0 "no face is a smooth mirror (a = 0 or rough), so set estimator.image_order=0" \
  -- "${ref[@]}" --photons 1 --set estimator.image_order=20 --set materials.paper.specular_fraction=0
sed 's/{"position": \[0.5, 0.5, 0\], "normal": \[0, 0, 1\]},//' many.json >limit.json  # 4096
expect 0 "4096 detectors: 2.54e+05 image paths at every collision, ~455x the work per history" \
  -- "${ref[@]}" --photons 1 --set materials.p.specular_fraction=0.5 --json out/limit.json limit.json
"$json_check" out/limit.json 'detectors#=4096' || fail "the JSON of a run with 4096 detectors"

# ---- good runs: the JSON is valid every time ------------------------------------
expect 0 "" -- "${ref[@]}" --photons 300 --seed 3 --json out/r.json --csv out/r.csv
"$json_check" out/r.json engine='"reference"' photons=300 seed=3 partial=false nonull \
  'detectors#=9' 'faces#=6' 'detectors[*].E_pol>0' 'detectors[*].E_pol_se>0' \
  'detectors[4].name="x0.5"' || fail "the JSON of a good run"
[ "$(grep -vc '^#' out/r.csv)" -eq 10 ] || fail "the CSV of a good run has $(grep -vc '^#' out/r.csv) rows"
[ -z "$(ls out | grep '\.tmp$')" ] || fail "temporary files left by a good run: $(ls out)"
# a second run over the same files replaces them whole
expect 0 "" -- "${ref[@]}" --photons 200 --seed 4 --json out/r.json --csv out/r.csv
"$json_check" out/r.json photons=200 seed=4 || fail "the JSON of the second run"
# polmc scene prints a scene that polmc run takes back
"$polmc" scene --set materials.paper.specular_fraction=0 >s.json 2>stderr || fail "polmc scene: $(cat stderr)"
"$json_check" s.json 'materials.paper.specular_fraction=0' 'detectors#=9' || fail "polmc scene output"
expect 0 "" -- "${ref[@]}" --photons 100 --json out/s.json s.json
"$json_check" out/s.json nonull 'faces[*].E_avg>0' 'detectors[*].rel_diff=0' \
  'scene.materials.paper.specular_fraction=0' || fail "JSON of the scene printed by polmc scene"
# detectors on walls, ceiling, in a corner and in mid-air; one history only
expect 0 "" -- "${ref[@]}" --photons 1 --json out/one.json \
  --set 'detectors=[{"position":[0,0,0],"normal":[0,0,1]},{"position":[0,0.5,0.5],"normal":[1,0,0]},{"position":[0.5,0.5,0.5],"normal":[0,0,-1]},{"position":[0.2,0.2,1],"normal":[0,0,-1]}]'
"$json_check" out/one.json photons=1 'detectors#=4' nonull || fail "the JSON of a one-history run"
"$polmc" --help >stdout 2>stderr || fail "polmc --help: exit $?"
grep -q "usage: polmc run" stdout || fail "polmc --help prints no usage on stdout"

echo "bad_inputs: $nbad bad inputs, $n cases in all, $failed failed"
[ "$nbad" -ge 40 ] || { echo "FAIL: fewer than 40 bad inputs"; failed=$((failed + 1)); }
[ "$failed" -eq 0 ]
