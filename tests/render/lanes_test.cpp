// The lanes walk against group's: the same crossings (both decide from the exact signs), colours
// within float rounding of the hit points, and most crossings taken in the SIMD lanes.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <sstream>

#include <tetcast/render/renderer.h>
#include <tetcast/render/detail/tet_walk.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>

#include <support/prepared_mesh.h>
#include <support/transfer_functions.h>

#include "reference.h"

using namespace tetcast;
using tetcast::reftest::ortho;
using tetcast::reftest::perspective;

namespace {

constexpr double kLanesTol = 1e-6;  // lanes against group where faces are well shaped
constexpr double kExactTol = 1e-5;  // any method against the reference

using Prepared = test::PreparedMesh;

RenderSettings settings(const Camera& cam, int w, int h, const std::string& field) {
    RenderSettings s;
    s.camera = cam;
    s.width = w;
    s.height = h;
    s.field = field;
    s.transferFunction = test::skewedThreeStopTf();
    s.options.threads = 2;
    return s;
}

struct Comparison {
    double maxDiff = 0;
    std::uint64_t groupCrossings = 0, lanesCrossings = 0, laneSteps = 0, lost = 0;
    double laneShare() const {
        return lanesCrossings ? double(laneSteps) / double(lanesCrossings) : 0.0;
    }
};

// With `ref`, a pixel counts toward maxDiff only where lanes is farther than group from the
// double reference: near edges seen edge-on group's float hit points lose digits, lanes' double
// ones do not.
Comparison compare(Renderer& r, RenderSettings s, const Image* ref = nullptr) {
    Comparison c;
    RenderStats gs, ls;
    s.options.method = TraversalMethod::Group;
    const Image g = r.render(s, &gs);
    s.options.method = TraversalMethod::Lanes;
    const Image l = r.render(s, &ls);
    for (std::size_t i = 0; i < g.rgba.size(); ++i) {
        const double d = std::fabs(double(g.rgba[i]) - l.rgba[i]);
        if (ref && std::fabs(double(l.rgba[i]) - ref->rgba[i]) <=
                       std::fabs(double(g.rgba[i]) - ref->rgba[i]))
            continue;
        c.maxDiff = std::max(c.maxDiff, std::isnan(d) ? INFINITY : d);
    }
    c.groupCrossings = gs.crossings;
    c.lanesCrossings = ls.crossings;
    c.laneSteps = ls.laneSteps;
    c.lost = gs.lostRays + ls.lostRays + ls.nanPixels;
    return c;
}

std::string describe(const Comparison& c) {
    std::ostringstream os;
    os << "max diff " << c.maxDiff << ", crossings group " << c.groupCrossings << " lanes "
       << c.lanesCrossings << ", in lanes " << c.laneShare() << ", lost/NaN " << c.lost;
    return os.str();
}

}  // namespace

TEST(Lanes, TakesMostCrossingsInItsLanes) {
    // A generic view of a box grid, perspective and orthographic, point and cell data: entries
    // and exits are lane steps too, so the fallback is for rays within rounding of an edge or a
    // vertex, none in these views (every crossing is a lane's, measured).
    Prepared p(makeBoxGrid(10, 9, 8, {-1, -1, -1}, {1, 1, 1}, CubeSplit::Five));
    addPointField(p.mesh, "f",
                  [](const Vec3d& q) { return 0.5 + 0.4 * std::sin(3 * q.x + 2 * q.y * q.z); });
    addCellField(p.mesh, "c", [](const Vec3d& q) { return 0.5 + 0.4 * q.x * q.y; });
    Renderer r(p.mesh, p.topo);
    const Camera cams[] = {perspective({3.1, -2.3, 2.2}, {0.05, 0.02, -0.03}, {0, 0, 1}, 35),
                           ortho({2.9, 2.1, -1.7}, {0, 0, 0}, 3.2, {0, 0, 1})};
    for (const Camera& cam : cams)
        for (const char* field : {"f", "c"}) {
            const Comparison c = compare(r, settings(cam, 90, 70, field));
            SCOPED_TRACE(std::string(field) + (cam.orthographic ? " ortho" : " perspective"));
            EXPECT_EQ(c.lost, 0u) << describe(c);
            EXPECT_EQ(c.lanesCrossings, c.groupCrossings) << describe(c);
            EXPECT_LE(c.maxDiff, kLanesTol) << describe(c);
            if (walk::laneStepsCompiled()) {
                EXPECT_GT(c.laneShare(), 0.99) << describe(c);
            }
        }
}

