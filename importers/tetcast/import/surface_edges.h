#pragma once
/// @file surface_edges.h
/// @brief A surface's edges, one entry per triangle side, sorted so that the sides of one
/// edge are adjacent: what the closed-surface check and the repairs count and orient by.
#include <algorithm>
#include <cstddef>
#include <tuple>
#include <vector>

#include <tetcast/tet/surface_mesh.h>

namespace tetcast {

struct SurfaceEdge {
    Index lo, hi;  // sorted endpoints
    Index face;
    bool forward;  // the face runs lo -> hi
    bool operator<(const SurfaceEdge& o) const {
        return std::tie(lo, hi, face) < std::tie(o.lo, o.hi, o.face);
    }
    bool sameEdge(const SurfaceEdge& o) const { return lo == o.lo && hi == o.hi; }
};

/// The sides of every triangle but those in `skip` (ascending triangle ids), sorted.
inline std::vector<SurfaceEdge> sortedEdges(const std::vector<Triangle>& tris,
                                            const std::vector<Index>& skip = {}) {
    std::vector<SurfaceEdge> edges;
    edges.reserve(3 * tris.size());
    for (std::size_t t = 0; t < tris.size(); ++t) {
        if (std::binary_search(skip.begin(), skip.end(), Index(t))) continue;
        for (int k = 0; k < 3; ++k) {
            const Index a = tris[t][std::size_t(k)], b = tris[t][std::size_t((k + 1) % 3)];
            edges.push_back({std::min(a, b), std::max(a, b), Index(t), a < b});
        }
    }
    std::sort(edges.begin(), edges.end());
    return edges;
}

}  // namespace tetcast
