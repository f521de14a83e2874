# tetcast::vdb -- OpenVDB volumes to tet grids. Only vdb_volume.cpp includes OpenVDB (35-60 s a
# translation unit); the public headers do not, so OpenVDB stays a private dependency.
# importers/CMakeLists.txt may include this file twice; define the target once.
if(NOT TETCAST_WITH_OPENVDB OR NOT TARGET tetcast_tetgen OR TARGET tetcast_vdb)
    return()
endif()
add_library(tetcast_vdb STATIC
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/bisection_mesh.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/lattice_mesh.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_header_check.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_import.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_volume.cpp)
add_library(tetcast::vdb ALIAS tetcast_vdb)
set_target_properties(tetcast_vdb PROPERTIES EXPORT_NAME vdb OUTPUT_NAME tetcast_vdb)
target_include_directories(tetcast_vdb PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_LIST_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tetcast_vdb
    PUBLIC tetcast_core tetcast_tetgen
    PRIVATE OpenVDB::openvdb $<BUILD_INTERFACE:tetcast_flags>)
include(GNUInstallDirs)
install(TARGETS tetcast_vdb EXPORT tetcastTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/bisection_mesh.h
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/lattice_mesh.h
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_example.h
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_import.h
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/vdb_volume.h
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tetcast/import)
