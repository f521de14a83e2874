#include <tetcast/tet/mesh_stats.h>

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include <tetcast/tet/generators.h>
#include <tetcast/tet/topology.h>

#include "tet/tet_test_util.h"

namespace tetcast {
namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

TEST(MeshStats, SingleTet) {
    TetMesh m = makeSingleTet();
    addPointField(m, "s", [](const Vec3d& p) { return p.x - 2 * p.z; });
    const MeshStats s = computeMeshStats(m, buildTopology(m));
    EXPECT_EQ(s.vertices, 4u);
    EXPECT_EQ(s.tets, 1u);
    EXPECT_EQ(s.faces, 4u);
    EXPECT_EQ(s.boundaryFaces, 4u);
    EXPECT_EQ(s.components, 1u);
    EXPECT_DOUBLE_EQ(s.totalVolume, 1.0 / 6.0);
    EXPECT_DOUBLE_EQ(s.minVolume, 1.0 / 6.0);
    // Right angles at the three axis edges; acos(1/sqrt 3) at the slanted face's edges.
    EXPECT_NEAR(s.minDihedralDeg, std::acos(1 / std::sqrt(3.0)) * kDeg, 1e-9);
    EXPECT_NEAR(s.maxDihedralDeg, 90.0, 1e-9);
    ASSERT_EQ(s.fields.size(), 1u);
    EXPECT_EQ(s.fields[0].name, "s");
    EXPECT_EQ(s.fields[0].min, -2.0);
    EXPECT_EQ(s.fields[0].max, 1.0);
    EXPECT_EQ(s.bounds.lo, (Vec3d{0, 0, 0}));
    EXPECT_EQ(s.bounds.hi, (Vec3d{1, 1, 1}));
    EXPECT_GT(s.meshBytes, 0u);
    EXPECT_GT(s.topologyBytes, 0u);
}

TEST(MeshStats, RegularTetDihedral) {
    TetMesh m;
    m.points = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
    m.tets = {{0, 1, 2, 3}};
    if (orient3dFast(m.points[0], m.points[1], m.points[2], m.points[3]) < 0)
        std::swap(m.tets[0][2], m.tets[0][3]);
    const MeshStats s = computeMeshStats(m, buildTopology(m));
    EXPECT_NEAR(s.minDihedralDeg, std::acos(1.0 / 3.0) * kDeg, 1e-9);
    EXPECT_NEAR(s.maxDihedralDeg, std::acos(1.0 / 3.0) * kDeg, 1e-9);
    EXPECT_NEAR(s.totalVolume, 8.0 / 3.0, 1e-12);
}

TEST(MeshStats, GridCountsInvertedAndZeroAndFieldsWithNaN) {
    TetMesh m = makeBoxGrid(4, 3, 2, {0, 0, 0}, {4, 3, 2}, CubeSplit::Six);
    addCellField(m, "c", [](const Vec3d& p) { return p.y; });
    m.findField("c")->values[3] = std::numeric_limits<double>::quiet_NaN();
    std::swap(m.tets[5][0], m.tets[5][1]);
    m.points.push_back({9, 9, 0});
    m.points.push_back({10, 9, 0});
    m.points.push_back({9, 10, 0});
    m.points.push_back({10, 10, 0});
    m.tets.push_back({Index(m.numPoints() - 4), Index(m.numPoints() - 3), Index(m.numPoints() - 2),
                      Index(m.numPoints() - 1)});
    m.findField("c")->values.push_back(100);
    const Topology topo = buildTopology(m);
    const MeshStats s1 = computeMeshStats(m, topo, 1);
    const MeshStats s2 = computeMeshStats(m, topo, 2);
    EXPECT_EQ(s1.invertedTets, 1u);
    EXPECT_EQ(s1.zeroVolumeTets, 1u);
    EXPECT_EQ(s1.components, 2u);
    EXPECT_NEAR(s1.totalVolume, 24.0 - 2.0 / 6.0, 1e-12);  // one Kuhn tet counted negative
    EXPECT_NEAR(s1.minVolume, -1.0 / 6.0, 1e-12);
    EXPECT_NEAR(s1.minDihedralDeg, 45.0, 1e-9);  // Kuhn tets: 45, 60 and 90 degrees
    EXPECT_NEAR(s1.maxDihedralDeg, 90.0, 1e-9);
    ASSERT_EQ(s1.fields.size(), 1u);
    EXPECT_EQ(s1.fields[0].association, FieldAssociation::Cell);
    EXPECT_EQ(s1.fields[0].nonFinite, 1u);
    EXPECT_EQ(s1.fields[0].max, 100.0);
    EXPECT_EQ(s1.totalVolume, s2.totalVolume);  // bit-identical for any thread count
    EXPECT_EQ(s1.minDihedralDeg, s2.minDihedralDeg);
}

TEST(MeshStats, DihedralAnglesOfADegenerateTetAreNaN) {
    const auto a = dihedralAngles({0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0});
    int nan = 0;
    for (double x : a) nan += std::isnan(x);
    EXPECT_GT(nan, 0);
}

}  // namespace
}  // namespace tetcast
