#pragma once
/// @file surface_repair.h
/// @brief repairSurface: the safe repairs of a triangle surface before it is checked and
/// tetrahedralized, what vtkCleanPolyData and vtkPolyDataNormals would do.
///
/// In order: exactly coincident points are merged; triangles that collapse to an edge or a
/// point (a repeated vertex) are dropped; a zero-area triangle with three distinct, collinear
/// corners is removed by splitting its neighbour across its longest edge at the middle corner
/// (the union of the two stays the same, so the surface stays closed); unused points are
/// dropped; each connected piece (triangles joined through edges shared by exactly two) is
/// wound consistently, and each closed piece outward (inward for a cavity, a piece inside an
/// odd number of others). Anything else (holes, non-manifold edges, self-intersections) is
/// left for checkSurface to refuse: it cannot be repaired without guessing.
/// @code
///   tetcast::RepairedSurface r = tetcast::repairSurface(surface);
///   for (const auto& note : r.report.notes) std::fprintf(stderr, "note: %s\n", note.c_str());
/// @endcode
#include <cstdint>
#include <string>
#include <vector>

#include <tetcast/tet/surface_mesh.h>

namespace tetcast {

/// What repairSurface did. Ids in the notes are the input's.
struct SurfaceRepairReport {
    std::int64_t mergedPoints = 0;        ///< Points merged into an exactly coincident one.
    std::int64_t collapsedTriangles = 0;  ///< Dropped: a repeated vertex (after merging).
    std::int64_t zeroAreaTriangles = 0;   ///< Removed by splitting their neighbour.
    std::int64_t unusedPoints = 0;        ///< Points no triangle uses, dropped.
    std::int64_t flippedTriangles = 0;    ///< Re-wound to agree with their piece.
    std::int64_t components = 0;          ///< Connected pieces.
    std::int64_t componentsTurned = 0;    ///< Closed pieces turned outward (or, cavities, in).
    /// One sentence per repair made; empty if the surface was left as it was.
    std::vector<std::string> notes;

    bool changed() const { return !notes.empty(); }
};

/// A repaired surface, with the input ids of its points and triangles (a triangle made by a
/// split carries the id of the triangle it was split from).
struct RepairedSurface {
    SurfaceMesh surface;
    std::vector<Index> pointOrigin;
    std::vector<Index> triangleOrigin;
    SurfaceRepairReport report;
};

/// Repairs what can be repaired safely (see the file comment). A surface with non-finite
/// points or out-of-range vertex ids is returned as it is, for checkSurface to refuse.
RepairedSurface repairSurface(const SurfaceMesh& surface);

}  // namespace tetcast
