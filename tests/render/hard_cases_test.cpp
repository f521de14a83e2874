// Hard cases of docs/numerics.md section 3 (H1-H14) beyond render_test.cpp: each has a known answer
// (analytic, or the brute-force reference of reference.h), and each image is rendered with every
// traversal method, which must agree bit for bit, with no lost ray and no NaN pixel.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <sstream>

#include <support/hash01.h>
#include <support/keep_tets.h>
#include <support/prepared_mesh.h>
#include <support/real_surfaces.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_ops.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>
#include <tetcast/tetgen/tetgen_bridge.h>

#include "reference.h"
#include "render_fixtures.h"

using tetcast::reftest::ortho;
using tetcast::reftest::perspective;

using namespace tetcast;
using tetcast::reftest::maxAbsDiff;
using tetcast::reftest::referenceImage;
using tetcast::reftest::RefInterval;

namespace {

constexpr double kExactTol = 1e-5;  // the exact integrator's promise on float output
constexpr TraversalMethod kMethods[] = {TraversalMethod::Bunyk, TraversalMethod::Vf,
                                        TraversalMethod::Index, TraversalMethod::Group,
                                        TraversalMethod::Lanes};

using Prepared = test::PreparedMesh;
using reftest::linearField;
using test::threeStopTf;

RenderSettings settings(const Camera& cam, int w, int h, const std::string& field,
                        TransferFunction tf = threeStopTf()) {
    RenderSettings s = reftest::imageSettings(cam, w, h, field, std::move(tf));
    s.options.threads = 2;
    return s;
}

/// "pixel (i, j): got r g b a, want r g b a" for the pixel where a and b differ most.
std::string worstPixel(const Image& a, const Image& b) {
    std::size_t best = 0;
    double worst = -1;
    for (std::size_t p = 0; p < a.rgba.size() / 4; ++p)
        for (std::size_t c = 0; c < 4; ++c) {
            double d = std::fabs(double(a.rgba[p * 4 + c]) - b.rgba[p * 4 + c]);
            if (std::isnan(d)) d = INFINITY;
            if (d > worst) {
                worst = d;
                best = p;
            }
        }
    std::ostringstream os;
    os << "pixel (" << best % std::size_t(a.width) << ", " << best / std::size_t(a.width)
       << "): got";
    for (std::size_t c = 0; c < 4; ++c) os << ' ' << a.rgba[best * 4 + c];
    os << ", want";
    for (std::size_t c = 0; c < 4; ++c) os << ' ' << b.rgba[best * 4 + c];
    return os.str();
}

/// How far the lanes walk may be from the others: it takes the same crossings (the exact
/// signs), and its hit points differ by float rounding only.
constexpr double kLanesTol = 1e-6;

/// Renders with every traversal method; expects clean statistics and identical bits (lanes:
/// the same crossings, colours within kLanesTol), and returns the image (stats of the last
/// method in `stats`).
Image renderAllMethods(const Prepared& p, RenderSettings s, RenderStats* stats = nullptr) {
    Renderer r(p.mesh, p.topo);
    Image first;
    std::uint64_t firstCrossings = 0;
    for (TraversalMethod m : kMethods) {
        if (m == TraversalMethod::Lanes) {
            s.options.method = m;
            RenderStats st;
            const Image img = r.render(s, &st);
            EXPECT_EQ(st.lostRays, 0u) << "lanes";
            EXPECT_EQ(st.nanPixels, 0u) << "lanes";
            EXPECT_EQ(st.crossings, firstCrossings) << "lanes";
            double worst = 0;
            for (std::size_t i = 0; i < img.rgba.size(); ++i)
                worst = std::max(worst, std::fabs(double(img.rgba[i]) - first.rgba[i]));
            EXPECT_LE(worst, kLanesTol)
                << "lanes against " << methodName(kMethods[0]) << ": " << worstPixel(img, first);
            continue;
        }
        s.options.method = m;
        RenderStats st;
        Image img = r.render(s, &st);
        EXPECT_EQ(st.lostRays, 0u) << methodName(m);
        EXPECT_EQ(st.nanPixels, 0u) << methodName(m);
        if (first.rgba.empty()) {
            first = std::move(img);
            firstCrossings = st.crossings;
        } else {
            EXPECT_EQ(0, std::memcmp(img.rgba.data(), first.rgba.data(),
                                     first.rgba.size() * sizeof(float)))
                << methodName(m) << " differs from " << methodName(kMethods[0]);
        }
        if (stats) *stats = st;
    }
    return first;
}

/// Chord [s0, s1] of the ray o + s d (s >= 0) through the box; `grazing` is set when the ray
/// lies in the plane of a box face (then the empty chord is an equally valid limit).
bool boxChord(const Vec3d& lo, const Vec3d& hi, const Vec3d& o, const Vec3d& d, double& s0,
              double& s1, bool* grazing = nullptr) {
    s0 = 0;
    s1 = INFINITY;
    if (grazing) *grazing = false;
    for (std::size_t a = 0; a < 3; ++a) {
        if (d[a] == 0) {
            if (o[a] < lo[a] || o[a] > hi[a]) return false;
            if (grazing && (o[a] == lo[a] || o[a] == hi[a])) *grazing = true;
            continue;
        }
        double t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
        if (t0 > t1) std::swap(t0, t1);
        s0 = std::max(s0, t0);
        s1 = std::min(s1, t1);
    }
    return s1 > s0;
}

/// Per pixel expected value, with an alternative (the other one-sided limit) on grazing rays.
struct Expected {
    Image want, alt;
};

/// Analytic image of a box carrying a field that is globally linear (so the tet interpolant is
/// the field itself): the 1D integral along the box chord.
Expected boxChordImage(const RenderSettings& s, const Vec3d& lo, const Vec3d& hi,
                       const std::function<double(const Vec3d&)>& field) {
    Expected e{Image(s.width, s.height), Image(s.width, s.height)};
    reftest::forEachPixelRay(s, [&](int i, int j, const Vec3d& o, const Vec3d& d) {
        double s0, s1;
        bool grazing = false;
        std::array<double, 4> v{0, 0, 0, 0};
        if (boxChord(lo, hi, o, d, s0, s1, &grazing)) {
            const RefInterval iv{s0, s1, field(o + d * s0), field(o + d * s1)};
            v = reftest::integrateIntervals({iv}, s.transferFunction);
        }
        for (int c = 0; c < 4; ++c) {
            e.want.pixel(i, j)[c] = float(v[std::size_t(c)]);
            e.alt.pixel(i, j)[c] = grazing ? 0.f : float(v[std::size_t(c)]);
        }
    });
    return e;
}

/// Largest per-pixel error, a pixel matching either `want` or `alt`.
double maxErrEither(const Image& img, const Expected& e) {
    double worst = 0;
    for (std::size_t p = 0; p < img.rgba.size() / 4; ++p) {
        double a = 0, b = 0;
        for (std::size_t c = 0; c < 4; ++c) {
            const double x = img.rgba[p * 4 + c];
            if (std::isnan(x)) return INFINITY;
            a = std::max(a, std::fabs(x - e.want.rgba[p * 4 + c]));
            b = std::max(b, std::fabs(x - e.alt.rgba[p * 4 + c]));
        }
        worst = std::max(worst, std::min(a, b));
    }
    return worst;
}

using test::hash01;
using test::keepTets;

}  // namespace

