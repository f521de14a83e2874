tetcast_add_gtest(test_tet
    SOURCES topology_test.cpp tet_adjacency_test.cpp validation_test.cpp generators_test.cpp mesh_stats_test.cpp
            info_command_test.cpp mesh_reorder_test.cpp validate_and_order_test.cpp cell_splitter_test.cpp field_selector_test.cpp folds_test.cpp
    LIBS tetcast_core nlohmann_json::nlohmann_json)
