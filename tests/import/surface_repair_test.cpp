// repairSurface and the exact self-intersection test on generated surfaces: flipped winding,
// nested pieces, duplicate points and zero-area triangles (surface_core only: no reader, no
// TetGen; those cases are in surface_to_tet_test.cpp, surface_real_test.cpp and
// surface_mesh2tet_test.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include <tetcast/core/error.h>
#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_intersections.h>
#include <tetcast/import/surface_repair.h>
#include <tetcast/import/surface_shapes.h>

#include "surface_test_util.h"

using namespace tetcast;
using namespace tetcast::test;

TEST(SurfaceRepair, LeavesAGoodSurfaceAlone) {
    const SurfaceMesh s = makeTorus(2, 0.5, 24, 12);
    const RepairedSurface r = repairSurface(s);
    EXPECT_FALSE(r.report.changed());
    EXPECT_EQ(r.surface.points.size(), s.points.size());
    EXPECT_EQ(r.surface.triangles, s.triangles);
    EXPECT_EQ(r.report.components, 1);
}

TEST(SurfaceRepair, WindsAHalfFlippedSphereConsistentlyAndOutward) {
    std::size_t flipped = 0;
    const SurfaceMesh s = halfFlippedSphere(&flipped);
    ASSERT_GT(flipped, 0u);
    const SurfaceCheck before = checkSurface(s);
    EXPECT_GT(before.numInconsistentEdges, 0);
    const RepairedSurface r = repairSurface(s);
    // The smaller half is re-wound, then the whole turned outward if needed.
    EXPECT_EQ(r.report.flippedTriangles,
              std::int64_t(std::min(flipped, s.triangles.size() - flipped)));
    EXPECT_TRUE(mentions(r.report.notes, "inconsistent winding")) << r.report.notes[0];
    const SurfaceCheck after = checkSurface(r.surface);
    EXPECT_TRUE(after.ok()) << after.message();
    EXPECT_NEAR(after.enclosedVolume, enclosedVolume(makeIcosphere({0, 0, 0}, 1, 2)), 1e-12);
}

TEST(SurfaceRepair, TurnsAnInwardSphereOutward) {
    const SurfaceMesh s = inverted(makeIcosphere({0, 0, 0}, 1, 2));
    const RepairedSurface r = repairSurface(s);
    EXPECT_EQ(r.report.flippedTriangles, 0);
    EXPECT_EQ(r.report.componentsTurned, 1);
    EXPECT_TRUE(mentions(r.report.notes, "turned the surface outward"));
    EXPECT_GT(enclosedVolume(r.surface), 0);
}

TEST(SurfaceRepair, CavityInwardSeparatePiecesOutward) {
    // A hollow ball (both shells wound outward, as a careless writer leaves them) and a
    // separate inward sphere beside it.
    const SurfaceMesh outer = makeIcosphere({0, 0, 0}, 2, 2),
                      inner = makeIcosphere({0, 0, 0}, 1, 2);
    const SurfaceMesh beside = inverted(makeIcosphere({5, 0, 0}, 1, 2));
    const SurfaceMesh s = merged(merged(outer, inner), beside);
    const RepairedSurface r = repairSurface(s);
    EXPECT_EQ(r.report.components, 3);
    EXPECT_EQ(r.report.componentsTurned, 2);  // the cavity in, the sphere beside out
    const double expected = enclosedVolume(outer) - enclosedVolume(inner) +
                            enclosedVolume(makeIcosphere({5, 0, 0}, 1, 2));
    EXPECT_NEAR(enclosedVolume(r.surface), expected, 1e-9);
}

TEST(SurfaceRepair, MergesASoupBackIntoTheSurface) {
    const SurfaceMesh sphere = makeIcosphere({0, 0, 0}, 1, 2);
    const SurfaceMesh s = soup(sphere);
    EXPECT_GT(checkSurface(s).numBoundaryEdges, 0);  // every edge open before merging
    const RepairedSurface r = repairSurface(s);
    EXPECT_EQ(r.report.mergedPoints, std::int64_t(s.points.size() - sphere.points.size()));
    EXPECT_EQ(r.surface.points.size(), sphere.points.size());
    const SurfaceCheck c = checkSurface(r.surface);
    EXPECT_TRUE(c.ok()) << c.message();
    EXPECT_NEAR(c.enclosedVolume, enclosedVolume(sphere), 1e-12);
}

