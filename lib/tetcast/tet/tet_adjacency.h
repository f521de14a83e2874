#pragma once
/// @file tet_adjacency.h
/// @brief Face adjacency of a TetMesh in 16 bytes per tet: what a walk through the tets needs,
/// without the per-face arrays of Topology.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// A half-face is a tet and one of its corners, coded t * 4 + k: the face opposite corner k.
struct TetAdjacency {
    static constexpr std::uint32_t kBoundary = 0xffffffffu;
    /// Most tets a half-face code can address (kBoundary stays free).
    static constexpr std::int64_t kMaxTets = (std::int64_t(1) << 30) - 1;

    /// across[t][k]: the half-face on the other side of half-face (t, k), or kBoundary.
    std::vector<std::array<std::uint32_t, 4>> across;
    std::size_t numFaces = 0;          ///< distinct faces
    std::size_t numBoundaryFaces = 0;  ///< faces with one tet

    static std::uint32_t code(Index t, int k) { return std::uint32_t(t) * 4u + std::uint32_t(k); }
    static Index tetOf(std::uint32_t h) { return Index(h >> 2); }
    /// tetOf, or kNoIndex for kBoundary.
    static Index tetOrNone(std::uint32_t h) { return h == kBoundary ? kNoIndex : tetOf(h); }
    static int cornerOf(std::uint32_t h) { return int(h & 3u); }
    /// The face's id: the lower code of its two half-faces (its only one on the boundary).
    /// Unique per face, below 4 * tets; the same whichever tet asks.
    std::uint32_t faceId(Index t, int k) const {
        const std::uint32_t h = code(t, k), o = across[std::size_t(t)][std::size_t(k)];
        return o < h ? o : h;  // kBoundary is never lower
    }
    std::size_t memoryBytes() const { return across.capacity() * sizeof(across[0]); }
};

/// Builds the adjacency. `threads` as in parallelFor; the result is the same for any thread
/// count. Memory beyond the result: 4 to 8 bytes per tet (the tet's id in the partitions of
/// its faces' lowest vertices) and under a byte per tet of counts. The lowest vertices are cut into
/// partitions of about `sliceHalfFaces` half-faces on average (0: a default that fits in the L2
/// cache), each matched on its own.
/// @throws ValueError naming the face and its tets if a face is shared by more than two tets,
/// naming the tet if a vertex id is out of range, or if the mesh has more than kMaxTets tets.
TetAdjacency buildAdjacency(const TetMesh& mesh, int threads = 0, std::int64_t sliceHalfFaces = 0);

}  // namespace tetcast
