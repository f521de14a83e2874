# Benchmarks (never run as tests). Each subfolder is one benchmark program or script set.
# What the programs share: clocks and the median (support/bench_timing.h).
add_library(tetcast_bench_support INTERFACE)
target_include_directories(tetcast_bench_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
file(GLOB _bench_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${_bench_dirs})
    if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
        add_subdirectory(${dir})
    endif()
endforeach()
