tetcast_add_gtest(test_render
    SOURCES render_test.cpp reference.cpp
    LIBS tetcast_render tetcast_core Boost::headers)
