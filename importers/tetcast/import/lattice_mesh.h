#pragma once
/// @file lattice_mesh.h
/// @brief The inside of a VDB region as tets on the voxel lattice, sized by the field: an
/// octree of blocks (corners on voxel centres) refined until linear interpolation over each
/// block matches the grids, balanced 2:1, and split into tets by fixed conforming templates.
///
/// @code
///   tetcast::LatticeRegion region{&density, 0.001, false};          // density > 0.001
///   tetcast::LatticeOctree tree(region, {&density}, 0.002);
///   tetcast::LatticeParts parts = tree.build();
///   // parts.tets fill the blocks well inside the region; parts.boundary is their outer
///   // surface, parts.freePoints the lattice points of the rest (near the region's boundary).
/// @endcode
///
/// @details Why the lattice: vertex values there are the voxels' own values, and a voxel cell
/// split into the 5 tets of the voxel split (central tet on the odd-parity corners) reproduces
/// the VDB's trilinear interpolation along every cell edge; so where the field bends fast the
/// octree stops at one voxel and the tets are exactly those of `--mode voxels`, and where it is
/// nearly linear the blocks grow. A block of edge s passes when max |trilinear interpolation of
/// its 8 corners - VDB| over its lattice points (exact: on every voxel cell both are
/// trilinear, so the difference peaks at lattice points) plus a quarter of each of its
/// bilinear and trilinear twist terms (what splitting it into corner tets can add) stays under
/// the tolerance. Templates: a block whose faces meet same-size or coarser blocks is split into
/// 5 tets the same way (parity of the block at its level); one next to finer blocks becomes a
/// cone from its centre over its faces, each face cut at the finer blocks' corners, so tets
/// conform across every face. Only blocks with every lattice point inside
/// the region get templates; the rest is left to the caller (TetGen, between `boundary` and
/// the region's boundary surface).
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <unordered_set>
#include <vector>

#include <tetcast/import/lattice_region.h>
#include <tetcast/import/vdb_volume.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// Templated tets and what the caller must mesh around them. World space.
struct LatticeParts {
    std::vector<Vec3d> points;
    std::vector<Tet> tets;
    /// Which template leaf each tet came from (for LatticeOctree::demote).
    std::vector<std::size_t> tetLeaf;
    /// The outer faces of the templated tets; they use points [0, boundaryPoints) only.
    std::vector<Triangle> boundary;
    std::size_t boundaryPoints = 0;
    /// Lattice points (octree corners) inside the region but not in the templated part.
    std::vector<Vec3d> freePoints;
};

class LatticeOctree {
  public:
    /// Builds and balances the octree; blocks up to 2^maxLevel voxels on an edge. `grids` are
    /// the fields to match; grids on another lattice are sampled at the region's lattice points.
    /// @throws ValueError for a non-positive tolerance, maxLevel outside [0, 10] or no grid;
    /// ConversionError for a region wider than 2^20 voxels.
    LatticeOctree(const LatticeRegion& region, const std::vector<const VdbScalarGrid*>& grids,
                  double tolerance, int maxLevel = 6, int threads = 0);
    ~LatticeOctree();
    LatticeOctree(LatticeOctree&&) noexcept;

    LatticeParts build() const;

    /// Leaves per level (index = log2 of the block edge in voxels) and how many get templates.
    std::vector<std::size_t> leavesPerLevel() const;
    std::size_t templateLeaves() const;

    /// Whether a world-space point lies in a templated leaf.
    bool inTemplate(const Vec3d& world) const;

    /// Leaves (ids from LatticeParts::tetLeaf of the last build) go to the caller's part.
    void demote(const std::vector<std::size_t>& leafIds);

  private:
    using Key = std::uint64_t;
    struct Leaf {
        int level;
        Key block;
    };
    class BlockTester;
    int containing(int level, const std::array<std::int64_t, 3>& b) const;
    void balance();
    /// Corners, template flags and the inside corners, after the leaves changed.
    void finish();

    LatticeRegion mRegion;
    int mMaxLevel;
    int mThreads;
    std::vector<const VdbScalarGrid*> mGrids;
    std::unique_ptr<BlockTester> mTester;
    std::vector<std::unordered_set<Key>> mLeaves;
    std::vector<std::unordered_set<Key>> mTemplate;
    std::unordered_set<Key> mCorners;        ///< Corners of all leaves (biased lattice keys).
    mutable std::vector<Leaf> mBuiltLeaves;  ///< Leaf ids of the last build.
    std::vector<Vec3d> mInsideCorners;       ///< Corners inside the region (key order).
    std::vector<Key> mInsideCornerKeys;
};

}  // namespace tetcast
