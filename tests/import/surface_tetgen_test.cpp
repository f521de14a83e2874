// The TetGen bridge on generated surfaces: volumes, orientation, preserved boundaries, options,
// the refine callback, point clouds and every error path (none may crash or print). Real
// surfaces: surface_mesh2tet_test.cpp.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <random>
#include <stdexcept>

#include <tetcast/core/error.h>
#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_shapes.h>
#include <tetcast/tetgen/tetgen_bridge.h>

#include "surface_test_util.h"
#include "tetgen_test_util.h"

using namespace tetcast;
using tetcast::test::expectFaithful;
using tetcast::test::merged;
using tetcast::test::nonPositiveTets;
using tetcast::test::totalVolume;

TEST(TetgenBridge, GeneratedSurfaces) {
    TetgenOptions keep;
    keep.preserveSurface = true;
    expectFaithful(makeCubeSurface({0, 0, 0}, {1, 2, 3}), keep, "cube");
    expectFaithful(makeIcosphere({0, 0, 0}, 1, 2), keep, "icosphere");
    expectFaithful(makeTorus(2, 0.5, 24, 12), keep, "torus");
    TetgenOptions quality = keep;
    quality.radiusEdgeRatio = 1.5;
    quality.maxVolume = 0.01;
    expectFaithful(makeIcosphere({0, 0, 0}, 1, 2), quality, "icosphere q1.5 a0.01");
    expectFaithful(makeTorus(2, 0.5, 24, 12), quality, "torus q1.5 a0.01");
}

TEST(TetgenBridge, MaxVolumeBoundsEveryTet) {
    TetgenOptions options;
    options.maxVolume = 0.001;
    const TetMesh m = tetrahedralize(makeCubeSurface({0, 0, 0}, {1, 1, 1}), options);
    EXPECT_GT(m.numTets(), 1000u);
    for (const Tet& t : m.tets) {
        const double v = orient3dFast(m.points[std::size_t(t[0])], m.points[std::size_t(t[1])],
                                      m.points[std::size_t(t[2])], m.points[std::size_t(t[3])]) /
                         6;
        ASSERT_LE(v, 0.001 * (1 + 1e-9));
    }
    // Tiny bounds are passed without exponent notation (TetGen would misread "1e-06").
    options.maxVolume = 2e-6;
    const TetMesh fine = tetrahedralize(makeCubeSurface({0, 0, 0}, {0.05, 0.05, 0.05}), options);
    EXPECT_GT(fine.numTets(), 62u);
}

TEST(TetgenBridge, RefineCallbackSplitsWhereAsked) {
    const SurfaceMesh cube = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    TetgenOptions options;
    options.radiusEdgeRatio = 2.0;
    std::atomic<long> calls{0};
    options.refine = [&](const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
        ++calls;
        const Vec3d centroid = (a + b + c + d) * 0.25;
        return centroid.x < 0.5 && std::fabs(orient3dFast(a, b, c, d)) / 6 > 1e-4;
    };
    const TetMesh m = tetrahedralize(cube, options);
    EXPECT_GT(calls.load(), 0);
    std::size_t left = 0, right = 0;
    for (const Tet& t : m.tets) {
        const double x = (m.points[std::size_t(t[0])].x + m.points[std::size_t(t[1])].x +
                          m.points[std::size_t(t[2])].x + m.points[std::size_t(t[3])].x) /
                         4;
        (x < 0.5 ? left : right)++;
    }
    EXPECT_GT(left, 4 * right);
    EXPECT_NEAR(totalVolume(m), 1.0, 1e-9);
}

TEST(TetgenBridge, RefineCallbackExceptionPropagates) {
    TetgenOptions options;
    options.radiusEdgeRatio = 2.0;
    options.refine = [](const Vec3d&, const Vec3d&, const Vec3d&, const Vec3d&) -> bool {
        throw std::runtime_error("refine failed on purpose");
    };
    EXPECT_THROW(tetrahedralize(makeIcosphere({0, 0, 0}, 1, 1), options), std::runtime_error);
    // TetGen is usable again afterwards.
    EXPECT_GT(tetrahedralize(makeIcosphere({0, 0, 0}, 1, 1)).numTets(), 0u);
}

