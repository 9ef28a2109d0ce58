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

# ---- libpolmc: everything but the command line ------------------------------
# One library, built static (libpolmc.a: the CLI and the tests, which also
# reach its internal modules) and shared (libpolmc.so: only the public API of
# include/polmc/polmc.h is exported).  host/ is grouped by concept; see
# docs/ARCHITECTURE.md.
set(POLMC_LIB_SOURCES
  host/api/polmc.c
  host/api/internal.c
  host/api/check.c
  host/api/analog.c
  host/util/clock.c
  host/util/gauss.c
  host/util/files.c
  host/scene/scene.c
  host/scene/schema.c
  host/scene/build.c
  host/scene/build_room.c
  host/scene/defaults.c
  host/scene/warnings.c
  host/scene/read.c
  host/scene/set.c
  host/physics/mueller.c
  host/physics/microfacet.c
  host/physics/images.c
  host/physics/image_tail.c
  host/physics/stokes.c
  host/physics/near_wall.c
  host/physics/tail.c
  host/physics/analog.c
  host/photometry/photometry.c
  host/photometry/ies.c
  host/photometry/eulumdat.c
  host/stats/tally.c
  host/stats/batch.c
  host/stats/checks.c
  host/stats/grid.c
  host/stats/exact_sum.c
  host/stats/results.c
  host/engines/reference/engine_reference.c
  host/engines/reference/engine_reference_exact.c
  host/output/table.c
  host/output/warnings.c
  host/output/json.c
  host/output/csv.c
  host/output/plot.c
  host/output/colormap.c
  host/output/contour.c
  host/scale/runner.c
  host/scale/checkpoint.c
  host/scale/engine_setup.c
  host/scale/multi_device.c
  host/scale/mpi_run.c
)
# `polmc --version`, polmc_version() and the run JSON: the version and the
# commit it was built from (git describe at configure time; "unknown" outside
# a git checkout)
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

# ---- the OpenCL engine's sources and the embedded kernel ------------------------
include(cmake/opencl_engine.cmake)

# ---- scale-out: MPI when CMake finds it (Debian: libopenmpi-dev); without it
# the build is a single process and the MPI tests are not registered.
find_package(Threads REQUIRED)
option(POLMC_MPI "Use MPI when it is found" ON)
if(POLMC_MPI)
  find_package(MPI COMPONENTS C)
endif()
if(POLMC_MPI AND MPI_C_FOUND)
  set(POLMC_HAVE_MPI ON)
  message(STATUS "polmc: MPI found (MPI ${MPI_C_VERSION}): mpirun -np N polmc run ...")
else()
  set(POLMC_HAVE_MPI OFF)
  message(STATUS "polmc: no MPI: a single process (the MPI tests are not registered)")
endif()

add_library(polmc_objects OBJECT ${POLMC_LIB_SOURCES} ${POLMC_OPENCL_SOURCES})
set_target_properties(polmc_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
                                               C_VISIBILITY_PRESET hidden)
target_include_directories(polmc_objects PUBLIC include host ${RANDOM123_INCLUDE_DIR})
target_compile_definitions(polmc_objects PUBLIC POLMC_VERSION="${PROJECT_VERSION}"
                                                POLMC_COMMIT="${POLMC_COMMIT}"
                                         PRIVATE POLMC_BUILDING_LIBRARY=1
                                                 CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(polmc_objects PUBLIC PkgConfig::CJSON PkgConfig::CAIRO OpenCL::OpenCL
                                           Threads::Threads m)
if(POLMC_HAVE_MPI)
  target_link_libraries(polmc_objects PUBLIC MPI::MPI_C)
  target_compile_definitions(polmc_objects PRIVATE POLMC_HAVE_MPI=1)
endif()

# the static library: the command line and the tests link it
add_library(libpolmc STATIC $<TARGET_OBJECTS:polmc_objects>)
set_target_properties(libpolmc PROPERTIES OUTPUT_NAME polmc)
target_link_libraries(libpolmc PUBLIC polmc_objects)
# the shared library: other programs (and the Python package)
add_library(libpolmc_shared SHARED $<TARGET_OBJECTS:polmc_objects>)
set_target_properties(libpolmc_shared PROPERTIES OUTPUT_NAME polmc)
if(NOT SKBUILD)   # in a wheel one file, libpolmc.so (wheels hold no symlinks)
  set_target_properties(libpolmc_shared PROPERTIES
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
endif()
target_link_libraries(libpolmc_shared PRIVATE PkgConfig::CJSON PkgConfig::CAIRO OpenCL::OpenCL
                                              Threads::Threads m)
if(POLMC_HAVE_MPI)
  target_link_libraries(libpolmc_shared PRIVATE MPI::MPI_C)
endif()

# ---- the command line: a client of libpolmc ------------------------------------
add_executable(polmc host/cli/main.c host/cli/args.c host/cli/cmd_check.c host/cli/cmd_analog.c)
target_link_libraries(polmc PRIVATE libpolmc)

# ---- installs ------------------------------------------------------------------
# Built by pip (scikit-build-core, python/pyproject.toml: SKBUILD is set): the
# shared library only, into the Python package's folder; otherwise the C
# library's own install, and the tests.
if(SKBUILD)
  install(TARGETS libpolmc_shared LIBRARY DESTINATION polmc)
else()
  include(cmake/install.cmake)

  # ---- tests -------------------------------------------------------------------
  enable_testing()
  add_subdirectory(tests)
endif()
