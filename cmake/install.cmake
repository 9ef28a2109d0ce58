# `cmake --install BUILD --prefix P`: libpolmc (shared and static), the public
# header polmc/polmc.h, a pkg-config file (pkg-config polmc) and a CMake
# package (find_package(polmc) gives the target polmc::polmc), and the CLI.
include(GNUInstallDirs)
install(TARGETS libpolmc_shared libpolmc
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS polmc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/polmc/polmc.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/polmc)

# What a static link needs besides libpolmc.a (the shared library carries its own).
set(POLMC_PC_PRIVATE "-lcjson -lcairo -lfontconfig -lOpenCL -lm -lpthread")
if(POLMC_HAVE_MPI)
  string(APPEND POLMC_PC_PRIVATE " -lmpi")
endif()
# The prefix is found from the .pc file's own place, so that an install with
# `cmake --install --prefix P` (or a copied tree) needs no reconfigure.
file(RELATIVE_PATH POLMC_PC_TO_PREFIX "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
configure_file(cmake/polmc.pc.in ${CMAKE_CURRENT_BINARY_DIR}/polmc.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/polmc.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/polmcConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/polmcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/polmc
  PATH_VARS CMAKE_INSTALL_INCLUDEDIR CMAKE_INSTALL_LIBDIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/polmcConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/polmcConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/polmcConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/polmc)
