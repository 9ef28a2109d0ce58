# Unit tests (label unit): host code, one test file per module, no OpenCL
# device and no polmc process, each short (the Monte Carlo heavy
# tests of host modules are in validation/).  Included from
# tests/CMakeLists.txt.
polmc_test(test_rng)
polmc_test(test_mueller)
polmc_test(test_scene_json)
polmc_test(test_images)
polmc_test(test_batch)
polmc_test(test_checks)
# the high-score tail: bins at their edges, a-priori thresholds (METHOD §8.4)
polmc_test(test_tail)
polmc_test(test_jones)
polmc_test(test_metals)
# rough (GGX) and polarizing diffuse pBRDFs against Jones calculus, reciprocity, furnace (METHOD §3.4–3.5)
polmc_test(test_microfacet)
# calculation grids: generation, bad grids, summaries, --target-delta-se
polmc_test(test_grids)
# the human table for values of any magnitude (columns never touch, blocks line up)
polmc_test(test_table)
set_tests_properties(test_grids PROPERTIES TIMEOUT 300)
# photometric files: IES and EULUMDAT symmetries, flux, sampling, bad files, the examples
polmc_test(test_photometry)
target_compile_definitions(test_photometry PRIVATE POLMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The repository explains itself: docs/METHOD.md exists with §1–§10, and no
# file points to documents outside the clone
add_test(NAME docs_check COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/docs_check.sh ${PROJECT_SOURCE_DIR})
