# OpenCL engine tests (label engine; see cmake/opencl_engine.cmake),
# included from tests/CMakeLists.txt, which defines polmc_cl_test.  Without
# an OpenCL device every one of them exits 77, which CTest reports as skipped
# (with the reason on stdout), never as passed.  The kernels they build are few (PoCL
# caches them in ~/.cache/pocl): specialised for the paper's room at a = 0,
# 0.6, 1, fresnel-normalized, the varied scene, the black room, the generic
# kernel, and double precision for two scenes.

# history by history against the reference
polmc_cl_test(test_opencl_history a0)
polmc_cl_test(test_opencl_history a0.6)
polmc_cl_test(test_opencl_history a1)
polmc_cl_test(test_opencl_history varied)
polmc_cl_test(test_opencl_history near)
polmc_cl_test(test_opencl_history tail)
polmc_cl_test(test_opencl_history metal)
polmc_cl_test(test_opencl_history double)
polmc_cl_test(test_opencl_history stokes)
# rooms of sources[] and obstacles[]: luminaires, a black disk, obstacles, float, double, records
polmc_cl_test(test_opencl_history rooms)
polmc_cl_test(test_opencl_history rough)
# independent seeds within 4 SE, exact answers
polmc_cl_test(test_opencl_stats)
# specialised == generic, bitwise
polmc_cl_test(test_opencl_generic)
# the two scoring paths (records, fused) bitwise identical; records vs reference at 1..4096 detectors
polmc_cl_test(test_opencl_paths)
# some twenty kernel variants (paths, capacities, reductions, lanes), each
# compiled anew when PoCL's cache is cold, on a machine others may share: a
# longer limit (a hang still ends it)
set_tests_properties(test_opencl_paths PROPERTIES TIMEOUT 900)
# bitwise identical tallies for any local size / launch split / call split
polmc_cl_test(test_opencl_determinism)
# the high-score tail's counts: the kernel's bins at the edges, every path
# against the reference, near the floor (METHOD §8.4)
polmc_cl_test(test_opencl_tail)
# exact fixed-point accumulation
polmc_cl_test(test_opencl_accum)
# the kernel's Philox4x32-10, scalar and history lanes, on Random123's known
# answers and against Random123 on the host (float and double kernels)
polmc_cl_test(test_opencl_philox)
# histories capped by max_events counted once, whatever the detector chunks
polmc_cl_test(test_opencl_capped)

# `polmc check` exit codes, and the CLI's JSON bitwise independent of the
# local size and launch split.  A missing device skips (77).
set(_polmc $<TARGET_FILE:polmc>)
set(_nodev "$0 devices >/dev/null 2>&1 || { echo 'SKIP: no OpenCL device'; exit 77; }")
# (agrees: also Δ and its SE, gated on their own scale, see cmd_check.c; the
# tiny tolerance must make the Δ gate itself report the disagreement)
set(_delta_line "^delta (E_pol/E_sca - 1): worst")
# (and the Stokes components in the detector frames, gated on the image
# chains' scale: the polarization line)
set(_stokes_line "^polarization (S_Q, S_U, S_V in the detector frames): worst")
add_test(NAME opencl_check_agrees
  COMMAND sh -c "${_nodev}; out=$($0 check --photons 3000) || { echo \"$out\"; exit 1; }; echo \"$out\"; \
echo \"$out\" | grep -q '${_delta_line}.* ok$' && echo \"$out\" | grep -q '${_stokes_line}.* ok$'" ${_polmc})
# (detects_disagreement: a disagreement planted in the OpenCL engine's S_Q at
# the first detector, 1e-3 on the polarization gate's scale, 10x the default
# tolerance and ~10^4 x the rounding (POLMC_TEST_CHECK_PLANT_SQ, test only,
# cmd_check.c) must make that gate, and only it, report it (exit 1); the
# same run without it must agree, so it is the planted change that is seen)
add_test(NAME opencl_check_detects_disagreement
  COMMAND sh -c "${_nodev}; out=$($0 check --photons 500) && echo \"$out\" | grep -q '${_stokes_line}.* ok$' || \
{ echo \"$out\"; echo 'FAIL: the engines must agree without the planted disagreement'; exit 1; }; \
out=$(POLMC_TEST_CHECK_PLANT_SQ=1e-3 $0 check --photons 500); rc=$?; echo \"$out\"; \
[ $rc -eq 1 ] && echo \"$out\" | grep -q '${_stokes_line}.* DISAGREE$' && \
echo \"$out\" | grep -q '${_delta_line}.* ok$' && echo \"$out\" | grep -q '^DISAGREE: the polarization at 1 detector beyond' && \
! echo \"$out\" | grep -q '^DISAGREE: [0-9]'" ${_polmc})
add_test(NAME opencl_check_gates_delta
  COMMAND sh -c "${_nodev}; out=$($0 check --photons 500 --tolerance 1e-12 \
--set materials.paper.specular_model='\"fresnel-normalized\"' --set materials.paper.specular_reflectance=0.5); \
rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q '${_delta_line}.* DISAGREE$'" ${_polmc})
add_test(NAME opencl_check_bad_input
  COMMAND sh -c "$0 check --photons lots; test $? -eq 2" ${_polmc})
