// checkSurface and the procedural surfaces: what is accepted, and what each bad input says.
#include <gtest/gtest.h>

#include <cmath>

#include <tetcast/core/error.h>
#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_shapes.h>

#include "surface_test_util.h"

using namespace tetcast;
using tetcast::test::merged;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(SurfaceShapes, ClosedManifoldAndOutward) {
    for (const SurfaceMesh& s : {makeCubeSurface({0, 0, 0}, {1, 2, 3}),
                                 makeIcosphere({1, 0, 0}, 2.0, 2), makeTorus(2.0, 0.5, 24, 12)}) {
        const SurfaceCheck c = checkSurface(s);
        EXPECT_TRUE(c.ok()) << c.message();
        EXPECT_GT(c.enclosedVolume, 0);
        EXPECT_TRUE(c.selfIntersectionsChecked);
    }
    EXPECT_NEAR(enclosedVolume(makeCubeSurface({0, 0, 0}, {1, 2, 3})), 6.0, 1e-12);
    // Inscribed polyhedra approach the smooth volume from below.
    const double sphere = 4.0 / 3.0 * kPi * 8.0;
    const double ico = enclosedVolume(makeIcosphere({1, 0, 0}, 2.0, 4));
    EXPECT_LT(ico, sphere);
    EXPECT_GT(ico, 0.99 * sphere);
    const double torus = 2 * kPi * kPi * 2.0 * 0.25;
    const double tor = enclosedVolume(makeTorus(2.0, 0.5, 128, 64));
    EXPECT_LT(tor, torus);
    EXPECT_GT(tor, 0.99 * torus);
    EXPECT_EQ(makeIcosphere({0, 0, 0}, 1, 3).triangles.size(), 20u * 64u);
}

TEST(SurfaceShapes, RejectsBadParameters) {
    EXPECT_THROW(makeCubeSurface({0, 0, 0}, {1, 0, 1}), ValueError);
    EXPECT_THROW(makeIcosphere({0, 0, 0}, -1, 2), ValueError);
    EXPECT_THROW(makeIcosphere({0, 0, 0}, 1, 9), ValueError);
    EXPECT_THROW(makeTorus(1, 2, 8, 8), ValueError);
    EXPECT_THROW(makeTorus(2, 1, 2, 8), ValueError);
}

TEST(SurfaceCheck, InwardWindingGivesNegativeVolumeButIsAccepted) {
    SurfaceMesh s = makeIcosphere({0, 0, 0}, 1, 1);
    for (auto& t : s.triangles) std::swap(t[1], t[2]);
    const SurfaceCheck c = checkSurface(s);
    EXPECT_TRUE(c.ok()) << c.message();
    EXPECT_LT(c.enclosedVolume, 0);
}

TEST(SurfaceCheck, OpenSurfaceCountsBoundaryEdges) {
    SurfaceMesh s = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    s.triangles.resize(10);  // drop one side (2 triangles): a square hole of 4 edges
    const SurfaceCheck c = checkSurface(s);
    EXPECT_FALSE(c.ok());
    EXPECT_EQ(c.numBoundaryEdges, 4);
    EXPECT_FALSE(c.selfIntersectionsChecked);
    EXPECT_NE(c.message().find("not closed: 4 boundary edges"), std::string::npos) << c.message();
    try {
        requireValidSurface(s, "box.off");
        FAIL() << "no throw";
    } catch (const ValueError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("box.off: not closed", 0), 0u) << e.what();
    }
}

TEST(SurfaceCheck, NonManifoldEdge) {
    // Three triangles on one edge (a "book" of a closed tet plus a flap).
    SurfaceMesh s = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    s.points.push_back({0.5, 0.5, 2});
    s.triangles.push_back({4, 5, 8});  // edge 4-5 is on the top side already
    const SurfaceCheck c = checkSurface(s);
    EXPECT_EQ(c.numNonManifoldEdges, 1);
    EXPECT_NE(c.message().find("non-manifold: 1 edges shared by more than 2"), std::string::npos)
        << c.message();
}

TEST(SurfaceCheck, NonManifoldVertexOfTwoCubesTouchingAtACorner) {
    const SurfaceMesh a = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    SurfaceMesh b = makeCubeSurface({1, 1, 1}, {2, 2, 2});
    SurfaceMesh s = merged(a, b);
    // Weld b's corner (1,1,1) (its vertex 0, now 8) onto a's vertex 7.
    for (auto& t : s.triangles)
        for (auto& v : t)
            if (v == 8) v = 7;
    const SurfaceCheck c = checkSurface(s);
    EXPECT_EQ(c.numBoundaryEdges, 0);
    EXPECT_EQ(c.numNonManifoldEdges, 0);
    EXPECT_EQ(c.numNonManifoldVertices, 1);
    EXPECT_NE(c.message().find("vertices where separate sheets touch: 7"), std::string::npos)
        << c.message();
}

TEST(SurfaceCheck, InconsistentOrientation) {
    SurfaceMesh s = makeIcosphere({0, 0, 0}, 1, 1);
    std::swap(s.triangles[5][1], s.triangles[5][2]);
    const SurfaceCheck c = checkSurface(s);
    EXPECT_EQ(c.numInconsistentEdges, 3);
    EXPECT_NE(c.message().find("inconsistent orientation: 3 edges"), std::string::npos)
        << c.message();
}

TEST(SurfaceCheck, FewerThanFourPointsAndFlat) {
    SurfaceMesh tri;
    tri.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    tri.triangles = {{0, 1, 2}, {0, 2, 1}};
    SurfaceCheck c = checkSurface(tri);
    EXPECT_TRUE(c.flat);
    EXPECT_NE(c.message().find("only 3 points; at least 4"), std::string::npos) << c.message();

    // A closed but slanted flat "double square": all points on x + y + z = 1.
    SurfaceMesh flat;
    flat.points = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, -1}};
    flat.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 1}, {0, 1, 3}};
    c = checkSurface(flat);
    EXPECT_TRUE(c.flat);
    EXPECT_NE(c.message().find("flat: all points lie in one plane"), std::string::npos)
        << c.message();
}

TEST(SurfaceCheck, DegenerateAndDuplicateTriangles) {
    SurfaceMesh s = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    s.triangles.push_back({0, 0, 1});
    s.triangles.push_back({0, 1, 99});
    SurfaceCheck c = checkSurface(s);
    EXPECT_EQ(c.numDegenerateTriangles, 2);
    EXPECT_NE(c.message().find("degenerate triangles"), std::string::npos) << c.message();

    s = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    s.triangles.push_back(s.triangles[3]);
    c = checkSurface(s);
    EXPECT_EQ(c.numDuplicateTriangles, 1);
}

TEST(SurfaceCheck, SelfIntersectionNamesTheTriangles) {
    const SurfaceMesh s = merged(makeCubeSurface({0, 0, 0}, {1, 1, 1}),
                                 makeCubeSurface({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}));
    const SurfaceCheck c = checkSurface(s);
    ASSERT_TRUE(c.selfIntersectionsChecked);
    // The three far sides of each cube (2 triangles each) cut through the other cube.
    EXPECT_EQ(c.selfIntersectingTriangles.size(), 12u);
    for (Index t : c.selfIntersectingTriangles) EXPECT_TRUE(t >= 0 && t < 24);
    EXPECT_NE(c.message().find("self-intersecting: triangles "), std::string::npos) << c.message();

    SurfaceCheckOptions skip;
    skip.selfIntersections = false;
    EXPECT_TRUE(checkSurface(s, skip).ok());
}
