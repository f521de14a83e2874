#pragma once
/// @file bisection_mesh.h
/// @brief vdb2tet's adaptive mesh of the voxel cells a VDB region touches: a conforming
/// longest-edge bisection of the Kuhn (Freudenthal) 6-tet split of lattice cubes, refined until
/// linear interpolation on each tet matches the VDB's samples within the tolerance.
///
/// @code
///   tetcast::LatticeRegion region{&density, 0.0, false};      // the cells with density > 0
///   tetcast::BisectionMesh mesh(region, {&density}, tetcast::SampleTolerance::values({0.01}),
///                               4'000'000);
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
/// closure of a few tets. Every vertex is a lattice point with the voxel's value, and no tet is
/// smaller than a one-voxel cube's, whose only lattice points are its corners: the finest mesh
/// has zero error, as the voxel split. A tet is kept when every cell its interior meets touches
/// the region (the cells `--mode voxels` splits; with a transfer function, only those where it
/// is not transparent over the cell's values) and its linear interpolation is within the
/// tolerance (sample_error.h) at every lattice point in it (with SampleTolerance::interpolant,
/// also against the voxel split's interpolation between them; a one-voxel Kuhn tet that misses
/// it has its 2-voxel cube split to one voxel everywhere, which then becomes the voxel split's
/// own 5-splits). Where a cube's 8 sub-cubes are all
/// split into their 6 Kuhn tets, their outer faces carry the diagonals an even-parity 5-split of
/// each sub-cube has too, so the 48 tets are replaced by 40 (8 5-splits, central tet on the even
/// corners) when those pass the same test (always, for one-voxel cubes: the voxel split's
/// 5 tets a cell). Leaves are 32-byte records (packed corner keys) in flat arrays and the
/// diamond centres an open-addressing hash set; the output is the same for any thread count.
/// Values are read once into a dense float cache of the active box (the region grid's lattice).
#include <cstddef>
#include <memory>
#include <vector>

#include <tetcast/import/edge_collapse.h>
#include <tetcast/import/lattice_region.h>
#include <tetcast/import/sample_error.h>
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
    /// Refines the region's cells to `tolerance` (one per grid, or the transfer function's;
    /// grids on another lattice are sampled at the region's lattice points); stops when the
    /// leaves exceed `leafLimit` (overLimit()). Root cubes are 2^maxLevel voxels on an edge.
    /// @throws ValueError for a non-positive tolerance, no grid or maxLevel outside [1, 10];
    /// ConversionError for a region beyond 2^19 voxels from the origin or an active box of
    /// more than 2^28 voxels.
    BisectionMesh(const LatticeRegion& region, const std::vector<const VdbScalarGrid*>& grids,
                  const SampleTolerance& tolerance, std::size_t leafLimit, int maxLevel = 6,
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

    /// Decimates the mesh by edge collapses onto its own vertices (edge_collapse.h), each new
    /// tet within the same tolerance at every lattice sample in it (and, with
    /// SampleTolerance::interpolant, against the voxel split between them); the covered region
    /// stays the same. build() then outputs the decimated mesh; refine() is an error.
    /// @throws ConversionError if overLimit() or already collapsed.
    collapse::Stats collapse(const collapse::Options& options = {});

    /// Bisects the leaves behind the given tets of the last build (those already one voxel
    /// stay; a 5-split cube goes back to its 48 Kuhn tets), with the closure, then
    /// refines the new tets by the error test. Returns how many tets could be refined.
    std::size_t refine(const std::vector<std::size_t>& tetIds);

    /// Cells the voxel split of the region covers (a corner inside), and those this mesh
    /// covers (fewer where a transfer function is transparent).
    std::size_t regionCells() const;
    std::size_t cells() const;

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
