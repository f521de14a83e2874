#pragma once
/// @file edge_collapse.h
/// @brief Decimation of a conforming lattice tet mesh by edge collapses onto existing vertices:
/// the anisotropic post-pass of vdb2tet's adaptive mode (long tets along a soft shell, one
/// voxel across it, where bisection's shape-regular tets stay at one voxel).
///
/// @code
///   tetcast::collapse::LatticeTets m{points, tets};      // integer points, positive tets
///   tetcast::collapse::Stats s = tetcast::collapse::collapseEdges(m, tetOk, cost, {});
/// @endcode
///
/// @details Collapsing a onto b (an edge ab) removes a and the tets round ab, and moves a to b
/// in the others. It is accepted only when every new tet is positively oriented (an exact
/// integer test) and passes `tetOk` (the tolerance at every lattice sample in it), and a is
/// interior or its boundary faces are coplanar, on one side, with b in their plane. The new
/// star's boundary is then the old one as a chain (a's boundary fan moved within its plane), so
/// positive tets tile exactly the old star: the covered region stays the same and the mesh stays
/// conforming. Vertices stay lattice points (they carry the samples). Rounds: each dirty vertex
/// (its star changed) gets its targets sorted by `cost`, the vertices are taken in cost order
/// into a set with tet-disjoint stars (serially: deterministic), the set's collapses are tested
/// in parallel and applied; the result is the same for any thread count.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace tetcast::collapse {

using Coord = std::array<std::int64_t, 3>;

/// Points (integer lattice coordinates) and tets (indices, positively oriented: orient3d of
/// corners 0..3 > 0 in the integer coordinates).
struct LatticeTets {
    std::vector<Coord> points;
    std::vector<std::array<std::uint32_t, 4>> tets;
};

struct Options {
    /// Rounds of independent collapses; the pass stops earlier when no vertex is dirty.
    int maxRounds = 400;
    /// Targets tried per vertex and round, cheapest first (at most 32).
    int maxTargets = 32;
    /// Work budget (vertex plans and tet tests; 0 = none): no round starts once it is spent.
    std::size_t maxWork = 0;
    int threads = 0;
};

struct Stats {
    std::size_t collapses = 0;
    std::size_t tetsBefore = 0;
    std::size_t tetsAfter = 0;
    int rounds = 0;
    std::size_t work = 0;      ///< Vertex plans and tet tests made.
    bool budgetSpent = false;  ///< Stopped by Options::maxWork, not for want of collapses.
};

/// Whether a candidate tet (corners in the mesh's coordinates, positively oriented) is good
/// enough: called concurrently.
using TetTest = std::function<bool(const std::array<Coord, 4>&)>;
/// Priority of collapsing vertex a onto b (lower first); called concurrently.
using CollapseCost = std::function<double(const Coord& a, const Coord& b)>;

/// Wide enough for exact orientations of any lattice tet.
__extension__ typedef __int128 Wide;

/// 6 x the signed volume, exactly.
Wide orient(const Coord& a, const Coord& b, const Coord& c, const Coord& d);

/// Collapses edges in place; unused points are dropped (tets reindexed, order kept).
Stats collapseEdges(LatticeTets& mesh, const TetTest& tetOk, const CollapseCost& cost,
                    const Options& options);

}  // namespace tetcast::collapse
