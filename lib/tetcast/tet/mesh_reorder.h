#pragma once
/// @file mesh_reorder.h
/// @brief Space-filling-curve order of a TetMesh, for the locality of a walk through it.
#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// Reorders the tets along a Morton (Z-order) curve of their centroids, then the vertices in
/// order of first use by the reordered tets (unused vertices last, in their old order).
/// Fields follow their elements. Deterministic, the same for any thread count; ties keep the
/// old order. `threads` as in parallelFor. Scratch: a word per tet (8 bytes) and, at once, its
/// radix sort's buffer or one array being moved (tets, adjacency rows, a cell field: at most
/// 16 bytes per tet), 8 bytes per vertex, plus a copy of one point array at a time.
/// @throws ValueError if a tet has a vertex out of range.
void mortonOrder(TetMesh& mesh);
/// The same, and `adjacency` (of this mesh, or null) is renumbered along: validation can build
/// it with the file's ids in its messages, and the order need not rebuild it.
/// @throws ValueError also if the adjacency has another number of tets.
void mortonOrder(TetMesh& mesh, TetAdjacency* adjacency, int threads = 0);

}  // namespace tetcast
