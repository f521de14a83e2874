#include <tetcast/tet/topology.h>

#include <algorithm>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <tetcast/core/error.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_ops.h>

#include "tet/tet_test_util.h"

namespace tetcast {
namespace {

using ::testing::HasSubstr;

// Every invariant the header promises, checked against the mesh itself.
void expectConsistent(const TetMesh& m, const Topology& topo) {
    ASSERT_EQ(topo.tetFaces.size(), m.numTets());
    ASSERT_EQ(topo.tetNeighbors.size(), m.numTets());
    ASSERT_EQ(topo.faceTets.size(), topo.numFaces());
    std::vector<int> uses(topo.numFaces(), 0);
    for (std::size_t t = 0; t < m.numTets(); ++t)
        for (int k = 0; k < 4; ++k) {
            const Index f = topo.tetFaces[t][std::size_t(k)];
            ASSERT_GE(f, 0);
            ASSERT_LT(std::size_t(f), topo.numFaces());
            ++uses[std::size_t(f)];
            // The face's vertices are this tet's corners other than k, ascending.
            Triangle expect{m.tets[t][std::size_t(kTetFaceCorners[k][0])],
                            m.tets[t][std::size_t(kTetFaceCorners[k][1])],
                            m.tets[t][std::size_t(kTetFaceCorners[k][2])]};
            std::sort(expect.begin(), expect.end());
            EXPECT_EQ(topo.faceVertices[std::size_t(f)], expect) << "tet " << t << " face " << k;
            const auto& ft = topo.faceTets[std::size_t(f)];
            const Index u = topo.tetNeighbors[t][std::size_t(k)];
            if (u == kNoIndex) {
                EXPECT_EQ(ft[0], Index(t));
                EXPECT_EQ(ft[1], kNoIndex);
            } else {
                // Symmetric: u sees t across the same face.
                EXPECT_TRUE((ft[0] == Index(t) && ft[1] == u) || (ft[0] == u && ft[1] == Index(t)));
                const auto& uf = topo.tetFaces[std::size_t(u)];
                const auto pos = std::find(uf.begin(), uf.end(), f) - uf.begin();
                ASSERT_LT(pos, 4);
                EXPECT_EQ(topo.tetNeighbors[std::size_t(u)][std::size_t(pos)], Index(t));
            }
        }
    std::vector<Index> boundary;
    for (std::size_t f = 0; f < topo.numFaces(); ++f) {
        EXPECT_EQ(uses[f], topo.faceTets[f][1] == kNoIndex ? 1 : 2) << "face " << f;
        if (topo.faceTets[f][1] == kNoIndex) boundary.push_back(Index(f));
        // Face ids follow the first tet that uses them.
        if (f > 0) {
            EXPECT_LE(topo.faceTets[f - 1][0], topo.faceTets[f][0]);
        }
        if (topo.faceTets[f][1] != kNoIndex) {
            EXPECT_LT(topo.faceTets[f][0], topo.faceTets[f][1]);
        }
    }
    EXPECT_EQ(topo.boundaryFaces, boundary);
}

TEST(Topology, SingleTet) {
    const TetMesh m = makeSingleTet();
    const Topology topo = buildTopology(m);
    expectConsistent(m, topo);
    EXPECT_EQ(topo.numFaces(), 4u);
    EXPECT_EQ(topo.boundaryFaces.size(), 4u);
    EXPECT_EQ(countComponents(m, topo), 1u);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(topo.tetFaces[0][std::size_t(k)], k);
}

TEST(Topology, CubeSplitFive) {
    const TetMesh m = test::cubeFive();
    ASSERT_EQ(m.numTets(), 5u);
    const Topology topo = buildTopology(m);
    expectConsistent(m, topo);
    // A central tet with four interior faces, four corner tets with three boundary faces each.
    EXPECT_EQ(topo.numFaces(), 16u);
    EXPECT_EQ(topo.boundaryFaces.size(), 12u);
    int central = 0;
    for (const auto& nb : topo.tetNeighbors)
        central += std::count(nb.begin(), nb.end(), kNoIndex) == 0;
    EXPECT_EQ(central, 1);
}

TEST(Topology, CubeSplitSix) {
    const TetMesh m = test::cubeSix();
    const Topology topo = buildTopology(m);
    expectConsistent(m, topo);
    EXPECT_EQ(topo.numFaces(), 18u);
    EXPECT_EQ(topo.boundaryFaces.size(), 12u);
    // Every Kuhn tet has two boundary faces and two interior ones (around the diagonal).
    for (const auto& nb : topo.tetNeighbors)
        EXPECT_EQ(std::count(nb.begin(), nb.end(), kNoIndex), 2);
}

TEST(Topology, GridFaceCountsAreAnalytic) {
    for (auto split : {CubeSplit::Five, CubeSplit::Six}) {
        const int per = split == CubeSplit::Five ? 5 : 6;
        for (auto [nx, ny, nz] : {std::array<int, 3>{4, 4, 4}, {3, 5, 2}, {7, 1, 1}}) {
            const TetMesh m = makeBoxGrid(nx, ny, nz, {0, 0, 0}, {1, 2, 3}, split);
            const Topology topo = buildTopology(m, 1);
            expectConsistent(m, topo);
            EXPECT_EQ(std::int64_t(topo.numFaces()), test::boxFaces(nx, ny, nz, per));
            EXPECT_EQ(std::int64_t(topo.boundaryFaces.size()), 4 * (nx * ny + ny * nz + nx * nz));
            EXPECT_EQ(countComponents(m, topo), 1u);
        }
    }
}

TEST(Topology, IdenticalForAnyThreadCount) {
    TetMesh m = makeBoxGrid(24, 20, 17, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five);
    test::shuffleTets(m, 7);
    const Topology a = buildTopology(m, 1);
    expectConsistent(m, a);
    for (int threads : {2, 3, 0}) {
        const Topology b = buildTopology(m, threads);
        EXPECT_EQ(a.faceVertices, b.faceVertices) << threads;
        EXPECT_EQ(a.faceTets, b.faceTets) << threads;
        EXPECT_EQ(a.tetFaces, b.tetFaces) << threads;
        EXPECT_EQ(a.tetNeighbors, b.tetNeighbors) << threads;
        EXPECT_EQ(a.boundaryFaces, b.boundaryFaces) << threads;
    }
    EXPECT_EQ(std::int64_t(a.numFaces()), test::boxFaces(24, 20, 17, 5));
}

TEST(Topology, TwoDisjointGridsAreTwoComponents) {
    TetMesh m = makeBoxGrid(3, 3, 3, {0, 0, 0}, {1, 1, 1});
    appendMesh(m, makeBoxGrid(2, 4, 3, {5, 0, 0}, {6, 1, 1}, CubeSplit::Five));
    const Topology topo = buildTopology(m, 2);
    expectConsistent(m, topo);
    EXPECT_EQ(countComponents(m, topo), 2u);
    appendMesh(m, makeSingleTet());
    EXPECT_EQ(countComponents(m, buildTopology(m)), 3u);
}

TEST(Topology, TouchingAtAnEdgeOnlyIsTwoComponents) {
    // Two tets sharing the edge (0,1) but no face.
    TetMesh m;
    m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}, {0, 0, -1}};
    m.tets = {{0, 1, 2, 3}, {0, 1, 5, 4}};
    EXPECT_EQ(countComponents(m, buildTopology(m)), 2u);
}

