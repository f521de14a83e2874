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
    /// Bisection: a tet may also cover cells outside the region where the samples there are
    /// within the tolerance (fog at the background cutoff, whose outside is the background; a
    /// transfer function's transparent cells), so that coarse tets can reach its edge.
    bool coverBeyond = false;
};

}  // namespace tetcast
