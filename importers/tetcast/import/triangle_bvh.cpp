#include <tetcast/import/triangle_bvh.h>

#include <algorithm>
#include <numeric>

#include <tetcast/core/error.h>

namespace tetcast {
namespace {

/// Triangles per leaf: a few exact tests are cheaper than more levels.
constexpr std::int32_t kLeafSize = 4;

}  // namespace

TriangleBvh::TriangleBvh(const SurfaceMesh& surface) {
    if (surface.triangles.size() > std::size_t(INT32_MAX / 2))
        fail<ValueError>("TriangleBvh: too many triangles (", surface.triangles.size(), ")");
    mBoxes.resize(surface.triangles.size());
    std::vector<Vec3d> centers(surface.triangles.size());
    for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
        Bounds3d b;
        for (Index v : surface.triangles[t]) b.extend(surface.points[std::size_t(v)]);
        mBoxes[t] = b;
        centers[t] = b.center();
    }
    mOrder.resize(surface.triangles.size());
    std::iota(mOrder.begin(), mOrder.end(), Index(0));
    if (mOrder.empty()) return;
    mNodes.reserve(2 * mOrder.size() / std::size_t(kLeafSize) + 1);
    build(0, std::int32_t(mOrder.size()), centers);
}

std::int32_t TriangleBvh::build(std::int32_t begin, std::int32_t end,
                                const std::vector<Vec3d>& centers) {
    const auto self = std::int32_t(mNodes.size());
    mNodes.emplace_back();
    Bounds3d box, spread;
    for (std::int32_t k = begin; k < end; ++k) {
        const Index t = mOrder[std::size_t(k)];
        box.extend(mBoxes[std::size_t(t)]);
        spread.extend(centers[std::size_t(t)]);
    }
    mNodes[std::size_t(self)].box = box;
    const Vec3d d = spread.diagonal();
    if (end - begin <= kLeafSize || std::max({d.x, d.y, d.z}) == 0) {
        mNodes[std::size_t(self)].index = begin;
        mNodes[std::size_t(self)].count = end - begin;
        mLeaves.push_back(std::size_t(self));
        return self;
    }
    // Median split along the widest spread of the centres: balanced, so the depth stays
    // below the traversal stack's 64 entries for any size that fits in 32 bits.
    const int axis = d.x >= d.y && d.x >= d.z ? 0 : (d.y >= d.z ? 1 : 2);
    const std::int32_t mid = begin + (end - begin) / 2;
    std::nth_element(mOrder.begin() + begin, mOrder.begin() + mid, mOrder.begin() + end,
                     [&](Index a, Index b) {
                         const Vec3d& ca = centers[std::size_t(a)];
                         const Vec3d& cb = centers[std::size_t(b)];
                         const double va = axis == 0 ? ca.x : axis == 1 ? ca.y : ca.z;
                         const double vb = axis == 0 ? cb.x : axis == 1 ? cb.y : cb.z;
                         return va < vb || (va == vb && a < b);
                     });
    build(begin, mid, centers);
    const std::int32_t right = build(mid, end, centers);
    mNodes[std::size_t(self)].index = right;
    return self;
}

}  // namespace tetcast
