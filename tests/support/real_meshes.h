#pragma once
/// @file real_meshes.h
/// @brief Real surfaces for the tests: CGAL's meshes from Debian's libcgal-demo, extracted
/// into the build tree at configure time (tests/support/CMakeLists.txt lists them).
///
/// A test that needs some starts with TETCAST_REQUIRE_REAL_MESHES, which skips it (naming the
/// package) when they were not extracted:
/// @code
///   TEST(Surface, Knot) {
///       TETCAST_REQUIRE_REAL_MESHES("knot1.off");
///       const SurfaceMesh s = readSurface(tetcast::test::realMeshPath("knot1.off"));
///   }
/// @endcode
#include <string>

#include <gtest/gtest.h>

namespace tetcast::test {

/// Whether `name` was extracted (and is one of the listed meshes).
bool haveRealMesh(const std::string& name);

/// The extracted file's path. @throws std::runtime_error if it is not there (a test must
/// check first, with TETCAST_REQUIRE_REAL_MESHES).
std::string realMeshPath(const std::string& name);

/// Why `name` is missing, for GTEST_SKIP: the package to install, or the list to add it to.
std::string realMeshMissing(const std::string& name);

}  // namespace tetcast::test

/// Skips the current test unless every named real mesh is available.
#define TETCAST_REQUIRE_REAL_MESHES(...)                        \
    for (const char* tetcast_real_mesh_ : {__VA_ARGS__})        \
        if (!::tetcast::test::haveRealMesh(tetcast_real_mesh_)) \
    GTEST_SKIP() << ::tetcast::test::realMeshMissing(tetcast_real_mesh_)
