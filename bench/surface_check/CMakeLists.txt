# bench_surface_check: mesh2tet's surface checks on real surfaces, the exact self-intersection
# test over a TriangleBvh against TetGen's -d (what the check ran before), alternating.
if(TARGET tetcast_surface AND TARGET tetcast_tetgen)
    add_executable(bench_surface_check surface_check_bench.cpp)
    target_link_libraries(bench_surface_check PRIVATE tetcast_bench_support tetcast_surface tetcast_tetgen
                                                      tetcast_flags)
endif()
