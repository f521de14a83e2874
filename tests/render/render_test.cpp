// Renderer tests: analytic and reference-integrator comparisons, degenerate rays, non-convex
// meshes, cameras inside, far origin, extinction extremes, cell data, determinism, bad scenes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include <tetcast/core/error.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/render/renderer.h>
#include <tetcast/render/detail/tet_walk.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_ops.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>

#include <support/keep_tets.h>
#include <support/prepared_mesh.h>

#include "reference.h"
#include "render_fixtures.h"

using tetcast::reftest::ortho;
using tetcast::reftest::perspective;

using namespace tetcast;
using tetcast::reftest::maxAbsDiff;
using tetcast::reftest::referenceImage;

namespace {

using Prepared = test::PreparedMesh;
using reftest::linearField;
using test::threeStopTf;

RenderSettings settings(const Camera& cam, int w, int h, const std::string& field,
                        TransferFunction tf = threeStopTf()) {
    return reftest::imageSettings(cam, w, h, field, std::move(tf));
}

Image render(const Prepared& p, const RenderSettings& s, RenderStats* st = nullptr) {
    Renderer r(p.mesh, p.topo);
    return r.render(s, st);
}

void expectClean(const RenderStats& st) {
    EXPECT_EQ(st.lostRays, 0u);
    EXPECT_EQ(st.nanPixels, 0u);
}

}  // namespace

TEST(Render, SingleTetConstantMatchesClosedForm) {
    TetMesh m = makeSingleTet();
    addPointField(m, "c", [](const Vec3d&) { return 0.5; });
    Prepared p(std::move(m));
    const TransferFunction tf({0.0, 1.0}, {{1.0, 0.5, 0.25, 3.0}, {1.0, 0.5, 0.25, 3.0}});
    RenderSettings s = settings(perspective({1.2, 0.9, 1.5}, {0.25, 0.25, 0.25}), 48, 40, "c", tf);
    RenderStats st;
    const Image img = render(p, s, &st);
    expectClean(st);
    double worst = 0;
    int covered = 0;
    reftest::forEachPixelRay(s, [&](int i, int j, const Vec3d& o, const Vec3d& d) {
        const auto iv = reftest::clipRay(p.mesh, *p.mesh.findField("c"), o, d);
        double L = 0;
        for (const auto& x : iv) L += x.s1 - x.s0;
        covered += L > 0;
        const double a = -std::expm1(-3.0 * L);
        const float* px = img.pixel(i, j);
        worst = std::max({worst, std::fabs(px[0] - a), std::fabs(px[1] - 0.5 * a),
                          std::fabs(px[2] - 0.25 * a), std::fabs(px[3] - a)});
    });
    EXPECT_GT(covered, 100);
    EXPECT_LE(worst, 1e-5);
}

// H1: axis-aligned orthographic rays on a 1/32 lattice through every vertex, edge and face
// plane of a Kuhn (or 5-split) grid; a globally linear field makes the exact image the 1D
// integral along the box chord, whatever tets the walk visits.
class AxisAlignedGrid : public ::testing::TestWithParam<CubeSplit> {};

TEST_P(AxisAlignedGrid, EveryRayMatchesAnalyticChord) {
    TetMesh m = makeBoxGrid(8, 8, 8, {0, 0, 0}, {1, 1, 1}, GetParam());
    addPointField(m, "f", linearField);
    Prepared p(std::move(m));
    // 41 pixels over 41/32 world units: pixel centres at x = 0.5 + k/32, k = -20..20.
    RenderSettings s = settings(ortho({0.5, 0.5, 3.0}, {0.5, 0.5, 0.0}, 41.0 / 32.0), 41, 41, "f");
    for (auto method : {TraversalMethod::Group, TraversalMethod::Bunyk}) {
        s.options.method = method;
        RenderStats st;
        const Image img = render(p, s, &st);
        expectClean(st);
        double worst = 0;
        int inside = 0;
        reftest::forEachPixelRay(s, [&](int i, int j, const Vec3d& o, const Vec3d&) {
            const bool in = o.x >= 0 && o.x <= 1 && o.y >= 0 && o.y <= 1;
            const bool onBoundary = o.x == 0 || o.x == 1 || o.y == 0 || o.y == 1;
            std::array<double, 4> want{0, 0, 0, 0};
            if (in) {
                // Chord from z = 1 (s = 2) to z = 0 (s = 3).
                const reftest::RefInterval iv{2.0, 3.0, linearField({o.x, o.y, 1.0}),
                                              linearField({o.x, o.y, 0.0})};
                want = reftest::integrateIntervals({iv}, s.transferFunction);
                ++inside;
            }
            const float* px = img.pixel(i, j);
            double err = 0;
            for (int c = 0; c < 4; ++c)
                err = std::max(err, std::fabs(px[c] - want[std::size_t(c)]));
            if (onBoundary) {
                // A ray in a boundary face plane: either one-sided limit is right.
                double errOut = 0;
                for (int c = 0; c < 4; ++c) errOut = std::max(errOut, double(std::fabs(px[c])));
                err = std::min(err, errOut);
            }
            worst = std::max(worst, err);
        });
        EXPECT_EQ(inside, 33 * 33);
        EXPECT_LE(worst, 1e-5) << methodName(method);
    }
}

