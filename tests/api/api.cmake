# The public C API (include/polmc/polmc.h) from an installed tree: a client
# built with pkg-config and with find_package(polmc) (tests/api/install.sh).
set(polmc_client_cflags "")
if(POLMC_SANITIZE)
  set(polmc_client_cflags "-fsanitize=address,undefined -fno-omit-frame-pointer")
endif()
add_test(NAME api_install
         COMMAND ${CMAKE_COMMAND} -E env "CLIENT_CFLAGS=${polmc_client_cflags}"
                 bash ${CMAKE_CURRENT_LIST_DIR}/install.sh ${PROJECT_BINARY_DIR}
                      ${PROJECT_SOURCE_DIR})
set_tests_properties(api_install PROPERTIES TIMEOUT 300)
