#pragma once
/// @file mesh_ops.h
/// @brief Whole-mesh edits: concatenation and translation.
#include <tetcast/core/vec3.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// Concatenates b into a (vertices re-indexed; fields with the same name and association
/// present in both are kept, others dropped).
void appendMesh(TetMesh& a, const TetMesh& b);

/// Translates every vertex.
void translateMesh(TetMesh& mesh, const Vec3d& offset);

}  // namespace tetcast
