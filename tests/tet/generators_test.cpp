#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_reorder.h>
#include <tetcast/tet/tet_adjacency.h>

#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include <tetcast/core/error.h>
#include <tetcast/tet/mesh_stats.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>

#include "tet/tet_test_util.h"

namespace tetcast {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Ball, EveryTetPositiveAndBoundaryOnTheSphere) {
    for (int n : {1, 2, 3, 5, 8}) {
        const Vec3d c{1, -2, 3};
        const double r = 2.5;
        const TetMesh m = makeBall(n, r, c);
        EXPECT_EQ(m.numTets(), std::size_t(6 * 8 * n * n * n));
        for (std::size_t t = 0; t < m.numTets(); ++t) {
            const auto& q = m.tets[t];
            ASSERT_GT(orient3dSign(m.points[std::size_t(q[0])], m.points[std::size_t(q[1])],
                                   m.points[std::size_t(q[2])], m.points[std::size_t(q[3])]),
                      0)
                << "n " << n << " tet " << t;
        }
        const Topology topo = buildTopology(m);
        EXPECT_EQ(countComponents(m, topo), 1u);
        EXPECT_EQ(topo.boundaryFaces.size(), std::size_t(12 * 4 * n * n));
        for (Index f : topo.boundaryFaces)
            for (Index v : topo.faceVertices[std::size_t(f)])
                EXPECT_NEAR(length(m.points[std::size_t(v)] - c), r, 1e-12 * r);
        // Interior vertices strictly inside.
        std::vector<bool> onBoundary(m.numPoints(), false);
        for (Index f : topo.boundaryFaces)
            for (Index v : topo.faceVertices[std::size_t(f)]) onBoundary[std::size_t(v)] = true;
        for (std::size_t v = 0; v < m.numPoints(); ++v)
            if (!onBoundary[v]) {
                EXPECT_LT(length(m.points[v] - c), r * (1 - 0.5 / n));
            }
    }
}

TEST(Ball, VolumeApproachesTheSphere) {
    const double exact = 4.0 / 3.0 * kPi;
    double prevErr = 1;
    for (int n : {2, 4, 8}) {
        const TetMesh m = makeBall(n);
        TetMesh c = m;
        const ValidationReport r = validateMesh(c);
        EXPECT_EQ(r.invertedFixed, 0u);
        EXPECT_EQ(r.zeroVolume, 0u);
        const MeshStats s = computeMeshStats(m, buildTopology(m));
        const double err = (exact - s.totalVolume) / exact;
        EXPECT_GT(err, 0);  // inscribed polyhedron
        EXPECT_LT(err, prevErr);
        prevErr = err;
    }
    EXPECT_LT(prevErr, 0.01);
}

TEST(Ball, BadArguments) {
    EXPECT_THROW(makeBall(0), ValueError);
    EXPECT_THROW(makeBall(2, -1), ValueError);
    EXPECT_THROW(makeBall(2, std::nan("")), ValueError);
}

// Each tet as the set of its corner positions, with its cell value.
std::multimap<std::array<double, 12>, double> tetsByGeometry(const TetMesh& m) {
    std::multimap<std::array<double, 12>, double> out;
    const ScalarField* cell = m.findField("cell");
    for (std::size_t t = 0; t < m.numTets(); ++t) {
        std::array<std::array<double, 3>, 4> c;
        for (int i = 0; i < 4; ++i) {
            const Vec3d& p = m.points[std::size_t(m.tets[t][std::size_t(i)])];
            c[std::size_t(i)] = {p.x, p.y, p.z};
        }
        std::sort(c.begin(), c.end());
        std::array<double, 12> key;
        for (int i = 0; i < 12; ++i)
            key[std::size_t(i)] = c[std::size_t(i / 3)][std::size_t(i % 3)];
        out.emplace(key, cell ? cell->values[t] : 0.0);
    }
    return out;
}

