# One program, one file per subcommand; each file only parses options and calls the library.
add_executable(tetcast_tool
    main.cpp
    cmd_bench.cpp
    cmd_info.cpp
    cmd_partition.cpp
    cmd_render.cpp)
set_target_properties(tetcast_tool PROPERTIES OUTPUT_NAME tetcast)
target_link_libraries(tetcast_tool PRIVATE tetcast_render tetcast_core CLI11::CLI11 tetcast_flags)
if(TARGET tetcast_surface AND TARGET tetcast_tetgen)
    target_sources(tetcast_tool PRIVATE cmd_mesh2tet.cpp)
    target_link_libraries(tetcast_tool PRIVATE tetcast_surface tetcast_tetgen)
    target_compile_definitions(tetcast_tool PRIVATE TETCAST_HAVE_MESH2TET)
endif()
if(TARGET tetcast_vdb)
    target_sources(tetcast_tool PRIVATE cmd_vdb2tet.cpp)
    target_link_libraries(tetcast_tool PRIVATE tetcast_vdb)
    target_compile_definitions(tetcast_tool PRIVATE TETCAST_HAVE_VDB2TET)
endif()
if(TARGET tetcast_mpi)
    target_sources(tetcast_tool PRIVATE cmd_render_mpi.cpp)
    target_link_libraries(tetcast_tool PRIVATE tetcast_mpi)
    target_compile_definitions(tetcast_tool PRIVATE TETCAST_HAVE_MPI)
endif()
include(GNUInstallDirs)
install(TARGETS tetcast_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
