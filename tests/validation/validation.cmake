# Validation tests (label validation), included from tests/CMakeLists.txt:
# Monte Carlo runs long enough to resolve a known answer or another
# estimator (the reference engine against METHOD §10, the polarization at
# the detectors, the stochastic image tail, the stopping rules, the analog
# estimator against the disk-averaged local estimate, the near-wall remedy)
# and the stiff and extreme scenes.  The stiff tests run both engines;
# without an OpenCL device their OpenCL part is skipped and the test exits
# 77 (reported as skipped) after the reference part has passed.
# the reference engine against the known answers of METHOD §10 (~70 checks
# within 4 SE on fixed seeds)
polmc_test(test_reference_physics)
# the polarization state at the detectors (METHOD §5.1), reference engine
polmc_test(test_stokes)
# the stochastic tail of the image series: its integer sampling, unbiased
# at fixed points and end to end, the engine's wiring
polmc_test(test_image_tail)
# the batch loop's stopping rules and convergence log: RSE ∝ N^-1/2,
# --target-rse, --time-limit
polmc_test(test_convergence)
polmc_test(test_analog)
# rough and polarizing diffuse rooms: local estimate against the analog walk (METHOD §3.4–3.5)
polmc_test(test_rough)
set_tests_properties(test_rough PROPERTIES TIMEOUT 300)
set_tests_properties(test_analog PROPERTIES TIMEOUT 300)
# the bounded local estimate near faces (host/physics/near_wall.h): geometry, bias, variance
polmc_test(test_near_wall)
set_tests_properties(test_near_wall PROPERTIES TIMEOUT 300)

add_executable(test_stiff ${CMAKE_CURRENT_LIST_DIR}/test_stiff.c)
target_link_libraries(test_stiff PRIVATE libpolmc)
target_include_directories(test_stiff PRIVATE ${POLMC_TEST_LIB})
foreach(case grazing normal brewster ior reflectance a1_K10 tiny_source long_room thin_room detectors rough)
  add_test(NAME test_stiff_${case} COMMAND test_stiff ${case})
  set_tests_properties(test_stiff_${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()

# polmc run --validate-analog: runs and agrees (exit 0), rejects bad input (exit 2)
set(_polmc $<TARGET_FILE:polmc>)
add_test(NAME cli_validate_analog
  COMMAND sh -c "d=$(mktemp -d) || exit 1; \
$0 run --validate-analog 0.05 --photons 300 --analog-photons 200000 --csv $d/a.csv > $d/out || exit 1; \
grep -q 'disk-avg local' $d/out && test $(wc -l < $d/a.csv) -eq 10; r=$?; rm -rf $d; exit $r" ${_polmc})
add_test(NAME cli_validate_analog_bad_input
  COMMAND sh -c "for a in '0' '-1' 'x' '0.11' '0.05 --engine opencl' '0.05 --bogus' '0.05 --photons 0' \
'0.05 --seed 1.5' '0.05 --seed 18446744073709551616' '0.05 --seed -1'; do \
$0 run --validate-analog $a --photons 10 >/dev/null 2>&1; r=$?; \
[ $r -eq 2 ] || { echo \"--validate-analog $a: exit $r, want 2\"; exit 1; }; done" ${_polmc})
# --validate-analog's --seed is an exact 64-bit integer too (2^53 + 1 is not rounded)
add_test(NAME cli_validate_analog_seed
  COMMAND sh -c "$0 run --validate-analog 0.05 --photons 10 --analog-photons 100 --seed 9007199254740993 \
| grep -q 'seed 9007199254740993,'" ${_polmc})
# rooms (sources[], photometric luminaires, obstacles), reference engine: point
# luminaires against the test's own bilinear I(C,γ) to 1e-9, the flux and the
# maintenance factors, exact box shadows, obstacle identities and the
# superposition of sources (30 checks within 4 SE on fixed seeds; ~30 s)
polmc_test(test_rooms)
# the same known answers (point luminaires, shadows, fluxes) through the
# OpenCL kernel, to the float kernel's 1e-5 (skipped without a device)
polmc_cl_test(test_rooms opencl)
# a zero-thickness panel lying on a room face (a black rug on a grey floor)
# is what the light meets: the obstacle wins the tie with the face
add_test(NAME test_rooms_panel_on_face COMMAND test_rooms panel_on_face)
