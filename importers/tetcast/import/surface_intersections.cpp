#include <tetcast/import/surface_intersections.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <utility>

#include <tetcast/core/detail/exact_dyadic.h>
#include <tetcast/core/parallel.h>
#include <tetcast/import/triangle_bvh.h>
#include <tetcast/tet/detail/orient3d_filter.h>

namespace tetcast {
namespace {

double coord(const Vec3d& p, int axis) {
    return axis == 0 ? p.x : axis == 1 ? p.y : p.z;
}

// Exact signs where the floating-point filter cannot decide. Neighbours in a flat region or
// along a straight crease give exactly-zero determinants, and often: when the coordinate
// differences are exact, the sum of their products is evaluated without rounding in doubles
// (error-free transformations, Shewchuk 1997); only inexact differences take big integers.

/// d = b - a; true if d is exact.
bool exactDifference(double b, double a, double& d) {
    d = b - a;
    const double bv = b - d, av = d + bv;
    return (bv - a) + (b - av) == 0 && std::isfinite(d);
}

/// Differences whose products (up to three, with their error terms) neither underflow nor
/// overflow.
bool productSafe(double d) {
    const double m = std::fabs(d);
    return m == 0 || (m > 0x1p-300 && m < 0x1p300);
}

void twoSum(double a, double b, double& x, double& y) {
    x = a + b;
    const double bv = x - a, av = x - bv;
    y = (a - av) + (b - bv);
}

/// Sign of the exact sum of n doubles (Grow-Expansion with zero elimination: the components
/// stay nonoverlapping and increasing, so the sign is the last one's).
int signOfSum(const double* t, int n) {
    double h[32];
    int m = 0;
    for (int i = 0; i < n; ++i) {
        double q = t[i];
        int k = 0;
        for (int j = 0; j < m; ++j) {
            double x, y;
            twoSum(q, h[j], x, y);
            if (y != 0) h[k++] = y;
            q = x;
        }
        if (q != 0) h[k++] = q;
        m = k;
    }
    return m == 0 ? 0 : (h[m - 1] > 0 ? 1 : -1);
}

/// Appends the exact x*y*z as four doubles (with `sign` +-1).
void tripleProduct(double x, double y, double z, double sign, double* out) {
    const double p = x * y, e = std::fma(x, y, -p);
    const double p2 = p * z, e2 = std::fma(p, z, -p2);
    const double p3 = e * z, e3 = std::fma(e, z, -p3);
    out[0] = sign * p2, out[1] = sign * e2, out[2] = sign * p3, out[3] = sign * e3;
}

/// Whether p, q (and r) lie strictly on one side of the plane of abc, by the filter alone.
bool filteredOneSide(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& p, const Vec3d& q,
                     const Vec3d& r) {
    const int s = orient3dFiltered(a, b, c, p);
    return s != 0 && orient3dFiltered(a, b, c, q) == s && orient3dFiltered(a, b, c, r) == s;
}

/// Exact orient3d, the sign of (b-a).((c-a)x(d-a)) (as orient3dSign).
int orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
    Vec3d u, v, w;
    bool ok = exactDifference(b.x, a.x, u.x) & exactDifference(b.y, a.y, u.y) &
              exactDifference(b.z, a.z, u.z) & exactDifference(c.x, a.x, v.x) &
              exactDifference(c.y, a.y, v.y) & exactDifference(c.z, a.z, v.z) &
              exactDifference(d.x, a.x, w.x) & exactDifference(d.y, a.y, w.y) &
              exactDifference(d.z, a.z, w.z);
    if (ok) {
        const double det = u.x * (v.y * w.z - v.z * w.y) - u.y * (v.x * w.z - v.z * w.x) +
                           u.z * (v.x * w.y - v.y * w.x);
        const double perm = std::fabs(u.x) * (std::fabs(v.y * w.z) + std::fabs(v.z * w.y)) +
                            std::fabs(u.y) * (std::fabs(v.x * w.z) + std::fabs(v.z * w.x)) +
                            std::fabs(u.z) * (std::fabs(v.x * w.y) + std::fabs(v.y * w.x));
        if (det > 1e-14 * perm) return 1;
        if (det < -1e-14 * perm) return -1;
        for (double x : {u.x, u.y, u.z, v.x, v.y, v.z, w.x, w.y, w.z}) ok = ok && productSafe(x);
        if (ok) {
            double t[24];
            tripleProduct(u.x, v.y, w.z, 1, t);
            tripleProduct(u.x, v.z, w.y, -1, t + 4);
            tripleProduct(u.y, v.x, w.z, -1, t + 8);
            tripleProduct(u.y, v.z, w.x, 1, t + 12);
            tripleProduct(u.z, v.x, w.y, 1, t + 16);
            tripleProduct(u.z, v.y, w.x, -1, t + 20);
            return signOfSum(t, 24);
        }
    }
    return orient3dSign(a, b, c, d);
}

/// Exact sign of component `axis` of (b-a)x(c-a): the orientation of a, b, c projected along
/// that axis.
int orient2dSign(const Vec3d& a, const Vec3d& b, const Vec3d& c, int axis) {
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    double ux, uy, vx, vy;
    const bool exactDiffs = exactDifference(coord(b, i), coord(a, i), ux) &
                            exactDifference(coord(b, j), coord(a, j), uy) &
                            exactDifference(coord(c, i), coord(a, i), vx) &
                            exactDifference(coord(c, j), coord(a, j), vy);
    const double det = ux * vy - uy * vx;
    // Rounding of the differences and of the products, generously bounded.
    const double bound = 1e-14 * (std::fabs(ux * vy) + std::fabs(uy * vx));
    if (det > bound) return 1;
    if (det < -bound) return -1;
    if (exactDiffs && productSafe(ux) && productSafe(uy) && productSafe(vx) && productSafe(vy)) {
        const double p = ux * vy, q = uy * vx;
        const double t[4] = {p, std::fma(ux, vy, -p), -q, -std::fma(uy, vx, -q)};
        return signOfSum(t, 4);
    }
    using namespace exact;
    const Vec A = toExact(a), B = toExact(b), C = toExact(c);
    const Vec n = cross(B - A, C - A);
    return sign(axis == 0 ? n.x : axis == 1 ? n.y : n.z);
}

/// The axis along which triangle (a, b, c) projects with the largest area: projecting its
/// plane along it is an affine bijection, so 2D orientations there are those in the plane.
int projectionAxis(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
    const Vec3d n = cross(b - a, c - a);
    const double x = std::fabs(n.x), y = std::fabs(n.y), z = std::fabs(n.z);
    return x >= y && x >= z ? 0 : (y >= z ? 1 : 2);
}

bool mixedSigns(int s1, int s2, int s3) {
    return (s1 > 0 || s2 > 0 || s3 > 0) && (s1 < 0 || s2 < 0 || s3 < 0);
}

/// Collinear p, q, r: r within the box of p and q (so on the segment).
bool onSegment(const Vec3d& p, const Vec3d& q, const Vec3d& r, int axis) {
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    return std::min(coord(p, i), coord(q, i)) <= coord(r, i) &&
           coord(r, i) <= std::max(coord(p, i), coord(q, i)) &&
           std::min(coord(p, j), coord(q, j)) <= coord(r, j) &&
           coord(r, j) <= std::max(coord(p, j), coord(q, j));
}

/// Closed segments pq and rs in one plane, projected along `axis`.
bool segmentsMeet2d(const Vec3d& p, const Vec3d& q, const Vec3d& r, const Vec3d& s, int axis) {
    const int d1 = orient2dSign(p, q, r, axis), d2 = orient2dSign(p, q, s, axis);
    const int d3 = orient2dSign(r, s, p, axis), d4 = orient2dSign(r, s, q, axis);
    if (d1 * d2 < 0 && d3 * d4 < 0) return true;
    return (d1 == 0 && onSegment(p, q, r, axis)) || (d2 == 0 && onSegment(p, q, s, axis)) ||
           (d3 == 0 && onSegment(r, s, p, axis)) || (d4 == 0 && onSegment(r, s, q, axis));
}

/// Closed point-in-triangle in the triangle's plane.
bool inTriangle2d(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c, int axis) {
    return !mixedSigns(orient2dSign(a, b, p, axis), orient2dSign(b, c, p, axis),
                       orient2dSign(c, a, p, axis));
}

/// Closed segment pq against closed triangle abc.
bool segmentHitsTriangle(const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b,
                         const Vec3d& c) {
    const int sp = orient3d(a, b, c, p), sq = orient3d(a, b, c, q);
    if (sp * sq > 0) return false;
    if (sp == 0 && sq == 0) {
        const int axis = projectionAxis(a, b, c);
        return inTriangle2d(p, a, b, c, axis) || inTriangle2d(q, a, b, c, axis) ||
               segmentsMeet2d(p, q, a, b, axis) || segmentsMeet2d(p, q, b, c, axis) ||
               segmentsMeet2d(p, q, c, a, axis);
    }
    // The segment crosses the plane once; the line through it pierces the closed triangle
    // iff it passes no edge on the outside.
    return !mixedSigns(orient3d(p, q, a, b), orient3d(p, q, b, c), orient3d(p, q, c, a));
}

/// Whether the ray from v through w, with w in the plane of triangle (v, c, d), starts into
/// that triangle (w inside the closed angle c-v-d).
bool rayEntersCorner(const Vec3d& v, const Vec3d& w, const Vec3d& c, const Vec3d& d) {
    if (orient3d(v, c, d, w) != 0) return false;
    const int axis = projectionAxis(v, c, d);
    const int s = orient2dSign(v, c, d, axis);
    return orient2dSign(v, c, w, axis) * s >= 0 && orient2dSign(v, w, d, axis) * s >= 0;
}

/// Whether the line through edge (e0, e1) of a triangle with third corner e2 strictly
/// separates p, q, r from it, in the projection along `axis`.
bool edgeSeparates2d(const Vec3d& e0, const Vec3d& e1, const Vec3d& e2, const Vec3d& p,
                     const Vec3d& q, const Vec3d& r, int axis) {
    const int s = orient2dSign(e0, e1, e2, axis);
    return s != 0 && orient2dSign(e0, e1, p, axis) == -s && orient2dSign(e0, e1, q, axis) == -s &&
           orient2dSign(e0, e1, r, axis) == -s;
}

/// A proof that triangles a and b (with `shared` corners) meet in nothing but those corners,
/// from their projections along a's dominant axis: if the projections meet only there, so do
/// the triangles (a projects one-to-one). Exact, and fast where the 3D test is slow: for
/// neighbours in a flat region the 3D test needs exact arithmetic (orient3d is exactly 0),
/// the 2D one does not. False = not proven.
bool projectionsApart(const Vec3d& a0, const Vec3d& a1, const Vec3d& a2, const Vec3d& b0,
                      const Vec3d& b1, const Vec3d& b2, int shared) {
    const int axis = projectionAxis(a0, a1, a2);
    if (shared == 2) {
        // a = (u, w, c) and b = (u, w, d) in these roles: c and d on opposite sides of uw.
        return orient2dSign(a0, a1, a2, axis) * orient2dSign(a0, a1, b2, axis) < 0;
    }
    if (shared == 1) {
        // a = (v, a1, a2), b = (v, b1, b2): one of the four edge lines through v separates.
        return edgeSeparates2d(a0, a1, a2, b1, b2, b2, axis) ||
               edgeSeparates2d(a0, a2, a1, b1, b2, b2, axis) ||
               edgeSeparates2d(b0, b1, b2, a1, a2, a2, axis) ||
               edgeSeparates2d(b0, b2, b1, a1, a2, a2, axis);
    }
    // Disjoint convex polygons are separated by the line of one of their edges.
    return edgeSeparates2d(a0, a1, a2, b0, b1, b2, axis) ||
           edgeSeparates2d(a1, a2, a0, b0, b1, b2, axis) ||
           edgeSeparates2d(a2, a0, a1, b0, b1, b2, axis) ||
           edgeSeparates2d(b0, b1, b2, a0, a1, a2, axis) ||
           edgeSeparates2d(b1, b2, b0, a0, a1, a2, axis) ||
           edgeSeparates2d(b2, b0, b1, a0, a1, a2, axis);
}

}  // namespace

