# bench_first_image: the steps of `tetcast render` one by one (read, validate + topology,
# reorder, renderer build, render, write), wall and CPU seconds and fresh pages of each (not a test).
add_executable(bench_first_image first_image_phases.cpp)
target_link_libraries(bench_first_image PRIVATE tetcast_render tetcast_core tetcast_flags)
