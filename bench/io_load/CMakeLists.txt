# bench_io_load: write a ~3.8M-tet box grid as .vtu (appended raw, appended zlib) and legacy
# binary .vtk, then time readMesh on each on 1 and 2 threads (medians of 5).
add_executable(bench_io_load io_load.cpp)
target_link_libraries(bench_io_load PRIVATE tetcast_bench_support tetcast_core tetcast_flags)