// H1 on a 16^3 Kuhn grid, tilted orthographic rays d ~ (1, 1, 4): the pixel rows fall on the
// projections of every lattice vertex, the centre column lies in the diagonal plane x = y.
TEST(HardCases, KuhnGrid16TiltedOrthographic) {
    TetMesh m = makeBoxGrid(16, 16, 16, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", linearField);
    Prepared p(std::move(m));
    const Vec3d c{0.5, 0.5, 0.5}, d{1, 1, 4};
    // Vertical screen axis u = (-2,-2,1)/3 up to sign: lattice projections are multiples of
    // 1/48 from the centre; the pixel pitch is 1/96.
    RenderSettings s = settings(ortho(c - d, c, 161.0 / 96.0, {0, 0, 1}), 161, 161, "f");
    RenderStats st;
    const Image img = renderAllMethods(p, s, &st);
    EXPECT_GT(st.entries, 10000u);
    EXPECT_LE(maxErrEither(img, boxChordImage(s, {0, 0, 0}, {1, 1, 1}, linearField)), kExactTol);
}

// Rays along (1, 1, 0): the columns lie in the diagonal planes x - y = m/16 (interior faces of
// the Kuhn grid), so each of those rays grazes a sheet of faces.
TEST(HardCases, KuhnGrid16RaysInDiagonalPlanes) {
    TetMesh m = makeBoxGrid(16, 16, 16, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", linearField);
    Prepared p(std::move(m));
    const Vec3d c{0.5, 0.5, 0.5};
    const double pitch = 1.0 / (32.0 * std::sqrt(2.0));
    for (const Vec3d& d : {Vec3d{1, 1, 0}, Vec3d{0, 1, 1}, Vec3d{1, 0, 1}}) {
        const Vec3d up = d.z == 0 ? Vec3d{0, 0, 1} : Vec3d{1, 0, 0};
        RenderSettings s = settings(ortho(c - d * 2.0, c, 97 * pitch, up), 97, 97, "f");
        const Image img = renderAllMethods(p, s);
        EXPECT_LE(maxErrEither(img, boxChordImage(s, {0, 0, 0}, {1, 1, 1}, linearField)), kExactTol)
            << d.x << "," << d.y << "," << d.z;
    }
}

// H2: the eye on the line through two mesh vertices, so the central ray runs along mesh edges:
// the Kuhn main diagonal (6 tets around it), an interior vertical grid line, and a box edge.
TEST(HardCases, EdgeAlignedPerspectiveRays) {
    TetMesh m = makeBoxGrid(16, 16, 16, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", linearField);
    Prepared p(std::move(m));
    const Camera cams[] = {perspective({-1, -1, -1}, {0.5, 0.5, 0.5}, {0, 0, 1}, 30),
                           perspective({0.5, 0.25, 2.5}, {0.5, 0.25, 1.0}, {0, 1, 0}, 50),
                           perspective({0, 0, 2}, {0, 0, 0.5}, {0, 1, 0}, 60),
                           perspective({0.625, -1.5, 0.375}, {0.625, 0, 0.375}, {0, 0, 1}, 45)};
    for (const Camera& c : cams) {
        RenderSettings s = settings(c, 49, 49, "f");
        const Image img = renderAllMethods(p, s);
        EXPECT_LE(maxErrEither(img, boxChordImage(s, {0, 0, 0}, {1, 1, 1}, linearField)), kExactTol)
            << c.eye.x << "," << c.eye.y << "," << c.eye.z;
    }
}

// H3: rays in the plane of boundary faces (z = 1, y = 0, ...) and of interior faces (z = 0.5,
// between cells of different cell values): finite, and between the one-sided limits taken by
// the reference at offsets of +-delta along both screen axes (no double counting).
TEST(HardCases, GrazingRaysStayBetweenOneSidedLimits) {
    TetMesh m = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", [](const Vec3d& q) { return q.x * q.x + 0.5 * q.y + 0.3 * q.z * q.z; });
    addCellField(m, "cell",
                 [](const Vec3d& q) { return std::fmod(7.3 * q.x + 3.1 * q.y + 5.7 * q.z, 1.0); });
    Prepared p(std::move(m));
    // Rows z = 0.5 + k/16 and columns y = 0.5 + k/16: the face planes of the grid and the box.
    const Camera cams[] = {ortho({-1, 0.5, 0.5}, {0, 0.5, 0.5}, 21.0 / 16.0, {0, 0, 1}),
                           ortho({0.5, 0.5, 3}, {0.5, 0.5, 0}, 21.0 / 16.0, {0, 1, 0})};
    for (const Camera& cam : cams)
        for (const char* field : {"f", "cell"}) {
            RenderSettings s = settings(cam, 21, 21, field, threeStopTf(3.0));
            const Image img = renderAllMethods(p, s);
            const CameraFrame cf(s.camera, s.width, s.height);
            const ScalarField& fld = *p.mesh.findField(field);
            const double delta = 1e-7;
            double worst = 0;
            std::string where;
            int spread = 0;  // pixels whose limits differ (the test must see some)
            for (int j = 0; j < s.height; ++j)
                for (int i = 0; i < s.width; ++i) {
                    std::array<double, 4> lo{INFINITY, INFINITY, INFINITY, INFINITY};
                    std::array<double, 4> hi{-INFINITY, -INFINITY, -INFINITY, -INFINITY};
                    // 16 directions around the ray, none in a plane of the grid (0, 90 or 45
                    // degrees), so every sector between the planes through the ray is sampled.
                    for (int a = 0; a < 16; ++a) {
                        const double ang = (a + 0.37) * (2 * M_PI / 16);
                        const Vec3d o = cf.origin(cf.screenX(i) + delta * std::cos(ang),
                                                  cf.screenY(j) + delta * std::sin(ang));
                        const auto v = reftest::integrateIntervals(
                            reftest::clipRay(p.mesh, fld, o, cf.f), s.transferFunction);
                        for (std::size_t c = 0; c < 4; ++c) {
                            lo[c] = std::min(lo[c], v[c]);
                            hi[c] = std::max(hi[c], v[c]);
                        }
                    }
                    const float* px = img.pixel(i, j);
                    spread += hi[3] - lo[3] > 1e-3;
                    for (std::size_t c = 0; c < 4; ++c) {
                        ASSERT_TRUE(std::isfinite(px[c]));
                        const double e = std::max(lo[c] - px[c], px[c] - hi[c]);
                        if (e > worst) {
                            worst = e;
                            where = "pixel (" + std::to_string(i) + ", " + std::to_string(j) +
                                    ") channel " + std::to_string(c) + ": " +
                                    std::to_string(px[c]) + " not in [" + std::to_string(lo[c]) +
                                    ", " + std::to_string(hi[c]) + "]";
                        }
                    }
                }
            EXPECT_GT(spread, 10) << field;
            EXPECT_LE(worst, kExactTol) << field << " " << where;
        }
}

namespace {
// A constant-colour component for the comb / cavity oracles.
struct Slab {
    Vec3d lo, hi;
    TfSample look;  // colour and sigma of the component
};

// I = sum_k T_before,k c_k (1 - exp(-sigma_k l_k)) over the chords of disjoint boxes, minus
// the chords of cavities (each cavity is inside exactly one box).
std::array<double, 4> slabIntegral(const std::vector<Slab>& slabs,
                                   const std::vector<Slab>& cavities, const Vec3d& o,
                                   const Vec3d& d) {
    struct Piece {
        double s0, s1;
        TfSample look;
    };
    std::vector<Piece> pieces;
    for (const Slab& b : slabs) {
        double s0, s1;
        if (!boxChord(b.lo, b.hi, o, d, s0, s1)) continue;
        std::vector<std::pair<double, double>> parts{{s0, s1}};
        for (const Slab& h : cavities) {
            double h0, h1;
            if (!boxChord(h.lo, h.hi, o, d, h0, h1)) continue;
            std::vector<std::pair<double, double>> next;
            for (auto [a, z] : parts) {
                if (h1 <= a || h0 >= z) {
                    next.push_back({a, z});
                    continue;
                }
                if (h0 > a) next.push_back({a, h0});
                if (h1 < z) next.push_back({h1, z});
            }
            parts = next;
        }
        for (auto [a, z] : parts) pieces.push_back({a, z, b.look});
    }
    std::sort(pieces.begin(), pieces.end(),
              [](const Piece& a, const Piece& b) { return a.s0 < b.s0; });
    double T = 1, C[3] = {0, 0, 0};
    for (const Piece& q : pieces) {
        const double alpha = -std::expm1(-q.look.sigma * (q.s1 - q.s0));
        C[0] += T * q.look.r * alpha;
        C[1] += T * q.look.g * alpha;
        C[2] += T * q.look.b * alpha;
        T *= 1 - alpha;
    }
    return {C[0], C[1], C[2], 1 - T};
}

Image slabImage(const RenderSettings& s, const std::vector<Slab>& slabs,
                const std::vector<Slab>& cavities) {
    Image img(s.width, s.height);
    reftest::forEachPixelRay(s, [&](int i, int j, const Vec3d& o, const Vec3d& d) {
        const auto v = slabIntegral(slabs, cavities, o, d);
        for (int c = 0; c < 4; ++c) img.pixel(i, j)[c] = float(v[std::size_t(c)]);
    });
    return img;
}
}  // namespace

// H4: a comb of k thin slabs, each its own component with its own colour: k exits and
// re-entries per ray, in depth order, against the analytic per-component formula.
TEST(HardCases, CombOfThinSlabs) {
    const int k = 9;
    std::vector<double> values;
    std::vector<TfSample> looks;
    std::vector<Slab> slabs;
    TetMesh comb;
    for (int q = 0; q < k; ++q) {
        const double z0 = 0.1 * q, z1 = z0 + 0.02;
        TetMesh slab =
            makeBoxGrid(3, 3, 1, {0, 0, z0}, {1, 1, z1}, q % 2 ? CubeSplit::Five : CubeSplit::Six);
        addPointField(slab, "f", [q](const Vec3d&) { return double(q); });
        if (q == 0)
            comb = std::move(slab);
        else
            appendMesh(comb, slab);
        const TfSample look{0.2 + 0.08 * q, 0.9 - 0.09 * q, 0.5 + 0.05 * (q % 3), 4.0 + 3.0 * q};
        values.push_back(q);
        looks.push_back(look);
        slabs.push_back({{0, 0, z0}, {1, 1, z1}, look});
    }
    Prepared p(std::move(comb));
    const TransferFunction tf(values, looks);
    for (const Camera& c : {perspective({0.45, 0.55, 3.0}, {0.5, 0.5, 0.4}, {0, 1, 0}, 30),
                            perspective({0.5, 0.4, -2.0}, {0.5, 0.5, 0.4}, {0, 1, 0}, 35),
                            ortho({-0.5, 0.5, 0.4}, {1.0, 0.5, 0.5}, 1.2, {0, 0, 1})}) {
        RenderSettings s = settings(c, 40, 40, "f", tf);
        RenderStats st;
        const Image img = renderAllMethods(p, s, &st);
        if (!c.orthographic) {
            EXPECT_GT(st.entries, st.rays * 3);  // many components per ray
        }
        EXPECT_LE(maxAbsDiff(img, slabImage(s, slabs, {})), kExactTol);
    }
}

// H4 + H11: a box with a box-shaped cavity, seen from outside through the cavity and from a
// camera inside the cavity.
TEST(HardCases, BoxWithCavityAndCameraInCavity) {
    const Vec3d clo{1.0 / 3, 1.0 / 3, 1.0 / 3}, chi{2.0 / 3, 2.0 / 3, 2.0 / 3};
    TetMesh g = makeBoxGrid(6, 6, 6, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    TetMesh m = keepTets(g, [&](std::size_t, const Vec3d& c) {
        return !(c.x > clo.x && c.x < chi.x && c.y > clo.y && c.y < chi.y && c.z > clo.z &&
                 c.z < chi.z);
    });
    addPointField(m, "f", [](const Vec3d&) { return 0.5; });
    addPointField(m, "g", [](const Vec3d& q) { return 0.2 + 0.5 * q.x * q.y + 0.3 * q.z; });
    Prepared p(std::move(m));
    const TfSample look{0.8, 0.4, 0.1, 2.5};
    const TransferFunction tf({0.0, 1.0}, {look, look});
    const Camera cams[] = {perspective({2.2, 1.7, 1.4}, {0.5, 0.5, 0.5}),
                           ortho({0.5, 0.5, 3}, {0.5, 0.5, 0}, 1.3, {0, 1, 0}),
                           perspective({0.45, 0.52, 0.61}, {1.0, 0.9, 0.2}, {0, 0, 1}, 80),
                           perspective({0.5, 0.5, 0.5}, {0.5, 0.5, 0.0}, {0, 1, 0}, 90)};
    for (const Camera& c : cams) {
        RenderSettings s = settings(c, 41, 41, "f", tf);
        const Image img = renderAllMethods(p, s);
        EXPECT_LE(
            maxErrEither(
                img, Expected{slabImage(s, {{{0, 0, 0}, {1, 1, 1}, look}}, {{clo, chi, look}}),
                              slabImage(s, {{{0, 0, 0}, {1, 1, 1}, look}}, {{clo, chi, look}})}),
            kExactTol);
        s.field = "g";
        s.transferFunction = threeStopTf(3.0);
        const Image img2 = renderAllMethods(p, s);
        EXPECT_LE(maxAbsDiff(img2, referenceImage(p.mesh, s)), kExactTol);
    }
}

// H4: a torus knot (knot1.off) tetrahedralized by TetGen: a non-convex, self-winding mesh
// with many exits and re-entries per ray, against the reference.
TEST(HardCases, TorusKnotFromTetgen) {
    TETCAST_REQUIRE_REAL_MESHES("knot1.off");
    const SurfaceMesh& surf = test::realSurface("knot1.off");
    TetgenOptions opt;
    opt.preserveSurface = true;
    TetMesh m = tetrahedralize(surf, opt);
    const Bounds3d b = m.bounds();
    const Vec3d c = (b.lo + b.hi) * 0.5, ext = b.hi - b.lo;
    const double size = std::max({ext.x, ext.y, ext.z});
    addPointField(m, "f", [&](const Vec3d& q) {
        const Vec3d u = (q - c) * (1.0 / size);
        return 0.5 + 0.4 * std::sin(5 * u.x) * std::cos(3 * u.y) + 0.3 * u.z;
    });
    Prepared p(std::move(m));
    RecordProperty("tets", int(p.mesh.numTets()));
    for (const Camera& cam : {perspective(c + Vec3d{0.3, -0.4, 1.6} * size, c),
                              perspective(c + Vec3d{1.7, 0.2, 0.3} * size, c)}) {
        RenderSettings s = settings(cam, 32, 32, "f", threeStopTf(6.0 / size));
        RenderStats st;
        const Image img = renderAllMethods(p, s, &st);
        EXPECT_GT(st.entries, st.rays / 4);
        EXPECT_LE(maxAbsDiff(img, referenceImage(p.mesh, s)), kExactTol);
    }
}

// H5: H1 at 1e6 from the origin with cells of 1e-3: axis-aligned orthographic rays through the
// vertices, against the analytic chord integral in local coordinates.
TEST(HardCases, FarOriginAxisAlignedGrid) {
    const Vec3d off{1e6, 1e6, 1e6};
    const double h = 0.016;
    TetMesh m = makeBoxGrid(16, 16, 16, off, off + Vec3d{h, h, h}, CubeSplit::Six);
    auto local = [off, h](const Vec3d& q) { return linearField((q - off) * (1.0 / h)); };
    addPointField(m, "f", local);
    Prepared p(std::move(m));
    const Vec3d c = off + Vec3d{h / 2, h / 2, h / 2};
    // Pixel pitch h/32: rays through every vertex, edge and grid plane (up to the rounding of
    // coordinates near 1e6, which is the point).
    for (const Camera& cam : {ortho(c + Vec3d{0, 0, 0.05}, c, 41 * h / 32, {0, 1, 0}),
                              ortho(c + Vec3d{0.05, 0, 0}, c, 41 * h / 32, {0, 0, 1})}) {
        RenderSettings s = settings(cam, 41, 41, "f", threeStopTf(100.0));
        const Image img = renderAllMethods(p, s);
        EXPECT_LE(maxErrEither(img, boxChordImage(s, off, off + Vec3d{h, h, h}, local)), kExactTol);
    }
}

// H6: TetGen's Delaunay of a lattice jittered by 1e-9, without quality: slivers and near-flat
// tets. A globally linear field makes the answer the box chord integral (the hull differs from
// the box by ~1e-9, far below the tolerance).
// Float edge functions alone cannot separate vertices 1e-9 apart (they lost 44 of 1369 rays
// here); the exact fallback for sides near zero (tet_walk.cpp, rule 2) must.
TEST(HardCases, TetgenSliversOfJitteredLattice) {
    std::vector<Vec3d> pts;
    const int n = 6;
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) {
                const std::uint64_t id = std::uint64_t((k * (n + 1) + j) * (n + 1) + i);
                auto jit = [&](int a) {
                    return 1e-9 * (2 * hash01(id * 3 + std::uint64_t(a)) - 1);
                };
                pts.push_back(
                    {double(i) / n + jit(0), double(j) / n + jit(1), double(k) / n + jit(2)});
            }
    TetMesh m = tetrahedralizePoints(pts);
    addPointField(m, "f", linearField);
    Prepared p(std::move(m));
    std::size_t slivers = 0;
    for (const Tet& t : p.mesh.tets)
        slivers +=
            orient3dFast(p.mesh.points[std::size_t(t[0])], p.mesh.points[std::size_t(t[1])],
                         p.mesh.points[std::size_t(t[2])], p.mesh.points[std::size_t(t[3])]) < 1e-6;
    EXPECT_GT(slivers, 50u);  // the case is really degenerate
    const Camera cams[] = {perspective({2.1, -1.3, 1.7}, {0.5, 0.5, 0.5}),
                           ortho({0.5, 0.5, 3}, {0.5, 0.5, 0}, 37.0 / 36.0 * 1.0, {0, 1, 0}),
                           ortho({0.5, -2, 0.5}, {0.5, 0, 0.5}, 37.0 / 36.0, {0, 0, 1})};
    for (const Camera& cam : cams) {
        RenderSettings s = settings(cam, 37, 37, "f");
        const Image img = renderAllMethods(p, s);
        const Expected e = boxChordImage(s, {0, 0, 0}, {1, 1, 1}, linearField);
        // A ray on a hull plane runs along the jittered hull, in and out of the mesh: its
        // answer lies anywhere between missing the box and the full chord. Elsewhere, exact.
        Image inner = img;
        const CameraFrame cf(s.camera, s.width, s.height);
        for (int j = 0; j < s.height; ++j)
            for (int i = 0; i < s.width; ++i) {
                const Vec3d o = cf.origin(cf.screenX(i), cf.screenY(j));
                const bool onHull =
                    cam.orthographic && (std::fabs(o.x) < 1e-8 || std::fabs(o.x - 1) < 1e-8 ||
                                         std::fabs(o.y) < 1e-8 || std::fabs(o.y - 1) < 1e-8 ||
                                         std::fabs(o.z) < 1e-8 || std::fabs(o.z - 1) < 1e-8);
                if (!onHull) continue;
                // Alpha at most the full chord's; premultiplied colour at most alpha (the TF's
                // colour is at most 1).
                const float* px = img.pixel(i, j);
                for (int c = 0; c < 4; ++c) {
                    const float hi = c == 3 ? e.want.pixel(i, j)[3] : px[3];
                    EXPECT_TRUE(px[c] >= -kExactTol && px[c] <= hi + kExactTol)
                        << "hull pixel " << i << " " << j << " channel " << c << ": " << px[c]
                        << " outside [0, " << hi << "]";
                    inner.pixel(i, j)[c] = e.want.pixel(i, j)[c];
                }
            }
        RenderStats st;
        Renderer(p.mesh, p.topo).render(s, &st);
        EXPECT_EQ(st.lostRays, 0u);
        EXPECT_LE(maxErrEither(inner, e), kExactTol)
            << "lost " << st.lostRays << " degenerate exits " << st.degenerateExits
            << ", zero-volume tets " << p.report.zeroVolume << " of " << p.mesh.numTets() << " "
            << worstPixel(img, e.want);
    }
}

// H7(i): two square pyramids whose shared base is split by different diagonals, glued by the
// flat tet on the four coplanar base points. Must equal the same mesh without the flat tet
// (the reference of that mesh); rays through the crossing of the diagonals included. Without
// the flat tet the base is a non-conforming interface (see TouchingComponents...).
TEST(HardCases, TwoPyramidsGluedByFlatTet) {
    TetMesh m;
    m.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}, {0.5, 0.5, -1}};
    m.tets = {{0, 1, 2, 4},
              {0, 2, 3, 4},  // top, diagonal 0-2
              {0, 1, 3, 5},
              {1, 2, 3, 5},   // bottom, diagonal 1-3
              {0, 1, 2, 3}};  // flat
    addPointField(m, "f", [](const Vec3d& q) { return 0.3 + 0.2 * q.x + 0.3 * q.y + 0.25 * q.z; });
    TetMesh noFlat = m;
    noFlat.tets.pop_back();
    Prepared p(std::move(m)), q(std::move(noFlat));
    EXPECT_EQ(p.report.zeroVolume, 1u);
    const Camera cams[] = {
        ortho({0.5, 0.5, 3}, {0.5, 0.5, 0}, 1.25, {0, 1, 0}),  // centre ray through the crossing
        ortho({-2, 0.5, 0}, {0, 0.5, 0}, 2.5, {0, 0, 1}),      // middle row in the base plane
        perspective({0.5, 0.5, 3}, {0.5, 0.5, 0}, {0, 1, 0}, 40),
        perspective({1.9, -1.2, 0.7}, {0.5, 0.5, 0}),
        perspective({-1.5, -1.5, 0}, {1, 1, 0}, {0, 0, 1}, 50)};  // along diagonal 0-2
    for (const Camera& cam : cams) {
        RenderSettings s = settings(cam, 41, 41, "f", threeStopTf(3.0));
        const Image a = renderAllMethods(p, s);
        const Image b = renderAllMethods(q, s);
        // Rays in the base plane graze both pyramids (either one-sided limit is right): skip them.
        const CameraFrame cf(s.camera, s.width, s.height);
        std::vector<bool> inPlane(std::size_t(s.width * s.height));
        for (int j = 0; j < s.height; ++j)
            for (int i = 0; i < s.width; ++i)
                inPlane[std::size_t(j * s.width + i)] =
                    cf.origin(cf.screenX(i), cf.screenY(j)).z == 0 &&
                    cf.rawDirection(cf.screenX(i), cf.screenY(j)).z == 0;
        // The reference of the mesh without the flat tet is the answer for both meshes.
        const Image ref = referenceImage(q.mesh, s);
        RenderStats st;
        Renderer(p.mesh, p.topo).render(s, &st);
        EXPECT_LE(maxAbsDiff(a, ref, &inPlane), kExactTol)
            << "with the flat tet: lost " << st.lostRays << " degenerate exits "
            << st.degenerateExits << " " << worstPixel(a, ref);
        EXPECT_LE(maxAbsDiff(b, ref, &inPlane), kExactTol) << "without: " << worstPixel(b, ref);
    }
}

// H8 / H9: optical depth per segment from ~1e-8 to ~1e6, with TFs whose sigma rises or falls
// by six decades inside a segment (the erfcx and Dawson branches), against the reference.
namespace {
void opticalDepthCase(const std::vector<double>& scales, bool risingFalling) {
    TetMesh m = makeBoxGrid(8, 8, 8, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", linearField);
    Prepared p(std::move(m));
    const Camera cam = perspective({2.0, -1.4, 1.2}, {0.5, 0.5, 0.5});
    // A typical segment is ~0.07 long; sigma scale s gives depths of ~0.07 s.
    for (double scale : scales) {
        RenderSettings s = settings(cam, 24, 24, "f", threeStopTf(scale));
        const Image img = renderAllMethods(p, s);
        const Image ref0 = referenceImage(p.mesh, s);
        EXPECT_LE(maxAbsDiff(img, ref0), kExactTol)
            << "scale " << scale << " " << worstPixel(img, ref0);
        if (scale < 1e-4) {
            // Tiny values: check relative accuracy too (1e-5 absolute says nothing there).
            const Image ref = referenceImage(p.mesh, s);
            double peak = 0;
            for (float v : ref.rgba) peak = std::max(peak, double(v));
            EXPECT_LE(maxAbsDiff(img, ref), 1e-5 * peak) << "scale " << scale;
        }
    }
    if (!risingFalling) return;
    for (bool rising : {true, false}) {
        const TfSample lo{0.9, 0.1, 0.3, 1e-2}, hi{0.1, 0.8, 0.6, 1e4};
        const TransferFunction tf(
            {0.1, 0.9}, rising ? std::vector<TfSample>{lo, hi} : std::vector<TfSample>{hi, lo});
        RenderSettings s = settings(cam, 24, 24, "f", tf);
        const Image img = renderAllMethods(p, s);
        const Image ref = referenceImage(p.mesh, s);
        EXPECT_LE(maxAbsDiff(img, ref), kExactTol)
            << (rising ? "rising " : "falling ") << worstPixel(img, ref);
    }
}
}  // namespace

TEST(HardCases, OpticalDepthPerSegmentFrom1e8To1) {
    opticalDepthCase({1e-7, 1e-5, 1e-3, 1e-1, 1e1}, false);
}

// Depths 1e2..1e6 per segment and sigma rising / falling by six decades (erfcx and Dawson
// branches). At this extinction a corner chord of 1e-7 is visible: the mesh's entry and exit
// points must be those of the pixel centre's exact ray, in double (the float screen position
// alone was off by 1.2e-5 on a silhouette pixel).
TEST(HardCases, OpticalDepthPerSegmentFrom1e2To1e6) {
    opticalDepthCase({1e3, 1e5, 1e7}, true);
}

// H10: NaN and infinite field values. The documented policy: a segment with a non-finite scalar
// is transparent, so a point field's tets touching a non-finite vertex (and a cell field's
// non-finite cells) vanish; the oracle is the reference on the mesh without those tets.
TEST(HardCases, NonFiniteFieldValuesAreTransparent) {
    TetMesh m = makeBoxGrid(6, 6, 6, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", [](const Vec3d& q) { return 0.2 + 0.5 * q.x + 0.3 * q.y * q.z; });
    addCellField(m, "cell", linearField);
    ScalarField& f = *m.findField("f");
    ScalarField& cell = *m.findField("cell");
    const double bad[] = {std::numeric_limits<double>::quiet_NaN(), INFINITY, -INFINITY};
    for (std::size_t k = 0; k < 12; ++k) f.values[(k * 97 + 40) % f.values.size()] = bad[k % 3];
    for (std::size_t k = 0; k < 40; ++k)
        cell.values[(k * 331 + 7) % cell.values.size()] = bad[k % 3];
    ValidationOptions nonFinite;
    nonFinite.allowNonFinite = true;
    Prepared p(std::move(m), nonFinite);
    EXPECT_GT(p.report.nonFiniteValues, 40u);
    auto finiteTet = [&](const ScalarField& fld, std::size_t t) {
        if (fld.association == FieldAssociation::Cell) return std::isfinite(fld.values[t]);
        for (Index i : p.mesh.tets[t])
            if (!std::isfinite(fld.values[std::size_t(i)])) return false;
        return true;
    };
    for (const char* field : {"f", "cell"}) {
        const ScalarField& fld = *p.mesh.findField(field);
        const TetMesh kept =
            keepTets(p.mesh, [&](std::size_t t, const Vec3d&) { return finiteTet(fld, t); });
        ASSERT_LT(kept.numTets(), p.mesh.numTets());
        for (const Camera& cam :
             {perspective({2.0, -1.4, 1.2}, {0.5, 0.5, 0.5}),
              // shifted so no ray lies in a diagonal face plane x - y = m/6
              // (there the cell field has no single right answer)
              ortho({0.5123, 0.5071, 3}, {0.5123, 0.5071, 0}, 1.3, {0, 1, 0})}) {
            RenderSettings s = settings(cam, 32, 32, field, threeStopTf(3.0));
            const Image img = renderAllMethods(p, s);
            const Image ref = referenceImage(kept, s);
            EXPECT_LE(maxAbsDiff(img, ref), kExactTol)
                << field << " " << (cam.orthographic ? "ortho " : "perspective ")
                << worstPixel(img, ref);
        }
    }
}

// H11: the eye on an interior edge (a Kuhn diagonal and a grid line), on a boundary face looking
// out and on a boundary edge, against the reference from t = 0.
TEST(HardCases, CameraOnEdgesAndOnABoundaryEdge) {
    TetMesh m = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", [](const Vec3d& q) { return q.x * q.x + 0.5 * q.y + 0.3 * q.z * q.z; });
    Prepared p(std::move(m));
    struct Case {
        Vec3d eye, target;
    };
    const Case cases[] = {{{0.375, 0.375, 0.375}, {0.9, 0.8, 0.7}},  // on the main-diagonal edge
                          {{0.375, 0.375, 0.375}, {0.1, 0.2, 0.3}},
                          {{0.6, 0.25, 0.5}, {0.2, 0.9, 0.1}},  // on an x grid line
                          {{0.3, 0.6, 1.0}, {0.9, 0.1, 1.5}},   // on the top face, looking out
                          {{1.0, 1.0, 0.3}, {0.2, 0.3, 0.4}}};  // on a boundary edge
    for (const Case& c : cases) {
        RenderSettings s = settings(perspective(c.eye, c.target, {0, 0, 1}, 80), 31, 29, "f");
        const Image img = renderAllMethods(p, s);
        const Image ref = referenceImage(p.mesh, s);
        EXPECT_LE(maxAbsDiff(img, ref), kExactTol)
            << c.eye.x << "," << c.eye.y << "," << c.eye.z << " " << worstPixel(img, ref);
    }
}

// H14: very long rays: a 20000-cube bar seen end-on, ~1e5 segments per ray, with a low
// extinction so the whole ray counts; the time per crossing is recorded, not asserted.
TEST(HardCases, LongRaysOfAHundredThousandSegments) {
    const int n = 20000;
    const double h = 1e-4, len = n * h;
    TetMesh m = makeBoxGrid(n, 1, 1, {0, 0, 0}, {len, h, h}, CubeSplit::Six);
    auto fld = [len](const Vec3d& q) { return 0.1 + 0.8 * q.x / len + 300 * q.y - 200 * q.z; };
    addPointField(m, "f", fld);
    Prepared p(std::move(m));
    RenderSettings s =
        settings(ortho({-1, 0.37 * h, 0.61 * h}, {0, 0.37 * h, 0.61 * h}, 0.5 * h, {0, 0, 1}), 4, 4,
                 "f", threeStopTf(1.0));
    RenderStats st;
    const auto t0 = std::chrono::steady_clock::now();
    const Image img = renderAllMethods(p, s, &st);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_GE(st.crossings / st.rays, 50000u);
    RecordProperty("crossings_per_ray", int(st.crossings / st.rays));
    RecordProperty("ns_per_crossing_4_methods", int(1e9 * seconds / double(4 * st.crossings)));
    Expected e = boxChordImage(s, {0, 0, 0}, {len, h, h}, fld);
    EXPECT_LE(maxErrEither(img, e), kExactTol);
    // Relative to the pixel, too: the accumulation must not drift.
    double peak = 0;
    for (float v : e.want.rgba) peak = std::max(peak, double(v));
    EXPECT_GT(peak, 0.3);
    EXPECT_LE(maxErrEither(img, e), 1e-5 * peak);
}

// H11: the eye on the boundary (inside a top face, and on two vertices of the top face), looking
// in. Rays leave the eye into the mesh at once; the faces through the eye are seen edge-on.
TEST(HardCases, CameraOnTheBoundaryLookingIn) {
    TetMesh m = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", [](const Vec3d& q) { return q.x * q.x + 0.5 * q.y + 0.3 * q.z * q.z; });
    Prepared p(std::move(m));
    for (const Vec3d& eye : {Vec3d{0.3, 0.6, 1.0}, Vec3d{0.5, 0.5, 1.0}, Vec3d{0.75, 0.25, 1.0}}) {
        RenderSettings s = settings(perspective(eye, {0.4, 0.6, 0.0}, {0, 0, 1}, 80), 31, 29, "f");
        const Image img = renderAllMethods(p, s);
        const Image ref = referenceImage(p.mesh, s);
        EXPECT_LE(maxAbsDiff(img, ref), kExactTol)
            << eye.x << "," << eye.y << "," << eye.z << " " << worstPixel(img, ref);
    }
}

// H4: two components touching along a plane with different triangulations (a non-conforming
// interface, as in H7(i) without the flat tet): the ray leaves one box and re-enters the other
// at the same depth. A globally linear field makes the image the chord integral of the union.
TEST(HardCases, TouchingComponentsWithNonConformingInterface) {
    TetMesh a = makeBoxGrid(3, 3, 2, {0, 0, 0}, {1, 1, 0.5}, CubeSplit::Six);
    TetMesh b = makeBoxGrid(4, 5, 2, {0, 0, 0.5}, {1, 1, 1}, CubeSplit::Five);
    addPointField(a, "f", linearField);
    addPointField(b, "f", linearField);
    appendMesh(a, b);
    Prepared p(std::move(a));
    for (const Camera& cam : {perspective({1.9, -1.2, 1.7}, {0.5, 0.5, 0.5}),
                              perspective({0.4, 0.6, 3.0}, {0.5, 0.5, 0.5}, {0, 1, 0}),
                              perspective({-1.3, 0.7, -1.1}, {0.5, 0.5, 0.5})}) {
        RenderSettings s = settings(cam, 33, 33, "f");
        const Image img = renderAllMethods(p, s);
        const Expected e = boxChordImage(s, {0, 0, 0}, {1, 1, 1}, linearField);
        EXPECT_LE(maxErrEither(img, e), kExactTol) << worstPixel(img, e.want);
    }
}
