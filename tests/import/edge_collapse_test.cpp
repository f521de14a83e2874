// Edge-collapse decimation (edge_collapse.h) on generated lattice meshes: positive tets, a
// conforming mesh (every interior face in exactly two tets), the region covered exactly (volume,
// boundary area, every cell centre in a tet), every sample within the tolerance (checked
// independently), stretched tets where the field is linear along them only, and the same result
// for any thread count.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <tetcast/import/edge_collapse.h>

namespace {

using tetcast::collapse::Coord;
using tetcast::collapse::LatticeTets;

/// The Kuhn split (6 tets round the (1, 1, 1) diagonal, the same in every cube, so conforming)
/// of the unit cubes of an n^3 block for which keep(x, y, z) holds.
template <class Keep>
LatticeTets kuhnBlock(int n, Keep keep) {
    LatticeTets m;
    std::map<Coord, std::uint32_t> ids;
    auto id = [&](const Coord& c) {
        auto it = ids.find(c);
        if (it != ids.end()) return it->second;
        const std::uint32_t i = std::uint32_t(m.points.size());
        m.points.push_back(c);
        ids[c] = i;
        return i;
    };
    static const int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                    {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (int x = 0; x < n; ++x)
        for (int y = 0; y < n; ++y)
            for (int z = 0; z < n; ++z) {
                if (!keep(x, y, z)) continue;
                for (const auto& p : kPerm) {
                    Coord c{x, y, z};
                    std::array<Coord, 4> q;
                    q[0] = c;
                    for (int s = 0; s < 3; ++s) {
                        c[std::size_t(p[s])] += 1;
                        q[std::size_t(s + 1)] = c;
                    }
                    std::array<std::uint32_t, 4> t{id(q[0]), id(q[1]), id(q[2]), id(q[3])};
                    if (tetcast::collapse::orient(q[0], q[1], q[2], q[3]) < 0)
                        std::swap(t[2], t[3]);
                    m.tets.push_back(t);
                }
            }
    return m;
}

std::array<Coord, 4> corners(const LatticeTets& m, const std::array<std::uint32_t, 4>& t) {
    return {m.points[t[0]], m.points[t[1]], m.points[t[2]], m.points[t[3]]};
}

/// Max |linear interpolation - f| at every lattice point of the closed tet, by brute force.
template <class F>
double sampleError(const std::array<Coord, 4>& c, F f) {
    const double vol = double(tetcast::collapse::orient(c[0], c[1], c[2], c[3]));
    Coord lo = c[0], hi = c[0];
    for (const Coord& p : c)
        for (int a = 0; a < 3; ++a) {
            lo[std::size_t(a)] = std::min(lo[std::size_t(a)], p[std::size_t(a)]);
            hi[std::size_t(a)] = std::max(hi[std::size_t(a)], p[std::size_t(a)]);
        }
    double worst = 0.0;
    for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
        for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
            for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
                const Coord q{x, y, z};
                double w[4], lin = 0.0;
                bool inside = true;
                for (int i = 0; i < 4; ++i) {
                    std::array<Coord, 4> r = c;
                    r[std::size_t(i)] = q;
                    const auto v = tetcast::collapse::orient(r[0], r[1], r[2], r[3]);
                    inside = inside && v >= 0;
                    w[i] = double(v) / vol;
                }
                if (!inside) continue;
                for (int i = 0; i < 4; ++i) lin += w[i] * f(c[std::size_t(i)]);
                worst = std::max(worst, std::abs(lin - f(q)));
            }
    return worst;
}

struct Faces {
    std::size_t interior = 0, boundary = 0, overShared = 0;
    double boundaryArea = 0.0;
    std::vector<std::array<Coord, 3>> boundaryFaces;
};

Faces faces(const LatticeTets& m) {
    std::map<std::array<std::uint32_t, 3>, int> count;
    for (const auto& t : m.tets)
        for (int i = 0; i < 4; ++i) {
            std::array<std::uint32_t, 3> f;
            int n = 0;
            for (int k = 0; k < 4; ++k)
                if (k != i) f[std::size_t(n++)] = t[std::size_t(k)];
            std::sort(f.begin(), f.end());
            ++count[f];
        }
    Faces out;
    for (const auto& [f, c] : count) {
        if (c == 2) ++out.interior;
        if (c > 2) ++out.overShared;
        if (c != 1) continue;
        ++out.boundary;
        const Coord &a = m.points[f[0]], &b = m.points[f[1]], &d = m.points[f[2]];
        const double u[3] = {double(b[0] - a[0]), double(b[1] - a[1]), double(b[2] - a[2])};
        const double v[3] = {double(d[0] - a[0]), double(d[1] - a[1]), double(d[2] - a[2])};
        const double cx = u[1] * v[2] - u[2] * v[1], cy = u[2] * v[0] - u[0] * v[2],
                     cz = u[0] * v[1] - u[1] * v[0];
        out.boundaryArea += 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
        out.boundaryFaces.push_back({a, b, d});
    }
    return out;
}

double volume6(const LatticeTets& m) {
    double v = 0.0;
    for (const auto& t : m.tets) {
        const auto c = corners(m, t);
        v += double(tetcast::collapse::orient(c[0], c[1], c[2], c[3]));
    }
    return v;
}

/// Whether the point (doubles, lattice units) is in the closed tet.
bool contains(const std::array<Coord, 4>& c, const double (&q)[3]) {
    auto o = [](const double* a, const double* b, const double* d, const double* e) {
        const double bx = b[0] - a[0], by = b[1] - a[1], bz = b[2] - a[2];
        const double dx = d[0] - a[0], dy = d[1] - a[1], dz = d[2] - a[2];
        const double ex = e[0] - a[0], ey = e[1] - a[1], ez = e[2] - a[2];
        return bx * (dy * ez - dz * ey) - by * (dx * ez - dz * ex) + bz * (dx * ey - dy * ex);
    };
    double p[4][3];
    for (int i = 0; i < 4; ++i)
        for (int a = 0; a < 3; ++a) p[i][a] = double(c[std::size_t(i)][std::size_t(a)]);
    const double* r[4] = {p[0], p[1], p[2], p[3]};
    for (int i = 0; i < 4; ++i) {
        const double* s[4] = {r[0], r[1], r[2], r[3]};
        s[i] = q;
        if (o(s[0], s[1], s[2], s[3]) < -1e-9) return false;
    }
    return true;
}

/// Every invariant of the pass, against the mesh before it.
template <class Keep>
void expectSameRegion(const LatticeTets& before, const LatticeTets& after, int n, Keep keep) {
    for (const auto& t : after.tets) {
        const auto c = corners(after, t);
        ASSERT_GT(tetcast::collapse::orient(c[0], c[1], c[2], c[3]), 0);
        ASSERT_EQ(std::set<std::uint32_t>(t.begin(), t.end()).size(), 4u);
    }
    const Faces fb = faces(before), fa = faces(after);
    EXPECT_EQ(fa.overShared, 0u);  // Every interior face in exactly two tets.
    EXPECT_EQ(volume6(after), volume6(before));
    EXPECT_NEAR(fa.boundaryArea, fb.boundaryArea, 1e-9 * fb.boundaryArea);
    // Every cell centre of the region in a tet.
    for (int x = 0; x < n; ++x)
        for (int y = 0; y < n; ++y)
            for (int z = 0; z < n; ++z) {
                if (!keep(x, y, z)) continue;
                const double q[3] = {x + 0.5, y + 0.5, z + 0.5};
                bool found = false;
                for (const auto& t : after.tets)
                    if (contains(corners(after, t), q)) {
                        found = true;
                        break;
                    }
                ASSERT_TRUE(found) << "cell " << x << " " << y << " " << z << " uncovered";
            }
}

TEST(EdgeCollapse, LinearFieldDecimatesAndKeepsTheBlock) {
    const int n = 6;
    auto all = [](int, int, int) { return true; };
    const LatticeTets before = kuhnBlock(n, all);
    LatticeTets m = before;
    auto ok = [](const std::array<Coord, 4>&) { return true; };
    auto cost = [](const Coord&, const Coord&) { return 0.0; };
    const auto s = tetcast::collapse::collapseEdges(m, ok, cost, {});
    EXPECT_EQ(s.tetsBefore, before.tets.size());
    EXPECT_EQ(s.tetsAfter, m.tets.size());
    EXPECT_GT(s.collapses, 0u);
    // Interior vertices all go; the box needs few tets.
    EXPECT_LT(m.tets.size(), before.tets.size() / 8);
    expectSameRegion(before, m, n, all);
}

TEST(EdgeCollapse, NothingPassesNothingChanges) {
    auto all = [](int, int, int) { return true; };
    const LatticeTets before = kuhnBlock(4, all);
    LatticeTets m = before;
    const auto s = tetcast::collapse::collapseEdges(
        m, [](const std::array<Coord, 4>&) { return false; },
        [](const Coord&, const Coord&) { return 0.0; }, {});
    EXPECT_EQ(s.collapses, 0u);
    EXPECT_EQ(m.tets, before.tets);
    EXPECT_EQ(m.points, before.points);
}

TEST(EdgeCollapse, NonConvexRegionStaysCovered) {
    // An L of cubes with a hole: creases and reflex edges must not move.
    const int n = 6;
    auto keep = [](int x, int y, int z) { return !(x >= 3 && y >= 3) && !(x == 1 && z == 2); };
    const LatticeTets before = kuhnBlock(n, keep);
    LatticeTets m = before;
    const auto s = tetcast::collapse::collapseEdges(
        m, [](const std::array<Coord, 4>&) { return true; },
        [](const Coord& a, const Coord& b) { return double(a[0] + 2 * b[1] + 3 * a[2]); }, {});
    EXPECT_GT(s.collapses, 0u);
    EXPECT_LT(m.tets.size(), before.tets.size());
    expectSameRegion(before, m, n, keep);
}

TEST(EdgeCollapse, ToleranceAtEverySampleAndStretchedAlongTheFlatDirections) {
    // f = x^2: curved across x, linear along y and z. Tets stay one unit across x and grow
    // along y and z, every sample within the tolerance.
    const int n = 8;
    auto all = [](int, int, int) { return true; };
    auto f = [](const Coord& p) { return double(p[0] * p[0]); };
    const double tol = 0.3;
    const LatticeTets before = kuhnBlock(n, all);
    LatticeTets m = before;
    auto ok = [&](const std::array<Coord, 4>& c) { return sampleError(c, f) <= tol; };
    auto cost = [&](const Coord& a, const Coord& b) {
        const Coord c{2 * a[0] - b[0], 2 * a[1] - b[1], 2 * a[2] - b[2]};
        return std::abs(f(b) + f(c) - 2 * f(a));
    };
    tetcast::collapse::collapseEdges(m, ok, cost, {});
    EXPECT_LT(m.tets.size(), before.tets.size() / 2);
    std::int64_t spanX = 0, spanYZ = 0;
    for (const auto& t : m.tets) {
        const auto c = corners(m, t);
        ASSERT_LE(sampleError(c, f), tol);
        for (int a = 0; a < 3; ++a) {
            std::int64_t lo = c[0][std::size_t(a)], hi = lo;
            for (const Coord& p : c) {
                lo = std::min(lo, p[std::size_t(a)]);
                hi = std::max(hi, p[std::size_t(a)]);
            }
            (a == 0 ? spanX : spanYZ) = std::max(a == 0 ? spanX : spanYZ, hi - lo);
        }
    }
    EXPECT_EQ(spanX, 1);
    EXPECT_GE(spanYZ, 4);
    expectSameRegion(before, m, n, all);
}

TEST(EdgeCollapse, SameResultForAnyThreadCount) {
    const int n = 7;
    auto keep = [](int x, int y, int z) { return (x + y + z) % 5 != 0 || x < 2; };
    auto f = [](const Coord& p) {
        return std::sin(0.7 * double(p[0])) + 0.1 * double(p[1] * p[2]);
    };
    auto ok = [&](const std::array<Coord, 4>& c) { return sampleError(c, f) <= 0.2; };
    auto cost = [&](const Coord& a, const Coord& b) {
        const Coord c{2 * a[0] - b[0], 2 * a[1] - b[1], 2 * a[2] - b[2]};
        return std::abs(f(b) + f(c) - 2 * f(a));
    };
    const LatticeTets before = kuhnBlock(n, keep);
    std::vector<LatticeTets> results;
    for (int threads : {1, 2, 3}) {
        LatticeTets m = before;
        tetcast::collapse::Options o;
        o.threads = threads;
        tetcast::collapse::collapseEdges(m, ok, cost, o);
        results.push_back(m);
    }
    EXPECT_LT(results[0].tets.size(), before.tets.size());
    for (std::size_t i = 1; i < results.size(); ++i) {
        EXPECT_EQ(results[i].tets, results[0].tets);
        EXPECT_EQ(results[i].points, results[0].points);
    }
    expectSameRegion(before, results[0], n, keep);
}

}  // namespace
