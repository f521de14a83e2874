#pragma once
/// @file surface_mesh.h
/// @brief SurfaceMesh: a closed triangle surface as flat arrays (the input of tetrahedralization).
#include <vector>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

struct SurfaceMesh {
    std::vector<Vec3d> points;
    /// Counter-clockwise seen from outside (outward normals).
    std::vector<Triangle> triangles;
};

}  // namespace tetcast