add_test(NAME opencl_check_no_such_device
  COMMAND sh -c "${_nodev}; $0 check --photons 100 --device 999; test $? -eq 3" ${_polmc})
add_test(NAME opencl_devices_lists
  COMMAND sh -c "${_nodev}; $0 devices | grep -q 'device 0:'" ${_polmc})
add_test(NAME opencl_run_json_deterministic
  COMMAND sh -c "${_nodev}; d=$(mktemp -d) || exit 1; \
$0 run --engine-option local_size=3 --engine-option launch_size=777 --photons 20000 --quiet --json $d/a.json || exit 1; \
$0 run --engine-option local_size=32 --engine-option histories_per_item=5 --photons 20000 --quiet --json $d/b.json || exit 1; \
grep -q '\"engine\":.*\"opencl\"' $d/a.json || exit 1; \
for f in a b; do grep -v -e second -e figure_of_merit $d/$f.json > $d/$f.txt; done; \
cmp $d/a.txt $d/b.txt; r=$?; rm -rf $d; exit $r" ${_polmc})
# The same with 40 detectors, whose sums the engine converts per group of 16
# histories (include/polmc/groups.h): engine calls of 777 and 50 histories
# (POLMC_TEST_STEP, standing in for machines of other speeds) and launches
# of 333, 777 and the default give the same JSON, because the runner and the
# engine cut them at multiples of 16
add_test(NAME opencl_run_json_deterministic_groups
  COMMAND sh -c "${_nodev}; d=$(mktemp -d) || exit 1; ${POLMC_TEST_LIB}/grid_scene.sh 40 > $d/s.json || exit 1; $0 run $d/s.json --photons 20000 --quiet --json $d/a.json || exit 1; POLMC_TEST_STEP=777 $0 run $d/s.json --engine-option launch_size=333 --photons 20000 --quiet --json $d/b.json || exit 1; POLMC_TEST_STEP=50 $0 run $d/s.json --engine-option launch_size=777 --photons 20000 --quiet --json $d/c.json || exit 1; for f in a b c; do grep -v -e second -e figure_of_merit $d/$f.json > $d/$f.txt; done; cmp $d/a.txt $d/b.txt && cmp $d/a.txt $d/c.txt; r=$?; rm -rf $d; exit $r" ${_polmc})
set_tests_properties(opencl_check_agrees opencl_check_detects_disagreement opencl_check_gates_delta
  opencl_check_no_such_device opencl_devices_lists opencl_run_json_deterministic
  opencl_run_json_deterministic_groups
  PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# A score beyond the fixed-point range fails the run, in words (the test
# lowers the kernel's range check to 2^40 units; real scores never reach the
# real limit, see host/engines/opencl/exact_sums.c)
add_test(NAME opencl_range_overflow_detected
  COMMAND sh -c "${_nodev}; out=$($0 run --engine-option test_xlim=40 --photons 2000 --quiet 2>&1); rc=$?; \
echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q 'out of the fixed-point range'" ${_polmc})
set_tests_properties(opencl_range_overflow_detected PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)

# The kernel source the engine would build, compiled offline by clang for
# NVIDIA (PTX) and AMD (gfx900), built-in scene and a 4096-detector grid,
# specialised and generic, float and double, and its program-scope
# __constant data against NVIDIA's 64 KB (tests/engine/portability.sh).  Needs no
# device; skips (77) without clang or its GPU targets.
add_test(NAME kernel_portability
  COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/portability.sh $<TARGET_FILE:polmc> ${PROJECT_SOURCE_DIR})
set_tests_properties(kernel_portability PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The GPU shape of the kernels run on PoCL (POLMC_CL_SHAPE=gpu) gives
# bitwise the CPU shape's tallies (tests/engine/shape.sh).
add_test(NAME opencl_shapes_bitwise
  COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/shape.sh $<TARGET_FILE:polmc>)
set_tests_properties(opencl_shapes_bitwise PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The kernels under oclgrind: no out-of-bounds access, data race or
# uninitialised value on any path (tests/engine/oclgrind.sh).  Not in the sanitizer
# build: oclgrind preloads its runtime, which ASan's must precede.
if(NOT POLMC_SANITIZE)
  add_test(NAME kernel_oclgrind
    COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/oclgrind.sh $<TARGET_FILE:polmc>)
  set_tests_properties(kernel_oclgrind PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
