#pragma once
/// @file triangle_bvh.h
/// @brief TriangleBvh: a bounding-volume hierarchy over the boxes of a surface's triangles, for
/// finding the pairs of triangles whose boxes touch (the candidates of the self-intersection
/// test) in O(n log n) instead of O(n^2).
///
/// Flat arrays: nodes in depth-first order, each leaf a range of `order`. Boxes are the exact
/// min/max of the corners and closed, so touching boxes count as overlapping.
/// @code
///   tetcast::TriangleBvh bvh(surface);
///   bvh.forEachOverlap(box, [&](tetcast::Index t) { ... });
/// @endcode
#include <cstdint>
#include <vector>

#include <tetcast/core/bounds3.h>
#include <tetcast/tet/surface_mesh.h>

namespace tetcast {

class TriangleBvh {
  public:
    /// Builds over every triangle of `surface` (whose vertex ids must be in range).
    explicit TriangleBvh(const SurfaceMesh& surface);

    std::size_t numTriangles() const { return mBoxes.size(); }
    /// The closed box of triangle t.
    const Bounds3d& box(Index t) const { return mBoxes[std::size_t(t)]; }

    /// Calls f(t) for every triangle t whose box overlaps `query` (closed boxes), in no
    /// particular order but always the same one.
    template <typename F>
    void forEachOverlap(const Bounds3d& query, F&& f) const;

    /// Leaves: a few triangles close together, and their common box. Querying once per leaf
    /// with its box, then filtering by each triangle's own, descends the tree a few times
    /// less than querying per triangle.
    std::size_t numLeaves() const { return mLeaves.size(); }
    const Bounds3d& leafBox(std::size_t leaf) const { return mNodes[mLeaves[leaf]].box; }
    /// The triangles of a leaf: [first, first + count) of one array.
    const Index* leafTriangles(std::size_t leaf, std::size_t& count) const {
        const Node& n = mNodes[mLeaves[leaf]];
        count = std::size_t(n.count);
        return mOrder.data() + n.index;
    }

  private:
    struct Node {
        Bounds3d box;
        /// Leaf: the first of `count` triangles in mOrder. Inner: the right child (the left
        /// one follows this node).
        std::int32_t index = 0;
        std::int32_t count = 0;  ///< 0 for an inner node
    };
    static bool overlaps(const Bounds3d& a, const Bounds3d& b) {
        return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y &&
               a.lo.z <= b.hi.z && b.lo.z <= a.hi.z;
    }
    std::int32_t build(std::int32_t begin, std::int32_t end, const std::vector<Vec3d>& centers);

    std::vector<Bounds3d> mBoxes;
    std::vector<Index> mOrder;
    std::vector<Node> mNodes;
    std::vector<std::size_t> mLeaves;  ///< node ids of the leaves, left to right
};

template <typename F>
void TriangleBvh::forEachOverlap(const Bounds3d& query, F&& f) const {
    if (mNodes.empty()) return;
    std::int32_t stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& n = mNodes[std::size_t(stack[--top])];
        if (!overlaps(n.box, query)) continue;
        if (n.count > 0) {
            for (std::int32_t k = n.index; k < n.index + n.count; ++k) {
                const Index t = mOrder[std::size_t(k)];
                if (overlaps(mBoxes[std::size_t(t)], query)) f(t);
            }
        } else {
            const auto self = std::int32_t(&n - mNodes.data());
            stack[top++] = n.index;
            stack[top++] = self + 1;
        }
    }
}

}  // namespace tetcast
