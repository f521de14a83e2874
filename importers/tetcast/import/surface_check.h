#pragma once
/// @file surface_check.h
/// @brief SurfaceCheck: can this triangle surface be tetrahedralized, and if not, why not.
///
/// TetGen crashes, aborts or silently returns nothing on many bad inputs, so a surface is
/// checked before it is handed over: closed, edge- and vertex-manifold, consistently
/// oriented, not flat, and free of self-intersections (exact tests on the pairs of triangles
/// a TriangleBvh finds close). repairSurface (surface_repair.h) fixes what can be fixed first.
/// @code
///   tetcast::SurfaceCheck c = tetcast::checkSurface(surface);
///   if (!c.ok()) std::puts(c.message().c_str());  // "not closed: 4 boundary edges (...)"
/// @endcode
#include <cstdint>
#include <string>
#include <vector>

#include <tetcast/tet/surface_mesh.h>

namespace tetcast {

struct SurfaceCheckOptions {
    /// Also look for self-intersecting triangles.
    bool selfIntersections = true;
    /// Threads for the self-intersection test (0 = all cores).
    int threads = 0;
    /// The ids to name points and triangles by in the messages (e.g. the file's, when the
    /// surface checked is a repaired one: RepairedSurface's origins); null = their own.
    const std::vector<Index>* pointNames = nullptr;
    const std::vector<Index>* triangleNames = nullptr;
};

/// What checkSurface found. Counts are of distinct elements.
struct SurfaceCheck {
    std::int64_t numPoints = 0;
    std::int64_t numTriangles = 0;
    /// Edges used by exactly one triangle (holes).
    std::int64_t numBoundaryEdges = 0;
    /// Edges used by more than two triangles.
    std::int64_t numNonManifoldEdges = 0;
    /// Vertices whose triangles form more than one fan (e.g. two cubes sharing a corner).
    std::int64_t numNonManifoldVertices = 0;
    /// Interior edges whose two triangles run along it in the same direction.
    std::int64_t numInconsistentEdges = 0;
    /// Triangles with a repeated or out-of-range vertex, or collinear corners.
    std::int64_t numDegenerateTriangles = 0;
    /// Triangles that repeat the vertex set of an earlier triangle.
    std::int64_t numDuplicateTriangles = 0;
    /// Points used by no triangle (harmless to TetGen, noted only).
    std::int64_t numUnusedPoints = 0;
    /// All points in one plane (or on a line), or fewer than 4 of them.
    bool flat = false;
    /// Whether the self-intersection test ran (it needs a surface that passed every other
    /// test).
    bool selfIntersectionsChecked = false;
    /// Ids of triangles that intersect another triangle (sorted).
    std::vector<Index> selfIntersectingTriangles;
    /// Signed enclosed volume by the divergence theorem; negative if wound inward.
    double enclosedVolume = 0;
    /// One sentence per problem found, in the order of the fields above; empty if the surface
    /// can be tetrahedralized.
    std::vector<std::string> problems;

    bool ok() const { return problems.empty(); }
    /// The problems joined with "; " (empty if ok()).
    std::string message() const;
};

/// Checks a surface for everything that stops TetGen. Never throws on bad geometry; the
/// findings are in the result (ids in the fields are the surface's own, in the messages
/// options.pointNames/triangleNames').
SurfaceCheck checkSurface(const SurfaceMesh& surface, const SurfaceCheckOptions& options = {});

/// Runs checkSurface and throws if it found a problem.
/// @param what names the surface in the message, e.g. its file path.
/// @throws ValueError "<what>: <problems>" if the surface cannot be tetrahedralized.
SurfaceCheck requireValidSurface(const SurfaceMesh& surface, const std::string& what,
                                 const SurfaceCheckOptions& options = {});

/// Whether triangle abc is degenerate for TetGen: twice its area at most 1e-12 times its
/// longest edge squared (collinear corners, or nearly), or not finite.
bool isDegenerateTriangle(const Vec3d& a, const Vec3d& b, const Vec3d& c);

/// Signed volume enclosed by the triangles (sum of (a . (b x c)) / 6), exact for a closed
/// surface wound counter-clockwise seen from outside.
double enclosedVolume(const SurfaceMesh& surface);

}  // namespace tetcast
