# OpenVDB importer tests. Only vdb_import_test.cpp includes OpenVDB (it makes the input VDBs;
# bisection_mesh_test.cpp takes them from the example writer); the tool test drives the built
# `tetcast` through example-vdb and vdb2tet. Without TetGen the cells path is tested alone
# (vdb_import_test.cpp covers level sets and cutoffs, which need the surface boundary).
if(TARGET tetcast_vdb)
    if(TARGET tetcast_tetgen)
        tetcast_add_gtest(test_vdb_import SOURCES vdb_import_test.cpp
                          LIBS tetcast_vdb OpenVDB::openvdb)
    endif()
    tetcast_add_gtest(test_edge_collapse SOURCES edge_collapse_test.cpp LIBS tetcast_vdb)
    tetcast_add_gtest(test_bisection_mesh SOURCES bisection_mesh_test.cpp
                      LIBS tetcast_vdb nlohmann_json::nlohmann_json)
    if(TARGET tetcast_tool)
        tetcast_add_gtest(test_vdb_tool SOURCES vdb_tool_test.cpp
                          LIBS tetcast_vdb nlohmann_json::nlohmann_json)
        if(TARGET tetcast_tetgen)
            target_compile_definitions(test_vdb_tool PRIVATE TETCAST_TEST_HAVE_TETGEN)
        endif()
    endif()
endif()
