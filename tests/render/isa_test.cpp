// The render kernels at each instruction-set level (render/isa.h) on the CPU that runs the test:
// every method but lanes gives the same image bits on every level; lanes gives the same bits at
// AVX2 and AVX-512 (one rule, four or eight lanes a register), and at the SSE level (the same
// walk on emulated registers, its integrator's fused multiply-adds unfused) within one float
// rounding of theirs: the accumulators agree within 2e-11 relative
// (Integrator.LanesAgreeWithIntegrate, whose bound holds on every level).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <tetcast/core/error.h>
#include <tetcast/render/isa.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>

#include <support/isa_levels.h>
#include <support/prepared_mesh.h>
#include <support/transfer_functions.h>

#include "reference.h"

using namespace tetcast;

namespace {

RenderSettings settings(const Camera& cam, TraversalMethod method) {
    RenderSettings s;
    s.camera = cam;
    s.width = 96;
    s.height = 80;
    s.field = "f";
    s.transferFunction = test::skewedThreeStopTf();
    s.options.threads = 2;
    s.options.method = method;
    return s;
}

bool sameBits(const Image& a, const Image& b) {
    return a.rgba.size() == b.rgba.size() &&
           std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0;
}

// Largest |a - b| over the pixels in units of the larger value's float spacing (ulps), and the
// largest absolute difference.
void floatGap(const Image& a, const Image& b, double& ulps, double& absolute) {
    ulps = absolute = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) {
        const double x = a.rgba[i], y = b.rgba[i];
        const double d = std::fabs(x - y);
        const double spacing =
            std::nextafter(float(std::max(std::fabs(x), std::fabs(y))), INFINITY) -
            float(std::max(std::fabs(x), std::fabs(y)));
        absolute = std::max(absolute, d);
        if (d > 0) ulps = std::max(ulps, d / spacing);
    }
}

std::vector<test::PreparedMesh*> scenes() {
    static test::PreparedMesh ball([] {
        TetMesh m = makeBall(7, 1.0);
        addPointField(m, "f", [](const Vec3d& p) { return 0.5 + 0.4 * std::sin(3 * p.x) * p.y; });
        return m;
    }());
    static test::PreparedMesh box([] {
        TetMesh m = makeBoxGrid(9, 8, 7, {-1, -1, -1}, {1, 1, 1}, CubeSplit::Six);
        addPointField(m, "f", [](const Vec3d& p) {
            return 0.5 + 0.25 * std::sin(3 * p.x) * std::cos(2 * p.y) + 0.2 * p.z;
        });
        return m;
    }());
    return {&ball, &box};
}

std::vector<Camera> cameras() {
    return {reftest::perspective({2.6, -3.1, 1.7}, {0, 0, 0}),
            reftest::perspective({0.1, 0.2, 0.05}, {1, 0.3, 0.2}),
            reftest::ortho({0.3, -4, 0.8}, {0, 0, 0}, 2.6, {0, 0, 1})};
}

}  // namespace

TEST(Isa, NamesParseAndTheBestLevelIsSupported) {
    for (IsaLevel l : {IsaLevel::Sse4, IsaLevel::Avx2, IsaLevel::Avx512})
        EXPECT_EQ(parseIsa(isaName(l)), l);
    try {
        parseIsa("avx3");
        FAIL() << "parseIsa accepted avx3";
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("'avx3'"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(isaSupported(bestIsa()));
    EXPECT_TRUE(isaSupported(IsaLevel::Sse4) || isaNativeBuild());
    for (IsaLevel l : {IsaLevel::Sse4, IsaLevel::Avx2, IsaLevel::Avx512})
        if (!isaSupported(l)) {
            EXPECT_THROW(forceIsa(l), ValueError) << isaName(l);
        }
}

TEST(Isa, StatsNameTheLevelThatRan) {
    test::RestoreIsa restore;
    test::PreparedMesh& sc = *scenes()[0];
    Renderer r(sc.mesh, sc.topo);
    for (IsaLevel level : test::supportedLevels()) {
        forceIsa(level);
        RenderStats st;
        r.render(settings(cameras()[0], TraversalMethod::Lanes), &st);
        EXPECT_EQ(st.isa, isaName(level));
        EXPECT_EQ(st.toJson().at("isa"), isaName(level));
        EXPECT_GT(st.laneSteps, st.crossings / 2);  // every level has its lanes
    }
}

TEST(Isa, ForcedLevelsGiveTheSameOrBoundedImages) {
    test::RestoreIsa restore;
    const std::vector<IsaLevel> levels = test::supportedLevels();
    if (levels.size() < 2) GTEST_SKIP() << "one instruction-set level on this CPU or build";
    double worstUlps = 0, worstAbs = 0;
    for (test::PreparedMesh* sc : scenes()) {
        Renderer r(sc->mesh, sc->topo);
        for (const Camera& cam : cameras()) {
            for (TraversalMethod m :
                 {TraversalMethod::Bunyk, TraversalMethod::Vf, TraversalMethod::Index,
                  TraversalMethod::Group, TraversalMethod::Lanes}) {
                std::vector<Image> images;
                std::vector<RenderStats> stats;
                for (IsaLevel level : levels) {
                    forceIsa(level);
                    RenderStats st;
                    images.push_back(r.render(settings(cam, m), &st));
                    stats.push_back(st);
                    EXPECT_EQ(st.lostRays, 0u);
                }
                for (std::size_t i = 1; i < levels.size(); ++i) {
                    SCOPED_TRACE(std::string(methodName(m)) + " " + isaName(levels[0]) + " vs " +
                                 isaName(levels[i]));
                    EXPECT_EQ(stats[0].crossings, stats[i].crossings);
                    const bool fusedApart =
                        m == TraversalMethod::Lanes &&
                        (levels[0] == IsaLevel::Sse4) != (levels[i] == IsaLevel::Sse4);
                    if (!fusedApart) {
                        EXPECT_TRUE(sameBits(images[0], images[i]));
                        continue;
                    }
                    double ulps, absolute;
                    floatGap(images[0], images[i], ulps, absolute);
                    worstUlps = std::max(worstUlps, ulps);
                    worstAbs = std::max(worstAbs, absolute);
                    EXPECT_LE(ulps, 1.0);
                }
            }
        }
    }
    char text[64];
    std::snprintf(text, sizeof text, "%.3g ulps, %.3g absolute", worstUlps, worstAbs);
    RecordProperty("lanes_sse4_vs_avx_worst", text);
    std::printf("lanes sse4 vs avx levels: worst %s\n", text);
}
