#pragma once
/// @file generators.h
/// @brief Procedural tet grids for tests, examples and benchmarks.
#include <cstdint>
#include <functional>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// How a cube of a box grid is split.
enum class CubeSplit {
    Five,  ///< 5 tets, alternating mirror image per cube so neighbours conform.
    Six,   ///< 6 Kuhn (Freudenthal) tets around the main diagonal.
};

/// A single positively oriented tet with corners (0,0,0), (1,0,0), (0,1,0), (0,0,1).
TetMesh makeSingleTet();

/// An nx*ny*nz grid of cubes over [lo, hi], each split into 5 or 6 tets; (nx+1)(ny+1)(nz+1)
/// vertices in x-fastest order. @throws ValueError if a count is < 1 or too large.
TetMesh makeBoxGrid(int nx, int ny, int nz, const Vec3d& lo, const Vec3d& hi,
                    CubeSplit split = CubeSplit::Six);

/// Adds a point field sampled from f(position).
void addPointField(TetMesh& mesh, const std::string& name,
                   const std::function<double(const Vec3d&)>& f);
/// Adds a cell field sampled from f(centroid).
void addCellField(TetMesh& mesh, const std::string& name,
                  const std::function<double(const Vec3d&)>& f);

/// Concatenates b into a (vertices re-indexed; fields with the same name and association
/// present in both are kept, others dropped).
void appendMesh(TetMesh& a, const TetMesh& b);

/// Translates every vertex.
void translateMesh(TetMesh& mesh, const Vec3d& offset);

}  // namespace tetcast
