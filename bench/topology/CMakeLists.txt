# bench_topology: validation, adjacency and topology throughput and memory on generated box grids (not a test).
add_executable(bench_topology topology_bench.cpp)
target_link_libraries(bench_topology PRIVATE tetcast_bench_support tetcast_core tetcast_flags)
