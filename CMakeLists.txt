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
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
find_package(OpenCL REQUIRED)

# ---- the core library: scene, reference engine, tallies, reports ----------
add_library(polmc_core STATIC
  host/scene.c
  host/scene_json.c
  host/tally.c
  host/batch.c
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
target_link_libraries(polmc_core PUBLIC PkgConfig::CJSON m)

# ---- OpenCL engine (kernels embedded at build time) -------------------------
# Defines the static library polmc_opencl (host/engine_opencl.c, host/cmd_check.c
# and the embedded kernels/).
include(cmake/opencl_engine.cmake)

# ---- the command line --------------------------------------------------------
add_executable(polmc host/main.c)
target_link_libraries(polmc PRIVATE polmc_core polmc_opencl)

# ---- tests ---------------------------------------------------------------------
enable_testing()
add_subdirectory(tests)
