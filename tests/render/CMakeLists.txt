tetcast_add_gtest(test_integrator SOURCES integrator_test.cpp LIBS tetcast_render Boost::headers)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render.cmake)
    include(render.cmake)
endif()
tetcast_add_gtest(test_isa SOURCES isa_test.cpp reference.cpp
    LIBS tetcast_render tetcast_core Boost::headers)
tetcast_add_gtest(test_prepare_mesh SOURCES prepare_mesh_test.cpp LIBS tetcast_render tetcast_core)
