# Examples.
#   minimal/       the tet grid and its topology: a point-location walk (tetcast::core).
#   render_exr/    the main use: make a grid, render it, write a float EXR (tetcast::render).
#   find_package/  a standalone project that consumes an *installed* tetcast through
#                  find_package(tetcast); tests/install builds it against a fresh install.
add_executable(tetcast_example_minimal minimal/minimal.cpp)
target_link_libraries(tetcast_example_minimal PRIVATE tetcast::core tetcast_flags)
if(TETCAST_BUILD_TESTS)
    add_test(NAME example_minimal COMMAND tetcast_example_minimal)
    set_tests_properties(example_minimal PROPERTIES PASS_REGULAR_EXPRESSION "interpolation ok")
endif()

add_executable(tetcast_example_render_exr render_exr/render_exr.cpp)
target_link_libraries(tetcast_example_render_exr PRIVATE tetcast::render tetcast_flags)
if(TETCAST_BUILD_TESTS)
    add_test(NAME example_render_exr COMMAND tetcast_example_render_exr
             ${CMAKE_CURRENT_BINARY_DIR}/render_exr.exr)
    set_tests_properties(example_render_exr PROPERTIES PASS_REGULAR_EXPRESSION "render ok")
endif()