bool trianglesIntersect(const std::vector<Vec3d>& points, const Triangle& a, const Triangle& b) {
    auto P = [&](Index v) -> const Vec3d& { return points[std::size_t(v)]; };
    // Which corners of b are corners of a.
    int shared = 0;
    std::array<int, 3> inA{-1, -1, -1};  // for each corner of b, its place in a (or -1)
    for (int k = 0; k < 3; ++k)
        for (int m = 0; m < 3; ++m)
            if (b[std::size_t(k)] == a[std::size_t(m)]) inA[std::size_t(k)] = m, ++shared;
    if (shared >= 3) return false;
    if (shared == 2) {
        // Sharing edge uv they meet beyond it only if folded flat onto each other: the other
        // corners in one plane and on the same side of uv.
        int kb = 0;
        while (inA[std::size_t(kb)] >= 0) ++kb;
        int ma = 0;
        while (ma == inA[0] || ma == inA[1] || ma == inA[2]) ++ma;
        const Vec3d& c = P(a[std::size_t(ma)]);
        const Vec3d& d = P(b[std::size_t(kb)]);
        const Vec3d& u = P(a[std::size_t((ma + 1) % 3)]);
        const Vec3d& w = P(a[std::size_t((ma + 2) % 3)]);
        if (orient3dFiltered(u, w, c, d) != 0 || projectionsApart(u, w, c, u, w, d, 2) ||
            orient3d(u, w, c, d) != 0)
            return false;
        const int axis = projectionAxis(u, w, c);
        return orient2dSign(u, w, c, axis) * orient2dSign(u, w, d, axis) > 0;
    }
    if (shared == 1) {
        // Sharing v: both are convex, so they meet beyond v iff the far edge of one crosses
        // the other, or an edge from v runs into the other's corner at v.
        int kb = 0;
        while (inA[std::size_t(kb)] < 0) ++kb;
        const int ma = inA[std::size_t(kb)];
        const Vec3d& v = P(b[std::size_t(kb)]);
        const Vec3d& a1 = P(a[std::size_t((ma + 1) % 3)]);
        const Vec3d& a2 = P(a[std::size_t((ma + 2) % 3)]);
        const Vec3d& b1 = P(b[std::size_t((kb + 1) % 3)]);
        const Vec3d& b2 = P(b[std::size_t((kb + 2) % 3)]);
        // Quick proofs first: b off a's plane but at v (or a off b's), or apart in projection.
        if (filteredOneSide(v, a1, a2, b1, b2, b2) || filteredOneSide(v, b1, b2, a1, a2, a2) ||
            projectionsApart(v, a1, a2, v, b1, b2, 1))
            return false;
        return segmentHitsTriangle(a1, a2, v, b1, b2) || segmentHitsTriangle(b1, b2, v, a1, a2) ||
               rayEntersCorner(v, a1, b1, b2) || rayEntersCorner(v, a2, b1, b2) ||
               rayEntersCorner(v, b1, a1, a2) || rayEntersCorner(v, b2, a1, a2);
    }
    // Disjoint corners: closed triangles meet iff an edge of one meets the other.
    const Vec3d &a0 = P(a[0]), &a1 = P(a[1]), &a2 = P(a[2]);
    const Vec3d &b0 = P(b[0]), &b1 = P(b[1]), &b2 = P(b[2]);
    if (filteredOneSide(a0, a1, a2, b0, b1, b2) || filteredOneSide(b0, b1, b2, a0, a1, a2) ||
        projectionsApart(a0, a1, a2, b0, b1, b2, 0))
        return false;
    return segmentHitsTriangle(a0, a1, b0, b1, b2) || segmentHitsTriangle(a1, a2, b0, b1, b2) ||
           segmentHitsTriangle(a2, a0, b0, b1, b2) || segmentHitsTriangle(b0, b1, a0, a1, a2) ||
           segmentHitsTriangle(b1, b2, a0, a1, a2) || segmentHitsTriangle(b2, b0, a0, a1, a2);
}

