# bench_paper: the measurements of Kim 2017 (figures 1 and 3, memory, thread scaling) on
# generated Delaunay grids; run.sh drives it, plot.py draws docs/paper/*.png (not a test).
if(TARGET tetcast_tetgen)
    add_executable(bench_paper paper_bench.cpp)
    target_link_libraries(bench_paper PRIVATE tetcast_bench_support tetcast_render tetcast_tetgen
                                              tetcast_core CLI11::CLI11 tetcast_flags)
endif()
