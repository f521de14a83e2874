#include <tetcast/import/surface_shapes.h>

#include <cmath>
#include <map>
#include <utility>

#include <tetcast/core/error.h>

namespace tetcast {

SurfaceMesh makeCubeSurface(const Vec3d& lo, const Vec3d& hi) {
    if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z))
        fail<ValueError>("makeCubeSurface: the box must have a positive extent on every axis");
    SurfaceMesh s;
    // Corner i has x from bit 0, y from bit 1, z from bit 2.
    for (int i = 0; i < 8; ++i)
        s.points.push_back({i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
    // Two triangles per side, counter-clockwise seen from outside.
    s.triangles = {{0, 2, 1}, {1, 2, 3},   // z = lo
                   {4, 5, 6}, {5, 7, 6},   // z = hi
                   {0, 1, 4}, {1, 5, 4},   // y = lo
                   {2, 6, 3}, {3, 6, 7},   // y = hi
                   {0, 4, 2}, {2, 4, 6},   // x = lo
                   {1, 3, 5}, {3, 7, 5}};  // x = hi
    return s;
}

SurfaceMesh makeIcosphere(const Vec3d& center, double radius, int subdivisions) {
    if (!(radius > 0)) fail<ValueError>("makeIcosphere: radius must be > 0, got ", radius);
    if (subdivisions < 0 || subdivisions > 8)
        fail<ValueError>("makeIcosphere: subdivisions must be in [0, 8], got ", subdivisions);
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    std::vector<Vec3d> unit = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                               {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                               {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    for (auto& p : unit) p = normalize(p);
    std::vector<Triangle> tris = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                  {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                  {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                  {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
    for (int level = 0; level < subdivisions; ++level) {
        std::map<std::pair<Index, Index>, Index> midpoints;
        auto midpoint = [&](Index a, Index b) {
            const auto key = std::make_pair(std::min(a, b), std::max(a, b));
            auto it = midpoints.find(key);
            if (it != midpoints.end()) return it->second;
            unit.push_back(normalize(unit[std::size_t(a)] + unit[std::size_t(b)]));
            const Index id = Index(unit.size() - 1);
            midpoints.emplace(key, id);
            return id;
        };
        std::vector<Triangle> next;
        next.reserve(tris.size() * 4);
        for (const Triangle& tri : tris) {
            const Index ab = midpoint(tri[0], tri[1]);
            const Index bc = midpoint(tri[1], tri[2]);
            const Index ca = midpoint(tri[2], tri[0]);
            next.push_back({tri[0], ab, ca});
            next.push_back({tri[1], bc, ab});
            next.push_back({tri[2], ca, bc});
            next.push_back({ab, bc, ca});
        }
        tris = std::move(next);
    }
    SurfaceMesh s;
    s.points.reserve(unit.size());
    for (const auto& p : unit) s.points.push_back(center + p * radius);
    s.triangles = std::move(tris);
    return s;
}

SurfaceMesh makeTorus(double majorRadius, double minorRadius, int majorSegments,
                      int minorSegments) {
    if (!(minorRadius > 0 && minorRadius < majorRadius))
        fail<ValueError>("makeTorus: need 0 < minor radius < major radius, got ", minorRadius,
                         " and ", majorRadius);
    if (majorSegments < 3 || majorSegments > 4096 || minorSegments < 3 || minorSegments > 4096)
        fail<ValueError>("makeTorus: segment counts must be in [3, 4096], got ", majorSegments,
                         " and ", minorSegments);
    const double kTwoPi = 6.283185307179586;
    SurfaceMesh s;
    for (int i = 0; i < majorSegments; ++i) {
        const double u = kTwoPi * i / majorSegments;
        for (int j = 0; j < minorSegments; ++j) {
            const double v = kTwoPi * j / minorSegments;
            const double r = majorRadius + minorRadius * std::cos(v);
            s.points.push_back({r * std::cos(u), r * std::sin(u), minorRadius * std::sin(v)});
        }
    }
    auto id = [&](int i, int j) {
        return Index((i % majorSegments) * minorSegments + (j % minorSegments));
    };
    // u runs around z, v around the tube; (du, dv) x ordering gives outward normals.
    for (int i = 0; i < majorSegments; ++i)
        for (int j = 0; j < minorSegments; ++j) {
            s.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            s.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    return s;
}

}  // namespace tetcast
