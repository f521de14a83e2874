# Hard-case stability suite (docs/numerics.md section 3): analytic or reference answers, every
# traversal method, no lost or NaN rays. Needs the TetGen bridge and the surface importer.
if(TARGET tetcast_tetgen AND TARGET tetcast_surface)
    tetcast_add_gtest(test_hard_cases
        SOURCES hard_cases_test.cpp reference.cpp
        LIBS tetcast_render tetcast_tetgen tetcast_surface tetcast_test_real_surfaces tetcast_core
             Boost::headers)
endif()
# The generator of degenerate configurations, every method against the reference.
if(TARGET tetcast_tetgen)
    tetcast_add_gtest(test_degenerate
        SOURCES degenerate_test.cpp degenerate_cases.cpp reference.cpp
        LIBS tetcast_render tetcast_tetgen tetcast_core Boost::headers)
endif()
