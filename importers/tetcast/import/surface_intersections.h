#pragma once
/// @file surface_intersections.h
/// @brief Exact self-intersection test of a triangle surface: a TriangleBvh finds the pairs
/// of triangles whose boxes touch, an exact test (orient3d in rational arithmetic when the
/// floating-point filter cannot decide) tells whether they meet anywhere but in the vertices
/// and edge they share.
/// @code
///   std::vector<tetcast::Index> bad = tetcast::findSelfIntersectingTriangles(surface);
/// @endcode
#include <array>
#include <vector>

#include <tetcast/tet/surface_mesh.h>

namespace tetcast {

/// Whether triangles (a0,a1,a2) and (b0,b1,b2) (vertex ids ia, ib into the same point set)
/// intersect other than in what they share: two triangles sharing an edge may only meet along
/// it, two sharing a vertex only in it, and disjoint ones not at all (touching counts).
/// Both triangles must be non-degenerate. Triangles on the same three vertices are not tested
/// (false): duplicates are checkSurface's to report.
bool trianglesIntersect(const std::vector<Vec3d>& points, const Triangle& a, const Triangle& b);

/// The triangles that intersect another triangle of the surface (sorted ids). Every triangle
/// must be non-degenerate (checkSurface tests that first); exactly coincident points with
/// other ids count as touching. Deterministic for any thread count.
std::vector<Index> findSelfIntersectingTriangles(const SurfaceMesh& surface, int threads = 0);

}  // namespace tetcast