TEST(Lanes, NearlyAxisAlignedViewsCrossLikeGroup) {
    // An axis-aligned orthographic view of a regular grid puts rays through its vertices and
    // edges (41 pixels over 2.05 units: a pixel centre every 0.05, a grid line every 0.5). Turned
    // by 2e-8 to 3e-7 radians, the rays pass within a few float ulps of them instead, where
    // rounding can flip a float sign: a lane must then hand the ray to group's step (crossings
    // equal). Where lanes does decide such a ray its exit point is the closer to the reference
    // (its double barycentrics against group's float ones). A perspective view of the same grid
    // for the generic case.
    Prepared p(makeBoxGrid(4, 4, 4, {-1, -1, -1}, {1, 1, 1}, CubeSplit::Six));
    addPointField(p.mesh, "f",
                  [](const Vec3d& q) { return 0.5 + 0.3 * q.x - 0.2 * q.y + 0.1 * q.z; });
    Renderer r(p.mesh, p.topo);
    for (double angle : {0.0, 1e-9, 2e-8, 5e-8, 1e-7, 3e-7, 1e-5})
        for (bool orthographic : {true, false}) {
            const Vec3d eye{4 * std::sin(angle), 4 * std::sin(0.7 * angle), 4};
            const Camera cam = orthographic ? ortho(eye, {0, 0, 0}, 2.05, {0, 1, 0})
                                            : perspective(eye, {0, 0, 0}, {0, 1, 0}, 30);
            const RenderSettings s = settings(cam, 41, 41, "f");
            const Image ref = reftest::referenceImage(p.mesh, s);
            const Comparison c = compare(r, s, &ref);
            SCOPED_TRACE("angle " + std::to_string(angle) + (orthographic ? " ortho" : " persp"));
            EXPECT_EQ(c.lost, 0u) << describe(c);
            EXPECT_EQ(c.lanesCrossings, c.groupCrossings) << describe(c);
            EXPECT_LE(c.maxDiff, kLanesTol) << describe(c);
        }
}

TEST(Lanes, SeededRandomBallsAndCamerasAgreeWithGroup) {
    // Jittered balls (slivers included) seen from random eyes: outside and inside the mesh,
    // perspective and orthographic, near and far.
    std::mt19937_64 rng(2026);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int round = 0; round < 12; ++round) {
        const TetMesh ball = makeBall(3 + round % 3, 1.0, {u(rng) * 10, u(rng) * 10, u(rng) * 10});
        const Vec3d centre = ball.bounds().center();
        // Interior vertices jittered, as far as the mesh stays unfolded (no tet turns inside
        // out): tets go thin, and rays meet edges at every angle.
        std::unique_ptr<Prepared> pp;
        for (double amp = 0.03;; amp *= 0.5) {
            TetMesh m = ball;
            for (Vec3d& q : m.points)
                if (length(q - centre) < 0.8) q = q + Vec3d{u(rng), u(rng), u(rng)} * amp;
            addPointField(
                m, "f", [](const Vec3d& q) { return 0.5 + 0.45 * std::sin(q.x + 2 * q.y - q.z); });
            pp = std::make_unique<Prepared>(std::move(m));
            if (pp->report.invertedFixed == 0) break;
        }
        const Prepared& p = *pp;
        Renderer r(p.mesh, p.topo);
        const Vec3d dir = normalize(Vec3d{u(rng), u(rng), u(rng)});
        const double dist = round % 4 == 0 ? 0.3 : 2 + 30 * std::fabs(u(rng));  // 0.3: inside
        const Camera cam = round % 3 == 2
                               ? ortho(centre + dir * dist, centre, 2.4, {0, 0, 1})
                               : perspective(centre + dir * dist, centre, {0, 0, 1},
                                             dist < 1 ? 90 : 2 * std::atan(1.3 / dist) * 57.3);
        RenderSettings s = settings(cam, 48, 36, "f");
        const Comparison c = compare(r, s);
        SCOPED_TRACE("round " + std::to_string(round));
        EXPECT_EQ(c.lost, 0u) << describe(c);
        EXPECT_EQ(c.lanesCrossings, c.groupCrossings) << describe(c);
        if (walk::laneStepsCompiled()) {
            EXPECT_GT(c.laneShare(), 0.5) << describe(c);
        }
        // Thin faces seen at a slant leave float barycentrics few digits: here the two walks'
        // hit points differ most, so each is held to the model's promise against the reference.
        const Image ref = reftest::referenceImage(p.mesh, s);
        s.options.method = TraversalMethod::Lanes;
        const double lanesErr = reftest::maxAbsDiff(r.render(s), ref);
        s.options.method = TraversalMethod::Group;
        const double groupErr = reftest::maxAbsDiff(r.render(s), ref);
        EXPECT_LE(lanesErr, kExactTol) << describe(c) << "; group's error " << groupErr;
        EXPECT_LE(groupErr, kExactTol) << describe(c);
    }
}

