#include <tetcast/tet/validation.h>

#include <cmath>
#include <limits>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <tetcast/core/error.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_stats.h>

#include "tet/tet_test_util.h"

namespace tetcast {
namespace {

using ::testing::HasSubstr;

// The ValueError message of validateMesh, or "" when it does not throw.
std::string errorOf(TetMesh m, const ValidationOptions& opt = {}) {
    try {
        validateMesh(m, opt);
    } catch (const ValueError& e) {
        return e.what();
    }
    return "";
}

ValidationOptions named(const std::string& name) {
    ValidationOptions opt;
    opt.name = name;
    return opt;
}

int countNegative(const TetMesh& m) {
    int n = 0;
    for (const auto& t : m.tets)
        n += orient3dSign(m.points[std::size_t(t[0])], m.points[std::size_t(t[1])],
                          m.points[std::size_t(t[2])], m.points[std::size_t(t[3])]) < 0;
    return n;
}

TEST(Validation, CleanGridPassesUnchanged) {
    TetMesh m = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five);
    addPointField(m, "x", [](const Vec3d& p) { return p.x; });
    const TetMesh before = m;
    Topology topo;
    const ValidationReport r = validateMesh(m, {}, &topo);
    EXPECT_EQ(r.invertedFixed, 0u);
    EXPECT_EQ(r.zeroVolume, 0u);
    EXPECT_EQ(r.nonFinitePoints, 0u);
    EXPECT_EQ(r.nonFiniteValues, 0u);
    EXPECT_EQ(m.tets, before.tets);
    EXPECT_EQ(topo.numFaces(), std::size_t(test::boxFaces(4, 4, 4, 5)));
}

TEST(Validation, VertexOutOfRange) {
    TetMesh m = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1});
    ASSERT_EQ(m.numPoints(), 125u);
    m.tets[17][1] = 9999;
    m.tets[40][0] = -1;
    EXPECT_EQ(errorOf(m, named("mesh.vtu")),
              "mesh.vtu: tet 17 has vertex 9999 out of range [0, 125)");
    ValidationOptions two = named("mesh.vtu");
    two.threads = 2;
    EXPECT_EQ(errorOf(m, two), "mesh.vtu: tet 17 has vertex 9999 out of range [0, 125)");
    m.tets[17][1] = m.tets[17][0];
    EXPECT_THAT(errorOf(m),
                HasSubstr("mesh: tet 17 repeats vertex " + std::to_string(m.tets[17][0])));
}

TEST(Validation, RepeatedVertex) {
    TetMesh m = makeBoxGrid(2, 2, 2, {0, 0, 0}, {1, 1, 1});
    m.tets[9][3] = m.tets[9][1];
    EXPECT_THAT(errorOf(m, named("a.vtk")),
                HasSubstr("a.vtk: tet 9 repeats vertex " + std::to_string(m.tets[9][1])));
}

TEST(Validation, DuplicateTet) {
    TetMesh m = makeBoxGrid(3, 3, 3, {0, 0, 0}, {1, 1, 1});
    const Tet t = m.tets[11];
    m.tets.push_back({t[3], t[1], t[0], t[2]});  // same vertex set, another order
    const std::string last = std::to_string(m.numTets() - 1);
    EXPECT_THAT(errorOf(m, named("d.vtu")),
                HasSubstr("d.vtu: tets 11 and " + last + " have the same vertices"));
    // Listed three times: still reported as a duplicate, not as a shared face.
    m.tets.push_back(t);
    EXPECT_THAT(errorOf(m), HasSubstr("tets 11 and " + last + " have the same vertices"));
}

TEST(Validation, FaceSharedByThreeTets) {
    TetMesh m = test::threeTetsOnOneFace();
    EXPECT_EQ(errorOf(m, named("s.vtu")),
              "s.vtu: face (0, 1, 2) is shared by 3 tets (0, 1, 2); at most two may share a face");
    ValidationOptions noFaces;
    noFaces.checkFaces = false;
    EXPECT_EQ(errorOf(m, noFaces), "");
}