TEST(MortonOrder, KeepsGeometryAndFieldsAndOrientation) {
    TetMesh m = makeBoxGrid(9, 7, 5, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five);
    test::shuffleTets(m, 3);
    addPointField(m, "point", [](const Vec3d& p) { return p.x + 10 * p.y + 100 * p.z; });
    addCellField(m, "cell", [](const Vec3d& p) { return p.x - 3 * p.y + 7 * p.z; });
    m.points.push_back({5, 5, 5});  // unused vertex: goes last
    m.findField("point")->values.push_back(-1);
    const TetMesh before = m;
    mortonOrder(m);
    ASSERT_EQ(m.numTets(), before.numTets());
    ASSERT_EQ(m.numPoints(), before.numPoints());
    EXPECT_EQ(tetsByGeometry(m), tetsByGeometry(before));
    // Point field values travel with their vertex.
    const ScalarField& pf = *m.findField("point");
    for (std::size_t v = 0; v + 1 < m.numPoints(); ++v) {
        const Vec3d& p = m.points[v];
        EXPECT_DOUBLE_EQ(pf.values[v], p.x + 10 * p.y + 100 * p.z);
    }
    EXPECT_EQ(m.points.back(), (Vec3d{5, 5, 5}));
    EXPECT_EQ(pf.values.back(), -1);
    // Vertices in order of first use: tet 0 uses the first ids.
    Tet t0 = m.tets[0];
    std::sort(t0.begin(), t0.end());
    EXPECT_EQ(t0, (Tet{0, 1, 2, 3}));
    // Corner order kept: still all positive.
    for (const auto& q : m.tets)
        EXPECT_GT(orient3dFast(m.points[std::size_t(q[0])], m.points[std::size_t(q[1])],
                               m.points[std::size_t(q[2])], m.points[std::size_t(q[3])]),
                  0);
    // Deterministic, and the order improves locality: consecutive centroids are close.
    TetMesh again = before;
    mortonOrder(again);
    EXPECT_EQ(again.tets, m.tets);
    auto meanStep = [](const TetMesh& mm) {
        double sum = 0;
        Vec3d prev{};
        for (std::size_t t = 0; t < mm.numTets(); ++t) {
            Vec3d c{};
            for (Index v : mm.tets[t]) c += mm.points[std::size_t(v)];
            c = c * 0.25;
            if (t > 0) sum += length(c - prev);
            prev = c;
        }
        return sum / double(mm.numTets() - 1);
    };
    EXPECT_LT(meanStep(m), 0.25 * meanStep(before));
    EXPECT_EQ(buildTopology(m).numFaces(), std::size_t(test::boxFaces(9, 7, 5, 5)));
}

TEST(MortonOrder, RenumbersTheAdjacencyAlong) {
    // The adjacency carried through the order equals the one built on the ordered mesh.
    TetMesh m = makeBoxGrid(8, 6, 5, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    test::shuffleTets(m, 11);
    addCellField(m, "cell", [](const Vec3d& p) { return p.x - 3 * p.y + 7 * p.z; });
    TetMesh plain = m;
    TetAdjacency adj = buildAdjacency(m);
    mortonOrder(m, &adj, 2);
    mortonOrder(plain);
    EXPECT_EQ(m.tets, plain.tets);
    EXPECT_EQ(m.points, plain.points);
    EXPECT_EQ(m.fields.at(0).values, plain.fields.at(0).values);
    const TetAdjacency rebuilt = buildAdjacency(m);
    EXPECT_EQ(adj.across, rebuilt.across);
    TetAdjacency wrong = buildAdjacency(makeBoxGrid(1, 1, 1, {0, 0, 0}, {1, 1, 1}));
    EXPECT_THROW(mortonOrder(m, &wrong), ValueError);
}

TEST(MortonOrder, BadFieldLeavesMeshUntouched) {
    TetMesh m = makeBoxGrid(2, 2, 2, {0, 0, 0}, {1, 1, 1});
    test::shuffleTets(m, 1);
    m.fields.push_back({"bad", FieldAssociation::Cell, {1.0}});
    const TetMesh before = m;
    EXPECT_THROW(mortonOrder(m), ValueError);
    EXPECT_EQ(m.tets, before.tets);
}

}  // namespace
}  // namespace tetcast
