#pragma once
/// @file validate_and_order.h
/// @brief Internal: validateMesh (with the adjacency) and mortonOrder in one: the same mesh,
/// adjacency, report and messages, but the faces are matched on the mesh in its Morton order
/// (no adjacency to renumber) and the sort keys come from validation's pass over the tets.
///
/// Not prepareMesh's path: on box grids, whose file order already suits the matching (vertex
/// ids follow the tets), matching in Morton order costs more than the adjacency's renumbering
/// saves (docs/time-to-first-image.md has the figures). bench_first_image's `fused` mode runs
/// it, for meshes whose file order is far from that (e.g. TetGen's).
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