TEST(Validation, InvertedTetsAreFixedAndCounted) {
    TetMesh m = makeBoxGrid(5, 4, 3, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five);
    const std::size_t flipped[] = {0, 7, 8, 100, m.numTets() - 1};
    for (std::size_t t : flipped) std::swap(m.tets[t][0], m.tets[t][1]);
    ASSERT_EQ(countNegative(m), 5);
    for (int threads : {1, 2}) {
        TetMesh c = m;
        ValidationOptions opt;
        opt.threads = threads;
        const ValidationReport r = validateMesh(c, opt);
        EXPECT_EQ(r.invertedFixed, 5u);
        EXPECT_EQ(countNegative(c), 0);
        // Same vertex sets as before: only the corner order changed.
        for (std::size_t t = 0; t < c.numTets(); ++t) {
            Tet a = c.tets[t], b = m.tets[t];
            std::sort(a.begin(), a.end());
            std::sort(b.begin(), b.end());
            EXPECT_EQ(a, b);
        }
    }
    ValidationOptions strict = named("inv.vtu");
    strict.fixOrientation = false;
    EXPECT_THAT(errorOf(m, strict), HasSubstr("inv.vtu: tet 0 "));
    EXPECT_THAT(errorOf(m, strict), HasSubstr("is inverted"));
}

TEST(Validation, ZeroVolumeTetsAreKeptAndCounted) {
    TetMesh m = makeSingleTet();
    m.points.push_back({1, 1, 0});   // coplanar with vertices 0, 1, 2
    m.tets.push_back({0, 2, 1, 4});  // shares face (0,1,2), flat
    const TetMesh before = m;
    const ValidationReport r = validateMesh(m);
    EXPECT_EQ(r.zeroVolume, 1u);
    EXPECT_EQ(r.invertedFixed, 0u);
    ASSERT_EQ(r.zeroVolumeTets.size(), 1u);
    EXPECT_EQ(r.zeroVolumeTets[0], 1);
    EXPECT_EQ(m.tets, before.tets);
}

TEST(Validation, ZeroVolumeByExactPredicate) {
    // Nearly flat but not exactly: orient3dSign says positive, so it is no zero-volume tet.
    TetMesh m;
    m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.3, 0.3, 1e-300}};
    m.tets = {{0, 1, 2, 3}};
    EXPECT_EQ(validateMesh(m).zeroVolume, 0u);
    m.points[3].z = -1e-300;
    EXPECT_EQ(validateMesh(m).invertedFixed, 1u);
}

TEST(Validation, NonFiniteCoordinate) {
    TetMesh m = makeBoxGrid(2, 2, 2, {0, 0, 0}, {1, 1, 1});
    m.points[13].y = std::numeric_limits<double>::quiet_NaN();
    m.points[20].z = std::numeric_limits<double>::infinity();
    EXPECT_THAT(errorOf(m, named("n.vtu")),
                HasSubstr("n.vtu: vertex 13 has a non-finite coordinate"));
    ValidationOptions allow;
    allow.allowNonFinite = true;
    const ValidationReport r = validateMesh(m, allow);
    EXPECT_EQ(r.nonFinitePoints, 2u);
    EXPECT_EQ(r.invertedFixed, 0u);
}

TEST(Validation, NonFiniteFieldValue) {
    TetMesh m = makeBoxGrid(2, 2, 2, {0, 0, 0}, {1, 1, 1});
    addPointField(m, "ok", [](const Vec3d& p) { return p.z; });
    addCellField(m, "rho", [](const Vec3d& p) { return p.x; });
    m.findField("rho")->values[31] = std::numeric_limits<double>::quiet_NaN();
    m.findField("rho")->values[40] = -std::numeric_limits<double>::infinity();
    EXPECT_THAT(errorOf(m, named("f.vtu")),
                HasSubstr("f.vtu: field 'rho' has a non-finite value (nan) at tet 31"));
    ValidationOptions allow;
    allow.allowNonFinite = true;
    const ValidationReport r = validateMesh(m, allow);
    EXPECT_EQ(r.nonFiniteValues, 2u);
    EXPECT_EQ(r.nonFinitePoints, 0u);
}

TEST(Validation, FieldWithWrongValueCount) {
    TetMesh m = makeSingleTet();
    m.fields.push_back({"t", FieldAssociation::Point, {1, 2, 3}});
    EXPECT_EQ(errorOf(m, named("w.vtu")),
              "w.vtu: field 't' has 3 values, expected 4 (one per vertex)");
}

