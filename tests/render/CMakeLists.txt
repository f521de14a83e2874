tetcast_add_gtest(test_integrator SOURCES integrator_test.cpp LIBS tetcast_render Boost::headers)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render.cmake)
    include(render.cmake)
endif()
