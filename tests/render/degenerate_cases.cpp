#include "degenerate_cases.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <sstream>
#include <utility>

#include <tetcast/tet/generators.h>
#include <tetcast/tetgen/tetgen_bridge.h>

#include "render_fixtures.h"

namespace tetcast::degen {

namespace {
ValidationOptions withFolds() {
    ValidationOptions options;
    options.checkFolds = true;
    return options;
}
}  // namespace

PreparedMesh::PreparedMesh(TetMesh m) : test::PreparedMesh(std::move(m), withFolds()) {}

std::vector<std::string> degenerateFamilies() {
    return {"lattice5",           "lattice6",        "delaunay-1e-6", "delaunay-1e-9",
            "delaunay-1e-12",     "delaunay-1e-15",  "eye-on-vertex", "eye-on-edge",
            "eye-on-face",        "eye-on-boundary", "eye-near",      "sliver",
            "far-1e6-cells-1e-3", "far-scaled-1e-6", "far-scaled-1e6"};
}

namespace {

// A lattice of n cells a side: point (i, j, k) at lo + h (i, j, k).
struct Lattice {
    int n;
    Vec3d lo;
    double h;
    Vec3d at(double i, double j, double k) const {
        return {lo.x + h * i, lo.y + h * j, lo.z + h * k};
    }
    double size() const { return n * h; }
    Vec3d centre() const { return at(n / 2, n / 2, n / 2); }
};

// A smooth, non-linear field over the lattice's box, in [0, 1] (the transfer function's range):
// its gradient varies, so a crossing taken at a wrong place shows.
// Linear: meshes with slivers (Delaunay of jittered lattices), where a non-linear field makes
// the interpolant of a sliver 1e-9 thick vary by its mismatch across 1e-9: the image is then no
// longer a continuous function of the ray at any tolerance a double reference can check. A
// linear field is its own interpolant on every tet, so any wrong tet or crossing point shows.
std::function<double(const Vec3d&)> boxField(const Lattice& L, bool linear = false) {
    return [L, linear](const Vec3d& p) {
        const double x = (p.x - L.lo.x) / L.size(), y = (p.y - L.lo.y) / L.size(),
                     z = (p.z - L.lo.z) / L.size();
        if (linear) return 0.1 + 0.4 * x + 0.3 * y + 0.2 * z;
        return 0.1 + 0.45 * x * x + 0.25 * y + 0.2 * z * (1 - x) + 0.1 * y * z;
    };
}

std::shared_ptr<const PreparedMesh> prepare(TetMesh m, const Lattice& L, bool linear = false) {
    addPointField(m, "f", boxField(L, linear));
    return std::make_shared<const PreparedMesh>(std::move(m));
}

RenderSettings settingsFor(const Camera& cam, int w, int h, const Lattice& L) {
    // Extinction about 1 over the box's size: rays see the whole chord.
    RenderSettings s = reftest::imageSettings(cam, w, h, "f", test::threeStopTf(1.5 / L.size()));
    s.options.threads = 2;
    return s;
}

Vec3d axisVec(int a, double sign = 1) {
    Vec3d v{0, 0, 0};
    v[std::size_t(a)] = sign;
    return v;
}

// An up vector not parallel to d.
Vec3d upFor(const Vec3d& d) {
    const Vec3d n = normalize(d);
    return std::fabs(n.z) < 0.9 ? Vec3d{0, 0, 1} : Vec3d{0, 1, 0};
}

// Orthographic W x W (W a power of two) along d through lattice point c: the pixel pitch is
// `pitch`, and the centre is moved by half a pixel, so pixel centres land exactly on lines
// c + (m r + l u) pitch (for axis views r and u are axes: pixel centres on lattice lines
// wherever pitch divides the spacing).
Camera orthoThrough(const Vec3d& c, const Vec3d& d, double pitch, int W, double dist) {
    Camera cam;
    cam.orthographic = true;
    cam.up = upFor(d);
    cam.eye = c - normalize(d) * dist;
    cam.target = c;
    cam.orthoHeight = pitch * W;
    const CameraFrame f(cam, W, W);
    const Vec3d half = (f.r + f.u) * (0.5 * pitch);
    cam.eye = cam.eye + half;
    cam.target = cam.target + half;
    return cam;
}

Camera perspectiveAt(const Vec3d& eye, const Vec3d& dir, double fov) {
    Camera cam;
    cam.eye = eye;
    cam.target = eye + dir;
    cam.up = upFor(dir);
    cam.fovY = fov;
    return cam;
}

std::string vecName(const Vec3d& v) {
    std::ostringstream os;
    os << "(" << v.x << "," << v.y << "," << v.z << ")";
    return os.str();
}

// The view directions of the eye families: axes, face diagonals, main diagonals.
const std::array<Vec3d, 13> kDirections = {{{1, 0, 0},
                                            {0, 1, 0},
                                            {0, 0, 1},
                                            {-1, 0, 0},
                                            {0, -1, 0},
                                            {0, 0, -1},
                                            {1, 1, 0},
                                            {1, -1, 0},
                                            {0, 1, 1},
                                            {1, 0, -1},
                                            {1, 1, 1},
                                            {-1, 1, 1},
                                            {1, -1, -1}}};

// Jittered lattice points: each coordinate moved by up to rel * h, except that a coordinate on
// the box's boundary stays (boundary points move within their face, so the hull is the box).
std::vector<Vec3d> jitteredLattice(const Lattice& L, double rel, std::uint64_t seed) {
    std::vector<Vec3d> pts;
    for (int k = 0; k <= L.n; ++k)
        for (int j = 0; j <= L.n; ++j)
            for (int i = 0; i <= L.n; ++i) {
                const int idx[3] = {i, j, k};
                Vec3d p = L.at(i, j, k);
                const std::uint64_t id = std::uint64_t((k * (L.n + 1) + j) * (L.n + 1) + i);
                for (std::size_t a = 0; a < 3; ++a) {
                    if (idx[a] == 0 || idx[a] == L.n) continue;
                    p[a] += rel * L.h * (2 * hash01(seed * 0x1000003ull + id * 3 + a) - 1);
                }
                pts.push_back(p);
            }
    return pts;
}

void addLatticeFamily(std::vector<DegenerateCase>& out, const std::string& family, CubeSplit split,
                      std::uint64_t seed) {
    const Lattice L{6, {0, 0, 0}, 0.125};
    const auto mesh = prepare(makeBoxGrid(L.n, L.n, L.n, L.lo, L.at(L.n, L.n, L.n), split), L);
    const Vec3d c = L.centre();
    // Orthographic along the three axes (both ways by seed) and two diagonals: pixel centres on
    // lattice lines (every other pixel) and planes (every other row and column).
    for (int a = 0; a < 3; ++a) {
        const Vec3d d = axisVec(a, hash01(seed * 31 + std::uint64_t(a)) < 0.5 ? 1 : -1);
        out.push_back({family, "ortho " + vecName(d), mesh,
                       settingsFor(orthoThrough(c, d, L.h / 2, 32, 2 * L.size()), 32, 32, L)});
    }
    for (const Vec3d d : {Vec3d{1, 1, 0}, Vec3d{1, 1, 1}})
        out.push_back(
            {family, "ortho " + vecName(d), mesh,
             settingsFor(orthoThrough(c, d, L.h / std::sqrt(8.0), 32, 2 * L.size()), 32, 32, L)});
    // Perspective from outside, the eye on the extension of a lattice line (odd size: the
    // centre ray runs along the line's vertices and edges, the centre row and column in
    // lattice planes).
    const int li = 1 + int(hash01(seed * 37) * (L.n - 1)),
              lj = 1 + int(hash01(seed * 41) * (L.n - 1));
    out.push_back({family, "perspective along a line", mesh,
                   settingsFor(perspectiveAt(L.at(li, lj, -3), {0, 0, 1}, 50), 33, 33, L)});
}

void addDelaunayFamily(std::vector<DegenerateCase>& out, double rel, const std::string& family,
                       std::uint64_t seed) {
    const Lattice L{6, {0, 0, 0}, 0.125};
    const auto mesh = prepare(tetrahedralizePoints(jitteredLattice(L, rel, seed)), L, true);
    const Vec3d c = L.centre();
    // The case: orthographic along each axis, pixel centres on lattice lines (64x64 along
    // z, as the issue's; 32x32 along x and y).
    for (int a = 0; a < 3; ++a) {
        const int W = a == 2 ? 64 : 32;
        out.push_back(
            {family, "ortho " + vecName(axisVec(a)), mesh,
             settingsFor(orthoThrough(c, axisVec(a), L.h * 8 / W, W, 2 * L.size()), W, W, L)});
    }
    out.push_back({family, "ortho diagonal", mesh,
                   settingsFor(orthoThrough(c, {1, 1, 0}, L.h / std::sqrt(8.0), 32, 2 * L.size()),
                               32, 32, L)});
    // Perspective, the eye on a (jittered) interior vertex, along an axis.
    const int vi = 1 + int(hash01(seed * 43) * (L.n - 1));
    const Vec3d want = L.at(vi, 3, 3);
    Vec3d veye = mesh->mesh.points[0];
    for (const Vec3d& q : mesh->mesh.points)
        if (length(q - want) < length(veye - want)) veye = q;
    out.push_back({family, "perspective eye on a vertex", mesh,
                   settingsFor(perspectiveAt(veye, {1, 0, 0}, 70), 17, 17, L)});
}

// The eye at `p` with three views picked by the seed from kDirections (for a boundary eye, only
// those that go into the box).
void addEyeCases(std::vector<DegenerateCase>& out, const std::string& family,
                 const std::string& what, const std::shared_ptr<const PreparedMesh>& mesh,
                 const Lattice& L, const Vec3d& p, std::uint64_t seed, int views = 3) {
    std::vector<Vec3d> dirs;
    const Vec3d lo = L.lo, hi = L.at(L.n, L.n, L.n);
    for (const Vec3d& d : kDirections) {
        bool in = true;
        for (std::size_t a = 0; a < 3; ++a) {
            if (p[a] == lo[a] && d[a] < 0) in = false;
            if (p[a] == hi[a] && d[a] > 0) in = false;
        }
        if (in) dirs.push_back(d);
    }
    for (int v = 0; v < views && !dirs.empty(); ++v) {
        const std::size_t pick = std::size_t(hash01(seed * 53 + std::uint64_t(v)) * dirs.size());
        const Vec3d d = dirs[pick];
        dirs.erase(dirs.begin() + std::ptrdiff_t(pick));
        out.push_back({family, what + " looking " + vecName(d), mesh,
                       settingsFor(perspectiveAt(p, d, 80), 17, 15, L)});
    }
}

void addEyeFamilies(std::vector<DegenerateCase>& out, std::uint64_t seed) {
    const Lattice L{4, {0, 0, 0}, 0.25};
    for (const CubeSplit split : {CubeSplit::Six, CubeSplit::Five}) {
        const std::string s = split == CubeSplit::Six ? "kuhn " : "5-split ";
        const auto mesh = prepare(makeBoxGrid(L.n, L.n, L.n, L.lo, L.at(L.n, L.n, L.n), split), L);
        const int i = 1 + int(hash01(seed * 59) * 3), j = 1 + int(hash01(seed * 61) * 3);
        struct Eye {
            const char* family;
            const char* what;
            Vec3d p;  // lattice units
        };
        const Eye eyes[] = {
            {"eye-on-vertex", "interior vertex", {double(i), double(j), 2}},
            {"eye-on-edge", "axis edge", {i + 0.5, double(j), 2}},
            {"eye-on-edge", "face-diagonal edge", {i + 0.5, j + 0.5, 2}},
            {"eye-on-edge", "cube centre (main diagonal)", {i + 0.5, j - 0.5, 1.5}},
            {"eye-on-face", "axis-plane face", {i + 0.25, j + 0.5, 2}},
            {"eye-on-face", "diagonal-plane face", {i + 0.5, j + 0.5, 1.25}},
            {"eye-on-boundary", "boundary corner", {0, 0, 0}},
            {"eye-on-boundary", "boundary vertex", {double(i), double(j), 0}},
            {"eye-on-boundary", "boundary edge", {i + 0.5, 0, 0}},
            {"eye-on-boundary", "boundary face-diagonal edge", {i + 0.5, 4, j + 0.5}},
            {"eye-on-boundary", "boundary face", {4, i + 0.25, j + 0.5}},
        };
        for (const Eye& e : eyes) {
            const Vec3d p = L.at(e.p.x, e.p.y, e.p.z);
            addEyeCases(out, e.family, s + e.what + " " + vecName(e.p), mesh, L, p, seed);
            // Within 1e-12 (relative) of it, into the box for a boundary eye.
            Vec3d off{2 * hash01(seed * 67) - 1, 2 * hash01(seed * 71) - 1,
                      2 * hash01(seed * 73) - 1};
            Vec3d q = p + normalize(off) * (1e-12 * L.size());
            for (std::size_t a = 0; a < 3; ++a)
                if (p[a] == L.lo[a] || p[a] == L.at(L.n, L.n, L.n)[a]) q[a] = p[a];
            addEyeCases(out, "eye-near", s + "1e-12 from " + e.what + " " + vecName(e.p), mesh, L,
                        q, seed + 1, 1);
        }
    }
}

// The flattest tet of nonzero volume (smallest volume over longest edge cubed).
std::size_t flattestTet(const TetMesh& m) {
    std::size_t best = 0;
    double bestQ = INFINITY;
    for (std::size_t t = 0; t < m.tets.size(); ++t) {
        const Tet& tv = m.tets[t];
        const Vec3d* P = m.points.data();
        const double vol = std::fabs(orient3dFast(P[tv[0]], P[tv[1]], P[tv[2]], P[tv[3]]));
        double e = 0;
        for (int a = 0; a < 4; ++a)
            for (int b = a + 1; b < 4; ++b) e = std::max(e, length(P[tv[a]] - P[tv[b]]));
        const double q = vol / (e * e * e);
        if (vol > 0 && q < bestQ) {
            bestQ = q;
            best = t;
        }
    }
    return best;
}

void addSliverFamily(std::vector<DegenerateCase>& out, std::uint64_t seed) {
    const Lattice L{4, {0, 0, 0}, 0.25};
    const auto mesh = prepare(tetrahedralizePoints(jitteredLattice(L, 1e-9, seed + 7)), L, true);
    const TetMesh& m = mesh->mesh;
    const Tet& tv = m.tets[flattestTet(m)];
    const Vec3d P[4] = {m.points[std::size_t(tv[0])], m.points[std::size_t(tv[1])],
                        m.points[std::size_t(tv[2])], m.points[std::size_t(tv[3])]};
    const Vec3d centroid = (P[0] + P[1] + P[2] + P[3]) * 0.25;
    // The eye inside the sliver, looking along its edges (rays in and near its faces' planes).
    for (const auto& e : {std::array<int, 2>{0, 1}, std::array<int, 2>{2, 3}})
        out.push_back(
            {"sliver", "eye inside, along edge " + std::to_string(e[0]) + std::to_string(e[1]),
             mesh, settingsFor(perspectiveAt(centroid, P[e[1]] - P[e[0]], 70), 33, 33, L)});
    // Rays in the plane of a sliver face through its centroid: the eye outside in the plane,
    // and orthographic rays along an edge of the face (odd size: the centre ray).
    const Vec3d fc = (P[0] + P[1] + P[2]) * (1.0 / 3);
    const Vec3d along = normalize(P[1] - P[0]);
    out.push_back({"sliver", "perspective, grazing face 012", mesh,
                   settingsFor(perspectiveAt(fc - along * (2 * L.size()), along, 30), 33, 33, L)});
    Camera o;
    o.orthographic = true;
    o.eye = fc - along * (2 * L.size());
    o.target = fc;
    o.up = upFor(along);
    o.orthoHeight = L.h;
    out.push_back({"sliver", "ortho, grazing face 012", mesh, settingsFor(o, 33, 33, L)});
}

void addFarFamilies(std::vector<DegenerateCase>& out, std::uint64_t seed) {
    struct Far {
        const char* family;
        double scale;
    };
    for (const Far& f : {Far{"far-1e6-cells-1e-3", 1.0}, Far{"far-scaled-1e-6", 1e-6},
                         Far{"far-scaled-1e6", 1e6}}) {
        const Lattice L{4, Vec3d{1e6, 1e6, 1e6} * f.scale, f.scale / 1024};
        const auto mesh =
            prepare(makeBoxGrid(L.n, L.n, L.n, L.lo, L.at(L.n, L.n, L.n), CubeSplit::Six), L);
        const Vec3d c = L.centre();
        for (int a = 0; a < 3; ++a)
            out.push_back(
                {f.family, "ortho " + vecName(axisVec(a)), mesh,
                 settingsFor(orthoThrough(c, axisVec(a), L.h / 2, 32, 2 * L.size()), 32, 32, L)});
        addEyeCases(out, f.family, "eye on interior vertex", mesh, L, L.at(2, 2, 2), seed, 2);
        addEyeCases(out, f.family, "eye on an axis edge", mesh, L, L.at(1.5, 2, 1), seed + 3, 1);
        out.push_back({f.family, "perspective from outside", mesh,
                       settingsFor(perspectiveAt(L.at(2, 1, -4), {0, 0.25, 1}, 40), 33, 33, L)});
    }
}

}  // namespace

std::vector<DegenerateCase> degenerateCases(std::uint64_t seed, const std::string& family) {
    std::vector<DegenerateCase> out;
    const std::string& f = family;
    if (f == "lattice5") addLatticeFamily(out, f, CubeSplit::Five, seed);
    if (f == "lattice6") addLatticeFamily(out, f, CubeSplit::Six, seed);
    const std::pair<const char*, double> jitters[] = {{"delaunay-1e-6", 1e-6},
                                                      {"delaunay-1e-9", 1e-9},
                                                      {"delaunay-1e-12", 1e-12},
                                                      {"delaunay-1e-15", 1e-15}};
    for (const auto& [name, rel] : jitters)
        if (f == name) addDelaunayFamily(out, rel, f, seed);
    if (f.rfind("eye-", 0) == 0) {
        addEyeFamilies(out, seed);
        out.erase(std::remove_if(out.begin(), out.end(),
                                 [&](const DegenerateCase& c) { return c.family != f; }),
                  out.end());
    }
    if (f == "sliver") addSliverFamily(out, seed);
    if (f.rfind("far-", 0) == 0) {
        addFarFamilies(out, seed);
        out.erase(std::remove_if(out.begin(), out.end(),
                                 [&](const DegenerateCase& c) { return c.family != f; }),
                  out.end());
    }
    return out;
}

}  // namespace tetcast::degen
