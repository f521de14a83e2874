# Tests of the surface importer, one executable per dependency, each built whenever its own
# dependency is: surface_core alone (checks, repairs, intersections on generated surfaces), the
# OpenMesh reader, the TetGen bridge, and both together (mesh2tet end to end and the tool).
if(NOT TARGET tetcast_surface_core)
    return()
endif()
set(_d ${CMAKE_CURRENT_LIST_DIR})
tetcast_add_gtest(test_import_surface_core
    SOURCES ${_d}/surface_check_test.cpp ${_d}/surface_repair_test.cpp LIBS tetcast_surface_core)
if(TARGET tetcast_surface)
    tetcast_add_gtest(test_import_surface_reader SOURCES ${_d}/surface_reader_test.cpp
        ${_d}/surface_real_test.cpp LIBS tetcast_surface tetcast_test_real_surfaces)
endif()
if(TARGET tetcast_tetgen)
    tetcast_add_gtest(test_import_surface_tetgen SOURCES ${_d}/surface_tetgen_test.cpp
        ${_d}/surface_to_tet_test.cpp LIBS tetcast_surface_core tetcast_tetgen)
endif()
if(TARGET tetcast_surface AND TARGET tetcast_tetgen)
    tetcast_add_gtest(test_import_mesh2tet SOURCES ${_d}/surface_mesh2tet_test.cpp
        ${_d}/surface_tool_test.cpp LIBS tetcast_surface tetcast_tetgen tetcast_test_real_surfaces)
endif()