TEST(Topology, EmptyMesh) {
    const TetMesh m;
    const Topology topo = buildTopology(m);
    EXPECT_EQ(topo.numFaces(), 0u);
    EXPECT_EQ(countComponents(m, topo), 0u);
}

TEST(Topology, FaceSharedByThreeTetsNamesFaceAndTets) {
    TetMesh m = test::threeTetsOnOneFace();
    for (int threads : {1, 2}) {
        try {
            buildTopology(m, threads);
            FAIL() << "no error";
        } catch (const ValueError& e) {
            EXPECT_THAT(e.what(), HasSubstr("face (0, 1, 2) is shared by 3 tets (0, 1, 2)"));
        }
    }
}

TEST(Topology, VertexOutOfRangeIsAnError) {
    TetMesh m = makeBoxGrid(2, 2, 2, {0, 0, 0}, {1, 1, 1});
    m.tets[5][2] = 27;
    EXPECT_THROW(buildTopology(m), ValueError);
    m.tets[5][2] = -3;
    try {
        buildTopology(m, 2);
        FAIL() << "no error";
    } catch (const ValueError& e) {
        EXPECT_THAT(e.what(), HasSubstr("tet 5 has vertex -3 out of range [0, 27)"));
    }
}

TEST(Topology, MemoryBytesCountsTheArrays) {
    const TetMesh m = makeBoxGrid(3, 3, 3, {0, 0, 0}, {1, 1, 1});
    const Topology topo = buildTopology(m);
    const std::size_t atLeast =
        topo.numFaces() * 20 + m.numTets() * 32 + topo.boundaryFaces.size() * 4;
    EXPECT_GE(topo.memoryBytes(), atLeast);
    EXPECT_LT(topo.memoryBytes(), 2 * atLeast);
}

}  // namespace
}  // namespace tetcast
