# tetcast_test_support: helpers every test may use. Real surfaces come from CGAL's data set,
# which Debian ships in libcgal-demo (scripts/setup.sh installs it); the files the tests need
# are extracted from its tarball into the build tree at configure time. Without the package
# the tests that need them skip, naming it.
include(TetcastRealMeshes)
set(TETCAST_REAL_MESHES
    bull.off cheese.off cow.off elephant.off fandisk.off femur.off knot1.off open_cube.off
    pig.stl rotor.off sphere.off sphere.ply sphere.stl)
tetcast_real_meshes(_real_root ${TETCAST_REAL_MESHES})
if(_real_root)
    set(_real_dir ${_real_root}/data/meshes)
else()
    set(_real_dir "")
    message(STATUS "tetcast: ${TETCAST_CGAL_DATA} not found (Debian package libcgal-demo): "
                   "the tests on real surfaces will skip")
endif()

list(JOIN TETCAST_REAL_MESHES "," _real_names)
add_library(tetcast_test_support STATIC ${CMAKE_CURRENT_LIST_DIR}/real_meshes.cpp
    ${CMAKE_CURRENT_LIST_DIR}/run_command.cpp ${CMAKE_CURRENT_LIST_DIR}/test_dirs.cpp)
target_include_directories(tetcast_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(tetcast_test_support PRIVATE
    TETCAST_REAL_MESH_DIR="${_real_dir}"
    TETCAST_REAL_MESH_NAMES="${_real_names}")
target_link_libraries(tetcast_test_support PUBLIC GTest::gtest PRIVATE tetcast_flags)

# The real surfaces read once per test binary (real_surfaces.h), for the tests that link the
# OpenMesh reader.
if(TARGET tetcast_surface)
    add_library(tetcast_test_real_surfaces STATIC ${CMAKE_CURRENT_LIST_DIR}/real_surfaces.cpp)
    target_link_libraries(tetcast_test_real_surfaces PUBLIC tetcast_test_support tetcast_core
        PRIVATE tetcast_surface tetcast_flags)
endif()
