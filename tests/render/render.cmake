tetcast_add_gtest(test_render
    SOURCES render_test.cpp reference.cpp
    LIBS tetcast_render tetcast_core Boost::headers)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hard.cmake)
    include(hard.cmake)
endif()
tetcast_add_gtest(test_exact_side
    SOURCES exact_side_test.cpp
    LIBS tetcast_render tetcast_core Boost::headers)
tetcast_add_gtest(test_lanes
    SOURCES lanes_test.cpp reference.cpp
    LIBS tetcast_render tetcast_core Boost::headers)
tetcast_add_gtest(test_fragments
    SOURCES fragment_test.cpp reference.cpp
    LIBS tetcast_render tetcast_core Boost::headers)
