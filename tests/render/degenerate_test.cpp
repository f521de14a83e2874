// Every degenerate configuration of degenerate_cases.h, rendered with every method,
// against the brute-force double reference (reference.h: per-tet plane clipping, no traversal,
// none of the walk's predicates). Targets: max abs error <= 1e-6 for lanes (the default) and
// <= 1e-5 for every method, no lost ray, no NaN, no degenerate exit on a mesh without flat
// tets; the VDFI methods give the same bits, and every method the same bits on 1 and 2 threads.
//
// A ray that lies in a plane of the hull (an eye on the boundary, a pixel centre on a boundary
// plane) has two answers: in or out of the mesh. The walk's tie rule shifts the ray by an
// infinitesimal along r, then u (tet_walk.cpp, rule 2): a pixel passes if it matches the
// reference of the ray itself or of that ray shifted by 1e-9 of the image along r and 1e-11
// along u (elsewhere the two agree: the integral is continuous in the ray).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>

#include <tetcast/tet/folds.h>
#include <tetcast/tet/generators.h>

#include "degenerate_cases.h"
#include "reference.h"

using namespace tetcast;
using namespace tetcast::degen;

namespace {

constexpr TraversalMethod kMethods[] = {TraversalMethod::Bunyk, TraversalMethod::Vf,
                                        TraversalMethod::Index, TraversalMethod::Group,
                                        TraversalMethod::Lanes};

// The reference of pixel (i, j)'s ray at screen (X + dx, Y + dy).
std::array<float, 4> referencePixel(const PreparedMesh& p, const RenderSettings& s,
                                    const CameraFrame& cam, int i, int j, double dx, double dy) {
    const double X = cam.screenX(i) + dx, Y = cam.screenY(j) + dy;
    const auto rgba = reftest::integrateIntervals(
        reftest::clipRay(p.mesh, *p.mesh.findField(s.field), cam.origin(X, Y),
                         normalize(cam.rawDirection(X, Y))),
        s.transferFunction);
    return {float(rgba[0]), float(rgba[1]), float(rgba[2]), float(rgba[3])};
}

// The reference image, and per pixel on demand the shifted ray's (the other one-sided limit).
class References {
  public:
    References(const PreparedMesh& p, const RenderSettings& s)
        : mP(p),
          mS(s),
          mCam(s.camera, s.width, s.height),
          mRef(s.width, s.height),
          mAlt(std::size_t(s.width) * std::size_t(s.height)),
          mHaveAlt(std::size_t(s.width) * std::size_t(s.height), 0) {
        for (int j = 0; j < s.height; ++j)
            for (int i = 0; i < s.width; ++i) {
                const auto px = referencePixel(p, s, mCam, i, j, 0, 0);
                std::copy(px.begin(), px.end(), mRef.pixel(i, j));
            }
        // The shift: 1e-9 of the image, and a few ulps at least of an orthographic ray's origin.
        const double far = s.camera.orthographic
                               ? 1e-15 * std::max({std::fabs(mCam.eye.x), std::fabs(mCam.eye.y),
                                                   std::fabs(mCam.eye.z)})
                               : 0.0;
        mDx = std::max(1e-9 * mCam.halfW, far);
        mDy = std::max(1e-11 * mCam.halfH, far / 2);
    }
    const float* ref(int i, int j) const { return mRef.pixel(i, j); }
    const float* alt(int i, int j) {
        const std::size_t k = std::size_t(j) * std::size_t(mS.width) + std::size_t(i);
        if (!mHaveAlt[k]) {
            mAlt[k] = referencePixel(mP, mS, mCam, i, j, mDx, mDy);
            mHaveAlt[k] = 1;
        }
        return mAlt[k].data();
    }

  private:
    const PreparedMesh& mP;
    const RenderSettings& mS;
    CameraFrame mCam;
    Image mRef;
    std::vector<std::array<float, 4>> mAlt;
    std::vector<char> mHaveAlt;
    double mDx = 0, mDy = 0;
};

struct PixelError {
    double worst = 0;
    int i = -1, j = -1;
};

double pixelDiff(const float* a, const float* b) {
    double d = 0;
    for (int c = 0; c < 4; ++c) {
        const double x = std::fabs(double(a[c]) - double(b[c]));
        d = std::isnan(x) ? INFINITY : std::max(d, x);
    }
    return d;
}

// Per pixel the smaller of the errors against the two references (the shifted one only where
// the first is off by more than tol); the largest over the image (NaN: infinite).
PixelError errorAgainst(const Image& img, References& refs, double tol) {
    PixelError e;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            double m = pixelDiff(img.pixel(i, j), refs.ref(i, j));
            if (m > tol) m = std::min(m, pixelDiff(img.pixel(i, j), refs.alt(i, j)));
            if (m > e.worst || e.i < 0) e = {m, i, j};
        }
    return e;
}

