# Examples.
#   minimal/       one heavily commented file, built here and run as a test.
#   find_package/  a standalone project that consumes an *installed* tetcast through
#                  find_package(tetcast); tests/install builds it against a fresh install.
add_executable(tetcast_example_minimal minimal/minimal.cpp)
target_link_libraries(tetcast_example_minimal PRIVATE tetcast::core tetcast_flags)
if(TETCAST_BUILD_TESTS)
    add_test(NAME example_minimal COMMAND tetcast_example_minimal)
    set_tests_properties(example_minimal PROPERTIES PASS_REGULAR_EXPRESSION "interpolation ok")
endif()
