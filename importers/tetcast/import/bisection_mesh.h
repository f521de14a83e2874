#pragma once
/// @file bisection_mesh.h
/// @brief The voxel cells a VDB region touches, as a conforming longest-edge bisection of the
/// Kuhn (Freudenthal) 6-tet split of lattice cubes, refined until linear interpolation on each
/// tet matches the grids.
///
/// @code
///   tetcast::LatticeRegion region{&density, 0.0, false, true};   // the cells with density > 0
///   tetcast::BisectionMesh mesh(region, {&density}, 0.002, 4'000'000);
///   tetcast::BisectionParts parts = mesh.build();   // world-space points and tets
/// @endcode
///
/// @details The scheme of Maubach (1995) and Zhou, Chen and Kaufman (1997) on regular volume
/// data: root cubes of 2^maxLevel voxels, each split into the 6 tets around a main diagonal
/// (mirrored cube by cube, so that every cube's diagonal runs through the centre of the cube
/// of twice its size, as bisection makes them); a tet is bisected at the midpoint of its
/// longest edge (unique for the three shapes that recur), and three bisections halve the cube.
/// The tets sharing an edge form a diamond (6 round a cube's diagonal, 4 round a face diagonal,
/// 8 round a cube edge); the mesh is the set of split diamond centres, closed under the
/// diamonds' parents (3, 2 and 4 of them at fixed offsets), which keeps it conforming with a
/// closure of a few tets. All vertices down to one voxel are lattice points with the voxels'
/// values; below it (where the tolerance needs it, down to 2^-subVoxelLevels voxel) they are
/// points of the VDB's trilinear field. A tet is kept when every cell its interior meets touches
/// the region (the cells `--mode voxels` splits) and its linear interpolation matches every grid
/// within the tolerance at the lattice points in it and at the 31 points of barycentric grid
/// step 1/4 that are not corners (one voxel cell: the trilinear field, so both are needed).
/// Where a cube's 8 sub-cubes are all split into their 6 Kuhn tets, their outer faces carry
/// the diagonals an even-parity 5-split of each sub-cube has too, so the 48 tets are replaced by
/// 40 (8 5-splits, central tet on the even corners) when those pass the same test; a one-voxel
/// Kuhn tet that misses tries that before going below a voxel (the 5-split is exact along
/// cell edges and misses by a quarter of a cell's twist, the Kuhn split by up to three quarters
/// along the cell's diagonal). Leaves are 32-byte records (packed corner keys) in flat arrays
/// and the diamond centres an open-addressing hash set; the output is the same for any thread
/// count. Values are read once into a dense float cache of the active box (the region grid's
/// lattice).
#include <cstddef>
#include <memory>
#include <vector>

#include <tetcast/import/lattice_mesh.h>
#include <tetcast/import/vdb_volume.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// The tets of a BisectionMesh, world space, positively oriented.
struct BisectionParts {
    std::vector<Vec3d> points;
    std::vector<Tet> tets;
};

class BisectionMesh {
  public:
    /// Refines the region's cells (region.cells must be set) to `tolerance` on every grid (grids
    /// on another lattice are sampled at the region's lattice points); stops when the leaves
    /// exceed `leafLimit` (overLimit()). Root cubes are 2^maxLevel voxels on an edge; tets
    /// shrink to cubes of 2^-subVoxelLevels voxels at most.
    /// @throws ValueError for a non-positive tolerance, no grid, region.cells unset, maxLevel
    /// outside [1, 10] or subVoxelLevels outside [1, 4]; ConversionError for a region beyond
    /// 2^(20 - subVoxelLevels) voxels from the origin or an active box of more than 2^28 voxels.
    BisectionMesh(const LatticeRegion& region, const std::vector<const VdbScalarGrid*>& grids,
                  double tolerance, std::size_t leafLimit, int maxLevel = 6, int subVoxelLevels = 2,
                  int threads = 0);
    ~BisectionMesh();
    BisectionMesh(BisectionMesh&&) noexcept;

    /// Refinement stopped at the leaf limit, half done: build() and refine() are then errors.
    bool overLimit() const;
    /// The tets build() makes.
    std::size_t size() const;

    /// Points and tets (ids for refine()).
    /// @throws ConversionError if overLimit().
    BisectionParts build() const;

    /// Bisects the leaves behind the given tets of the last build (those already at the
    /// smallest size stay; a 5-split cube goes back to its 48 Kuhn tets), with the closure, then
    /// refines the new tets by the error test. Returns how many tets could be refined.
    std::size_t refine(const std::vector<std::size_t>& tetIds);

    /// Cubes output as 8 5-splits (40 tets) instead of their 48 Kuhn tets.
    std::size_t fiveSplitCubes() const;

    /// Tets per bisection depth: 0 = the root cubes' tets, 3 per halving of the cube edge
    /// (3 * maxLevel = one-voxel cubes; a 5-split cube's tets count at its cubes' depth).
    std::vector<std::size_t> leavesPerDepth() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace tetcast