INSTANTIATE_TEST_SUITE_P(Splits, AxisAlignedGrid,
                         ::testing::Values(CubeSplit::Six, CubeSplit::Five));

// H2: perspective eye on the line of a vertical edge, so the central ray runs along it; plus
// tilted and generic views, against the reference.
TEST(Render, EdgeAlignedAndGenericPerspectiveMatchReference) {
    TetMesh m = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", [](const Vec3d& q) { return q.x * q.x + 0.5 * q.y + 0.3 * q.z * q.z; });
    Prepared p(std::move(m));
    const Camera cams[] = {perspective({0.5, 0.5, 2.5}, {0.5, 0.5, 0.0}, {0, 1, 0}, 50),
                           perspective({2.1, -1.3, 1.7}, {0.5, 0.5, 0.5}),
                           perspective({0.25, 0.75, -2.0}, {0.25, 0.75, 1.0}, {0, 1, 0}, 60)};
    for (const Camera& c : cams) {
        RenderSettings s = settings(c, 33, 33, "f");
        RenderStats st;
        const Image img = render(p, s, &st);
        expectClean(st);
        EXPECT_LE(maxAbsDiff(img, referenceImage(p.mesh, s)), 1e-5);
    }
}

TEST(Render, DisjointComponentsInDepthOrder) {
    TetMesh a = makeBoxGrid(3, 3, 2, {0, 0, 0}, {1, 1, 0.4}, CubeSplit::Five);
    TetMesh b = makeBoxGrid(3, 3, 2, {0.2, 0.1, 0.9}, {1.3, 1.2, 1.5}, CubeSplit::Six);
    addPointField(a, "f", [](const Vec3d&) { return 0.0; });
    addPointField(b, "f", [](const Vec3d&) { return 1.0; });
    appendMesh(a, b);
    Prepared p(std::move(a));
    const TransferFunction tf({0.0, 1.0}, {{1, 0, 0, 3}, {0, 0, 1, 2}});
    for (const Camera& c : {perspective({0.6, 0.5, 4.0}, {0.6, 0.6, 0.5}, {0, 1, 0}),
                            perspective({0.6, 0.5, -3.0}, {0.6, 0.6, 0.5}, {0, 1, 0})}) {
        RenderSettings s = settings(c, 40, 40, "f", tf);
        RenderStats st;
        const Image img = render(p, s, &st);
        expectClean(st);
        EXPECT_GT(st.entries, st.rays / 4);
        EXPECT_LE(maxAbsDiff(img, referenceImage(p.mesh, s)), 1e-5);
    }
}

namespace {
// A staircase torus: the tets of a box grid whose centroid lies in a torus. Non-convex, with a
// hole; rays leave and re-enter.
TetMesh voxelTorus(int n) {
    TetMesh g = makeBoxGrid(n, n, n / 2, {-1, -1, -0.5}, {1, 1, 0.5}, CubeSplit::Six);
    return test::keepTets(g, [](std::size_t, const Vec3d& c) {
        const double q = std::sqrt(c.x * c.x + c.y * c.y) - 0.6;
        return q * q + c.z * c.z < 0.3 * 0.3;
    });
}
}  // namespace