struct FamilyResult {
    int cases = 0;
    std::uint64_t rays = 0;
    std::map<std::string, double> worst;  // per method
};

void runSeed(std::uint64_t seed, const std::string& family, FamilyResult& fr) {
    const std::vector<DegenerateCase> cases = degenerateCases(seed, family);
    ASSERT_FALSE(cases.empty()) << family;
    int index = 0;
    const char* only = std::getenv("DEGEN_ONLY");  // a substring of "family: name", to debug
    for (const DegenerateCase& c : cases) {
        if (only && (c.family + ": " + c.name).find(only) == std::string::npos) continue;
        SCOPED_TRACE(c.family + ": " + c.name + " (seed " + std::to_string(seed) + ")");
        const PreparedMesh& p = *c.mesh;
        References refs(p, c.settings);
        ++fr.cases;
        fr.rays += std::uint64_t(c.settings.width) * std::uint64_t(c.settings.height);
        Renderer r(p.mesh, p.topo);
        Image firstVdfi;
        const bool threadCheck = index++ % 4 == 0;
        for (const TraversalMethod m : kMethods) {
            RenderSettings s = c.settings;
            s.options.method = m;
            RenderStats st;
            const Image img = r.render(s, &st);
            const std::string name = methodName(m);
            EXPECT_EQ(st.lostRays, 0u) << name;
            EXPECT_EQ(st.nanPixels, 0u) << name;
            if (p.report.zeroVolume == 0) {
                EXPECT_EQ(st.degenerateExits, 0u) << name;
            }
            const double tol = m == TraversalMethod::Lanes ? 1e-6 : 1e-5;
            const PixelError e = errorAgainst(img, refs, 1e-7);
            EXPECT_LE(e.worst, tol)
                << name << " at pixel (" << e.i << ", " << e.j << ") of " << s.width << "x"
                << s.height << ": got alpha " << img.pixel(e.i, e.j)[3] << ", reference "
                << refs.ref(e.i, e.j)[3];
            double& w = fr.worst[name];
            w = std::max(w, e.worst);
            if (m != TraversalMethod::Lanes) {
                if (firstVdfi.rgba.empty())
                    firstVdfi = img;
                else
                    EXPECT_EQ(0, std::memcmp(img.rgba.data(), firstVdfi.rgba.data(),
                                             img.rgba.size() * sizeof(float)))
                        << name << " differs from bunyk";
            }
            if (threadCheck) {
                s.options.threads = 1;
                const Image one = r.render(s);
                EXPECT_EQ(0, std::memcmp(img.rgba.data(), one.rgba.data(),
                                         img.rgba.size() * sizeof(float)))
                    << name << ": 1 and 2 threads differ";
            }
        }
    }
}

}  // namespace

class DegenerateFamily : public ::testing::TestWithParam<std::string> {};

// One family, two seeds: each family is its own ctest entry (they run in parallel).
TEST_P(DegenerateFamily, EveryMethodMatchesTheReference) {
    FamilyResult r;
    for (std::uint64_t seed : {1u, 2u}) runSeed(seed, GetParam(), r);
    std::ostringstream os;
    os << r.cases << " cases, " << r.rays << " rays (x5 methods); worst abs error";
    for (const auto& [m, w] : r.worst) os << " " << m << " " << w;
    std::printf("%-20s %s\n", GetParam().c_str(), os.str().c_str());
    RecordProperty("summary", os.str());
}

INSTANTIATE_TEST_SUITE_P(Generated, DegenerateFamily, ::testing::ValuesIn(degenerateFamilies()),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                             std::string n = i.param;
                             for (char& ch : n)
                                 if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                             return n;
                         });

namespace {

// A Kuhn grid with its interior vertex (2, 2, 2), at x = y = z = 0.5, pushed through the
// plane z = 0.75, and a smooth field "f".
TetMesh foldedGrid() {
    TetMesh grid = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    grid.points[(2 * 5 + 2) * 5 + 2] = {0.55, 0.47, 0.83};
    addPointField(grid, "f", [](const Vec3d& q) { return 0.2 + 0.5 * q.x * q.y + 0.3 * q.z; });
    return grid;
}

// The folded grid's view: a small image from above one corner.
RenderSettings foldedGridSettings() {
    RenderSettings s;
    s.camera = reftest::perspective({2.2, -1.6, 1.9}, {0.5, 0.5, 0.55});
    s.width = 33;
    s.height = 31;
    s.field = "f";
    s.transferFunction = TransferFunction({0.0, 1.0}, {{0.2, 0.4, 0.9, 1.5}, {1.0, 0.8, 0.3, 2.5}});
    return s;
}

}  // namespace

