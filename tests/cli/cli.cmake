# Command line tests (label cli), included from tests/CMakeLists.txt.
# Robustness: bad input to the command line, interrupted runs, and
# the replay of the fuzzer's corpus and regression inputs.  The fuzzer itself
# (libFuzzer, clang only) is built and run by tests/fuzz/run.sh, from .ci/run.
# The scripts share tests/lib/cli.sh; json_check (tests/lib/json_check.c,
# built in tests/CMakeLists.txt) validates their JSON output.
set(POLMC_CLI ${CMAKE_CURRENT_LIST_DIR})

# ≥ 40 bad inputs to `polmc` (scene files and command line), each with its
# exit code and message, and valid JSON from the good runs
add_test(NAME cli_bad_inputs
  COMMAND bash ${POLMC_CLI}/bad_inputs.sh $<TARGET_FILE:polmc> $<TARGET_FILE:json_check>
          ${POLMC_CLI}/bad)
set_tests_properties(cli_bad_inputs PROPERTIES TIMEOUT 120)

# The image series in the run's output: Δ's truncation with the
# deterministic series (JSON keys, warnings), none with the stochastic one
add_test(NAME cli_image_series
  COMMAND bash ${POLMC_CLI}/series.sh $<TARGET_FILE:polmc> $<TARGET_FILE:json_check>)
set_tests_properties(cli_image_series PROPERTIES TIMEOUT 120)

# What a run writes and where: "-" as standard output, FIFOs,
# symlinks, units, version, per-command help, the effective defaults
add_test(NAME cli_output
  COMMAND bash ${POLMC_CLI}/output.sh $<TARGET_FILE:polmc> $<TARGET_FILE:json_check>)
set_tests_properties(cli_output PROPERTIES TIMEOUT 120)

# Grids: the effective scene and --set, the table's and the JSON's
# summaries, --plot's pictures and matrices and its bad DIRs, --target-delta-se
add_test(NAME cli_grids
  COMMAND bash ${POLMC_CLI}/grids.sh $<TARGET_FILE:polmc> $<TARGET_FILE:json_check>)
set_tests_properties(cli_grids PROPERTIES TIMEOUT 300)

# --seed: 64-bit integers exactly (2^53 + 1 is its own stream), bad seeds refused
add_test(NAME cli_seed COMMAND bash ${POLMC_CLI}/seed.sh $<TARGET_FILE:polmc>)
set_tests_properties(cli_seed PROPERTIES TIMEOUT 60)

# OpenCL failures (device out of range, kernel build failure): skipped without a device
add_test(NAME cli_opencl_errors
  COMMAND bash ${POLMC_CLI}/opencl_errors.sh $<TARGET_FILE:polmc> $<TARGET_FILE:json_check>)
set_tests_properties(cli_opencl_errors PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# A complex ior with k = 0 is the real ior: the same printed scene, kernel
# sources and (bitwise) results; the OpenCL part skips (77) without a device
add_test(NAME cli_ior_k0 COMMAND bash ${POLMC_CLI}/ior_k0.sh $<TARGET_FILE:polmc>)
set_tests_properties(cli_ior_k0 PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# SIGINT / SIGTERM: partial results, exit 130; a second signal aborts at once
add_executable(test_sigint ${POLMC_CLI}/test_sigint.c)
target_link_libraries(test_sigint PRIVATE libpolmc)
target_include_directories(test_sigint PRIVATE ${POLMC_TEST_LIB})
add_test(NAME cli_sigint
  COMMAND test_sigint $<TARGET_FILE:polmc> ${CMAKE_CURRENT_BINARY_DIR}/sigint)
set_tests_properties(cli_sigint PROPERTIES TIMEOUT 180)

# Every fuzzer input kept in the repository, through the fuzz target without libFuzzer
add_executable(fuzz_scene_replay ${POLMC_TESTS}/fuzz/fuzz_scene.c ${POLMC_TESTS}/fuzz/replay_main.c)
target_link_libraries(fuzz_scene_replay PRIVATE libpolmc)
add_test(NAME fuzz_scene_replay
  COMMAND fuzz_scene_replay ${POLMC_TESTS}/fuzz/corpus ${POLMC_TESTS}/fuzz/regressions)
# The same for the photometric readers (IES, EULUMDAT): their seeds and the
# inputs that once failed
add_executable(fuzz_photometry_replay ${POLMC_TESTS}/fuzz/fuzz_photometry.c ${POLMC_TESTS}/fuzz/replay_main.c)
target_link_libraries(fuzz_photometry_replay PRIVATE libpolmc)
add_test(NAME fuzz_photometry_replay
  COMMAND fuzz_photometry_replay ${POLMC_TESTS}/fuzz/corpus_photometry ${POLMC_TESTS}/fuzz/regressions_photometry)

# The README's commands: the quick start (the test command is
# .ci/run's, the run command runs), every command of the summary, the
# example scene
add_test(NAME readme_commands
  COMMAND bash ${POLMC_CLI}/readme_commands.sh $<TARGET_FILE:polmc> ${CMAKE_SOURCE_DIR})
set_tests_properties(readme_commands PROPERTIES TIMEOUT 300)

# The statistical checks: the paper room passes, a detector 1e-4 m
# from a wall fails without the remedy and passes with it, --target-rse waits
# for the checks
add_test(NAME cli_checks COMMAND bash ${POLMC_CLI}/checks.sh $<TARGET_FILE:polmc>)
set_tests_properties(cli_checks PROPERTIES TIMEOUT 300)