TEST(Lanes, FarEyesWideViewsAndFarMeshesCrossLikeGroup) {
    // The lanes' sign bound has a term for the double projection's error: it grows with the
    // eye's distance (orthographic), and perspective vertices projected beyond View::kLaneReach
    // are left to group's step. A grid far from the origin, seen from eyes 1e4 away (nearly
    // axis-aligned, so rays pass within ulps of edges, and generic), and a 160-degree view from
    // close by, whose outer vertices project beyond the reach. A regression check of those paths,
    // not of the projection term's size: with it set to 0 this test still passes (tried, eyes up
    // to 1e7 away), as the bound's factor 2 covers the actual errors here.
    const Vec3d c{1e5, -3e4, 2e4};
    Prepared p(makeBoxGrid(4, 4, 4, c - Vec3d{1, 1, 1}, c + Vec3d{1, 1, 1}, CubeSplit::Six));
    addPointField(p.mesh, "f", [&](const Vec3d& q) {
        const Vec3d d = q - c;
        return 0.5 + 0.3 * d.x - 0.2 * d.y + 0.1 * d.z;
    });
    Renderer r(p.mesh, p.topo);
    // The least share of crossings the lanes must take: none near the axis (every ray is within
    // ulps of an edge), most in the generic view (entries and exits aside), some in the wide one
    // (rays there cross a few large tets; its outer ones have corners beyond the reach).
    const struct {
        Camera cam;
        double minShare;
    } views[] = {
        {ortho(c + Vec3d{1e4 * std::sin(3e-7), 0, 1e4}, c, 2.05, {0, 1, 0}), 0.0},
        {ortho(c + normalize(Vec3d{0.3, -0.5, 0.8}) * 1e4, c, 2.6, {0, 0, 1}), 0.7},
        {perspective(c + Vec3d{0.2, -0.3, 1.05}, c, {0, 1, 0}, 160), 0.1},
    };
    for (const auto& view : views) {
        const RenderSettings s = settings(view.cam, 41, 41, "f");
        const Image ref = reftest::referenceImage(p.mesh, s);
        const Comparison k = compare(r, s, &ref);
        SCOPED_TRACE(view.cam.orthographic ? "ortho" : "perspective");
        EXPECT_EQ(k.lost, 0u) << describe(k);
        EXPECT_EQ(k.lanesCrossings, k.groupCrossings) << describe(k);
        EXPECT_LE(k.maxDiff, kLanesTol) << describe(k);
        if (walk::laneStepsCompiled() && view.minShare > 0) {
            EXPECT_GE(k.laneShare(), view.minShare) << describe(k);
        }
    }
}
