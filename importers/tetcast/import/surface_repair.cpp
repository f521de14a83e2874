#include <tetcast/import/surface_repair.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <tuple>

#include <tetcast/import/id_list.h>
#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_edges.h>

namespace tetcast {
namespace {

std::string plural(std::int64_t n, const char* word) {
    return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

/// Merges exactly coincident points into the first of them; returns each point's keeper.
std::vector<Index> coincidentKeepers(const std::vector<Vec3d>& points) {
    std::vector<Index> order(points.size());
    std::iota(order.begin(), order.end(), Index(0));
    std::sort(order.begin(), order.end(), [&](Index a, Index b) {
        const Vec3d &p = points[std::size_t(a)], &q = points[std::size_t(b)];
        return std::tie(p.x, p.y, p.z, a) < std::tie(q.x, q.y, q.z, b);
    });
    std::vector<Index> keeper(points.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
        const Vec3d& p = points[std::size_t(order[i])];
        const bool same = i > 0 && p.x == points[std::size_t(order[i - 1])].x &&
                          p.y == points[std::size_t(order[i - 1])].y &&
                          p.z == points[std::size_t(order[i - 1])].z;
        keeper[std::size_t(order[i])] = same ? keeper[std::size_t(order[i - 1])] : order[i];
    }
    return keeper;
}

/// Removes collinear triangles by splitting the neighbour across each one's longest edge at
/// its middle corner; returns the input ids of the triangles removed.
std::vector<Index> splitAwayZeroArea(const std::vector<Vec3d>& points, std::vector<Triangle>& tris,
                                     std::vector<Index>& origin) {
    std::vector<Index> removedIds;
    auto degenerate = [&](const Triangle& t) {
        return isDegenerateTriangle(points[std::size_t(t[0])], points[std::size_t(t[1])],
                                    points[std::size_t(t[2])]);
    };
    // A chain of collinear triangles needs a pass per link; a few passes suffice in practice,
    // and what is left is checkSurface's to report.
    for (int pass = 0; pass < 8; ++pass) {
        std::vector<char> bad(tris.size());
        bool any = false;
        for (std::size_t t = 0; t < tris.size(); ++t) any |= bad[t] = degenerate(tris[t]);
        if (!any) break;
        const std::vector<SurfaceEdge> edges = sortedEdges(tris);
        std::vector<char> touched(tris.size(), 0), removed(tris.size(), 0);
        bool progress = false;
        const std::size_t before = tris.size();
        for (std::size_t k = 0; k < before; ++k) {
            if (!bad[k] || touched[k]) continue;
            const Triangle t = tris[k];
            // The corner opposite the longest edge lies between the edge's ends.
            int m = 0;
            double longest = -1;
            for (int c = 0; c < 3; ++c) {
                const Vec3d d = points[std::size_t(t[std::size_t((c + 2) % 3)])] -
                                points[std::size_t(t[std::size_t((c + 1) % 3)])];
                if (dot(d, d) > longest) longest = dot(d, d), m = c;
            }
            const Index mid = t[std::size_t(m)], u = t[std::size_t((m + 1) % 3)],
                        w = t[std::size_t((m + 2) % 3)];
            const SurfaceEdge key{std::min(u, w), std::max(u, w), 0, false};
            auto range = std::equal_range(edges.begin(), edges.end(), key,
                                          [](const SurfaceEdge& a, const SurfaceEdge& b) {
                                              return std::tie(a.lo, a.hi) < std::tie(b.lo, b.hi);
                                          });
            if (range.second - range.first != 2) continue;  // open or non-manifold: refused later
            const auto nb = std::size_t(range.first->face == Index(k) ? (range.first + 1)->face
                                                                      : range.first->face);
            if (nb == k || bad[nb] || touched[nb]) continue;
            Triangle a = tris[nb], b = tris[nb];
            for (auto& v : a) v = v == u ? mid : v;
            for (auto& v : b) v = v == w ? mid : v;
            tris[nb] = a;
            tris.push_back(b);
            origin.push_back(origin[nb]);
            touched.push_back(1);
            removed.push_back(0);
            touched[k] = touched[nb] = removed[k] = 1;
            removedIds.push_back(origin[k]);
            progress = true;
        }
        std::size_t keep = 0;
        for (std::size_t t = 0; t < tris.size(); ++t)
            if (!removed[t]) tris[keep] = tris[t], origin[keep] = origin[t], ++keep;
        tris.resize(keep);
        origin.resize(keep);
        if (!progress) break;
    }
    std::sort(removedIds.begin(), removedIds.end());
    return removedIds;
}

/// Winding number of the closed triangles `faces` around p (solid angles, Van Oosterom and
/// Strackee 1983): about +-1 inside, 0 outside.
double windingNumber(const std::vector<Vec3d>& points, const std::vector<Triangle>& tris,
                     const Index* faces, std::size_t count, const Vec3d& p) {
    double sum = 0;
    for (std::size_t i = 0; i < count; ++i) {
        const Triangle& t = tris[std::size_t(faces[i])];
        const Vec3d a = points[std::size_t(t[0])] - p, b = points[std::size_t(t[1])] - p,
                    c = points[std::size_t(t[2])] - p;
        const double la = length(a), lb = length(b), lc = length(c);
        const double num = dot(a, cross(b, c));
        const double den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
        sum += 2 * std::atan2(num, den);
    }
    return sum / (4 * M_PI);
}

/// Winds each piece consistently and each closed piece outward (cavities inward). Returns
/// (triangles re-wound, pieces, closed pieces turned).
std::tuple<std::int64_t, std::int64_t, std::int64_t> orient(const std::vector<Vec3d>& points,
                                                            std::vector<Triangle>& tris) {
    const std::size_t n = tris.size();
    const std::vector<SurfaceEdge> edges = sortedEdges(tris);
    // Across each edge shared by exactly two triangles: the neighbour, and whether the two
    // run along it the same way (then one of them must be flipped).
    std::vector<Index> nbr(3 * n, kNoIndex);
    std::vector<char> sameWay(3 * n, 0), closed(n, 1);
    std::vector<int> slots(n, 0);
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i + 1;
        while (j < edges.size() && edges[j].sameEdge(edges[i])) ++j;
        if (j - i == 2) {
            const SurfaceEdge &e = edges[i], &f = edges[i + 1];
            const std::size_t se =
                3 * std::size_t(e.face) + std::size_t(slots[std::size_t(e.face)]++);
            const std::size_t sf =
                3 * std::size_t(f.face) + std::size_t(slots[std::size_t(f.face)]++);
            nbr[se] = f.face, nbr[sf] = e.face;
            sameWay[se] = sameWay[sf] = e.forward == f.forward;
        } else {
            for (std::size_t k = i; k < j; ++k) closed[std::size_t(edges[k].face)] = 0;
        }
        i = j;
    }
    std::vector<Index> comp(n, kNoIndex), queue;
    std::vector<char> flip(n, 0);
    std::vector<Index> byComp;  // faces grouped by piece, in BFS order
    std::vector<std::size_t> compStart{0};
    std::int64_t flipped = 0;
    for (std::size_t seed = 0; seed < n; ++seed) {
        if (comp[seed] != kNoIndex) continue;
        const auto c = Index(compStart.size() - 1);
        const std::size_t first = byComp.size();
        comp[seed] = c;
        byComp.push_back(Index(seed));
        bool orientable = true;
        for (std::size_t q = first; q < byComp.size(); ++q) {
            const auto f = std::size_t(byComp[q]);
            for (std::size_t s = 3 * f; s < 3 * f + 3; ++s) {
                if (nbr[s] == kNoIndex) continue;
                const auto g = std::size_t(nbr[s]);
                const char want = char(flip[f] ^ sameWay[s]);
                if (comp[g] == kNoIndex) {
                    comp[g] = c;
                    flip[g] = want;
                    byComp.push_back(Index(g));
                } else if (flip[g] != want) {
                    orientable = false;
                }
            }
        }
        std::size_t count = 0;
        for (std::size_t q = first; q < byComp.size(); ++q) count += flip[std::size_t(byComp[q])];
        // A non-orientable piece is left as it is (checkSurface names its edges); otherwise
        // the smaller set of triangles is flipped.
        const bool invert = orientable && 2 * count > byComp.size() - first;
        for (std::size_t q = first; q < byComp.size(); ++q) {
            const auto f = std::size_t(byComp[q]);
            flip[f] = orientable && (flip[f] != invert);
            if (flip[f]) std::swap(tris[f][1], tris[f][2]), ++flipped;
        }
        compStart.push_back(byComp.size());
    }
    const std::size_t pieces = compStart.size() - 1;

    // Closed pieces: signed volume, box and one vertex each.
    Bounds3d all;
    for (const auto& p : points) all.extend(p);
    const Vec3d centre = all.empty() ? Vec3d{} : all.center();
    struct Piece {
        bool closed = true;
        double volume = 0;
        Bounds3d box;
        Vec3d probe;
    };
    std::vector<Piece> piece(pieces);
    for (std::size_t c = 0; c < pieces; ++c) {
        Piece& pc = piece[c];
        for (std::size_t q = compStart[c]; q < compStart[c + 1]; ++q) {
            const Triangle& t = tris[std::size_t(byComp[q])];
            pc.closed = pc.closed && closed[std::size_t(byComp[q])];
            const Vec3d a = points[std::size_t(t[0])], b = points[std::size_t(t[1])],
                        d = points[std::size_t(t[2])];
            pc.volume += dot(a - centre, cross(b - centre, d - centre));
            pc.box.extend(a), pc.box.extend(b), pc.box.extend(d);
        }
        pc.probe = points[std::size_t(tris[std::size_t(byComp[compStart[c]])][0])];
    }
    std::int64_t turned = 0;
    for (std::size_t c = 0; c < pieces; ++c) {
        if (!piece[c].closed || piece[c].volume == 0) continue;
        int depth = 0;
        const Vec3d& p = piece[c].probe;
        for (std::size_t o = 0; o < pieces; ++o) {
            const Bounds3d& b = piece[o].box;
            if (o == c || !piece[o].closed || p.x < b.lo.x || p.y < b.lo.y || p.z < b.lo.z ||
                p.x > b.hi.x || p.y > b.hi.y || p.z > b.hi.z)
                continue;
            const double w = windingNumber(points, tris, byComp.data() + compStart[o],
                                           compStart[o + 1] - compStart[o], p);
            depth += std::fabs(w) > 0.5;
        }
        const bool outward = depth % 2 == 0;
        if ((piece[c].volume > 0) != outward) {
            ++turned;
            for (std::size_t q = compStart[c]; q < compStart[c + 1]; ++q) {
                Triangle& t = tris[std::size_t(byComp[q])];
                std::swap(t[1], t[2]);
            }
        }
    }
    return {flipped, std::int64_t(pieces), turned};
}

}  // namespace

RepairedSurface repairSurface(const SurfaceMesh& in) {
    RepairedSurface out;
    SurfaceRepairReport& r = out.report;
    const auto np = std::int64_t(in.points.size());
    bool sane = true;
    for (const auto& p : in.points) sane = sane && isFinite(p);
    for (const auto& t : in.triangles)
        for (Index v : t) sane = sane && v >= 0 && v < np;
    if (!sane) {
        out.surface = in;
        out.pointOrigin.resize(in.points.size());
        std::iota(out.pointOrigin.begin(), out.pointOrigin.end(), Index(0));
        out.triangleOrigin.resize(in.triangles.size());
        std::iota(out.triangleOrigin.begin(), out.triangleOrigin.end(), Index(0));
        return out;
    }

    // Coincident points, and the triangles they collapse.
    const std::vector<Index> keeper = coincidentKeepers(in.points);
    std::vector<Index> mergedIds;
    for (std::size_t i = 0; i < keeper.size(); ++i)
        if (keeper[i] != Index(i)) mergedIds.push_back(Index(i));
    std::vector<Triangle> tris;
    std::vector<Index> origin, collapsedIds;
    tris.reserve(in.triangles.size());
    origin.reserve(in.triangles.size());
    for (std::size_t t = 0; t < in.triangles.size(); ++t) {
        Triangle k;
        for (int c = 0; c < 3; ++c)
            k[std::size_t(c)] = keeper[std::size_t(in.triangles[t][std::size_t(c)])];
        if (k[0] == k[1] || k[1] == k[2] || k[0] == k[2]) {
            collapsedIds.push_back(Index(t));
            continue;
        }
        tris.push_back(k);
        origin.push_back(Index(t));
    }
    const std::vector<Index> zeroAreaIds = splitAwayZeroArea(in.points, tris, origin);

    // Only the points the triangles use, in input order.
    std::vector<Index> newId(in.points.size(), kNoIndex);
    for (const Triangle& t : tris)
        for (Index v : t) newId[std::size_t(v)] = 0;
    for (std::size_t i = 0; i < in.points.size(); ++i) {
        if (keeper[i] != Index(i)) continue;
        if (newId[i] == kNoIndex) {
            ++r.unusedPoints;
            continue;
        }
        newId[i] = Index(out.surface.points.size());
        out.surface.points.push_back(in.points[i]);
        out.pointOrigin.push_back(Index(i));
    }
    for (Triangle& t : tris)
        for (Index& v : t) v = newId[std::size_t(v)];

    std::tie(r.flippedTriangles, r.components, r.componentsTurned) =
        orient(out.surface.points, tris);
    out.surface.triangles = std::move(tris);
    out.triangleOrigin = std::move(origin);

    r.mergedPoints = std::int64_t(mergedIds.size());
    r.collapsedTriangles = std::int64_t(collapsedIds.size());
    r.zeroAreaTriangles = std::int64_t(zeroAreaIds.size());
    if (r.mergedPoints > 0)
        r.notes.push_back("merged " + plural(r.mergedPoints, "duplicate point") +
                          " (exactly coincident with an earlier one): " + listIds(mergedIds));
    if (r.collapsedTriangles > 0)
        r.notes.push_back("dropped " + plural(r.collapsedTriangles, "zero-area triangle") +
                          " with a repeated vertex: " + listIds(collapsedIds));
    if (r.zeroAreaTriangles > 0)
        r.notes.push_back("removed " + plural(r.zeroAreaTriangles, "zero-area triangle") +
                          " with collinear corners by splitting the neighbour across the "
                          "longest edge: " +
                          listIds(zeroAreaIds));
    if (r.unusedPoints > 0)
        r.notes.push_back("dropped " + plural(r.unusedPoints, "point") + " no triangle uses");
    if (r.flippedTriangles > 0)
        r.notes.push_back("re-wound " + plural(r.flippedTriangles, "triangle") +
                          " to agree with their neighbours (inconsistent winding)");
    if (r.componentsTurned > 0)
        r.notes.push_back(r.components == 1
                              ? std::string("turned the surface outward (it was wound inward)")
                              : "turned " + std::to_string(r.componentsTurned) + " of " +
                                    plural(r.components, "piece") + " outward (cavities inward)");
    return out;
}

}  // namespace tetcast
