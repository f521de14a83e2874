tetcast_add_gtest(test_io SOURCES base64_test.cpp mesh_io_test.cpp vtk_files_test.cpp pvtu_test.cpp
    zlib_block_test.cpp LIBS tetcast_core ZLIB::ZLIB)
# The fuzz test replaces the global operator new (to catch absurd allocations), so it is its
# own executable.
tetcast_add_gtest(test_io_fuzz SOURCES mesh_io_fuzz_test.cpp LIBS tetcast_core)