TEST(Render, NonConvexTorusReentersExactly) {
    TetMesh m = voxelTorus(16);
    addPointField(m, "f", [](const Vec3d& q) { return 0.5 + 0.5 * std::sin(3 * q.x) * q.y; });
    addCellField(m, "cell", [](const Vec3d& q) { return 0.5 + 0.4 * q.x; });
    Prepared p(std::move(m));
    for (const char* field : {"f", "cell"}) {
        RenderSettings s = settings(perspective({2.4, 0.3, 0.9}, {0, 0, 0}), 40, 32, field);
        RenderStats st;
        const Image img = render(p, s, &st);
        expectClean(st);
        EXPECT_GT(st.entries, st.rays / 3);  // many rays enter twice
        EXPECT_LE(maxAbsDiff(img, referenceImage(p.mesh, s)), 1e-5) << field;
    }
}

TEST(Render, CameraInsideOnFaceAndOnVertex) {
    TetMesh m = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", linearField);
    Prepared p(std::move(m));
    const Vec3d eyes[] = {{0.43, 0.37, 0.51}, {0.5, 0.5, 0.5}, {0.5, 0.3, 0.6}, {0.25, 0.25, 0.25}};
    for (const Vec3d& eye : eyes) {
        RenderSettings s = settings(perspective(eye, {0.9, 0.8, 0.7}, {0, 0, 1}, 70), 31, 29, "f");
        RenderStats st;
        const Image img = render(p, s, &st);
        expectClean(st);
        EXPECT_EQ(st.insideStarts, st.rays);
        EXPECT_LE(maxAbsDiff(img, referenceImage(p.mesh, s)), 1e-5)
            << eye.x << "," << eye.y << "," << eye.z;
    }
    // Orthographic origin plane through the mesh: nothing behind it counts.
    RenderSettings s = settings(ortho({0.5, 0.5, 0.5}, {0.3, 0.6, 1.5}, 1.4), 30, 30, "f");
    RenderStats st;
    const Image img = render(p, s, &st);
    expectClean(st);
    EXPECT_LE(maxAbsDiff(img, referenceImage(p.mesh, s)), 1e-5);
}

TEST(Render, FarFromOriginEqualsTranslatedImage) {
    const Vec3d off{1e6, 1e6, 1e6};
    TetMesh near = makeBoxGrid(16, 16, 16, {0, 0, 0}, {0.016, 0.016, 0.016}, CubeSplit::Six);
    TetMesh far = makeBoxGrid(16, 16, 16, off, off + Vec3d{0.016, 0.016, 0.016}, CubeSplit::Six);
    auto fld = [](const Vec3d& q) { return 0.5 + 20 * q.x - 10 * q.y + 15 * q.z; };
    addPointField(near, "f", fld);
    addPointField(far, "f", [&](const Vec3d& q) { return fld(q - off); });
    Prepared pn(std::move(near)), pf(std::move(far));
    const TransferFunction tf = threeStopTf(200.0);
    RenderSettings sn =
        settings(perspective({0.05, -0.03, 0.04}, {0.008, 0.008, 0.008}), 32, 32, "f", tf);
    RenderSettings sf = sn;
    sf.camera.eye = sn.camera.eye + off;
    sf.camera.target = sn.camera.target + off;
    RenderStats st;
    const Image a = render(pn, sn, &st);
    expectClean(st);
    const Image b = render(pf, sf, &st);
    expectClean(st);
    EXPECT_LE(maxAbsDiff(a, b), 1e-5);
    EXPECT_LE(maxAbsDiff(a, referenceImage(pn.mesh, sn)), 1e-5);
}

TEST(Render, HighAndNearZeroExtinctionAndCellData) {
    TetMesh m = makeBoxGrid(5, 5, 5, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five);
    addPointField(m, "f", linearField);
    addCellField(m, "cell", linearField);
    Prepared p(std::move(m));
    for (double scale : {1e4, 1e-6, 1.0})
        for (const char* field : {"f", "cell"}) {
            RenderSettings s = settings(perspective({1.9, -1.1, 1.6}, {0.5, 0.5, 0.5}), 24, 24,
                                        field, threeStopTf(scale));
            RenderStats st;
            const Image img = render(p, s, &st);
            expectClean(st);
            EXPECT_LE(maxAbsDiff(img, referenceImage(p.mesh, s)), 1e-5) << scale << " " << field;
        }
}

