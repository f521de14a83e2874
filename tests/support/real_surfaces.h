#pragma once
/// @file real_surfaces.h
/// @brief The real surfaces (real_meshes.h) read once per test binary: the first test that
/// asks for one reads it through readSurface, every later test in the same process gets the
/// same mesh. Tests copy it before changing it.
/// @code
///   TEST(Surface, Knot) {
///       TETCAST_REQUIRE_REAL_MESHES("knot1.off");
///       const SurfaceMesh& s = tetcast::test::realSurface("knot1.off");
///   }
/// @endcode
#include <string>

#include <support/real_meshes.h>
#include <tetcast/tet/surface_mesh.h>

namespace tetcast::test {

/// The surface `name`, read on first use. @throws what realMeshPath or readSurface throw (a
/// test must check first, with TETCAST_REQUIRE_REAL_MESHES).
const SurfaceMesh& realSurface(const std::string& name);

}  // namespace tetcast::test
