add_library(polmc_opencl STATIC
  host/engine_opencl.c
  host/cmd_check.c
)
target_link_libraries(polmc_opencl PUBLIC polmc_core OpenCL::OpenCL)