TEST(Render, EveryMethodSlotCountAndThreadCountGivesTheSameBits) {
    TetMesh m = voxelTorus(12);
    addPointField(m, "f", [](const Vec3d& q) { return 0.5 + 0.3 * q.x - 0.2 * q.y * q.z; });
    Prepared p(std::move(m));
    RenderSettings s = settings(perspective({2.0, 1.1, 1.3}, {0, 0, 0}), 64, 48, "f");
    s.options.threads = 1;
    s.options.method = TraversalMethod::Bunyk;
    const Image base = render(p, s);
    struct Case {
        TraversalMethod m;
        int slots, threads, tile, ways = 16;
        int usedWays = 0;  // what the stats report, where the slots are not a multiple
        bool hints = true;
    };
    for (const Case& c :
         {Case{TraversalMethod::Bunyk, 32, 2, 8}, Case{TraversalMethod::Vf, 16, 2, 8},
          Case{TraversalMethod::Index, 1, 1, 8}, Case{TraversalMethod::Index, 7, 3, 5},
          Case{TraversalMethod::Group, 32, 2, 8}, Case{TraversalMethod::Group, 1024, 1, 16},
          Case{TraversalMethod::Group, 3, 4, 1}, Case{TraversalMethod::Group, 32, 2, 8, 1},
          Case{TraversalMethod::Index, 64, 1, 4, 8}, Case{TraversalMethod::Vf, 24, 2, 8, 1},
          Case{TraversalMethod::Group, 32, 2, 8, 4}, Case{TraversalMethod::Group, 32, 1, 8, 32},
          Case{TraversalMethod::Group, 64, 2, 8, 32},
          Case{TraversalMethod::Index, 24, 2, 8, 16, 12},
          Case{TraversalMethod::Group, 7, 2, 8, 16, 7},
          Case{TraversalMethod::Group, 32, 2, 8, 16, 0, false},
          Case{TraversalMethod::Group, 4, 1, 16, 4, 0, false}}) {
        s.options.method = c.m;
        s.options.slots = c.slots;
        s.options.threads = c.threads;
        s.options.tile = c.tile;
        s.options.ways = c.ways;
        s.options.exitHints = c.hints;
        RenderStats st;
        const Image img = render(p, s, &st);
        expectClean(st);
        ASSERT_EQ(img.rgba.size(), base.rgba.size());
        EXPECT_EQ(0,
                  std::memcmp(img.rgba.data(), base.rgba.data(), base.rgba.size() * sizeof(float)))
            << methodName(c.m) << " slots " << c.slots << " threads " << c.threads;
        if (c.m != TraversalMethod::Bunyk) {
            EXPECT_EQ(st.bufferSlots, c.slots);
            EXPECT_EQ(st.bufferWays, c.usedWays ? c.usedWays : std::min(c.ways, c.slots));
            EXPECT_GT(st.bufferLookups, 0u);
            EXPECT_LE(st.bufferHits, st.bufferLookups);
            EXPECT_EQ(st.vdfiBytes, std::uint64_t(c.threads) * 88u *
                                        std::uint64_t(c.slots));  // record + key + age
        }
    }
}

TEST(Render, ExitHintsCutLookupsAndKeepTheImage) {
    // Many rays per tet (a 6^3 grid at 96^2): neighbours in a tile leave a tet by the same
    // face, so testing the last exit first saves most of the other faces' lookups.
    TetMesh m = makeBoxGrid(6, 6, 6, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five);
    addPointField(m, "f", linearField);
    Prepared p(std::move(m));
    RenderSettings s = settings(perspective({2.2, -1.6, 1.4}, {0.5, 0.5, 0.5}), 96, 96, "f");
    s.options.threads = 1;  // one buffer sees every tile in order: the counts are deterministic
    s.options.method = TraversalMethod::Group;  // the hints are group traversal's
    ASSERT_TRUE(s.options.exitHints);           // the default
    RenderStats on, off;
    const Image a = render(p, s, &on);
    s.options.exitHints = false;
    const Image b = render(p, s, &off);
    expectClean(on);
    EXPECT_EQ(on.crossings, off.crossings);
    EXPECT_EQ(0, std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)));
    // Without hints a crossing looks up 2 faces on average (the exit is equally likely any of
    // the 3 candidates); with them well under 1.5.
    EXPECT_GT(double(off.bufferLookups), 1.8 * double(off.crossings));
    EXPECT_LT(double(on.bufferLookups), 1.5 * double(on.crossings));
    EXPECT_LE(on.bufferLookups - on.bufferHits, off.bufferLookups - off.bufferHits);
}