TEST(Validation, FarFromOriginGrid) {
    // Cells of 1e-2 at 1e6: volumes 1e-6 per cube, far below the coordinates' magnitude.
    const Vec3d lo{1e6, 1e6, 1e6};
    const double h = 1e-2;
    const int n = 6;
    TetMesh m = makeBoxGrid(n, n, n, lo, lo + Vec3d{n * h, n * h, n * h}, CubeSplit::Five);
    EXPECT_EQ(countNegative(m), 0);
    // Flip half of them; validation must restore every one.
    for (std::size_t t = 0; t < m.numTets(); t += 2) std::swap(m.tets[t][2], m.tets[t][3]);
    Topology topo;
    const ValidationReport r = validateMesh(m, {}, &topo);
    EXPECT_EQ(r.invertedFixed, (m.numTets() + 1) / 2);
    EXPECT_EQ(r.zeroVolume, 0u);
    EXPECT_EQ(countNegative(m), 0);
    const MeshStats s = computeMeshStats(m, topo);
    const double cube = h * h * h;
    EXPECT_NEAR(s.totalVolume, n * n * n * cube, 1e-6 * n * n * n * cube);
    // Five-split: four corner tets of 1/6 and one central tet of 1/3 of the cube.
    EXPECT_NEAR(s.minVolume, cube / 6, 1e-4 * cube);
    EXPECT_NEAR(s.maxVolume, cube / 3, 1e-4 * cube);
    EXPECT_EQ(s.invertedTets, 0u);
    EXPECT_EQ(s.components, 1u);
}

}  // namespace
}  // namespace tetcast

namespace tetcast {
namespace {

// Flat tets with zero coordinates reach the exact branch of orient3dSign (the common case of
// an axis-aligned grid with a collapsed cell); it must answer 0, not throw.
TEST(Orient3dSign, ExactZeroWithZeroCoordinates) {
    EXPECT_EQ(orient3dSign({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}), 0);
    EXPECT_EQ(orient3dSign({0, 0, 0}, {2, 0, 0}, {0, 3, 0}, {5, 7, 0}), 0);
    EXPECT_EQ(orient3dSign({0.5, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}), 0);
}

}  // namespace
}  // namespace tetcast

namespace tetcast {
namespace {

// The adjacency validation gives is the one of the fixed mesh, whatever the thread count: its
// matching reads the inverted tets as they will be once fixed.
TEST(Validation, AdjacencyIsThatOfTheFixedMesh) {
    TetMesh m = makeBoxGrid(6, 5, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    test::shuffleTets(m, 5);
    for (std::size_t t = 0; t < m.numTets(); t += 3) std::swap(m.tets[t][0], m.tets[t][1]);
    for (int threads : {1, 2, 3}) {
        TetMesh c = m;
        ValidationOptions opt;
        opt.threads = threads;
        TetAdjacency adj;
        Topology topo;
        const ValidationReport r = validateMesh(c, opt, &topo, &adj);
        EXPECT_EQ(r.invertedFixed, (m.numTets() + 2) / 3);
        const TetAdjacency rebuilt = buildAdjacency(c, 1);
        EXPECT_EQ(adj.across, rebuilt.across) << threads;
        EXPECT_EQ(adj.numFaces, rebuilt.numFaces);
        EXPECT_EQ(adj.numBoundaryFaces, rebuilt.numBoundaryFaces);
        const Topology direct = buildTopology(c, 1);
        EXPECT_EQ(topo.tetFaces, direct.tetFaces);
        EXPECT_EQ(topo.faceVertices, direct.faceVertices);
        EXPECT_EQ(topo.boundaryFaces, direct.boundaryFaces);
    }
}

// A mesh that fails validation is left as it was, inverted tets included, and the message shows
// the file's corner order.
TEST(Validation, FailingMeshIsLeftUnchanged) {
    TetMesh m = makeBoxGrid(3, 3, 3, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five);
    std::swap(m.tets[4][0], m.tets[4][1]);  // inverted, would be fixed
    const Tet t = m.tets[4];
    m.tets.push_back({t[2], t[0], t[1], t[3]});  // a duplicate of it
    const TetMesh before = m;
    TetAdjacency adj;
    try {
        validateMesh(m, named("u.vtu"), nullptr, &adj);
        FAIL() << "expected an error";
    } catch (const ValueError& e) {
        std::ostringstream want;
        want << "u.vtu: tets 4 and " << m.numTets() - 1 << " have the same vertices (" << t[0]
             << ", " << t[1] << ", " << t[2] << ", " << t[3] << ")";
        EXPECT_THAT(e.what(), HasSubstr(want.str()));
    }
    EXPECT_EQ(m.tets, before.tets);
}

}  // namespace
}  // namespace tetcast
