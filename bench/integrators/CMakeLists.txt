# bench_integrators: ns per segment and error against the reference for every integrator kind
# on random rays (smooth and spike transfer functions). Not a test.
add_executable(bench_integrators integrators_bench.cpp)
# The transfer functions come from the tests' support headers (tests/support).
target_include_directories(bench_integrators PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(bench_integrators PRIVATE tetcast_bench_support tetcast_render tetcast_flags)
