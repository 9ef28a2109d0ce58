# OpenCL engine tests (see cmake/opencl_engine.cmake)