// A folded grid (an interior vertex of a Kuhn grid pushed through the lattice
// plane above it: the tets above it turn inside out, validation makes them positive, and they
// then overlap their neighbours). Validation counts and names the folds apart from the flips,
// from the topology as from the adjacency; the render reports them and renders the mesh as if
// cut along its folded faces (renderer.cpp) in every method alike: no ray lost, the VDFI methods
// the same bits, lanes within 1e-6 of them, the same bits on 1 and 2 threads. Without the cut,
// bunyk, vf, index and group lost 13 rays here (back and forth between two tets on one side of
// a face), and the methods differed by 0.3.
TEST(FoldedGrid, DetectedAndReportedByValidationAndRender) {
    const PreparedMesh p(foldedGrid());
    EXPECT_GT(p.report.invertedFixed, 0u);
    const FoldReport& folds = p.report.folds;
    ASSERT_GT(folds.foldedTets, 0u);
    EXPECT_GT(folds.foldedFaces, 0u);
    ASSERT_FALSE(folds.foldedTetIds.empty());
    EXPECT_TRUE(std::is_sorted(folds.foldedTetIds.begin(), folds.foldedTetIds.end()));
    // Every listed tet has a neighbour on its own side of their face.
    for (const Index t : folds.foldedTetIds) {
        bool found = false;
        for (int k = 0; k < 4; ++k) {
            const Index n = p.topo.tetNeighbors[std::size_t(t)][std::size_t(k)];
            if (n == kNoIndex) continue;
            const Tet& q = p.mesh.tets[std::size_t(t)];
            const int* c = kTetFaceCorners[k];
            const Vec3d* P = p.mesh.points.data();
            Index opp = kNoIndex;
            for (Index v : p.mesh.tets[std::size_t(n)])
                if (v != q[std::size_t(c[0])] && v != q[std::size_t(c[1])] &&
                    v != q[std::size_t(c[2])])
                    opp = v;
            const Vec3d &A = P[q[std::size_t(c[0])]], &B = P[q[std::size_t(c[1])]],
                        &C = P[q[std::size_t(c[2])]];
            found |= orient3dSign(A, B, C, P[q[std::size_t(k)]]) == orient3dSign(A, B, C, P[opp]);
        }
        EXPECT_TRUE(found) << "tet " << t;
    }
    // The same from the adjacency as from the topology; none in an unfolded grid.
    TetAdjacency adj;
    TetMesh copy = p.mesh;
    ValidationOptions folding;
    folding.checkFolds = true;
    const ValidationReport viaAdjacency = validateMesh(copy, folding, nullptr, &adj);
    EXPECT_EQ(viaAdjacency.folds.foldedTetIds, folds.foldedTetIds);
    EXPECT_EQ(validateMesh(copy, ValidationOptions{}, nullptr, &adj).folds.foldedTets, 0u)
        << "folds are found only when asked for";
    const FoldReport again = findFolds(p.mesh, adj, 1);
    EXPECT_EQ(again.foldedTets, folds.foldedTets);
    EXPECT_EQ(again.foldedFaces, folds.foldedFaces);
    EXPECT_EQ(again.foldedTetIds, folds.foldedTetIds);
    const PreparedMesh plain(makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five));
    EXPECT_EQ(plain.report.folds.foldedTets, 0u);

    Renderer r(p.mesh, p.topo);
    RenderSettings s = foldedGridSettings();
    Image bunyk;
    double spread = 0;
    for (const TraversalMethod m : kMethods) {
        s.options.method = m;
        s.options.threads = 2;
        RenderStats st;
        const Image img = r.render(s, &st);
        EXPECT_EQ(st.lostRays, 0u) << methodName(m);
        EXPECT_EQ(st.nanPixels, 0u) << methodName(m);
        EXPECT_EQ(st.foldedTets, folds.foldedTets) << methodName(m);
        EXPECT_EQ(st.foldedTetIds, folds.foldedTetIds) << methodName(m);
        s.options.threads = 1;
        const Image one = r.render(s);
        EXPECT_EQ(0, std::memcmp(one.rgba.data(), img.rgba.data(), img.rgba.size() * 4))
            << methodName(m) << ": 1 and 2 threads differ";
        if (bunyk.rgba.empty()) {
            bunyk = img;
            continue;
        }
        const double d = reftest::maxAbsDiff(img, bunyk);
        spread = std::max(spread, d);
        if (m == TraversalMethod::Lanes)
            EXPECT_LE(d, 1e-6) << "lanes";
        else
            EXPECT_EQ(d, 0.0) << methodName(m) << " differs from bunyk";
    }
    RecordProperty("method_spread", std::to_string(spread));
    std::printf("folded grid: %zu folded tets, %zu folded faces; methods differ by up to %g\n",
                folds.foldedTets, folds.foldedFaces, spread);
}

