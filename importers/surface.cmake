# tetcast::surface -- reads OFF/OBJ/PLY/STL surfaces through OpenMesh, generates and checks
# closed surfaces, repairs what can be repaired safely. OpenMesh stays private.
if(NOT TETCAST_WITH_OPENMESH OR TARGET tetcast_surface)
    return()
endif()
add_library(tetcast_surface STATIC
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/surface_check.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/surface_intersections.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/surface_repair.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/triangle_bvh.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/surface_header_check.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/surface_reader.cpp
    ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/surface_shapes.cpp)
add_library(tetcast::surface ALIAS tetcast_surface)
set_target_properties(tetcast_surface PROPERTIES EXPORT_NAME surface OUTPUT_NAME tetcast_surface)
target_include_directories(tetcast_surface PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_LIST_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tetcast_surface PUBLIC tetcast_core
    PRIVATE OpenMeshCore $<BUILD_INTERFACE:tetcast_flags>)
if(TARGET tetcast_tetgen)
    # The mesh2tet conversion (surface_to_tet.h) needs TetGen.
    target_sources(tetcast_surface PRIVATE ${CMAKE_CURRENT_LIST_DIR}/tetcast/import/surface_to_tet.cpp)
    target_link_libraries(tetcast_surface PRIVATE tetcast_tetgen)
    target_compile_definitions(tetcast_surface PRIVATE TETCAST_SURFACE_HAVE_TETGEN)
endif()
include(GNUInstallDirs)
install(TARGETS tetcast_surface EXPORT tetcastTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_LIST_DIR}/tetcast/import DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tetcast
        FILES_MATCHING PATTERN "surface_*.h" PATTERN "triangle_bvh.h")
# Instantiating OpenMesh's property containers for double points trips a false
# -Wmaybe-uninitialized inside libstdc++ at -O3.
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/tetcast/import/surface_reader.cpp
    PROPERTIES COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
