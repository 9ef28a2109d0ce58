# The tests, one folder per kind (tests/README.md): unit/, engine/, cli/,
# validation/, scale/, and lib/ for what they share (headers, the JSON tools,
# the shell helpers, the grid scene).  Each folder's tests are registered by
# its .cmake file, include()d here, not add_subdirectory()'d: every test then
# belongs to this directory, and the sanitizer block at the end (which
# collects this directory's TESTS) applies to all of them.  Each test gets
# its folder's name as a CTest label; `slow` marks the long ones.  Monte
# Carlo tests use fixed seeds and state how often they would fail by chance.
set(POLMC_TESTS ${CMAKE_CURRENT_SOURCE_DIR})
set(POLMC_TEST_LIB ${CMAKE_CURRENT_SOURCE_DIR}/lib)
set(POLMC_TEST_LABELS unit engine cli validation scale api python)

# polmc_test(name [libs...]): a C test NAME.c in the folder of the .cmake
# file that calls it, linked with libpolmc and the shared headers of lib/
function(polmc_test name)
  add_executable(${name} ${CMAKE_CURRENT_LIST_DIR}/${name}.c)
  target_link_libraries(${name} PRIVATE libpolmc ${ARGN})
  target_include_directories(${name} PRIVATE ${POLMC_TEST_LIB})
  add_test(NAME ${name} COMMAND ${name})
endfunction()

# polmc_cl_test(name [args...]): an OpenCL engine test (see
# cmake/opencl_engine.cmake), NAME.c in the calling file's folder, run with
# ARGS (the test is then NAME_ARG1_ARG2...).  Without an OpenCL device every
# one of them exits 77, which CTest reports as skipped (with the reason on
# stdout), never as passed.
function(polmc_cl_test name)
  if(NOT TARGET ${name})
    add_executable(${name} ${CMAKE_CURRENT_LIST_DIR}/${name}.c)
    target_link_libraries(${name} PRIVATE libpolmc)
    target_include_directories(${name} PRIVATE ${POLMC_TEST_LIB})
  endif()
  set(testname ${name})
  if(ARGN)
    string(REPLACE ";" "_" suffix "${ARGN}")
    set(testname ${name}_${suffix})
  endif()
  add_test(NAME ${testname} COMMAND ${name} ${ARGN})
  set_tests_properties(${testname} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endfunction()

# The tools the scripts share (tests/lib/): json_check validates JSON output
# (the tests do not depend on python); json_tallies prints every number of a
# run's JSON but the clock's (the scale-out tests cmp them); ckpt_tool reads
# and damages checkpoints
foreach(tool json_check json_tallies ckpt_tool)
  add_executable(${tool} lib/${tool}.c)
  target_link_libraries(${tool} PRIVATE libpolmc)
endforeach()

# polmc_test_folder(label file): includes FILE and labels every test it
# added with LABEL
macro(polmc_test_folder label file)
  get_property(_polmc_before DIRECTORY PROPERTY TESTS)
  include(${file})
  get_property(_polmc_added DIRECTORY PROPERTY TESTS)
  if(_polmc_before)
    list(REMOVE_ITEM _polmc_added ${_polmc_before})
  endif()
  if(_polmc_added)
    set_property(TEST ${_polmc_added} APPEND PROPERTY LABELS ${label})
  endif()
endmacro()

# Host code alone, test by test: RNG, Mueller and Jones algebra, scene JSON,
# the reference engine's physics, statistics, the repository's docs
polmc_test_folder(unit unit/unit.cmake)
# The OpenCL engine against the reference, bitwise invariances, `polmc check`,
# the kernels' portability, shapes and oclgrind
polmc_test_folder(engine engine/engine.cmake)
# Command line robustness: bad input, output, interrupted runs, fuzzing replay
polmc_test_folder(cli cli/cli.cmake)
# Validation: the reference engine against known answers, the polarization
# at the detectors, the image tail, the stopping rules, analog estimator,
# near-wall remedy, stiff and extreme cases, and do the reported standard
# errors cover the truth as often as they should
polmc_test_folder(validation validation/validation.cmake)
polmc_test_folder(validation validation/coverage.cmake)
# The public C API from an installed tree: a program of its own built with
# pkg-config and with find_package(polmc)
polmc_test_folder(api api/api.cmake)
# Scale-out: exact states, checkpoints, several devices, MPI ranks (bitwise)
polmc_test_folder(scale scale/scale.cmake)
# The Python package: pytest over the library, and pip install ./python
polmc_test_folder(python python/python.cmake)

# `slow`: the tests that took more than 20 s in a whole-suite run at -j2 on
# the 2-core machine, PoCL's kernel cache warm (tests/README.md has the
# times and the load); `ctest -LE slow` or `ctest -L <folder> -LE slow`
# leaves them out.  No unit test is among them.
set(polmc_slow_tests
  test_analog
  kernel_oclgrind
  test_reference_physics
  cli_grids
  test_opencl_history_metal
  kernel_portability
  test_opencl_stats
  test_opencl_history_a0.6
  mpi_bitwise
  test_near_wall
  api_install
  cli_checkpoint
  cli_checks
  test_convergence
  test_image_tail
  test_stiff_a1_K10
  test_stiff_ior
  )
foreach(t ${polmc_slow_tests})
  if(TEST ${t})
    set_property(TEST ${t} APPEND PROPERTY LABELS slow)
  endif()
endforeach()

# Every test has its folder's label (a test registered outside the folders'
# files would not)
get_property(polmc_all_tests DIRECTORY PROPERTY TESTS)
foreach(t ${polmc_all_tests})
  get_property(l TEST ${t} PROPERTY LABELS)
  set(found 0)
  foreach(want ${POLMC_TEST_LABELS})
    if(want IN_LIST l)
      set(found 1)
    endif()
  endforeach()
  if(NOT found)
    message(FATAL_ERROR "test ${t} has none of the labels ${POLMC_TEST_LABELS}: register it in a folder's .cmake file")
  endif()
endforeach()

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
  set_property(TEST ${polmc_all_tests} APPEND PROPERTY ENVIRONMENT
    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizer/lsan.supp:print_suppressions=0"
    "ASAN_OPTIONS=intercept_tls_get_addr=0"
    "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endif()
