// Repairs and the exact self-intersection test on real surfaces (the OpenMesh reader, no
// TetGen): CAD models are clean; a scrambled, souped elephant is wound back as in its file.
#include <gtest/gtest.h>

#include <random>

#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_repair.h>

#include "surface_test_util.h"

using namespace tetcast;
using namespace tetcast::test;

TEST(SurfaceIntersections, RealCadSurfacesAreClean) {
    TETCAST_REQUIRE_REAL_MESHES("fandisk.off", "cheese.off");
    for (const char* name : {"fandisk.off", "cheese.off"}) {
        const SurfaceMesh& s = test::realSurface(name);
        const SurfaceCheck c = checkSurface(s);
        EXPECT_TRUE(c.ok()) << name << ": " << c.message();
        EXPECT_TRUE(c.selfIntersectionsChecked);
    }
}

TEST(SurfaceRepair, RealSurfaceScrambledAndSouped) {
    TETCAST_REQUIRE_REAL_MESHES("elephant.off");
    const SurfaceMesh& original = test::realSurface("elephant.off");
    SurfaceMesh s = original;
    std::mt19937 rng(26);
    std::size_t flipped = 0;
    for (Triangle& t : s.triangles)
        if (rng() % 3 == 0) std::swap(t[1], t[2]), ++flipped;
    const RepairedSurface r = repairSurface(soup(s));
    EXPECT_EQ(r.report.mergedPoints, std::int64_t(3 * s.triangles.size() - s.points.size()));
    EXPECT_EQ(r.report.flippedTriangles, std::int64_t(flipped));
    EXPECT_EQ(r.report.componentsTurned, 0);
    const SurfaceCheck c = checkSurface(r.surface);
    EXPECT_TRUE(c.ok()) << c.message();
    EXPECT_NEAR(c.enclosedVolume, enclosedVolume(original), 1e-12 * enclosedVolume(original));
    // The same triangles, wound as in the file.
    ASSERT_EQ(r.surface.triangles.size(), original.triangles.size());
    for (std::size_t t = 0; t < original.triangles.size(); ++t) {
        const Triangle& a = original.triangles[std::size_t(r.triangleOrigin[t])];
        const Triangle& b = r.surface.triangles[t];
        const Vec3d na =
            cross(original.points[std::size_t(a[1])] - original.points[std::size_t(a[0])],
                  original.points[std::size_t(a[2])] - original.points[std::size_t(a[0])]);
        const Vec3d nb =
            cross(r.surface.points[std::size_t(b[1])] - r.surface.points[std::size_t(b[0])],
                  r.surface.points[std::size_t(b[2])] - r.surface.points[std::size_t(b[0])]);
        ASSERT_GT(dot(na, nb), 0) << "triangle " << t;
    }
}
