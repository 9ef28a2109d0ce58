# Coverage of the reported SEs (bench/coverage.sh is the full benchmark):
# 100 short runs of the paper's room (a = 0.6, detectors x0.3 and x0.5,
# E_pol, E_sca, Δ) against a longer one, the fraction within 2 SE
# and the SD of the z-scores in their chance bands (coverage_calibration.sh
# derives them: chance failure rate ≤ 1.2·10⁻⁴ for a normal z, ≤ 2·10⁻³ at
# the excess kurtosis measured).  Without an OpenCL device the runs are
# skipped (exit 77).
set(_cov ${CMAKE_CURRENT_LIST_DIR}/coverage_calibration.sh)
set(_cov_dir ${CMAKE_CURRENT_BINARY_DIR}/coverage_calibration)
# the aggregator (tests/lib/coverage_stats.awk) on a made-up input with a known answer
add_test(NAME coverage_stats_known COMMAND bash ${_cov} selftest)
# the runs and the check; it leaves the runs in ${_cov_dir} for the test below
add_test(NAME coverage_calibration COMMAND bash ${_cov} all $<TARGET_FILE:polmc> ${_cov_dir})
set_tests_properties(coverage_calibration PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
  FIXTURES_SETUP coverage_runs)
# 101 polmc processes: under ASan each starts PoCL slowly (900 s is a
# generous allowance, not a measured time)
if(POLMC_SANITIZE)
  set_tests_properties(coverage_calibration PROPERTIES TIMEOUT 900)
endif()
# the same runs with their SEs multiplied by 0.7 (understated by 30 %): the
# check must fail, and by the statistics: expect-fail passes only when the
# check ran to its end with pairs outside the bands (its exit 10); an error
# (a missing tool, a bad argument, missing or malformed runs) fails the
# test, and no runs skip it (77)
add_test(NAME coverage_calibration_se_x0.7 COMMAND bash ${_cov} expect-fail ${_cov_dir} 0.7)
set_tests_properties(coverage_calibration_se_x0.7 PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60
  FIXTURES_REQUIRED coverage_runs)
