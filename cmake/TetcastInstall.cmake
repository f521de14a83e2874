# Installs the libraries, headers, the tool and a package config, so that an outside project
# can write find_package(tetcast) and link tetcast::core, tetcast::render, ...
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(TETCAST_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/tetcast)
install(EXPORT tetcastTargets NAMESPACE tetcast:: DESTINATION ${TETCAST_CMAKE_DIR})
if(TARGET tetcast_mpi)
    set(TETCAST_WITH_MPI_COMPONENT ON)
else()
    set(TETCAST_WITH_MPI_COMPONENT OFF)
endif()
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/tetcastConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/tetcastConfig.cmake INSTALL_DESTINATION ${TETCAST_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tetcastConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tetcastConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/tetcastConfigVersion.cmake
        DESTINATION ${TETCAST_CMAKE_DIR})
