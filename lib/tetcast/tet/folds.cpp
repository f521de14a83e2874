#include <tetcast/tet/folds.h>

#include <algorithm>
#include <cstdint>

#include <tetcast/core/parallel.h>

namespace tetcast {

namespace {

// `neighbor(t, k, n, kn)`: the tet n across face k of t and its corner kn opposite that face, or
// false on the boundary. Each face is tested once, from its lower tet.
template <class Neighbor>
FoldReport folds(const TetMesh& mesh, Neighbor&& neighbor, int threads,
                 std::vector<std::uint8_t>* faceBits) {
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    std::vector<std::uint8_t> folded(std::size_t(nt), 0);  // bit k: face k is folded
    const Vec3d* P = mesh.points.data();
    parallelFor(
        0, nt, 1 << 12,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t) {
                const Tet& q = mesh.tets[std::size_t(t)];
                for (int k = 0; k < 4; ++k) {
                    Index n = kNoIndex;
                    int kn = 0;
                    if (!neighbor(Index(t), k, n, kn) || n < Index(t)) continue;
                    const int* c = kTetFaceCorners[k];
                    const Vec3d &A = P[q[std::size_t(c[0])]], &B = P[q[std::size_t(c[1])]],
                                &C = P[q[std::size_t(c[2])]];
                    const int s = orient3dSign(A, B, C, P[q[std::size_t(k)]]);
                    const int o =
                        orient3dSign(A, B, C, P[mesh.tets[std::size_t(n)][std::size_t(kn)]]);
                    if (s != 0 && s == o) folded[std::size_t(t)] |= std::uint8_t(1u << k);
                }
            }
        },
        threads);
    // Mark the upper tet of each folded face too (serially: the marks are the result).
    FoldReport r;
    std::vector<std::uint8_t> bits = folded;
    for (std::int64_t t = 0; t < nt; ++t)
        for (int k = 0; k < 4; ++k)
            if ((folded[std::size_t(t)] >> k) & 1u) {
                Index n = kNoIndex;
                int kn = 0;
                neighbor(Index(t), k, n, kn);
                ++r.foldedFaces;
                bits[std::size_t(n)] |= std::uint8_t(1u << kn);
            }
    for (std::int64_t t = 0; t < nt; ++t)
        if (bits[std::size_t(t)]) {
            ++r.foldedTets;
            if (r.foldedTetIds.size() < FoldReport::kListed) r.foldedTetIds.push_back(Index(t));
        }
    if (faceBits) *faceBits = std::move(bits);
    return r;
}

}  // namespace

FoldReport findFolds(const TetMesh& mesh, const TetAdjacency& adj, int threads,
                     std::vector<std::uint8_t>* faceBits) {
    return folds(
        mesh,
        [&](Index t, int k, Index& n, int& kn) {
            const std::uint32_t o = adj.across[std::size_t(t)][std::size_t(k)];
            if (o == TetAdjacency::kBoundary) return false;
            n = TetAdjacency::tetOf(o);
            kn = TetAdjacency::cornerOf(o);
            return true;
        },
        threads, faceBits);
}

FoldReport findFolds(const TetMesh& mesh, const Topology& topo, int threads) {
    return folds(
        mesh,
        [&](Index t, int k, Index& n, int& kn) {
            n = topo.tetNeighbors[std::size_t(t)][std::size_t(k)];
            if (n == kNoIndex) return false;
            const Index f = topo.tetFaces[std::size_t(t)][std::size_t(k)];
            kn = 0;
            while (kn < 3 && topo.tetFaces[std::size_t(n)][std::size_t(kn)] != f) ++kn;
            return true;
        },
        threads, nullptr);
}

}  // namespace tetcast
