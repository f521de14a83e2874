// Fragment mode: a grid's pieces rendered apart and composited in depth order give the whole
// grid's image (box and a voxel torus knot, every camera kind, pieces 1..4, three methods).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include <tetcast/core/error.h>
#include <tetcast/io/pvtu_io.h>
#include <tetcast/render/fragment.h>
#include <tetcast/render/prepare_mesh.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/partition.h>

#include "reference.h"
#include "support/piece_grids.h"

using namespace tetcast;
using tetcast::reftest::maxAbsDiff;
using tetcast::reftest::ortho;
using tetcast::reftest::perspective;

namespace {

// A mesh prepared as the tool prepares it (prepareMesh), and its renderer.
struct Loaded {
    TetMesh mesh;
    std::unique_ptr<Renderer> renderer;
    explicit Loaded(TetMesh m) : mesh(std::move(m)), renderer(prepareMesh(mesh).renderer) {}
};

RenderSettings settings(const Camera& cam, const std::string& field, TraversalMethod method) {
    RenderSettings s = testdata::pieceGridSettings(cam, field, 56, 48);
    s.options.method = method;
    s.options.threads = 2;
    return s;
}

// The image of the pieces' fragments, composited in piece order (as ranks deliver them).
Image composite(std::vector<Loaded>& pieces, const RenderSettings& s, RenderStats& total) {
    std::vector<Fragment> all;
    for (Loaded& p : pieces) {
        RenderStats st;
        std::vector<Fragment> f = p.renderer->renderFragments(s, &st);
        all.insert(all.end(), f.begin(), f.end());
        total.lostRays += st.lostRays;
        total.crossings += st.crossings;
    }
    Image img(s.width, s.height);
    total.nanPixels =
        compositeFragments(all, 0, std::uint64_t(s.width) * s.height, img.rgba.data());
    return img;
}

void checkPieces(const TetMesh& whole, const std::string& name) {
    Loaded one(whole);
    const std::string dir = std::string(TETCAST_TEST_TMP) + "/fragments_" + name;
    std::filesystem::create_directories(dir);
    const std::vector<Camera> cams = {perspective({3.1, -2.2, 1.7}, {0, 0, 0}),
                                      ortho({0, 0, 5}, {0, 0, 0}, 3.2),
                                      perspective({0.85, 0.02, 0.01}, {0, 1, 0.2}, {0, 0, 1}, 70)};
    for (int n : {1, 2, 3, 4}) {
        const std::string path = dir + "/p" + std::to_string(n) + ".pvtu";
        writePvtu(whole, partitionTets(whole, n), n, path);
        std::vector<Loaded> pieces;
        pieces.reserve(std::size_t(n));  // a renderer refers to its mesh: no moves
        for (int k = 0; k < n; ++k) pieces.emplace_back(readPvtuPieces(path, {k}));
        for (std::size_t c = 0; c < cams.size(); ++c)
            for (TraversalMethod m :
                 {TraversalMethod::Lanes, TraversalMethod::Group, TraversalMethod::Bunyk})
                for (const char* field : {"f", "cell"}) {
                    const RenderSettings s = settings(cams[c], field, m);
                    RenderStats st1, stn;
                    const Image ref = one.renderer->render(s, &st1);
                    const Image img = composite(pieces, s, stn);
                    const std::string what = name + " pieces " + std::to_string(n) + " camera " +
                                             std::to_string(c) + " " + methodName(m) + " " + field;
                    EXPECT_EQ(st1.lostRays, 0u) << what;
                    EXPECT_EQ(stn.lostRays, 0u) << what;
                    EXPECT_EQ(stn.nanPixels, 0u) << what;
                    EXPECT_EQ(stn.crossings, st1.crossings) << what;
                    EXPECT_LE(maxAbsDiff(ref, img), 1e-6) << what;
                }
    }
}

TEST(Fragments, BoxPiecesCompositeToTheWholeImage) {
    checkPieces(testdata::fieldBox(), "box");
}

TEST(Fragments, KnotPiecesCompositeToTheWholeImage) {
    const TetMesh knot = testdata::fieldKnot(26);
    ASSERT_GT(knot.numTets(), 3000u);
    checkPieces(knot, "knot");
}

TEST(Fragments, DeterministicAndSeparateFromTheImagePath) {
    TetMesh box = makeBoxGrid(6, 6, 6, {-1, -1, -1}, {1, 1, 1});
    addPointField(box, "f", [](const Vec3d& q) { return 0.5 + 0.4 * q.x; });
    addCellField(box, "cell", [](const Vec3d& q) { return 0.5 + 0.3 * q.z; });
    Loaded one(box);
    RenderSettings s = settings(perspective({3, 2, 1.5}, {0, 0, 0}), "f", TraversalMethod::Lanes);
    const std::vector<Fragment> a = one.renderer->renderFragments(s);
    s.options.threads = 1;
    const std::vector<Fragment> b = one.renderer->renderFragments(s);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(Fragment)));
    // A convex grid: one run per ray that hits it.
    RenderStats st;
    one.renderer->render(s, &st);
    EXPECT_GT(a.size(), 0u);
    EXPECT_LE(a.size(), st.rays);
    // Termination is off in fragments: the composite is the image rendered without it.
    s.termination = 0.5;
    const std::vector<Fragment> c = one.renderer->renderFragments(s);
    ASSERT_EQ(c.size(), a.size());
    EXPECT_EQ(0, std::memcmp(a.data(), c.data(), a.size() * sizeof(Fragment)));
    s.options.aovDepth = true;
    EXPECT_THROW(one.renderer->renderFragments(s), ValueError);
    std::vector<Fragment> bad = {{7, 0, 0, 0, 0, 1, 1}};
    float px[4];
    EXPECT_THROW(compositeFragments(bad, 0, 1, px), ValueError);
}

}  // namespace
