# The Python package (python/, issue: polmc from Python): its pytest suite
# against this build's libpolmc.so and polmc, and `pip install ./python`
# into a fresh virtual environment.  Both skip (77) where python3 lacks
# numpy, pytest or scikit-build-core (.ci/install-deps.sh installs them).
# Not in the sanitizer build: a python3 that loads an ASan-built library
# without the ASan runtime first cannot run it (the C API's own tests,
# tests/api, run there).
if(POLMC_SANITIZE)
  return()
endif()
add_test(NAME python_package
         COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/run.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:libpolmc_shared> $<TARGET_FILE:polmc>)
set_tests_properties(python_package PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
add_test(NAME python_pip_install COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/pip_install.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(python_pip_install PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
# the example of docs/PYTHON.md (a sweep of a with its figure), small
add_test(NAME python_example
         COMMAND sh -c "python3 -c 'import numpy, matplotlib' 2>/dev/null || { echo 'SKIP: no numpy/matplotlib'; exit 77; }; cd \"$0\" && POLMC_LIBRARY=\"$1\" PYTHONPATH=\"$2/python\" python3 \"$2/docs/examples/sweep_specular_fraction.py\" --photons 2000 --out delta_vs_a.png && test -s delta_vs_a.png"
                 ${CMAKE_CURRENT_BINARY_DIR} $<TARGET_FILE:libpolmc_shared> ${PROJECT_SOURCE_DIR})
set_tests_properties(python_example PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
