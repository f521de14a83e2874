# bench_hex_read: reading an n^3 hex .vtu and .vts (split into tets on load) against the same
# grid already split into tets.
add_executable(bench_hex_read hex_read.cpp)
target_link_libraries(bench_hex_read PRIVATE tetcast_bench_support tetcast_core tetcast_flags)
