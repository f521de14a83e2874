# Surfaces, in two targets that follow the adapter boundary:
# tetcast::surface_core -- no third-party mesh library: closed-surface checks (self-intersections
#   through a triangle BVH), generated shapes, safe repairs; with the TetGen bridge also the
#   mesh2tet conversion (surface_to_tet.h). The TetGen switch removes only that conversion.
# tetcast::surface -- the OpenMesh adapter: reads OFF/OBJ/PLY/STL after a bounded header check.
#   OpenMesh stays private; the OpenMesh switch removes only this target.
# importers/CMakeLists.txt may include this file twice; define the targets once.
if(TARGET tetcast_surface_core)
    return()
endif()
include(GNUInstallDirs)
set(_import ${CMAKE_CURRENT_LIST_DIR}/tetcast/import)

add_library(tetcast_surface_core STATIC
    ${_import}/surface_check.cpp
    ${_import}/surface_intersections.cpp
    ${_import}/surface_repair.cpp
    ${_import}/surface_shapes.cpp
    ${_import}/triangle_bvh.cpp)
add_library(tetcast::surface_core ALIAS tetcast_surface_core)
set_target_properties(tetcast_surface_core PROPERTIES EXPORT_NAME surface_core
    OUTPUT_NAME tetcast_surface_core)
target_include_directories(tetcast_surface_core PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_LIST_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tetcast_surface_core PUBLIC tetcast_core PRIVATE $<BUILD_INTERFACE:tetcast_flags>)
set(_tetcast_surface_headers
    ${_import}/surface_check.h ${_import}/surface_intersections.h ${_import}/surface_repair.h
    ${_import}/surface_shapes.h ${_import}/triangle_bvh.h)
if(TARGET tetcast_tetgen)
    target_sources(tetcast_surface_core PRIVATE ${_import}/surface_to_tet.cpp)
    target_link_libraries(tetcast_surface_core PRIVATE tetcast_tetgen)
    list(APPEND _tetcast_surface_headers ${_import}/surface_to_tet.h)
endif()
install(TARGETS tetcast_surface_core EXPORT tetcastTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

if(TETCAST_WITH_OPENMESH)
    add_library(tetcast_surface STATIC ${_import}/surface_header_check.cpp ${_import}/surface_reader.cpp)
    add_library(tetcast::surface ALIAS tetcast_surface)
    set_target_properties(tetcast_surface PROPERTIES EXPORT_NAME surface OUTPUT_NAME tetcast_surface)
    target_link_libraries(tetcast_surface PUBLIC tetcast_surface_core
        PRIVATE OpenMeshCore $<BUILD_INTERFACE:tetcast_flags>)
    install(TARGETS tetcast_surface EXPORT tetcastTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
    list(APPEND _tetcast_surface_headers ${_import}/surface_header_check.h ${_import}/surface_reader.h)
    # Instantiating OpenMesh's property containers for double points trips a false
    # -Wmaybe-uninitialized inside libstdc++ at -O3.
    set_source_files_properties(${_import}/surface_reader.cpp
        PROPERTIES COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()
install(FILES ${_tetcast_surface_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tetcast/import)
