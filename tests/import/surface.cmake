# Tests of the surface importer, the TetGen bridge and `tetcast mesh2tet`.
if(NOT TARGET tetcast_surface OR NOT TARGET tetcast_tetgen)
    return()
endif()
tetcast_add_gtest(test_import_surface
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/surface_check_test.cpp
            ${CMAKE_CURRENT_LIST_DIR}/surface_reader_test.cpp
            ${CMAKE_CURRENT_LIST_DIR}/surface_repair_test.cpp
            ${CMAKE_CURRENT_LIST_DIR}/surface_tetgen_test.cpp
            ${CMAKE_CURRENT_LIST_DIR}/surface_tool_test.cpp
    LIBS tetcast_surface tetcast_tetgen tetcast_test_real_surfaces)