TEST(Render, AutoTileFollowsTheTetSizeOnScreenAndKeepsTheImage) {
    // A 12^3 grid (6 tets per cube, edge ~0.06) seen whole: a few pixels per tet edge at
    // 64^2, ~20 at 512^2. The buffered methods' tile follows the tets' size on screen (group's
    // here); the lanes walk's is 8 at both sizes where it has its SIMD steps.
    TetMesh m = makeBoxGrid(12, 12, 12, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", linearField);
    Prepared p(std::move(m));
    RenderSettings s = settings(perspective({2.2, -1.6, 1.4}, {0.5, 0.5, 0.5}), 64, 64, "f");
    ASSERT_EQ(s.options.tile, 0);  // auto is the default
    const bool simdLanes = walk::laneStepsCompiled();
    for (int size : {64, 512}) {
        RenderSettings l = s;
        l.width = l.height = size;
        l.options.method = TraversalMethod::Lanes;
        RenderStats st;
        render(p, l, &st);
        EXPECT_EQ(st.tile, simdLanes ? 8 : size == 64 ? 4 : 16) << size;
    }
    s.options.method = TraversalMethod::Group;
    RenderStats small, large;
    const Image autoImg = render(p, s, &small);
    EXPECT_EQ(small.tile, 4);
    s.options.tile = 8;
    const Image fixed = render(p, s);
    EXPECT_EQ(0, std::memcmp(autoImg.rgba.data(), fixed.rgba.data(),
                             autoImg.rgba.size() * sizeof(float)));
    s.options.tile = 0;
    s.width = s.height = 512;
    render(p, s, &large);
    EXPECT_EQ(large.tile, 16);
    s.options.tile = 5;
    RenderStats given;
    render(p, s, &given);
    EXPECT_EQ(given.tile, 5);
}

TEST(Render, EveryMethodGivesTheSameBitsWithTerminationAndAovs) {
    // Group traversal integrates a round's segments after its steps, then applies depth and
    // early termination: rays must still end at the same crossing as walked one by one, with
    // the same depth, crossing count and colour. Point and cell data, hints on and off.
    TetMesh m = voxelTorus(12);
    addPointField(m, "f", [](const Vec3d& q) { return 0.5 + 0.3 * q.x - 0.2 * q.y * q.z; });
    addCellField(m, "cell", [](const Vec3d& q) { return 0.5 + 0.4 * q.x; });
    Prepared p(std::move(m));
    for (const char* field : {"f", "cell"}) {
        RenderSettings s =
            settings(perspective({2.0, 1.1, 1.3}, {0, 0, 0}), 48, 40, field, threeStopTf(40.0));
        s.termination = 0.3;
        s.options.aovDepth = true;
        s.options.aovCrossings = true;
        s.options.depthThreshold = 0.4;
        s.options.threads = 2;
        s.options.method = TraversalMethod::Bunyk;
        RenderStats baseStats;
        const Image base = render(p, s, &baseStats);
        expectClean(baseStats);
        for (TraversalMethod method :
             {TraversalMethod::Group, TraversalMethod::Index, TraversalMethod::Vf}) {
            for (bool hints : {true, false}) {
                s.options.method = method;
                s.options.exitHints = hints;
                RenderStats st;
                const Image img = render(p, s, &st);
                expectClean(st);
                const std::string what = std::string(field) + " " + methodName(method);
                EXPECT_EQ(st.crossings, baseStats.crossings) << what;
                EXPECT_EQ(0, std::memcmp(img.rgba.data(), base.rgba.data(),
                                         base.rgba.size() * sizeof(float)))
                    << what;
                for (const char* aov : {"Z", "crossings"}) {
                    ASSERT_TRUE(img.extra.count(aov)) << aov;
                    EXPECT_EQ(0, std::memcmp(img.extra.at(aov).data(), base.extra.at(aov).data(),
                                             base.extra.at(aov).size() * sizeof(float)))
                        << what << " " << aov;
                }
            }
        }
        // Termination must have cut rays short here, or the test shows nothing.
        s.termination = 0;
        RenderStats full;
        render(p, s, &full);
        EXPECT_LT(baseStats.crossings, full.crossings * 9 / 10) << field;
    }
}

TEST(Render, RendererThatConsumesItsTopologyGivesTheSameBits) {
    // Renderer(mesh, Topology&&) frees the topology while it builds: it must read everything it
    // needs first. Re-entry (torus), an eye inside and cell data cover the boundary list, the
    // eye's tet and the tet ids.
    TetMesh m = voxelTorus(10);
    addPointField(m, "f", [](const Vec3d& q) { return 0.5 + 0.3 * q.x - 0.2 * q.y * q.z; });
    addCellField(m, "cell", [](const Vec3d& q) { return 0.5 + 0.4 * q.y; });
    Prepared p(std::move(m));
    Topology copy = p.topo;
    Renderer kept(p.mesh, p.topo), consumed(p.mesh, std::move(copy));
    EXPECT_EQ(copy.numFaces(), 0u);
    EXPECT_TRUE(copy.tetNeighbors.empty() && copy.tetFaces.empty() && copy.boundaryFaces.empty());
    const Bounds3d bb = p.mesh.bounds();
    // An eye inside the torus's tube (the ring of radius 0.6 about the origin, as voxelTorus).
    const Vec3d inTube = p.mesh.points[std::size_t(p.mesh.tets[0][0])] * 0.25 +
                         p.mesh.points[std::size_t(p.mesh.tets[0][1])] * 0.25 +
                         p.mesh.points[std::size_t(p.mesh.tets[0][2])] * 0.25 +
                         p.mesh.points[std::size_t(p.mesh.tets[0][3])] * 0.25;
    const Camera cams[] = {perspective({1.9, 1.2, 1.4}, bb.center()),
                           perspective(inTube, bb.center() + Vec3d{0.1, 0.2, 0.05})};
    for (int c = 0; c < 2; ++c)
        for (const char* field : {"f", "cell"}) {
            RenderSettings s = settings(cams[c], 40, 36, field, threeStopTf(8.0));
            for (TraversalMethod method : {TraversalMethod::Group, TraversalMethod::Bunyk}) {
                s.options.method = method;
                RenderStats a, b;
                const Image ia = kept.render(s, &a), ib = consumed.render(s, &b);
                expectClean(b);
                EXPECT_GT(b.crossings, 0u);
                EXPECT_EQ(a.crossings, b.crossings);
                EXPECT_EQ(a.entries, b.entries);
                EXPECT_EQ(a.insideStarts, b.insideStarts);
                EXPECT_EQ(b.insideStarts > 0, c == 1);
                EXPECT_EQ(
                    0, std::memcmp(ia.rgba.data(), ib.rgba.data(), ia.rgba.size() * sizeof(float)))
                    << field << " " << methodName(method);
            }
        }
}

TEST(Render, EarlyTerminationErrorIsBounded) {
    TetMesh m = makeBoxGrid(6, 6, 6, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", linearField);
    Prepared p(std::move(m));
    RenderSettings s =
        settings(perspective({2.0, -1.4, 1.2}, {0.5, 0.5, 0.5}), 32, 32, "f", threeStopTf(6.0));
    RenderStats full, early;
    const Image a = render(p, s, &full);
    s.termination = 0.02;
    const Image b = render(p, s, &early);
    EXPECT_LE(maxAbsDiff(a, b), 0.02);
    EXPECT_LT(early.crossings, full.crossings);
}

TEST(Render, AovsDepthAndCrossings) {
    TetMesh m = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", [](const Vec3d&) { return 0.5; });
    Prepared p(std::move(m));
    const TransferFunction tf({0.0, 1.0}, {{1, 1, 1, 2}, {1, 1, 1, 2}});
    RenderSettings s = settings(ortho({0.5, 0.5, 3}, {0.5, 0.5, 0}, 0.5), 8, 8, "f", tf);
    s.options.aovDepth = true;
    s.options.aovCrossings = true;
    s.options.depthThreshold = 0.5;
    const Image img = render(p, s);
    ASSERT_TRUE(img.extra.count("Z"));
    ASSERT_TRUE(img.extra.count("crossings"));
    // sigma = 2 from z=1 down: alpha 0.5 at ln 2 / 2 past the entry at distance 2.
    EXPECT_NEAR(img.extra.at("Z")[27], 2.0 + std::log(2.0) / 2.0, 1e-5);
    EXPECT_GE(img.extra.at("crossings")[27], 4.f);
}

TEST(Render, BadSettingsGiveClearErrors) {
    TetMesh m = makeSingleTet();
    addPointField(m, "f", [](const Vec3d&) { return 0.5; });
    Prepared p(std::move(m));
    Renderer r(p.mesh, p.topo);
    RenderSettings s = settings(perspective({2, 2, 2}, {0, 0, 0}), 8, 8, "nope");
    try {
        r.render(s);
        FAIL();
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("'nope'"), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("f"), std::string::npos);
    }
    s.field = "f";
    s.width = 0;
    EXPECT_THROW(r.render(s), ValueError);
    s.width = 8;
    s.camera.target = s.camera.eye;
    EXPECT_THROW(r.render(s), ValueError);
}

TEST(Scene, ParsesAndRejectsBadScenes) {
    const std::string good = R"({"mesh": "m.vtu", "field": "f",
        "camera": {"eye": [0,0,5], "target": [0,0,0], "up": [0,1,0], "fov_y": 30},
        "image": {"width": 64, "height": 32},
        "transfer_function": {"points": [[0, 0,0,0, 0], [1, 1,0.6,0.2, 4]]},
        "termination": 0.01, "render": {"method": "index", "slots": 16, "integrator": "exact"}})";
    const Scene s = parseScene(good, "good.json", "/data");
    EXPECT_EQ(s.width, 64);
    EXPECT_EQ(s.render.method, TraversalMethod::Index);
    EXPECT_EQ(s.render.slots, 16);
    EXPECT_TRUE(s.render.exitHints);
    std::string noHints = good;
    noHints.replace(noHints.find("\"slots\": 16"), 11, "\"slots\": 16, \"exit_hints\": false");
    EXPECT_FALSE(parseScene(noHints, "good.json", "").render.exitHints);
    EXPECT_EQ(s.meshPath(1), "/data/m.vtu");
    auto expectError = [&](const std::string& text, const std::string& needle) {
        try {
            parseScene(text, "bad.json", "");
            ADD_FAILURE() << "no error for " << needle;
        } catch (const ValueError& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
        }
    };
    auto edit = [&](const std::string& from, const std::string& to) {
        std::string t = good;
        t.replace(t.find(from), from.size(), to);
        return t;
    };
    expectError(edit("\"termination\"", "\"terminaton\""), "unknown key 'terminaton'");
    expectError(edit("\"up\"", "\"upp\""), "unknown key 'camera.upp'");
    expectError(edit("[1, 1,0.6,0.2, 4]", "[0, 1,0.6,0.2, 4]"), "control point 1");
    expectError(edit("\"width\": 64", "\"width\": 0"), "empty");
    expectError(edit("\"index\"", "\"fast\""), "unknown method 'fast'");
    expectError(edit("\"slots\": 16", "\"slots\": 5000"), "slots");
    expectError(edit("\"slots\": 16", "\"slots\": 16, \"exit_hints\": 1"), "exit_hints");
    expectError(edit("\"exact\"", "\"sampled:x\""), "sampled:x");
    expectError("{\"mesh\": 1}", "mesh");
    expectError("{not json", "not valid JSON");
}

TEST(Scene, FramePatternsAndOrbit) {
    EXPECT_EQ(applyFramePattern("smoke.####.vtu", 1), "smoke.0001.vtu");
    EXPECT_EQ(applyFramePattern("a#b##", 7), "a7b07");
    EXPECT_EQ(applyFramePattern("x.#.exr", 123), "x.123.exr");
    Orbit o;
    o.center = {1, 2, 3};
    o.radius = 2;
    o.count = 4;
    o.up = {0, 0, 1};
    o.elevationDeg = 0;
    const Camera c0 = o.camera(0), c1 = o.camera(1);
    EXPECT_NEAR(c0.eye.x, 3, 1e-12);  // azimuth 0 on +X
    EXPECT_NEAR(c1.eye.y, 4, 1e-12);  // counter-clockwise about +Z
}
