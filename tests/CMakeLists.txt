find_package(GTest REQUIRED CONFIG)
include(GoogleTest)

# Test helpers, and the real surfaces (from Debian's libcgal-demo) they find for the tests.
add_subdirectory(support)

# tetcast_add_gtest(<name> SOURCES ... LIBS ...): one GoogleTest executable, its tests
# discovered into ctest. Tests find the repo, temp folder and the tool through macros, the real
# meshes through tetcast_test_support (support/real_meshes.h).
function(tetcast_add_gtest name)
    cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_LIBS} tetcast_test_support GTest::gtest_main tetcast_flags)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
    target_compile_definitions(${name} PRIVATE
        TETCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        TETCAST_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
    if(TARGET tetcast_tool)
        target_compile_definitions(${name} PRIVATE TETCAST_TOOL="$<TARGET_FILE:tetcast_tool>")
        add_dependencies(${name} tetcast_tool)
    endif()
    file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

foreach(dir core tet io render import tools python install mpi)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
        add_subdirectory(${dir})
    endif()
endforeach()
