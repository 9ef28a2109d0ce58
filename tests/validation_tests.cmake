# Validation (issue 5): the analog estimator against the disk-averaged local
# estimate, and the stiff and extreme scenes.  The stiff tests run both
# engines; without an OpenCL device their OpenCL part is skipped and the test
# exits 77 (reported as skipped) after the reference part has passed.
polmc_test(test_analog)
set_tests_properties(test_analog PROPERTIES TIMEOUT 300)
