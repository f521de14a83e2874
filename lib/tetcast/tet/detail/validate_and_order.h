#pragma once
/// @file validate_and_order.h
/// @brief Internal: validateMesh (with the adjacency) and mortonOrder in one, for prepareMesh:
/// the same mesh, adjacency, report and messages, but the faces are matched on the mesh in its
/// Morton order (the matching's reads and writes near each other, no adjacency to renumber)
/// and the sort keys come from validation's pass over the tets.
#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/tet_mesh.h>
#include <tetcast/tet/validation.h>

namespace tetcast::detail {

/// Where validateAndMortonOrder's time went, in seconds.
struct ValidateAndOrderTimes {
    double faces = 0;  ///< matching the faces (the adjacency)
    double order = 0;  ///< sorting the keys and moving the arrays
};

/// validateMesh(mesh, options, nullptr, &adjacency) then mortonOrder(mesh, &adjacency,
/// options.threads): the same result bit for bit, and the same message on a bad mesh (a mesh
/// that fails a face check is put back in its order and validated as it was). Options that
/// need the file's order throughout (checkFolds, non-finite points) take that path.
/// @throws ValueError as validateMesh and mortonOrder.
ValidationReport validateAndMortonOrder(TetMesh& mesh, const ValidationOptions& options,
                                        TetAdjacency& adjacency,
                                        ValidateAndOrderTimes* times = nullptr);

}  // namespace tetcast::detail
