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
/// tets of the face); it is left empty when there are no folds.
FoldReport findFolds(const TetMesh& mesh, const TetAdjacency& adjacency, int threads = 0,
                     std::vector<std::uint8_t>* faceBits = nullptr);
FoldReport findFolds(const TetMesh& mesh, const Topology& topology, int threads = 0);

/// In a tet's orientation byte (tetOrientationBits): the tet has exactly zero volume.
inline constexpr std::uint8_t kFoldFlatTet = 1u << 4;

/// A tet's orientation byte from its exact orientation sign (orient3dSign of its corners in
/// order): bit k set where the ascending order of face k's vertex ids runs the same way round as
/// kTetFaceCorners[k] (the outward order of a positive tet), the other way for a negative tet;
/// kFoldFlatTet for a zero sign. Only the vertex ids are read. (The renderer's per-tet flags.)
inline std::uint8_t tetOrientationBits(const Tet& tet, int sign) {
    auto ascendingIsCycle = [](Index p, Index q, Index r) {
        if (p < q && p < r) return q < r;
        if (q < p && q < r) return r < p;
        return p < q;
    };
    std::uint8_t bits = sign == 0 ? kFoldFlatTet : 0;
    for (int k = 0; k < 4; ++k) {
        const int* c = kTetFaceCorners[k];
        const bool match = ascendingIsCycle(tet[std::size_t(c[0])], tet[std::size_t(c[1])],
                                            tet[std::size_t(c[2])]);
        if (match != (sign < 0)) bits |= std::uint8_t(1u << k);
    }
    return bits;
}

/// The same folds as findFolds, from the tets' orientation bytes (tetOrientationBits, one per
/// tet) and no geometry: a face of two non-flat tets is folded when both give it the same
/// outward order (its two exact tests are those signs up to the corners' permutation), a face
/// of a flat tet never. Equal to findFolds wherever orient3dSign's filter is exact (finite
/// coordinates, no overflow), which tests/tet/folds_test.cpp checks on random meshes.
FoldReport findFoldsByOrientation(const TetAdjacency& adjacency, const std::uint8_t* orientation,
                                  int threads = 0, std::vector<std::uint8_t>* faceBits = nullptr);

}  // namespace tetcast