std::vector<Index> findSelfIntersectingTriangles(const SurfaceMesh& surface, int threads) {
    const TriangleBvh bvh(surface);
    // Each pair once (j > i); the triangles found are gathered per range and sorted, so the
    // result does not depend on the thread count or the order the ranges finish in.
    std::vector<Index> faces;
    std::mutex facesMutex;
    parallelFor(
        0, std::int64_t(bvh.numLeaves()), 64,
        [&](std::int64_t begin, std::int64_t end) {
            std::vector<Index> local, near;
            for (std::int64_t leaf = begin; leaf < end; ++leaf) {
                near.clear();
                bvh.forEachOverlap(bvh.leafBox(std::size_t(leaf)),
                                   [&](Index j) { near.push_back(j); });
                std::size_t count = 0;
                const Index* mine = bvh.leafTriangles(std::size_t(leaf), count);
                for (std::size_t k = 0; k < count; ++k) {
                    const Index i = mine[k];
                    const Bounds3d& bi = bvh.box(i);
                    const Triangle& ti = surface.triangles[std::size_t(i)];
                    for (Index j : near) {
                        const Bounds3d& bj = bvh.box(j);
                        if (j <= i || bi.lo.x > bj.hi.x || bj.lo.x > bi.hi.x || bi.lo.y > bj.hi.y ||
                            bj.lo.y > bi.hi.y || bi.lo.z > bj.hi.z || bj.lo.z > bi.hi.z)
                            continue;
                        if (trianglesIntersect(surface.points, ti,
                                               surface.triangles[std::size_t(j)]))
                            local.push_back(i), local.push_back(j);
                    }
                }
            }
            if (local.empty()) return;
            std::lock_guard<std::mutex> lock(facesMutex);
            faces.insert(faces.end(), local.begin(), local.end());
        },
        threads);
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    return faces;
}

}  // namespace tetcast
