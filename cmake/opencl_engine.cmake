# The OpenCL engine: host/engine_opencl.c (device selection, specialised
# kernel builds, launches, exact fixed-point tallies), host/cmd_check.c
# (`polmc check`) and the photon-history kernel kernels/polmc_history.cl,
# embedded at build time with the Random123 headers it includes (see
# cmake/embed_kernel.cmake).

set(POLMC_KERNEL_MAIN ${CMAKE_CURRENT_SOURCE_DIR}/kernels/polmc_history.cl)
set(POLMC_KERNEL_C ${CMAKE_CURRENT_BINARY_DIR}/polmc_kernel_source.c)
file(GLOB POLMC_R123_HEADERS ${RANDOM123_INCLUDE_DIR}/Random123/*.h
                             ${RANDOM123_INCLUDE_DIR}/Random123/features/*.h)
add_custom_command(
  OUTPUT ${POLMC_KERNEL_C}
  COMMAND ${CMAKE_COMMAND}
          -DINPUT=${POLMC_KERNEL_MAIN}
          -DOUTPUT=${POLMC_KERNEL_C}
          -DSYMBOL=polmc_kernel_source
          "-DINCLUDE_DIRS=${CMAKE_CURRENT_SOURCE_DIR}/kernels;${CMAKE_CURRENT_SOURCE_DIR}/include;${RANDOM123_INCLUDE_DIR}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernel.cmake
  DEPENDS ${POLMC_KERNEL_MAIN}
          ${CMAKE_CURRENT_SOURCE_DIR}/include/polmc/rng_layout.h
          ${CMAKE_CURRENT_SOURCE_DIR}/include/polmc/image_tail.h
          ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernel.cmake
          ${POLMC_R123_HEADERS}
  COMMENT "Embedding the OpenCL kernel"
  VERBATIM)

add_library(polmc_opencl STATIC
  host/engine_opencl.c
  host/cmd_check.c
  ${POLMC_KERNEL_C}
)
target_link_libraries(polmc_opencl PUBLIC polmc_core OpenCL::OpenCL)
# CL/cl.h: the OpenCL 1.2 API is all the engine uses.
target_compile_definitions(polmc_opencl PRIVATE CL_TARGET_OPENCL_VERSION=120)
