# tetcast::tetgen -- the only code that includes tetgen.h (TetGen 1.5 is AGPL-3.0+).
add_library(tetcast_tetgen STATIC
    tetgen_bridge.cpp
    terminate_fix.cpp)
add_library(tetcast::tetgen ALIAS tetcast_tetgen)
set_target_properties(tetcast_tetgen PROPERTIES EXPORT_NAME tetgen OUTPUT_NAME tetcast_tetgen)
target_include_directories(tetcast_tetgen PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tetcast_tetgen PUBLIC tetcast_core PRIVATE TetGen::tet $<BUILD_INTERFACE:tetcast_flags>)
install(TARGETS tetcast_tetgen EXPORT tetcastTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY tetcast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