TEST(TetgenBridge, ExtraPointsAreInserted) {
    TetgenOptions options;
    options.preserveSurface = true;
    options.extraPoints = {{0.5, 0.5, 0.5}, {0.25, 0.25, 0.75}};
    const TetMesh m = tetrahedralize(makeCubeSurface({0, 0, 0}, {1, 1, 1}), options);
    EXPECT_EQ(m.numPoints(), 10u);
    EXPECT_NEAR(totalVolume(m), 1.0, 1e-12);
}

TEST(TetgenBridge, IntersectingCubesGiveConversionErrorNotACrash) {
    const SurfaceMesh s = merged(makeCubeSurface({0, 0, 0}, {1, 1, 1}),
                                 makeCubeSurface({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}));
    try {
        tetrahedralize(s);
        FAIL() << "no throw";
    } catch (const ConversionError& e) {
        EXPECT_NE(std::string(e.what()).find("intersects itself"), std::string::npos) << e.what();
    }
    EXPECT_EQ(findSelfIntersections(s).size(), 12u);
    EXPECT_TRUE(findSelfIntersections(makeTorus(2, 0.5, 24, 12)).empty());
}

TEST(TetgenBridge, OpenSurfaceGivesConversionError) {
    SurfaceMesh s = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    s.triangles.resize(10);
    try {
        tetrahedralize(s);
        FAIL() << "no throw";
    } catch (const ConversionError& e) {
        EXPECT_NE(std::string(e.what()).find("no tetrahedra"), std::string::npos) << e.what();
    }
}

TEST(TetgenBridge, InputTetgenWouldAbortOnIsRejected) {
    SurfaceMesh three;
    three.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    three.triangles = {{0, 1, 2}, {0, 2, 1}};
    EXPECT_THROW(tetrahedralize(three), ValueError);

    SurfaceMesh flatZ = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    for (auto& p : flatZ.points) p.z = 0;
    try {
        tetrahedralize(flatZ);
        FAIL() << "no throw";
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("zero extent along z"), std::string::npos);
    }
    SurfaceMesh slanted = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    for (auto& p : slanted.points) p.z = 1 - p.x - p.y;
    EXPECT_THROW(tetrahedralize(slanted), ValueError);

    SurfaceMesh badIndex = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    badIndex.triangles[3][1] = 8;
    EXPECT_THROW(tetrahedralize(badIndex), ValueError);
    SurfaceMesh collinear = makeCubeSurface({0, 0, 0}, {1, 1, 1});
    collinear.points.push_back({0.5, 0, 0});
    collinear.triangles.push_back({0, 1, 8});
    EXPECT_THROW(tetrahedralize(collinear), ValueError);

    TetgenOptions badRatio;
    badRatio.radiusEdgeRatio = 0.5;
    EXPECT_THROW(tetrahedralize(makeCubeSurface({0, 0, 0}, {1, 1, 1}), badRatio), ValueError);
}

TEST(TetgenBridge, PointCloudDelaunayFillsTheConvexHull) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<Vec3d> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                              {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
    for (int i = 0; i < 2000; ++i) pts.push_back({u(rng), u(rng), u(rng)});
    const TetMesh m = tetrahedralizePoints(pts);
    EXPECT_EQ(m.numPoints(), pts.size());
    EXPECT_EQ(nonPositiveTets(m), 0u);
    EXPECT_NEAR(totalVolume(m), 1.0, 1e-9);
    // About 6.5 tets per point for a uniform cloud.
    EXPECT_GT(m.numTets(), 5 * pts.size());
    EXPECT_LT(m.numTets(), 8 * pts.size());

    EXPECT_THROW(tetrahedralizePoints({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}), ValueError);
    EXPECT_THROW(tetrahedralizePoints({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 3, 0}}),
                 ValueError);
}

TEST(TetgenBridge, StdoutStaysClean) {
    testing::internal::CaptureStdout();
    tetrahedralize(makeIcosphere({0, 0, 0}, 1, 1));
    try {
        tetrahedralize(merged(makeCubeSurface({0, 0, 0}, {1, 1, 1}),
                              makeCubeSurface({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5})));
    } catch (const ConversionError&) {
    }
    findSelfIntersections(makeTorus(2, 0.5, 12, 6));
    EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
}