// prepareMesh tells the renderer validation's verdict (every tet positive) so that it tests no
// tet's orientation: the same folds and the same bits as the renderer that tests them all.
TEST(FoldedGrid, KnownOrientationRendersTheSameBits) {
    TetMesh grid = foldedGrid();
    TetAdjacency adj;
    const ValidationReport report = validateMesh(grid, ValidationOptions{}, nullptr, &adj);
    ASSERT_EQ(report.zeroVolume, 0u);
    ASSERT_GT(report.invertedFixed, 0u);
    Renderer tested(grid, adj, Renderer::Orientation::Unknown);
    Renderer told(grid, adj, Renderer::Orientation::AllPositive);
    RenderSettings s = foldedGridSettings();
    for (const TraversalMethod m : kMethods) {
        s.options.method = m;
        RenderStats a, b;
        const Image x = tested.render(s, &a), y = told.render(s, &b);
        EXPECT_GT(a.foldedTets, 0u);
        EXPECT_EQ(a.foldedTets, b.foldedTets) << methodName(m);
        EXPECT_EQ(a.foldedTetIds, b.foldedTetIds) << methodName(m);
        EXPECT_EQ(0, std::memcmp(x.rgba.data(), y.rgba.data(), x.rgba.size() * 4)) << methodName(m);
    }
}

// The bound README states ("lanes lies within 1e-6 of the VDFI methods"): the
// largest |lanes - group| on the accuracy benchmark's smooth ball (82944 tets, smooth field,
// smooth and spike transfer functions) from several views, recorded; lanes' exit points are the
// double ones of the pixel centre's ray, group's the float ones, so the bound is measured, and
// asserted only at the value measured when this was written (docs/accuracy/degenerate.md).
TEST(LanesAgainstGroup, SmoothBallFromSeveralViews) {
    TetMesh ball = makeBall(12, 1.0);
    addPointField(ball, "f", [](const Vec3d& q) {
        return 0.5 + 0.25 * std::sin(3.1 * q.x + 0.4) * std::cos(2.3 * q.y - 0.2) + 0.2 * q.z;
    });
    const PreparedMesh p(std::move(ball));
    Renderer r(p.mesh, p.topo);
    const double sigma = 2.0;
    const TransferFunction smooth({0.0, 0.2, 0.45, 0.7, 1.0}, {{0.1, 0.2, 0.9, 0.2 * sigma},
                                                               {0.3, 0.8, 0.4, 1.0 * sigma},
                                                               {1.0, 0.6, 0.1, 0.5 * sigma},
                                                               {0.2, 0.3, 0.7, 2.0 * sigma},
                                                               {0.9, 0.9, 0.2, 0.1 * sigma}});
    const double spikeSigma = 40.0;
    const TransferFunction spike({0.0, 0.4995, 0.5, 0.5005, 1.0},
                                 {{0.05, 0.05, 0.1, 0.02 * spikeSigma},
                                  {0.05, 0.05, 0.1, 0.02 * spikeSigma},
                                  {1.0, 0.5, 0.25, spikeSigma},
                                  {0.05, 0.05, 0.1, 0.02 * spikeSigma},
                                  {0.05, 0.05, 0.1, 0.02 * spikeSigma}});
    const Vec3d eyes[] = {{2.6, -3.1, 1.9}, {0.3, 0.2, 4.0}, {-3.5, 1.2, -0.7}, {0.05, 0.02, 0.1}};
    double worst = 0, worstSpike = 0;
    for (const Vec3d& eye : eyes) {
        RenderSettings s;
        s.camera = reftest::perspective(eye, {0, 0, 0}, {0, 0, 1}, length(eye) < 1 ? 90 : 30);
        s.width = s.height = 160;
        s.field = "f";
        s.transferFunction = smooth;
        s.options.method = TraversalMethod::Group;
        const Image g = r.render(s);
        s.options.method = TraversalMethod::Lanes;
        const Image l = r.render(s);
        const double d = reftest::maxAbsDiff(g, l);
        std::printf("lanes vs group, smooth ball, eye (%g, %g, %g): %.3g\n", eye.x, eye.y, eye.z,
                    d);
        worst = std::max(worst, d);
        s.transferFunction = spike;
        const Image ls = r.render(s);
        s.options.method = TraversalMethod::Group;
        const Image gs = r.render(s);
        const double ds = reftest::maxAbsDiff(gs, ls);
        std::printf("lanes vs group, spike TF (width 1e-3): %.3g\n", ds);
        worstSpike = std::max(worstSpike, ds);
    }
    RecordProperty("lanes_group_max_abs", std::to_string(worst));
    RecordProperty("lanes_group_max_abs_spike", std::to_string(worstSpike));
    EXPECT_LE(worst, 1e-6);
    // A transfer-function feature 1e-3 wide turns group's float hit points (~1e-7 off) into more.
    EXPECT_LE(worstSpike, 1e-4);
}
