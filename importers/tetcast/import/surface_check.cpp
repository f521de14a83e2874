#include <tetcast/import/surface_check.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <sstream>
#include <tuple>

#include <tetcast/core/error.h>
#include <tetcast/import/id_list.h>
#include <tetcast/import/surface_edges.h>
#include <tetcast/import/surface_intersections.h>

namespace tetcast {
namespace {

/// True if all points lie in one plane (tested against a well-spread base triangle).
bool allCoplanar(const std::vector<Vec3d>& points) {
    if (points.size() < 4) return true;
    const Vec3d& p0 = points[0];
    std::size_t i1 = 0, i2 = 0;
    double best = 0;
    for (std::size_t i = 1; i < points.size(); ++i)
        if (dot(points[i] - p0, points[i] - p0) > best)
            best = dot(points[i] - p0, points[i] - p0), i1 = i;
    best = 0;
    for (std::size_t i = 1; i < points.size(); ++i) {
        const Vec3d c = cross(points[i1] - p0, points[i] - p0);
        if (dot(c, c) > best) best = dot(c, c), i2 = i;
    }
    if (best == 0) return true;
    // Relative tolerance: a nearly flat surface is as hopeless for TetGen as a flat one.
    Bounds3d box;
    for (const auto& p : points) box.extend(p);
    const Vec3d n = cross(points[i1] - p0, points[i2] - p0);
    const double tol = 1e-12 * std::sqrt(dot(n, n)) * length(box.diagonal());
    for (std::size_t i = 1; i < points.size(); ++i)
        if (std::fabs(dot(points[i] - p0, n)) > tol) return false;
    return true;
}

struct DisjointSets {
    std::vector<int> parent;
    explicit DisjointSets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
    int find(int x) {
        while (parent[std::size_t(x)] != x)
            x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
        return x;
    }
    void unite(int a, int b) { parent[std::size_t(find(a))] = find(b); }
};

}  // namespace

std::string SurfaceCheck::message() const {
    std::string out;
    for (const auto& p : problems) out += (out.empty() ? "" : "; ") + p;
    return out;
}

bool isDegenerateTriangle(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
    const Vec3d area2 = cross(b - a, c - a);
    const double edge2 = std::max({dot(b - a, b - a), dot(c - b, c - b), dot(a - c, a - c)});
    return !(std::sqrt(dot(area2, area2)) > 1e-12 * edge2);
}

double enclosedVolume(const SurfaceMesh& surface) {
    Bounds3d box;
    for (const auto& p : surface.points) box.extend(p);
    const Vec3d c = box.empty() ? Vec3d{} : box.center();  // shifting reduces cancellation
    const auto n = std::int64_t(surface.points.size());
    double sum = 0;
    for (const Triangle& t : surface.triangles) {
        if (t[0] < 0 || t[1] < 0 || t[2] < 0 || t[0] >= n || t[1] >= n || t[2] >= n) continue;
        const Vec3d a = surface.points[std::size_t(t[0])] - c;
        const Vec3d b = surface.points[std::size_t(t[1])] - c;
        const Vec3d d = surface.points[std::size_t(t[2])] - c;
        sum += dot(a, cross(b, d));
    }
    return sum / 6.0;
}

SurfaceCheck checkSurface(const SurfaceMesh& surface, const SurfaceCheckOptions& options) {
    SurfaceCheck r;
    r.numPoints = std::int64_t(surface.points.size());
    r.numTriangles = std::int64_t(surface.triangles.size());
    const auto n = r.numPoints;
    // Names in messages: the caller's ids for points and triangles (a file's, when it checks
    // a repaired surface), else the surface's own.
    auto named = [](const std::vector<Index>* names, Index id) {
        return names && id >= 0 && std::size_t(id) < names->size() ? (*names)[std::size_t(id)] : id;
    };
    auto pointName = [&](Index v) { return named(options.pointNames, v); };
    auto triangleName = [&](Index t) { return named(options.triangleNames, t); };
    auto triangleNames = [&](std::vector<Index> ids) {
        for (Index& t : ids) t = triangleName(t);
        std::sort(ids.begin(), ids.end());
        ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
        return ids;
    };
    auto pointNames = [&](std::vector<Index> ids) {
        for (Index& v : ids) v = pointName(v);
        return ids;
    };

    // Points and triangles on their own.
    std::vector<Index> nonFinite;
    for (std::size_t i = 0; i < surface.points.size(); ++i)
        if (!isFinite(surface.points[i])) nonFinite.push_back(Index(i));
    std::vector<Index> degenerate;
    std::vector<char> used(surface.points.size(), 0);
    for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
        const Triangle& tri = surface.triangles[t];
        bool bad = false;
        for (Index v : tri) bad = bad || v < 0 || v >= n;
        bad = bad || tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2];
        if (!bad) {
            bad = isDegenerateTriangle(surface.points[std::size_t(tri[0])],
                                       surface.points[std::size_t(tri[1])],
                                       surface.points[std::size_t(tri[2])]);
            for (Index v : tri) used[std::size_t(v)] = 1;
        }
        if (bad) degenerate.push_back(Index(t));
    }
    r.numDegenerateTriangles = std::int64_t(degenerate.size());
    r.numUnusedPoints = std::int64_t(std::count(used.begin(), used.end(), 0));

    if (n < 4) {
        r.flat = true;
        r.problems.push_back("only " + std::to_string(n) + " points; at least 4 are needed");
    } else if (!nonFinite.empty()) {
        r.problems.push_back("points " + listIds(pointNames(nonFinite)) +
                             " have non-finite coordinates");
    } else if (allCoplanar(surface.points)) {
        r.flat = true;
        r.problems.push_back("flat: all points lie in one plane, so it encloses no volume");
    }
    if (surface.triangles.empty()) r.problems.push_back("no triangles");

    // Edges: each non-degenerate triangle contributes its three sides, equal edges adjacent.
    const std::vector<SurfaceEdge> edges = sortedEdges(surface.triangles, degenerate);
    std::vector<std::string> boundaryExamples, nonManifoldExamples, inconsistentExamples;
    auto edgeName = [&](const SurfaceEdge& e) {
        return std::to_string(pointName(e.lo)) + "-" + std::to_string(pointName(e.hi));
    };
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i + 1;
        while (j < edges.size() && edges[j].sameEdge(edges[i])) ++j;
        const std::size_t count = j - i;
        if (count == 1) {
            ++r.numBoundaryEdges;
            boundaryExamples.push_back(edgeName(edges[i]));
        } else if (count > 2) {
            ++r.numNonManifoldEdges;
            nonManifoldExamples.push_back(edgeName(edges[i]) + " (" + std::to_string(count) +
                                          " triangles)");
        } else if (edges[i].forward == edges[i + 1].forward) {
            ++r.numInconsistentEdges;
            inconsistentExamples.push_back(edgeName(edges[i]) + " (triangles " +
                                           std::to_string(triangleName(edges[i].face)) + " and " +
                                           std::to_string(triangleName(edges[i + 1].face)) + ")");
        }
        i = j;
    }

    // Vertex fans: the triangles around a manifold vertex are connected through shared edges.
    std::vector<Index> nonManifoldVertices;
    {
        std::vector<std::int64_t> start(surface.points.size() + 1, 0);
        for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
            if (std::binary_search(degenerate.begin(), degenerate.end(), Index(t))) continue;
            for (Index v : surface.triangles[t]) ++start[std::size_t(v) + 1];
        }
        std::partial_sum(start.begin(), start.end(), start.begin());
        std::vector<Index> faces(std::size_t(start.back()));
        std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
        for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
            if (std::binary_search(degenerate.begin(), degenerate.end(), Index(t))) continue;
            for (Index v : surface.triangles[t])
                faces[std::size_t(fill[std::size_t(v)]++)] = Index(t);
        }
        std::vector<Index> link;
        for (std::size_t v = 0; v < surface.points.size(); ++v) {
            const auto b = start[v], e = start[v + 1];
            if (e - b < 2) continue;
            // Union the two other corners of each triangle; one component = one fan.
            link.clear();
            for (auto k = b; k < e; ++k)
                for (Index w : surface.triangles[std::size_t(faces[std::size_t(k)])])
                    if (w != Index(v)) link.push_back(w);
            std::sort(link.begin(), link.end());
            link.erase(std::unique(link.begin(), link.end()), link.end());
            DisjointSets sets(link.size());
            auto local = [&](Index w) {
                return int(std::lower_bound(link.begin(), link.end(), w) - link.begin());
            };
            for (auto k = b; k < e; ++k) {
                std::array<int, 2> other{};
                int m = 0;
                for (Index w : surface.triangles[std::size_t(faces[std::size_t(k)])])
                    if (w != Index(v)) other[std::size_t(m++)] = local(w);
                sets.unite(other[0], other[1]);
            }
            int components = 0;
            for (std::size_t k = 0; k < link.size(); ++k) components += sets.find(int(k)) == int(k);
            if (components > 1) nonManifoldVertices.push_back(Index(v));
        }
    }
    r.numNonManifoldVertices = std::int64_t(nonManifoldVertices.size());

    // Duplicates: two triangles on the same three vertices.
    std::vector<std::pair<Triangle, Index>> sorted;
    sorted.reserve(surface.triangles.size());
    for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
        Triangle key = surface.triangles[t];
        std::sort(key.begin(), key.end());
        sorted.push_back({key, Index(t)});
    }
    std::sort(sorted.begin(), sorted.end());
    std::vector<std::string> duplicateExamples;
    for (std::size_t i = 1; i < sorted.size(); ++i)
        if (sorted[i].first == sorted[i - 1].first) {
            ++r.numDuplicateTriangles;
            duplicateExamples.push_back(std::to_string(triangleName(sorted[i - 1].second)) + "/" +
                                        std::to_string(triangleName(sorted[i].second)));
        }

    r.enclosedVolume = enclosedVolume(surface);

    // Messages, most fundamental first.
    if (!degenerate.empty())
        r.problems.push_back(std::to_string(degenerate.size()) +
                             " degenerate triangles (repeated or out-of-range vertex, or "
                             "collinear corners): " +
                             listIds(triangleNames(degenerate)));
    if (r.numDuplicateTriangles > 0)
        r.problems.push_back(std::to_string(r.numDuplicateTriangles) +
                             " duplicate triangles: " + listIds(duplicateExamples, 4));
    if (r.numBoundaryEdges > 0)
        r.problems.push_back("not closed: " + std::to_string(r.numBoundaryEdges) +
                             " boundary edges (used by one triangle only), e.g. " +
                             listIds(boundaryExamples, 4));
    if (r.numNonManifoldEdges > 0)
        r.problems.push_back("non-manifold: " + std::to_string(r.numNonManifoldEdges) +
                             " edges shared by more than 2 triangles, e.g. " +
                             listIds(nonManifoldExamples, 3));
    if (r.numNonManifoldVertices > 0)
        r.problems.push_back(
            "non-manifold: " + std::to_string(r.numNonManifoldVertices) +
            " vertices where separate sheets touch: " + listIds(pointNames(nonManifoldVertices)));
    if (r.numInconsistentEdges > 0)
        r.problems.push_back("inconsistent orientation: " + std::to_string(r.numInconsistentEdges) +
                             " edges where both triangles run the same way, e.g. " +
                             listIds(inconsistentExamples, 3));

    // The exact test needs a sane surface; an open or flat one has been reported above.
    if (options.selfIntersections && r.problems.empty()) {
        r.selfIntersectingTriangles = findSelfIntersectingTriangles(surface, options.threads);
        r.selfIntersectionsChecked = true;
        const std::vector<Index> f = triangleNames(r.selfIntersectingTriangles);
        if (f.size() == 1)
            r.problems.push_back("self-intersecting: triangle " + std::to_string(f[0]) +
                                 " intersects the surface");
        else if (!f.empty())
            r.problems.push_back("self-intersecting: triangles " + listIds(f) +
                                 " intersect each other");
    }
    return r;
}

SurfaceCheck requireValidSurface(const SurfaceMesh& surface, const std::string& what,
                                 const SurfaceCheckOptions& options) {
    SurfaceCheck r = checkSurface(surface, options);
    if (!r.ok()) fail<ValueError>(what, ": ", r.message());
    return r;
}

}  // namespace tetcast
