# One test file per module.  Monte Carlo tests use fixed seeds and state how
# often they would fail by chance.
function(polmc_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE libpolmc ${ARGN})
  add_test(NAME ${name} COMMAND ${name})
endfunction()

polmc_test(test_rng)
polmc_test(test_mueller)
polmc_test(test_scene_json)
polmc_test(test_reference_physics)
polmc_test(test_images)
polmc_test(test_image_tail)
polmc_test(test_batch)
polmc_test(test_checks)
# the high-score tail: bins at their edges, a-priori thresholds (METHOD §8.4)
polmc_test(test_tail)
polmc_test(test_jones)
polmc_test(test_metals)
# the polarization state at the detectors (METHOD §5.1)
polmc_test(test_stokes)
polmc_test(test_convergence)
# calculation grids: generation, bad grids, summaries, --target-delta-se
polmc_test(test_grids)
set_tests_properties(test_grids PROPERTIES TIMEOUT 300)

# OpenCL engine tests
include(opencl_tests.cmake)
# Command line robustness: bad input, interrupted runs, fuzzing
include(robustness_tests.cmake)
# Validation: analog estimator, stiff and extreme cases
include(validation_tests.cmake)
# Validation: do the reported standard errors cover the truth as often as they should
include(coverage_tests.cmake)
# The public API, installed and used by a program of its own
include(api_tests.cmake)
# Scale-out: checkpoints, several devices, MPI ranks (bitwise)
include(scale_tests.cmake)
# The repository explains itself: docs/METHOD.md exists with §1–§10, and no
# file points to documents outside the clone
add_test(NAME docs_check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs_check.sh ${PROJECT_SOURCE_DIR})

# The sanitizer build: every test (this block comes last, after every file
# that adds tests) runs with these settings, and so do the polmc processes the
# scripts start.  PoCL runs under ASan; its own leaks are suppressed (see
# sanitizer/lsan.supp), ours are not.  intercept_tls_get_addr=0: the
# sanitizer runtime of GCC 12 takes a dynamic TLS block whose address is
# 16 bytes past a page boundary for glibc 2.19's header, reads a bogus range
# from it and its leak checker's tracer dies at exit ("Tracer caught signal
# 11", google/sanitizers#1322); PoCL's dlopen'ed kernels made that happen
# with two devices and 64 detectors (cli_multi_device), and whether it does
# depends on where malloc puts a block, not on polmc.  Leaks held only in
# dynamic TLS would go unseen; polmc keeps none there.
if(POLMC_SANITIZE)
  get_property(polmc_all_tests DIRECTORY PROPERTY TESTS)
  set_property(TEST ${polmc_all_tests} APPEND PROPERTY ENVIRONMENT
    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizer/lsan.supp:print_suppressions=0"
    "ASAN_OPTIONS=intercept_tls_get_addr=0"
    "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endif()
