// Topology: unique faces from the adjacency.
//
// 1-3. buildAdjacency pairs every half-face (tet, corner) with the other half-face of its face,
//    or none on the boundary (face_matching.cpp: faces bucketed by their lowest vertex).
// 4. Number the faces in the order of their first half-face (tet order, then k), so a
//    space-filling order of the tets carries over to the faces.
// The result is identical for any thread count. Memory beyond the result: the adjacency
// (16 bytes per tet) and its build's scratch (16 bytes per tet).
#include <tetcast/tet/topology.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>

#include <tetcast/core/detail/huge_pages.h>
#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/tet/tet_adjacency.h>

#include <tetcast/tet/detail/sorted_faces.h>

namespace tetcast {

std::size_t Topology::memoryBytes() const {
    return faceVertices.capacity() * sizeof(Triangle) +
           faceTets.capacity() * sizeof(std::array<Index, 2>) +
           tetFaces.capacity() * sizeof(std::array<Index, 4>) +
           tetNeighbors.capacity() * sizeof(std::array<Index, 4>) +
           boundaryFaces.capacity() * sizeof(Index);
}

namespace {

// Fixed blocks (independent of the thread count) for counts and scans.
constexpr std::int64_t kBlock = 1 << 14;

}  // namespace

Topology buildTopology(const TetMesh& mesh, int threads) {
    // Steps 1-3: every half-face's partner (or none on the boundary).
    return buildTopology(mesh, buildAdjacency(mesh, threads), threads);
}

Topology buildTopology(const TetMesh& mesh, const TetAdjacency& adj, int threads) {
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    if (adj.across.size() != mesh.tets.size())
        fail<ValueError>("topology: the adjacency has ", adj.across.size(), " tets, the mesh ", nt);
    Topology topo;
    detail::allocateHuge(topo.tetNeighbors, std::size_t(nt), threads);
    parallelFor(
        0, nt, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t)
                for (int k = 0; k < 4; ++k) {
                    const std::uint32_t o = adj.across[std::size_t(t)][std::size_t(k)];
                    topo.tetNeighbors[std::size_t(t)][std::size_t(k)] =
                        o == TetAdjacency::kBoundary ? kNoIndex : TetAdjacency::tetOf(o);
                }
        },
        threads);

    // Step 4: a half-face owns its face if it comes before its partner (or has none).
    auto owns = [&](std::int64_t code) {
        const std::uint32_t o = adj.across[std::size_t(code / 4)][std::size_t(code % 4)];
        return o == TetAdjacency::kBoundary || std::int64_t(o) > code;
    };
    const std::int64_t nCodes = nt * 4;
    const std::vector<std::int64_t> blockFaces = blockOffsets(nCodes, kBlock, owns, threads);
    const std::int64_t nf = blockFaces.back();
    if (nf > kMaxElements)
        fail<ValueError>("topology: ", nf, " faces: more than a 32-bit index can address");

    detail::allocateHuge(topo.faceVertices, std::size_t(nf), threads);
    detail::allocateHuge(topo.faceTets, std::size_t(nf), threads);
    detail::allocateHuge(topo.tetFaces, std::size_t(nt), threads);
    parallelForBlocks(
        nCodes, kBlock,
        [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
            std::int64_t f = blockFaces[std::size_t(blk)];
            for (std::int64_t c = b; c < e; ++c) {
                if (!owns(c)) continue;
                const auto t = std::size_t(c / 4), k = std::size_t(c % 4);
                topo.faceVertices[std::size_t(f)] = detail::sortedFace(mesh.tets[t], int(k));
                topo.faceTets[std::size_t(f)] = {Index(t), topo.tetNeighbors[t][k]};
                topo.tetFaces[t][k] = Index(f);
                ++f;
            }
        },
        threads);
    // The second incidence of each interior face takes its owner's face id.
    parallelFor(
        0, nt, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t)
                for (std::int64_t k = 0; k < 4; ++k) {
                    const std::int64_t c = t * 4 + k;
                    if (owns(c)) continue;
                    const std::uint32_t o = adj.across[std::size_t(t)][std::size_t(k)];
                    topo.tetFaces[std::size_t(t)][std::size_t(k)] =
                        topo.tetFaces[std::size_t(TetAdjacency::tetOf(o))]
                                     [std::size_t(TetAdjacency::cornerOf(o))];
                }
        },
        threads);

    // Boundary faces, ascending: per-block counts, then a fill.
    const std::vector<std::int64_t> blockBoundary = blockOffsets(
        nf, kBlock, [&](std::int64_t f) { return topo.faceTets[std::size_t(f)][1] == kNoIndex; },
        threads);
    detail::allocateHuge(topo.boundaryFaces, std::size_t(blockBoundary.back()), threads);
    parallelForBlocks(
        nf, kBlock,
        [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
            std::int64_t out = blockBoundary[std::size_t(blk)];
            for (std::int64_t f = b; f < e; ++f)
                if (topo.faceTets[std::size_t(f)][1] == kNoIndex)
                    topo.boundaryFaces[std::size_t(out++)] = Index(f);
        },
        threads);
    return topo;
}

std::size_t countComponents(const TetMesh& mesh, const Topology& topo) {
    // Union-find over the interior faces, with path halving and union by index.
    const std::size_t nt = mesh.tets.size();
    if (topo.tetFaces.size() != nt)
        fail<ValueError>("components: topology has ", topo.tetFaces.size(), " tets, mesh has ", nt);
    std::vector<Index> parent(nt);
    std::iota(parent.begin(), parent.end(), Index(0));
    auto find = [&](Index x) {
        while (parent[std::size_t(x)] != x) {
            parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
            x = parent[std::size_t(x)];
        }
        return x;
    };
    std::size_t components = nt;
    for (const auto& ft : topo.faceTets) {
        if (ft[1] == kNoIndex) continue;
        Index a = find(ft[0]), b = find(ft[1]);
        if (a == b) continue;
        if (a < b) std::swap(a, b);
        parent[std::size_t(a)] = b;
        --components;
    }
    return components;
}

}  // namespace tetcast
