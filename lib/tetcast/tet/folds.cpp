#include <tetcast/tet/folds.h>

#include <algorithm>
#include <cstdint>

#include <tetcast/core/parallel.h>

namespace tetcast {

namespace {

constexpr std::int64_t kBlock = 1 << 14;

// `neighbor(t, k, n, kn)`: the tet n across face k of t and its corner kn opposite that face, or
// false on the boundary; `isFolded(t, k, n, kn)` decides a face. Each face is tested once, from
// its lower tet.
template <class Neighbor, class IsFolded>
FoldReport folds(std::int64_t nt, Neighbor&& neighbor, IsFolded&& isFolded, int threads,
                 std::vector<std::uint8_t>* faceBits) {
    // Fixed blocks: the per-face marks land in the tet of each block, counted per block, so a
    // mesh without folds (the usual case) needs no per-tet array at all.
    std::vector<std::size_t> blockFolds(std::size_t(blockCount(nt, kBlock)), 0);
    std::vector<std::uint8_t> folded;  // bit k: face k is folded, tested from its lower tet
    auto scan = [&](bool mark) {
        parallelForBlocks(
            nt, kBlock,
            [&](std::int64_t blk, std::int64_t tb, std::int64_t te) {
                if (mark && blockFolds[std::size_t(blk)] == 0) return;
                std::size_t c = 0;
                for (std::int64_t t = tb; t < te; ++t) {
                    std::uint8_t bits = 0;
                    for (int k = 0; k < 4; ++k) {
                        Index n = kNoIndex;
                        int kn = 0;
                        if (!neighbor(Index(t), k, n, kn) || n < Index(t)) continue;
                        if (isFolded(Index(t), k, n, kn)) bits |= std::uint8_t(1u << k);
                    }
                    if (mark)
                        folded[std::size_t(t)] = bits;
                    else
                        c += std::size_t(__builtin_popcount(bits));
                }
                if (!mark) blockFolds[std::size_t(blk)] = c;
            },
            threads);
    };
    scan(false);
    FoldReport r;
    for (std::size_t c : blockFolds) r.foldedFaces += c;
    if (faceBits) faceBits->clear();
    if (r.foldedFaces == 0) return r;
    // Folds are rare: mark them in a second pass (blocks without any are skipped).
    folded.assign(std::size_t(nt), 0);
    scan(true);
    // Mark the upper tet of each folded face too (serially: the marks are the result).
    std::vector<std::uint8_t> bits = folded;
    for (std::int64_t t = 0; t < nt; ++t)
        for (int k = 0; k < 4; ++k)
            if ((folded[std::size_t(t)] >> k) & 1u) {
                Index n = kNoIndex;
                int kn = 0;
                neighbor(Index(t), k, n, kn);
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

// The two exact tests of face k of t: t's own corner k and n's corner kn against the face.
auto exactTest(const TetMesh& mesh) {
    return [&mesh](Index t, int k, Index n, int kn) {
        const Vec3d* P = mesh.points.data();
        const Tet& q = mesh.tets[std::size_t(t)];
        const int* c = kTetFaceCorners[k];
        const Vec3d &A = P[q[std::size_t(c[0])]], &B = P[q[std::size_t(c[1])]],
                    &C = P[q[std::size_t(c[2])]];
        const int s = orient3dSign(A, B, C, P[q[std::size_t(k)]]);
        const int o = orient3dSign(A, B, C, P[mesh.tets[std::size_t(n)][std::size_t(kn)]]);
        return s != 0 && s == o;
    };
}

auto adjacencyNeighbor(const TetAdjacency& adj) {
    return [&adj](Index t, int k, Index& n, int& kn) {
        const std::uint32_t o = adj.across[std::size_t(t)][std::size_t(k)];
        if (o == TetAdjacency::kBoundary) return false;
        n = TetAdjacency::tetOf(o);
        kn = TetAdjacency::cornerOf(o);
        return true;
    };
}

}  // namespace

FoldReport findFolds(const TetMesh& mesh, const TetAdjacency& adj, int threads,
                     std::vector<std::uint8_t>* faceBits) {
    return folds(std::int64_t(mesh.tets.size()), adjacencyNeighbor(adj), exactTest(mesh), threads,
                 faceBits);
}

FoldReport findFolds(const TetMesh& mesh, const Topology& topo, int threads) {
    return folds(
        std::int64_t(mesh.tets.size()),
        [&](Index t, int k, Index& n, int& kn) {
            n = topo.tetNeighbors[std::size_t(t)][std::size_t(k)];
            if (n == kNoIndex) return false;
            const Index f = topo.tetFaces[std::size_t(t)][std::size_t(k)];
            kn = 0;
            while (kn < 3 && topo.tetFaces[std::size_t(n)][std::size_t(kn)] != f) ++kn;
            return true;
        },
        exactTest(mesh), threads, nullptr);
}

FoldReport findFoldsByOrientation(const TetAdjacency& adj, const std::uint8_t* orientation,
                                  int threads, std::vector<std::uint8_t>* faceBits) {
    return folds(
        std::int64_t(adj.across.size()), adjacencyNeighbor(adj),
        [orientation](Index t, int k, Index n, int kn) {
            const std::uint8_t a = orientation[std::size_t(t)], b = orientation[std::size_t(n)];
            // Opposite sides give the shared face opposite outward orders.
            return ((a | b) & kFoldFlatTet) == 0 && ((a >> k) & 1u) == ((b >> kn) & 1u);
        },
        threads, faceBits);
}

}  // namespace tetcast
