# The OpenCL engine: host/engines/opencl/ (device selection, specialised
# kernel builds, launches, exact fixed-point tallies) and the photon-history
# kernel kernels/polmc_history.cl, embedded at build time with every header
# it includes (see cmake/embed_kernel.cmake).  Sets POLMC_OPENCL_SOURCES.

set(POLMC_KERNEL_MAIN ${CMAKE_CURRENT_SOURCE_DIR}/kernels/polmc_history.cl)
set(POLMC_KERNEL_C ${CMAKE_CURRENT_BINARY_DIR}/polmc_kernel_source.c)
# Every file the kernel can include: a change to any of them re-embeds it.
file(GLOB POLMC_KERNEL_DEPENDS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.cl
     ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.h
     ${CMAKE_CURRENT_SOURCE_DIR}/include/polmc/*.h
     ${RANDOM123_INCLUDE_DIR}/Random123/*.h
     ${RANDOM123_INCLUDE_DIR}/Random123/features/*.h)
add_custom_command(
  OUTPUT ${POLMC_KERNEL_C}
  COMMAND ${CMAKE_COMMAND}
          -DINPUT=${POLMC_KERNEL_MAIN}
          -DOUTPUT=${POLMC_KERNEL_C}
          -DSYMBOL=polmc_kernel_source
          "-DINCLUDE_DIRS=${CMAKE_CURRENT_SOURCE_DIR}/kernels;${CMAKE_CURRENT_SOURCE_DIR}/include;${RANDOM123_INCLUDE_DIR}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernel.cmake
  DEPENDS ${POLMC_KERNEL_DEPENDS}
          ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernel.cmake
  COMMENT "Embedding the OpenCL kernel"
  VERBATIM)

set(POLMC_OPENCL_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/host/engines/opencl/engine_opencl.c
  ${CMAKE_CURRENT_SOURCE_DIR}/host/engines/opencl/errors.c
  ${CMAKE_CURRENT_SOURCE_DIR}/host/engines/opencl/options.c
  ${CMAKE_CURRENT_SOURCE_DIR}/host/engines/opencl/devices.c
  ${CMAKE_CURRENT_SOURCE_DIR}/host/engines/opencl/kernel_scene.c
  ${CMAKE_CURRENT_SOURCE_DIR}/host/engines/opencl/exact_sums.c
  ${CMAKE_CURRENT_SOURCE_DIR}/host/engines/opencl/program.c
  ${CMAKE_CURRENT_SOURCE_DIR}/host/engines/opencl/launch.c
  ${CMAKE_CURRENT_SOURCE_DIR}/host/engines/opencl/state.c
  ${POLMC_KERNEL_C}
)
