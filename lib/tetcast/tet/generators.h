#pragma once
/// @file generators.h
/// @brief Procedural tet grids for tests, examples and benchmarks (whole-mesh edits are in
/// mesh_ops.h, the Morton order in mesh_reorder.h).
#include <cstdint>
#include <functional>
#include <string>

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

/// A tetrahedralized ball: the (2n)^3 Kuhn grid of the cube [-1,1]^3, each vertex moved
/// radially so that the cube's shells become spheres (p -> p |p|_inf / |p|_2), then scaled by
/// `radius` and moved to `center`. Every tet stays positively oriented; the boundary vertices
/// lie on the sphere. @throws ValueError if n < 1 or too large, or radius <= 0.
TetMesh makeBall(int n, double radius = 1.0, const Vec3d& center = {0, 0, 0});

}  // namespace tetcast
