#pragma once
/// @file folds.h
/// @brief Folded grids: two tets on the same side of the face they share.
///
/// A conforming grid has its two tets of every interior face on opposite sides of it. Solver
/// output can hold folds instead (a tangled element that a reader made positive by swapping two
/// corners still overlaps its neighbours): harmless orientation flips are not folds, and a
/// validated mesh (all tets positive) can still have folds. The test is exact (orient3dSign);
/// a zero-volume tet on either side is not a fold (it has no side).
#include <cstddef>
#include <cstdint>
#include <vector>

#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/tet_mesh.h>
#include <tetcast/tet/topology.h>

namespace tetcast {

/// What findFolds found.
struct FoldReport {
    std::size_t foldedFaces = 0;      ///< interior faces whose two tets lie on the same side
    std::size_t foldedTets = 0;       ///< tets with at least one folded face
    std::vector<Index> foldedTetIds;  ///< the lowest of them, ascending (at most kListed)
    static constexpr std::size_t kListed = 16;
};

/// The folds of `mesh` with its adjacency (or topology); the same for any thread count.
/// `faceBits`, if given, receives one byte per tet: bit k set where face k is folded (on both
/// tets of the face).
FoldReport findFolds(const TetMesh& mesh, const TetAdjacency& adjacency, int threads = 0,
                     std::vector<std::uint8_t>* faceBits = nullptr);
FoldReport findFolds(const TetMesh& mesh, const Topology& topology, int threads = 0);

}  // namespace tetcast
