#!/bin/bash
# Builds the scene-parser fuzzer with clang (libFuzzer + ASan + UBSan) and
# runs it for a bounded time.
#   tests/fuzz/run.sh [SECONDS]     (default 60)
# Environment: FUZZ_BUILD (build folder, default build-fuzz), CC (default
# clang, or clang-14/15 when that is what is installed).
# The seed corpus tests/fuzz/corpus/ is copied into FUZZ_BUILD/corpus, which
# keeps what the fuzzer finds between runs; the repository is not written.
# A crash leaves FUZZ_BUILD/crash-*; copy it into tests/fuzz/regressions/,
# where CTest (fuzz_scene_replay) replays it from then on.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-60}
out=${FUZZ_BUILD:-build-fuzz}
cc=${CC:-}
if [ -z "$cc" ]; then
  for c in clang clang-14 clang-15; do
    if command -v "$c" >/dev/null; then cc=$c; break; fi
  done
fi
if [ -z "$cc" ]; then
  echo "fuzz: clang not found (apt-get install clang)" >&2
  exit 1
fi
mkdir -p "$out/corpus"
cjson_cflags=$(pkg-config --cflags libcjson 2>/dev/null || true)
cjson_libs=$(pkg-config --libs libcjson 2>/dev/null || echo -lcjson)
# cJSON itself comes from the system library (not instrumented): the fuzzer
# targets our code; the coverage of cJSON's parser is not needed to reach it.
"$cc" -std=c11 -D_POSIX_C_SOURCE=200809L -g -O1 -fno-omit-frame-pointer \
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
  -Iinclude -Ihost $cjson_cflags \
  tests/fuzz/fuzz_scene.c host/scene/scene.c host/scene/schema.c host/scene/build.c host/scene/build_room.c \
  host/scene/defaults.c host/scene/warnings.c host/scene/read.c host/scene/set.c \
  host/photometry/photometry.c host/photometry/ies.c host/photometry/eulumdat.c \
  $cjson_libs -lm -o "$out/fuzz_scene"
cp -n tests/fuzz/corpus/* "$out/corpus/" 2>/dev/null || true
echo "fuzz: running $out/fuzz_scene for $seconds s"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
set +e
nice "$out/fuzz_scene" "$out/corpus" tests/fuzz/regressions \
  -dict=tests/fuzz/scene.dict -max_total_time="$seconds" -max_len=4096 \
  -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$out/" >"$out/fuzz.log" 2>&1
status=$?
set -e
grep -v -E '^#[0-9]+[[:space:]]+(NEW|REDUCE|pulse)' "$out/fuzz.log" | tail -n 40
if [ "$status" -ne 0 ]; then
  echo "fuzz: FAILED (status $status); the input is in $out/crash-* (or leak-*, timeout-*):" >&2
  echo "fuzz: copy it into tests/fuzz/regressions/ so that CTest replays it" >&2
  exit 1
fi
echo "fuzz: no crash in $seconds s"

# The photometric-file readers (IES LM-63, EULUMDAT; host/photometry/), half
# the time; the seeds are tests/fuzz/corpus_photometry/, a crash goes into
# tests/fuzz/regressions_photometry/ (replayed by fuzz_photometry_replay).
pseconds=$(( (seconds + 1) / 2 ))
mkdir -p "$out/corpus_photometry"
"$cc" -std=c11 -D_POSIX_C_SOURCE=200809L -g -O1 -fno-omit-frame-pointer \
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
  -Iinclude -Ihost \
  tests/fuzz/fuzz_photometry.c host/photometry/photometry.c host/photometry/ies.c host/photometry/eulumdat.c \
  -lm -o "$out/fuzz_photometry"
cp -n tests/fuzz/corpus_photometry/* "$out/corpus_photometry/" 2>/dev/null || true
echo "fuzz: running $out/fuzz_photometry for $pseconds s"
set +e
nice "$out/fuzz_photometry" "$out/corpus_photometry" tests/fuzz/regressions_photometry \
  -max_total_time="$pseconds" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
  -print_final_stats=1 -artifact_prefix="$out/" >"$out/fuzz_photometry.log" 2>&1
status=$?
set -e
grep -v -E '^#[0-9]+[[:space:]]+(NEW|REDUCE|pulse)' "$out/fuzz_photometry.log" | tail -n 20
if [ "$status" -ne 0 ]; then
  echo "fuzz: photometry FAILED (status $status); the input is in $out/crash-* (or leak-*, timeout-*):" >&2
  echo "fuzz: copy it into tests/fuzz/regressions_photometry/ so that CTest replays it" >&2
  exit 1
fi
echo "fuzz: no crash in the photometry readers in $pseconds s"
