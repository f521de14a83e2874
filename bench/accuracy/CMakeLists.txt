# bench_accuracy: time against error of every integrator and traversal method on smooth, spike,
# step, high/low extinction, cell-data and hard-case scenes (see run_accuracy.sh). Not a test.
if(TARGET tetcast_tetgen AND TARGET tetcast_surface)
    # The tests' brute-force reference renderer checks the exact images on a pixel subset.
    add_executable(bench_accuracy accuracy_bench.cpp ${PROJECT_SOURCE_DIR}/tests/render/reference.cpp)
    target_include_directories(bench_accuracy PRIVATE ${PROJECT_SOURCE_DIR}/tests)
    target_link_libraries(bench_accuracy PRIVATE tetcast_bench_support tetcast_render tetcast_tetgen
                                                 tetcast_surface tetcast_core Boost::headers tetcast_flags)
    # knot1.off from CGAL's data set (libcgal-demo); --meshes DIR overrides.
    include(TetcastRealMeshes)
    tetcast_real_meshes(_real_root knot1.off)
    target_compile_definitions(bench_accuracy PRIVATE TETCAST_REAL_MESH_ROOT="${_real_root}")
endif()
