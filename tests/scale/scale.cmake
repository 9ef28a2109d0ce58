# Scale-out tests (label scale), included from tests/CMakeLists.txt:
# exact states, checkpoints, several devices, MPI ranks.  Every comparison is
# bitwise: json_tallies (tests/lib/) prints every number of a run's JSON but
# the clock's, and the scripts cmp them.
set(POLMC_SCALE ${CMAKE_CURRENT_LIST_DIR})

# exact digit sums, the reference engine's exact accumulation
polmc_test(test_exact_sum)
# the OpenCL engine's exact state: saved, added, per detector
polmc_cl_test(test_opencl_state)

# stopped (at chosen points, and by real signals) and resumed: bitwise the
# uninterrupted run; damaged and mismatched checkpoints refused
add_test(NAME cli_checkpoint
  COMMAND bash ${POLMC_SCALE}/checkpoint.sh $<TARGET_FILE:polmc> $<TARGET_FILE:json_tallies>
          $<TARGET_FILE:ckpt_tool>)
set_tests_properties(cli_checkpoint PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# two PoCL devices in one process: bitwise one device
add_test(NAME cli_multi_device
  COMMAND bash ${POLMC_SCALE}/multi_device.sh $<TARGET_FILE:polmc> $<TARGET_FILE:json_tallies>
          ${POLMC_TEST_LIB}/grid_scene.sh)
set_tests_properties(cli_multi_device PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# MPI ranks: only when CMake found MPI (CI has Open MPI; as root it needs
# --allow-run-as-root, and two cores need --oversubscribe for three ranks)
if(POLMC_HAVE_MPI)
  set(polmc_mpiexec ${MPIEXEC_EXECUTABLE})
  if(MPI_C_LIBRARY_VERSION_STRING MATCHES "Open MPI" OR MPIEXEC_EXECUTABLE MATCHES "openmpi|orterun")
    list(APPEND polmc_mpiexec --oversubscribe --allow-run-as-root)
  else()
    execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE polmc_mpiexec_version
                    ERROR_QUIET)
    if(polmc_mpiexec_version MATCHES "Open MPI|OpenRTE")
      list(APPEND polmc_mpiexec --oversubscribe --allow-run-as-root)
    endif()
  endif()
  foreach(mode bitwise failures)
    add_test(NAME mpi_${mode}
      COMMAND bash ${POLMC_SCALE}/mpi.sh ${mode} $<TARGET_FILE:polmc> $<TARGET_FILE:json_tallies>
              ${POLMC_TEST_LIB}/grid_scene.sh ${polmc_mpiexec})
    set_tests_properties(mpi_${mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
  endforeach()
endif()
