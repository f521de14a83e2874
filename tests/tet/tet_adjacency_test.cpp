#include <tetcast/tet/tet_adjacency.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <tetcast/core/error.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/topology.h>

#include "tet/tet_test_util.h"

namespace tetcast {
namespace {

using ::testing::HasSubstr;

// The adjacency says what the topology says: neighbours, the neighbour's corner of the same
// face, face and boundary counts; and a half-face's partner points back.
void expectMatchesTopology(const TetMesh& m, const TetAdjacency& adj) {
    const Topology topo = buildTopology(m, 1);
    ASSERT_EQ(adj.across.size(), m.numTets());
    EXPECT_EQ(adj.numFaces, topo.numFaces());
    EXPECT_EQ(adj.numBoundaryFaces, topo.boundaryFaces.size());
    for (std::size_t t = 0; t < m.numTets(); ++t)
        for (int k = 0; k < 4; ++k) {
            const std::uint32_t o = adj.across[t][std::size_t(k)];
            const Index nb = topo.tetNeighbors[t][std::size_t(k)];
            if (nb == kNoIndex) {
                EXPECT_EQ(o, TetAdjacency::kBoundary) << t << " " << k;
                EXPECT_EQ(adj.faceId(Index(t), k), TetAdjacency::code(Index(t), k));
                continue;
            }
            ASSERT_NE(o, TetAdjacency::kBoundary) << t << " " << k;
            EXPECT_EQ(TetAdjacency::tetOf(o), nb);
            const int ok = TetAdjacency::cornerOf(o);
            EXPECT_EQ(topo.tetFaces[std::size_t(nb)][std::size_t(ok)],
                      topo.tetFaces[t][std::size_t(k)]);
            EXPECT_EQ(adj.across[std::size_t(nb)][std::size_t(ok)],
                      TetAdjacency::code(Index(t), k));
            // Independently of the topology: both half-faces have the same three vertices.
            auto corners = [&](std::size_t tet, int c) {
                Triangle f{m.tets[tet][std::size_t(kTetFaceCorners[c][0])],
                           m.tets[tet][std::size_t(kTetFaceCorners[c][1])],
                           m.tets[tet][std::size_t(kTetFaceCorners[c][2])]};
                std::sort(f.begin(), f.end());
                return f;
            };
            EXPECT_EQ(corners(t, k), corners(std::size_t(nb), ok));
            EXPECT_EQ(adj.faceId(Index(t), k), adj.faceId(nb, ok));
        }
}

TEST(TetAdjacency, MatchesTopologyOnGrids) {
    for (CubeSplit split : {CubeSplit::Five, CubeSplit::Six}) {
        const TetMesh m = makeBoxGrid(5, 4, 3, {0, 0, 0}, {1, 1, 1}, split);
        expectMatchesTopology(m, buildAdjacency(m));
    }
}

TEST(TetAdjacency, SlicesAndThreadsGiveTheSameResult) {
    // Shuffled vertex ids and tet order, so slices cut through every part of the mesh.
    TetMesh m = makeBoxGrid(7, 6, 5, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    test::shuffleTets(m, 2017);
    std::vector<Index> perm(m.points.size());
    std::iota(perm.begin(), perm.end(), Index(0));
    std::shuffle(perm.begin(), perm.end(), std::mt19937(7));
    std::vector<Vec3d> points(m.points.size());
    for (std::size_t v = 0; v < perm.size(); ++v) points[std::size_t(perm[v])] = m.points[v];
    m.points = points;
    for (Tet& t : m.tets)
        for (Index& v : t) v = perm[std::size_t(v)];
    const TetAdjacency ref = buildAdjacency(m, 1);
    expectMatchesTopology(m, ref);
    for (std::int64_t slice : {1, 7, 64, 1000})
        for (int threads : {1, 2, 3}) {
            const TetAdjacency a = buildAdjacency(m, threads, slice);
            EXPECT_EQ(a.across, ref.across) << slice << " " << threads;
            EXPECT_EQ(a.numFaces, ref.numFaces);
            EXPECT_EQ(a.numBoundaryFaces, ref.numBoundaryFaces);
        }
}

TEST(TetAdjacency, FaceSharedByThreeTetsNamesFaceAndTets) {
    TetMesh m;
    m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}, {1, 1, 1}};
    m.tets = {{0, 1, 2, 3}, {0, 1, 2, 4}, {0, 1, 2, 5}};
    for (std::int64_t slice : {0, 1}) {
        try {
            buildAdjacency(m, 2, slice);
            FAIL() << "expected an error";
        } catch (const ValueError& e) {
            EXPECT_THAT(e.what(), HasSubstr("face (0, 1, 2) is shared by 3 tets (0, 1, 2)"));
        }
    }
}

TEST(TetAdjacency, VertexOutOfRangeIsAnError) {
    TetMesh m;
    m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    m.tets = {{0, 1, 2, 3}, {0, 1, 2, 9}};
    try {
        buildAdjacency(m);
        FAIL() << "expected an error";
    } catch (const ValueError& e) {
        EXPECT_THAT(e.what(), HasSubstr("tet 1 has vertex 9 out of range [0, 4)"));
    }
}

// Several blocks of tets and many partitions, checked against a map of the sorted faces.
TEST(TetAdjacency, LargeShuffledMeshMatchesAFaceMap) {
    TetMesh m = makeBoxGrid(26, 24, 22, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    test::shuffleTets(m, 31);
    ASSERT_GT(m.numTets(), std::size_t(1) << 16);
    std::map<Triangle, std::vector<std::uint32_t>> faces;
    for (std::size_t t = 0; t < m.numTets(); ++t)
        for (int k = 0; k < 4; ++k) {
            Triangle f{m.tets[t][std::size_t(kTetFaceCorners[k][0])],
                       m.tets[t][std::size_t(kTetFaceCorners[k][1])],
                       m.tets[t][std::size_t(kTetFaceCorners[k][2])]};
            std::sort(f.begin(), f.end());
            faces[f].push_back(TetAdjacency::code(Index(t), k));
        }
    const TetAdjacency ref = buildAdjacency(m, 1);
    std::size_t boundary = 0;
    for (const auto& [f, codes] : faces) {
        ASSERT_LE(codes.size(), 2u);
        const std::uint32_t c0 = codes[0];
        if (codes.size() == 1) {
            ++boundary;
            EXPECT_EQ(ref.across[c0 >> 2][c0 & 3u], TetAdjacency::kBoundary);
        } else {
            EXPECT_EQ(ref.across[c0 >> 2][c0 & 3u], codes[1]);
            EXPECT_EQ(ref.across[codes[1] >> 2][codes[1] & 3u], c0);
        }
    }
    EXPECT_EQ(ref.numFaces, faces.size());
    EXPECT_EQ(ref.numBoundaryFaces, boundary);
    for (std::int64_t partition : {0, 100, 5000})
        for (int threads : {2, 3})
            EXPECT_EQ(buildAdjacency(m, threads, partition).across, ref.across)
                << partition << " " << threads;
}

TEST(TetAdjacency, EmptyMesh) {
    const TetAdjacency a = buildAdjacency(TetMesh{});
    EXPECT_TRUE(a.across.empty());
    EXPECT_EQ(a.numFaces, 0u);
}

}  // namespace
}  // namespace tetcast
