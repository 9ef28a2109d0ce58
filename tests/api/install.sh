#!/bin/bash
# The public API from outside the project: `cmake --install` into a
# temporary prefix, a small C program (api_client.c) built against it twice
# (pkg-config polmc; find_package(polmc) in a CMake project of its own), and
# run: the built-in room through the API and through the `polmc` command with
# the same seed gives the same JSON (minus timings), bit for bit; a bad edit
# gives the command line's one-line message; two runs in two threads give the
# numbers of the same runs one after the other; a cancelled run returns a
# partial result; a grid's arrays have the grid's shape and axes; the
# engines' cross-check and the analog validation run through the API.
#
#   install.sh BUILD_DIR SOURCE_DIR      (CLIENT_CFLAGS: e.g. the sanitizers')
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "api install: FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$tmp/prefix" > /dev/null
pc=$(find "$tmp/prefix" -name polmc.pc)
[ -n "$pc" ] || fail "no polmc.pc installed"
libdir=$(dirname "$(find "$tmp/prefix" -name 'libpolmc.so' | head -1)")
[ -f "$tmp/prefix/include/polmc/polmc.h" ] || fail "no polmc/polmc.h installed"
# only the public header is installed: the client cannot reach the internals
[ "$(find "$tmp/prefix/include" -type f | wc -l)" = 1 ] || fail "headers other than polmc.h installed"

export PKG_CONFIG_PATH=$(dirname "$pc")
# shellcheck disable=SC2086,SC2046
cc -std=c11 -Wall -Wextra -Werror -D_POSIX_C_SOURCE=200809L ${CLIENT_CFLAGS:-} \
    $(pkg-config --cflags polmc) "$src/tests/api/api_client.c" -o "$tmp/client" \
    $(pkg-config --libs polmc) -lm -lpthread
export LD_LIBRARY_PATH=$libdir
client=$tmp/client
"$client" version | grep -q "^[0-9]" || fail "polmc_version"

# docs/examples/api_example.c, the example docs/API.md shows, as its comment says to build it
# shellcheck disable=SC2086,SC2046
cc -std=c11 -Wall -Wextra -Werror ${CLIENT_CFLAGS:-} "$src/docs/examples/api_example.c" \
    $(pkg-config --cflags --libs polmc) -o "$tmp/api_example"
set +e
"$tmp/api_example" 3000 > "$tmp/example.txt"; rc=$?
set -e
if [ "$rc" = 3 ]; then echo "api install: no OpenCL device: the example skipped"
else
    [ "$rc" = 0 ] || fail "docs/examples/api_example.c: exit $rc"
    [ "$(grep -c '±.*±' "$tmp/example.txt")" = 3 ] || { cat "$tmp/example.txt" >&2; fail "the example's three rows"; }
fi

# the CMake package
mkdir -p "$tmp/cmk"
cat > "$tmp/cmk/CMakeLists.txt" <<CMK
cmake_minimum_required(VERSION 3.18)
project(api_client C)
find_package(polmc 0.1 REQUIRED)
find_package(Threads REQUIRED)
add_executable(api_client $src/tests/api/api_client.c)
target_compile_definitions(api_client PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(api_client PRIVATE polmc::polmc Threads::Threads m)
CMK
cmake -S "$tmp/cmk" -B "$tmp/cmk/build" -DCMAKE_PREFIX_PATH="$tmp/prefix" \
    -DCMAKE_C_FLAGS="${CLIENT_CFLAGS:-}" > /dev/null
cmake --build "$tmp/cmk/build" > /dev/null
"$tmp/cmk/build/api_client" version > /dev/null || fail "the client built with find_package(polmc)"

# a bad edit: the CLI's message
want=$("$build/polmc" scene --set materials.paper.nope=1 2>&1 >/dev/null | sed 's/^polmc: //' || true)
set +e
got=$("$client" set materials.paper.nope=1); rc=$?
set -e
[ "$rc" = 2 ] || fail "a bad --set path: code $rc, not 2"
[ -n "$want" ] && [ "$got" = "$want" ] || fail "bad --set: API says '$got', the CLI '$want'"
set +e
got=$("$client" set materials.paper.ior=0.5); rc=$?
set -e
want=$("$build/polmc" scene --set materials.paper.ior=0.5 2>&1 >/dev/null | sed 's/^polmc: //' || true)
[ "$rc" = 2 ] && [ "$got" = "$want" ] || fail "a bad ior: API says '$got' ($rc), the CLI '$want'"

strip='del(.seconds, .setup_seconds, .histories_per_second)
       | walk(if type == "object" then del(.figure_of_merit) else . end)'
for engine in reference opencl; do
    n=3000
    [ "$engine" = opencl ] && n=50000
    set +e
    "$client" run "$engine" "$n" 11 "$tmp/api.json"; rc=$?
    set -e
    if [ "$rc" = 77 ]; then echo "api install: no OpenCL device: $engine skipped"; continue; fi
    [ "$rc" = 0 ] || fail "api run $engine: exit $rc"
    "$build/polmc" run --engine "$engine" --photons "$n" --seed 11 --quiet --json "$tmp/cli.json"
    jq -S "$strip" "$tmp/api.json" > "$tmp/a"
    jq -S "$strip" "$tmp/cli.json" > "$tmp/b"
    cmp -s "$tmp/a" "$tmp/b" || { diff "$tmp/a" "$tmp/b" | head -20 >&2; fail "$engine: API and CLI JSON differ"; }
    echo "api install: $engine: the API's JSON is the CLI's ($(jq '.detectors | length' "$tmp/a") detectors)"
done

set +e
"$client" threads reference 2000; rc=$?
[ "$rc" = 0 ] || fail "two reference runs in two threads"
"$client" threads opencl 20000; rc=$?
[ "$rc" = 0 ] || [ "$rc" = 77 ] || fail "two OpenCL runs in two threads"
"$client" cancel reference; rc=$?
[ "$rc" = 0 ] || fail "cancel"
"$client" grid; rc=$?
[ "$rc" = 0 ] || fail "grid arrays"
"$client" check 3000 > "$tmp/check_api.txt"; rc=$?
if [ "$rc" = 0 ]; then
    # the report is what `polmc check` prints (the timing lines aside)
    "$build/polmc" check --photons 3000 --set materials.paper.specular_fraction=0.6 > "$tmp/check_cli.txt"
    diff <(grep -v ' s$\| s (build' "$tmp/check_api.txt") <(grep -v ' s$\| s (build' "$tmp/check_cli.txt") >&2 ||
        fail "polmc_check_text differs from polmc check's output"
elif [ "$rc" != 77 ]; then
    fail "check through the API"
fi
"$client" analog; rc=$?
[ "$rc" = 0 ] || fail "analog validation through the API"
set -e
echo "api install: passed"
