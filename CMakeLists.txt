cmake_minimum_required(VERSION 3.18)
project(polmc VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(POLMC_WERROR "Treat warnings as errors" OFF)
option(POLMC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

add_compile_options(-Wall -Wextra -Wshadow -Wstrict-prototypes)
if(POLMC_WERROR)
  add_compile_options(-Werror)
endif()
if(POLMC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
# POSIX clocks and signals; nothing GNU-specific.
add_compile_definitions(_POSIX_C_SOURCE=200809L)

find_package(PkgConfig REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
# --plot's pictures (Debian: libcairo2-dev)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo fontconfig)
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
find_package(OpenCL REQUIRED)

# ---- the core library: scene, reference engine, tallies, reports ----------
add_library(polmc_core STATIC
  host/scene.c
  host/scene_json.c
  host/tally.c
  host/tail.c
  host/batch.c
  host/checks.c
  host/grid.c
  host/mueller.c
  host/images.c
  host/stokes.c
  host/image_tail.c
  host/engine_reference.c
  host/analog.c
  host/cmd_analog.c
  host/near_wall.c
  host/runner.c
  host/report.c
  host/plot.c
  host/exact_sum.c
  host/engine_reference_exact.c
  host/checkpoint.c
)
target_include_directories(polmc_core PUBLIC include host ${RANDOM123_INCLUDE_DIR})
# `polmc --version` and the run JSON: the version and the commit it was built
# from (git describe at configure time; "unknown" outside a git checkout)
set(POLMC_COMMIT "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    OUTPUT_VARIABLE polmc_describe OUTPUT_STRIP_TRAILING_WHITESPACE
    RESULT_VARIABLE polmc_describe_rc ERROR_QUIET)
  if(polmc_describe_rc EQUAL 0 AND polmc_describe)
    set(POLMC_COMMIT "${polmc_describe}")
  endif()
endif()
target_compile_definitions(polmc_core PUBLIC POLMC_VERSION="${PROJECT_VERSION}"
                                             POLMC_COMMIT="${POLMC_COMMIT}")
target_link_libraries(polmc_core PUBLIC PkgConfig::CJSON PkgConfig::CAIRO m)

# ---- OpenCL engine (kernels embedded at build time) -------------------------
# Defines the static library polmc_opencl (host/engine_opencl.c, host/cmd_check.c
# and the embedded kernels/).
include(cmake/opencl_engine.cmake)

# ---- scale-out: several devices (threads), MPI ranks, the engine of a run ------
# MPI is used when CMake finds it (Debian: libopenmpi-dev); without it the
# build is a single process, as before, and the MPI tests are not registered.
find_package(Threads REQUIRED)
option(POLMC_MPI "Use MPI when it is found" ON)
if(POLMC_MPI)
  find_package(MPI COMPONENTS C)
endif()
add_library(polmc_scale STATIC host/engine_setup.c host/multi_device.c host/mpi_run.c)
target_link_libraries(polmc_scale PUBLIC polmc_opencl Threads::Threads)
if(POLMC_MPI AND MPI_C_FOUND)
  set(POLMC_HAVE_MPI ON)
  target_link_libraries(polmc_scale PUBLIC MPI::MPI_C)
  target_compile_definitions(polmc_scale PRIVATE POLMC_HAVE_MPI=1)
  message(STATUS "polmc: MPI found (MPI ${MPI_C_VERSION}): mpirun -np N polmc run ...")
else()
  set(POLMC_HAVE_MPI OFF)
  message(STATUS "polmc: no MPI: a single process (the MPI tests are not registered)")
endif()

# ---- the command line --------------------------------------------------------
add_executable(polmc host/main.c)
target_link_libraries(polmc PRIVATE polmc_core polmc_opencl polmc_scale)

# ---- tests ---------------------------------------------------------------------
enable_testing()
add_subdirectory(tests)
