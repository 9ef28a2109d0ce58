# Validation (issue 5): the analog estimator against the disk-averaged local
# estimate, and the stiff and extreme scenes.  The stiff tests run both
# engines; without an OpenCL device their OpenCL part is skipped and the test
# exits 77 (reported as skipped) after the reference part has passed.
polmc_test(test_analog)
set_tests_properties(test_analog PROPERTIES TIMEOUT 300)
# the bounded local estimate near faces (host/near_wall.h): geometry, bias, variance
polmc_test(test_near_wall)
set_tests_properties(test_near_wall PROPERTIES TIMEOUT 300)

add_executable(test_stiff test_stiff.c)
target_link_libraries(test_stiff PRIVATE polmc_core polmc_opencl)
foreach(case grazing normal brewster ior reflectance a1_K10 tiny_source long_room thin_room detectors)
  add_test(NAME test_stiff_${case} COMMAND test_stiff ${case})
  set_tests_properties(test_stiff_${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()