TEST(SurfaceRepair, DropsCollapsedAndSplitsAwayZeroAreaTriangles) {
    const SurfaceMesh s = damagedSphere();
    const SurfaceCheck before = checkSurface(s);
    EXPECT_EQ(before.numDegenerateTriangles, 3);  // the sliver and the collapsed pair
    EXPECT_GT(before.numBoundaryEdges, 0);        // the moved point is not yet merged
    const RepairedSurface r = repairSurface(s);
    EXPECT_EQ(r.report.mergedPoints, 1);
    EXPECT_EQ(r.report.collapsedTriangles, 2);
    EXPECT_EQ(r.report.zeroAreaTriangles, 1);
    EXPECT_TRUE(mentions(r.report.notes, "merged 1 duplicate point"));
    EXPECT_TRUE(mentions(r.report.notes, "dropped 2 zero-area triangles with a repeated vertex"));
    EXPECT_TRUE(mentions(r.report.notes, "collinear corners"));
    // The sliver's id is the last one of the input.
    EXPECT_TRUE(mentions(r.report.notes, std::to_string(s.triangles.size() - 1)));
    const SurfaceCheck after = checkSurface(r.surface);
    EXPECT_TRUE(after.ok()) << after.message();
    EXPECT_EQ(r.surface.triangles.size(), s.triangles.size() - 2 - 1 + 1);
    EXPECT_NEAR(after.enclosedVolume, enclosedVolume(s), 1e-9);
    // Every triangle and point still knows its input id.
    ASSERT_EQ(r.triangleOrigin.size(), r.surface.triangles.size());
    ASSERT_EQ(r.pointOrigin.size(), r.surface.points.size());
    for (std::size_t i = 0; i < r.pointOrigin.size(); ++i)
        EXPECT_EQ(r.surface.points[i], s.points[std::size_t(r.pointOrigin[i])]);
}

TEST(SurfaceIntersections, ExactCasesOfTouchingTriangles) {
    const std::vector<Vec3d> p{{0, 0, 0},     {1, 0, 0},   {0, 1, 0},        {1, 1, 0},
                               {0.2, 0.2, 0}, {0, 0, 1},   {0.25, 0.25, -1}, {0.25, 0.25, 1},
                               {-1, 0, 0},    {-1, -1, 0}, {0.5, 0.5, 0},    {2, 2, 0}};
    // Sharing edge 0-1: folded flat onto each other (same side) meets, opposite sides do not,
    // out of plane does not.
    EXPECT_TRUE(trianglesIntersect(p, {0, 1, 2}, {1, 0, 4}));
    EXPECT_FALSE(trianglesIntersect(p, {0, 1, 2}, {1, 0, 9}));
    EXPECT_FALSE(trianglesIntersect(p, {0, 1, 2}, {1, 0, 5}));
    // Sharing vertex 0: in plane and overlapping, in plane and apart, out of plane.
    EXPECT_TRUE(trianglesIntersect(p, {0, 1, 2}, {0, 3, 9}));  // edge 0-3 runs into the first
    EXPECT_FALSE(trianglesIntersect(p, {0, 1, 2}, {0, 8, 9}));
    EXPECT_FALSE(trianglesIntersect(p, {0, 1, 2}, {0, 5, 8}));
    EXPECT_TRUE(trianglesIntersect(p, {0, 1, 2}, {0, 6, 7}));  // far edge 6-7 pierces it
    // Disjoint ids: piercing, touching with a vertex (10 lies on edge 1-2), apart.
    EXPECT_TRUE(trianglesIntersect(p, {0, 1, 2}, {6, 7, 5}));
    EXPECT_TRUE(trianglesIntersect(p, {0, 1, 2}, {10, 3, 11}));
    EXPECT_FALSE(trianglesIntersect(p, {0, 1, 2}, {3, 11, 7}));
}

TEST(SurfaceIntersections, BvhFindsWhatBruteForceFinds) {
    std::mt19937 rng(26);
    std::uniform_real_distribution<double> u(0, 10), d(-0.8, 0.8);
    SurfaceMesh s;
    for (int t = 0; t < 600; ++t) {
        const Vec3d c{u(rng), u(rng), u(rng)};
        const auto base = Index(s.points.size());
        for (int k = 0; k < 3; ++k) s.points.push_back(c + Vec3d{d(rng), d(rng), d(rng)});
        s.triangles.push_back({base, base + 1, base + 2});
    }
    // Some triangles sharing corners with others, so every case of the pair test runs.
    for (int t = 0; t < 200; ++t) {
        const Triangle& a = s.triangles[std::size_t(t)];
        const auto base = Index(s.points.size());
        s.points.push_back(s.points[std::size_t(a[0])] + Vec3d{d(rng), d(rng), d(rng)});
        s.triangles.push_back({a[0], t % 2 ? a[1] : base, base});
        if (t % 2 == 0)
            s.points.push_back(s.points[std::size_t(a[2])] + Vec3d{d(rng), d(rng), d(rng)});
        if (t % 2 == 0) s.triangles.back()[1] = base + 1;
    }
    std::vector<Index> brute;
    for (std::size_t i = 0; i < s.triangles.size(); ++i)
        for (std::size_t j = 0; j < s.triangles.size(); ++j)
            if (i != j && trianglesIntersect(s.points, s.triangles[i], s.triangles[j])) {
                brute.push_back(Index(i));
                break;
            }
    ASSERT_GT(brute.size(), 20u);
    EXPECT_EQ(findSelfIntersectingTriangles(s, 1), brute);
    EXPECT_EQ(findSelfIntersectingTriangles(s, 2), brute);
}
