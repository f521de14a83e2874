# tetcast::vdb -- OpenVDB volumes to tet grids. Only vdb_volume.cpp includes OpenVDB (35-60 s a
# translation unit); the public headers do not, so OpenVDB stays a private dependency. The
# cells path (voxel split, bisection) needs no TetGen; the surface boundary
# (surface_region_mesh.cpp, with the lattice octree) is built only with the TetGen bridge.
# importers/CMakeLists.txt may include this file twice; define the target once.
if(NOT TETCAST_WITH_OPENVDB OR TARGET tetcast_vdb)
    return()
endif()
add_library(tetcast_vdb STATIC
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/bisection_mesh.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/edge_collapse.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/sample_error.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_header_check.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_tree_check.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_import.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_volume.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/voxel_split.cpp)
add_library(tetcast::vdb ALIAS tetcast_vdb)
set_target_properties(tetcast_vdb PROPERTIES EXPORT_NAME vdb OUTPUT_NAME tetcast_vdb)
target_include_directories(tetcast_vdb PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_LIST_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# tetcast_render for the transfer function the error can be measured after.
target_link_libraries(tetcast_vdb
    PUBLIC tetcast_core tetcast_render
    PRIVATE OpenVDB::openvdb $<BUILD_INTERFACE:tetcast_flags>)
set(_tetcast_vdb_headers
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/bisection_mesh.h
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/edge_collapse.h
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/lattice_region.h
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/sample_error.h
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_example.h
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_import.h
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_volume.h)
if(TARGET tetcast_tetgen)
    target_sources(tetcast_vdb PRIVATE
        ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/lattice_mesh.cpp
        ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/surface_region_mesh.cpp)
    target_link_libraries(tetcast_vdb PRIVATE tetcast_tetgen)
    target_compile_definitions(tetcast_vdb PRIVATE TETCAST_VDB_HAVE_TETGEN)
    list(APPEND _tetcast_vdb_headers ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/lattice_mesh.h)
endif()
include(GNUInstallDirs)
install(TARGETS tetcast_vdb EXPORT tetcastTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${_tetcast_vdb_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tetcast/import)
