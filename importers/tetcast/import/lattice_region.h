#pragma once
/// @file lattice_region.h
/// @brief The region of a VDB grid that vdb2tet meshes, on the grid's voxel lattice.
#include <tetcast/import/vdb_volume.h>

namespace tetcast {

/// The region: voxel value < iso (insideBelow, level sets) or > iso (fog).
struct LatticeRegion {
    const VdbScalarGrid* grid = nullptr;
    double iso = 0.0;
    bool insideBelow = false;
    /// Cover the voxel cells that touch the region (any corner inside, the cells of the voxel
    /// split), all with templates, instead of templating only blocks wholly inside it.
    bool cells = false;
    /// Bisection: a tet may also cover cells outside the region where the samples there are
    /// within the tolerance (fog at the background cutoff, whose outside is the background; a
    /// transfer function's transparent cells), so that coarse tets can reach its edge.
    bool coverBeyond = false;
};

}  // namespace tetcast
