// surfaceToTet on generated surfaces (TetGen, no reader): separate pieces wound either way,
// and what it refuses, naming the input's elements; the exact self-intersection test against
// TetGen's.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <tetcast/core/error.h>
#include <tetcast/import/surface_intersections.h>
#include <tetcast/import/surface_repair.h>
#include <tetcast/import/surface_shapes.h>
#include <tetcast/import/surface_to_tet.h>
#include <tetcast/tetgen/tetgen_bridge.h>

#include "surface_test_util.h"

using namespace tetcast;
using namespace tetcast::test;

TEST(SurfaceToTet, TwoSeparateSpheresOneInwardAreBothFilled) {
    // surfaceToTet turns the inward one outward and checks the volume. (A cavity TetGen
    // fills: mesh2tet has no hole points, so only separate pieces are tested here.)
    const SurfaceMesh outer = makeIcosphere({0, 0, 0}, 2, 2);
    const SurfaceMesh beside = inverted(makeIcosphere({5, 0, 0}, 1, 2));
    SurfaceToTetReport report;
    const TetMesh m = surfaceToTet(merged(outer, beside), "two", {}, &report);
    const double both = enclosedVolume(outer) + enclosedVolume(makeIcosphere({5, 0, 0}, 1, 2));
    EXPECT_NEAR(totalVolume(m), both, 1e-9 * both);
    EXPECT_EQ(report.repair.componentsTurned, 1);
}

TEST(SurfaceToTet, RefusesWhatItCannotRepairNamingTheInputsElements) {
    // Open: a triangle missing (after merging a soup, so the ids differ from the input's).
    SurfaceMesh open = makeIcosphere({0, 0, 0}, 1, 1);
    open.triangles.pop_back();
    try {
        surfaceToTet(soup(open), "open.off");
        FAIL() << "an open surface was accepted";
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("open.off: not closed: 3 boundary edges"),
                  std::string::npos)
            << e.what();
    }
    // Self-intersecting: two overlapping spheres, with a duplicate point in front so that the
    // repaired surface's ids are shifted by one from the input's.
    SurfaceMesh two = merged(makeIcosphere({0, 0, 0}, 1, 1), makeIcosphere({1, 0, 0}, 1, 1));
    SurfaceMesh shifted;
    shifted.points.push_back(two.points[0]);
    shifted.points.insert(shifted.points.end(), two.points.begin(), two.points.end());
    for (Triangle t : two.triangles) shifted.triangles.push_back({t[0] + 1, t[1] + 1, t[2] + 1});
    const std::vector<Index> truth = findSelfIntersectingTriangles(two);
    ASSERT_FALSE(truth.empty());
    try {
        surfaceToTet(shifted, "two.off");
        FAIL() << "a self-intersecting surface was accepted";
    } catch (const ValueError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("two.off: self-intersecting: triangles " + std::to_string(truth[0]) +
                         ", " + std::to_string(truth[1])),
                  std::string::npos)
            << m;
    }
    // Non-manifold after merging: two spheres touching in one point.
    SurfaceMesh a = makeIcosphere({0, 0, 0}, 1, 1), b = makeIcosphere({0, 0, 0}, 1, 1);
    const Vec3d top = a.points[0];
    for (Vec3d& p : b.points) p = p + top * 2.0;  // b's point opposite its first now touches a's
    SurfaceMesh touching = merged(a, b);
    bool found = false;
    for (std::size_t i = a.points.size(); i < touching.points.size(); ++i)
        if (touching.points[i] == top) found = true;
    ASSERT_TRUE(found) << "the icosphere's first point should have an opposite point";
    EXPECT_THROW(
        {
            try {
                surfaceToTet(touching, "touching.off");
            } catch (const ValueError& e) {
                EXPECT_NE(std::string(e.what()).find("non-manifold"), std::string::npos)
                    << e.what();
                throw;
            }
        },
        ValueError);
    // Without repairs, a flipped sphere is refused.
    SurfaceToTetOptions strict;
    strict.repair = false;
    EXPECT_THROW(surfaceToTet(halfFlippedSphere(), "flipped.off", strict), ValueError);
}

TEST(SurfaceIntersections, AgreesWithTetgenOnOverlappingShapes) {
    for (const SurfaceMesh& s :
         {merged(makeCubeSurface({0, 0, 0}, {1, 1, 1}),
                 makeCubeSurface({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5})),
          merged(makeIcosphere({0, 0, 0}, 1, 2), makeIcosphere({0.7, 0.3, 0.1}, 0.8, 2)),
          merged(makeTorus(2, 0.5, 24, 12), makeIcosphere({2, 0, 0}, 0.7, 2))}) {
        const std::vector<Index> mine = findSelfIntersectingTriangles(s);
        EXPECT_FALSE(mine.empty());
        EXPECT_EQ(mine, findSelfIntersections(s));
    }
    // A sphere inside a torus's tube intersects nothing.
    EXPECT_TRUE(findSelfIntersectingTriangles(
                    merged(makeTorus(2, 0.5, 24, 12), makeIcosphere({2, 0, 0}, 0.2, 2)))
                    .empty());
}
