#pragma once
/// @file morton_order.h
/// @brief Internal: the steps of mortonOrder (mesh_reorder.h), for validation's fused path
/// (validate_and_order.h), which computes the keys in its own pass over the tets and puts the
/// mesh in order before matching its faces.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <tetcast/core/bounds3.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast::detail {

/// The lattice of the keys: the finite points' bounds.
struct MortonFrame {
    Vec3d lo{}, extent{1, 1, 1};
    static MortonFrame of(const Bounds3d& finiteBox) {
        MortonFrame f;
        if (!finiteBox.empty()) {
            f.lo = finiteBox.lo;
            f.extent = finiteBox.diagonal();
        }
        return f;
    }
};

/// Spreads the low 21 bits of x to every third bit.
inline std::uint64_t spreadBits(std::uint64_t x) {
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
}

/// Tet t's sort word: the top 32 bits of its centroid's Morton code on a 2^21 lattice over the
/// frame, then t (ties keep the old order). The centroid sums the corners in the tet's order.
inline std::uint64_t mortonWord(const Vec3d& p0, const Vec3d& p1, const Vec3d& p2,
                                const Vec3d& p3, const MortonFrame& f, std::uint64_t t) {
    Vec3d c{};
    c += p0;
    c += p1;
    c += p2;
    c += p3;
    c = c * 0.25;
    std::uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
        const auto ax = std::size_t(a);
        const double rel = f.extent[ax] > 0 ? (c[ax] - f.lo[ax]) / f.extent[ax] : 0.0;
        // NaN and out-of-range centroids clamp to the lattice.
        const double q = std::isnan(rel) ? 0.0 : std::clamp(rel, 0.0, 1.0) * 2097151.0;
        code |= spreadBits(std::uint64_t(q)) << a;
    }
    return (code >> 31) << 32 | t;
}

/// The old id in a sorted word.
constexpr std::uint64_t kMortonId = (std::uint64_t(1) << 30) - 1;

/// Sorts the words by their high 32 bits, stably (their low bits are distinct and ascending,
/// so this is their full order): LSD radix over fixed blocks, the same for any thread count.
void sortByHigh32(std::vector<std::uint64_t>& words, int threads);

/// Each vertex's new id: vertices numbered in order of first use by `tets` (already in their
/// new order), the unused ones last in their old order.
std::vector<Index> numberByFirstUse(const std::vector<Tet>& tets, std::size_t numVertices,
                                    int threads);

/// The tets into the order `oldOf` gives (the old id at each new position: the low bits of
/// sortByHigh32's words), corners 2 and 3 swapped where `swapped` has the old tet's bit.
void gatherTets(TetMesh& mesh, const std::vector<std::uint32_t>& oldOf,
                const std::uint64_t* swapped, int threads);

/// After gatherTets: the vertices numbered by first use (numberByFirstUse), the tets' ids,
/// points and fields moved along. Returns each old vertex's new id. The mesh's ids must be in
/// range and its fields sized.
std::vector<Index> orderVertices(TetMesh& mesh, const std::vector<std::uint32_t>& oldOf,
                                 int threads);

/// Undoes gatherTets and orderVertices (given their map, swap bits and vertex ids): the mesh
/// as it was before, bit for bit.
void undoMortonOrder(TetMesh& mesh, const std::vector<std::uint32_t>& oldOf,
                     const std::uint64_t* swapped, const std::vector<Index>& newVertex,
                     int threads);

}  // namespace tetcast::detail
