// The voxel split, vdb2tet's exact mesh: every dual voxel cell (corners at voxel centres) with a
// corner in the region, 5 tets each, mirrored by parity so that neighbours conform. Its only
// lattice points are its vertices, so it reproduces every sample (zero error).
#include <algorithm>
#include <cstdint>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>

#include "vdb_import_detail.h"

namespace tetcast::vdb_detail {

TetMesh voxelSplit(const VdbScalarGrid& region, const Region& r, const VdbToTetOptions& o,
                   const std::vector<const VdbScalarGrid*>& grids, SamplerBank& bank,
                   Progress& progress) {
    const std::string where = region.path() + ": grid '" + region.name() + "'";
    const std::uint64_t inside = region.countInsideVoxels(r.iso, r.insideBelow);
    // Every inside voxel is a corner of at least one cell, and a cell gives 5 tets.
    const std::uint64_t cellLimit = o.maxTets / 5;
    if (inside > cellLimit)
        fail<ConversionError>(where, ": the voxel split needs at least ", inside * 5, " tets (",
                              inside, " voxels inside the region), more than the cap ", o.maxTets,
                              "; raise the tet cap or use the adaptive mode");
    const std::vector<VoxelCoord> voxels = region.insideVoxels(r.iso, r.insideBelow, cellLimit);
    progress(0.2);

    // Dual cells (corners at voxel centres) keyed by their lowest corner, packed 21 bits an
    // axis relative to the box of the inside voxels grown by one.
    VoxelCoord lo = voxels.front(), hi = voxels.front();
    for (const auto& v : voxels)
        for (int a = 0; a < 3; ++a) {
            lo[std::size_t(a)] = std::min(lo[std::size_t(a)], v[std::size_t(a)]);
            hi[std::size_t(a)] = std::max(hi[std::size_t(a)], v[std::size_t(a)]);
        }
    for (int a = 0; a < 3; ++a) {
        lo[std::size_t(a)] -= 1;
        if (std::int64_t(hi[std::size_t(a)]) + 1 - lo[std::size_t(a)] >= (1 << 21))
            fail<ConversionError>(where, ": the region spans more than 2^21 voxels on one axis");
    }
    auto pack = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
        return (std::uint64_t(x - lo[0]) << 42) | (std::uint64_t(y - lo[1]) << 21) |
               std::uint64_t(z - lo[2]);
    };
    auto unpack = [&](std::uint64_t k) {
        return VoxelCoord{std::int32_t(std::int64_t(k >> 42) + lo[0]),
                          std::int32_t(std::int64_t((k >> 21) & 0x1FFFFF) + lo[1]),
                          std::int32_t(std::int64_t(k & 0x1FFFFF) + lo[2])};
    };
    std::vector<std::uint64_t> cells;
    cells.reserve(voxels.size() * 2);
    for (const auto& v : voxels)
        for (int d = 0; d < 8; ++d)
            cells.push_back(pack(v[0] - (d & 1), v[1] - ((d >> 1) & 1), v[2] - ((d >> 2) & 1)));
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    if (cells.size() * 5 > o.maxTets)
        fail<ConversionError>(where, ": the voxel split needs ", cells.size() * 5,
                              " tets, more than the cap ", o.maxTets,
                              "; raise the tet cap or use the adaptive mode");
    if (cells.size() * 5 > std::size_t(kMaxElements))
        fail<ConversionError>(where, ": the voxel split exceeds the 32-bit element index");

    std::vector<std::uint64_t> corners;
    corners.reserve(cells.size() * 2);
    for (std::uint64_t c : cells) {
        const VoxelCoord v = unpack(c);
        for (int d = 0; d < 8; ++d)
            corners.push_back(pack(v[0] + (d & 1), v[1] + ((d >> 1) & 1), v[2] + ((d >> 2) & 1)));
    }
    std::sort(corners.begin(), corners.end());
    corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
    progress(0.4);

    TetMesh mesh;
    mesh.points.resize(corners.size());
    for (std::size_t i = 0; i < corners.size(); ++i) {
        const VoxelCoord v = unpack(corners[i]);
        mesh.points[i] = region.indexToWorld(Vec3d(v[0], v[1], v[2]));
    }
    auto vid = [&](std::uint64_t k) {
        return Index(std::lower_bound(corners.begin(), corners.end(), k) - corners.begin());
    };
    // Five tets: a central one plus four corners, mirrored on odd parity so the face
    // diagonals of neighbouring cells match (corner bits: 1 = x, 2 = y, 4 = z).
    static const int even5[5][4] = {
        {0, 1, 2, 4}, {1, 2, 3, 7}, {1, 4, 5, 7}, {2, 4, 6, 7}, {1, 2, 4, 7}};
    static const int odd5[5][4] = {
        {0, 1, 3, 5}, {0, 2, 3, 6}, {0, 4, 5, 6}, {3, 5, 6, 7}, {0, 3, 5, 6}};
    mesh.tets.reserve(cells.size() * 5);
    for (std::uint64_t c : cells) {
        const VoxelCoord v = unpack(c);
        Index cv[8];
        for (int d = 0; d < 8; ++d)
            cv[d] = vid(pack(v[0] + (d & 1), v[1] + ((d >> 1) & 1), v[2] + ((d >> 2) & 1)));
        const bool odd = ((v[0] + v[1] + v[2]) & 1) != 0;
        for (const auto& p : odd ? odd5 : even5) {
            Tet t{cv[p[0]], cv[p[1]], cv[p[2]], cv[p[3]]};
            if (orient3dFast(mesh.points[std::size_t(t[0])], mesh.points[std::size_t(t[1])],
                             mesh.points[std::size_t(t[2])], mesh.points[std::size_t(t[3])]) < 0)
                std::swap(t[2], t[3]);
            mesh.tets.push_back(t);
        }
    }
    progress(0.5);

    // Values: exact voxel values on the region's lattice, trilinear samples on other lattices.
    for (std::size_t g = 0; g < grids.size(); ++g) {
        std::vector<double> values(corners.size());
        const bool exact = grids[g]->sameLattice(region);
        parallelFor(
            0, std::int64_t(corners.size()), 4096,
            [&](std::int64_t b, std::int64_t e) {
                VdbSampler& s = bank.at(workerSlot(bank.threads()), g);
                for (std::int64_t i = b; i < e; ++i)
                    values[std::size_t(i)] = exact ? s.voxel(unpack(corners[std::size_t(i)]))
                                                   : s.sample(mesh.points[std::size_t(i)]);
            },
            o.threads);
        mesh.addField(fieldName(*grids[g]), FieldAssociation::Point, std::move(values));
    }
    return mesh;
}

}  // namespace tetcast::vdb_detail
