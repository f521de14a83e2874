# tetcast::core -- math, errors, parallelism, the tet grid, its topology and its files.
# tetcast::render -- camera, scene, transfer function, traversal, integrators, images.
# Neither links TetGen, OpenVDB or OpenMesh.
add_library(tetcast_core STATIC)
add_library(tetcast::core ALIAS tetcast_core)
set_target_properties(tetcast_core PROPERTIES EXPORT_NAME core OUTPUT_NAME tetcast_core)
target_include_directories(tetcast_core PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tetcast_core
    PUBLIC TBB::tbb Threads::Threads nlohmann_json::nlohmann_json
    PRIVATE ZLIB::ZLIB pugixml::pugixml Boost::headers $<BUILD_INTERFACE:tetcast_flags>)
configure_file(tetcast/core/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tetcast/core/version.h)

add_library(tetcast_render STATIC)
add_library(tetcast::render ALIAS tetcast_render)
set_target_properties(tetcast_render PROPERTIES EXPORT_NAME render OUTPUT_NAME tetcast_render)
target_link_libraries(tetcast_render
    PUBLIC tetcast_core
    PRIVATE OpenEXR::OpenEXR Imath::Imath PNG::PNG PkgConfig::CERF Boost::headers
            $<BUILD_INTERFACE:tetcast_flags>)

add_subdirectory(tetcast/core)
add_subdirectory(tetcast/tet)
add_subdirectory(tetcast/io)
add_subdirectory(tetcast/render)

# tetcast::mpi (distributed rendering) only where CMake finds MPI; everything else without it.
option(TETCAST_WITH_MPI "Build the MPI distributed renderer (tetcast::mpi)" ON)
if(TETCAST_WITH_MPI)
    find_package(MPI COMPONENTS CXX)
    if(MPI_CXX_FOUND)
        add_subdirectory(tetcast/mpi)
    else()
        message(STATUS "tetcast: MPI not found (Debian: libopenmpi-dev); no distributed render")
    endif()
endif()

include(GNUInstallDirs)
install(TARGETS tetcast_core tetcast_render EXPORT tetcastTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
# The public headers only: detail/ folders hold the internals (walk, SIMD lanes, exact
# predicates, segment weights), which may branch on the ISA and are never installed.
# tetcast::mpi's headers only where it is built (and installed: lib/tetcast/mpi/CMakeLists.txt).
if(TARGET tetcast_mpi)
    set(_tetcast_no_mpi_headers)
else()
    set(_tetcast_no_mpi_headers PATTERN "mpi" EXCLUDE)
endif()
install(DIRECTORY tetcast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h"
        PATTERN "detail" EXCLUDE ${_tetcast_no_mpi_headers})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/tetcast/core/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tetcast/core)
