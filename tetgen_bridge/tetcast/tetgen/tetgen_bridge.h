#pragma once
/// @file tetgen_bridge.h
/// @brief The only door to TetGen 1.5: a closed surface in, a TetMesh out.
///
/// No TetGen type crosses this header. TetGen's errors (which crash Debian's 1.5.0 unless
/// handled) become ConversionError with the reason in words; TetGen's stdout chatter is
/// suppressed.
#include <cstdint>
#include <functional>
#include <vector>

#include <tetcast/tet/surface_mesh.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

struct TetgenOptions {
    /// Quality bound on the radius-edge ratio (TetGen -q), >= 1; 0 = no quality refinement.
    double radiusEdgeRatio = 0.0;
    /// Maximum tet volume (TetGen -a); 0 = none.
    double maxVolume = 0.0;
    /// Keep the input surface as the boundary (TetGen -Y); false lets TetGen split it.
    bool preserveSurface = false;
    /// Refinement callback: return true if the tet with these corners must be split. Called
    /// only while quality refinement runs (radiusEdgeRatio > 0). Must be thread-compatible:
    /// only one tetrahedralize call at a time uses it.
    std::function<bool(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d)> refine;
    /// Extra points to insert inside (TetGen -i), e.g. sample points of a field.
    std::vector<Vec3d> extraPoints;
};

/// Tetrahedralizes the region enclosed by a closed surface.
/// @throws ConversionError with TetGen's reason (self-intersection, too-close facets, ...) or
/// if TetGen produced no tets; ValueError for input TetGen cannot take (fewer than 4 points,
/// a flat input, indices out of range).
TetMesh tetrahedralize(const SurfaceMesh& surface, const TetgenOptions& options = {});

/// Delaunay tetrahedralization of a point cloud (convex hull), e.g. for benchmark grids.
/// @throws as tetrahedralize.
TetMesh tetrahedralizePoints(const std::vector<Vec3d>& points);

/// Ids (into `surface.triangles`, sorted, unique) of the triangles that intersect another
/// triangle of the surface, found with TetGen's -d; empty if the surface is free of
/// self-intersections. TetGen reports the faces involved, not which pairs meet.
/// @throws ValueError for input TetGen cannot take (as tetrahedralize); ConversionError if
/// TetGen fails.
std::vector<Index> findSelfIntersections(const SurfaceMesh& surface);

}  // namespace tetcast
