tetcast_add_gtest(test_io SOURCES base64_test.cpp mesh_io_test.cpp vtk_files_test.cpp pvtu_test.cpp
    zlib_block_test.cpp LIBS tetcast_core ZLIB::ZLIB)
# The fuzz test replaces the global operator new with the fuzz harnesses' guard (to catch absurd
# allocations, under ASan too), so it is its own executable.
tetcast_add_gtest(test_io_fuzz SOURCES mesh_io_fuzz_test.cpp
    ${PROJECT_SOURCE_DIR}/fuzz/large_allocation_guard.cpp LIBS tetcast_core)
target_include_directories(test_io_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
target_compile_definitions(test_io_fuzz PRIVATE TETCAST_FUZZ_GUARD_ALWAYS)
