#pragma once
/// @file partition.h
/// @brief Splitting a tet grid into spatially compact, balanced pieces.
#include <vector>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// The piece of each tet for `pieces` pieces, by recursive coordinate bisection of the tets'
/// centroids: the set is cut across the longest axis of its centroids' box at the tet count
/// that splits the pieces in two halves (sizes differ by at most one tet). Deterministic; ties
/// on a coordinate are cut by tet index. Scratch: 16 bytes per tet.
/// @throws ValueError if pieces < 1 or more than the tets.
std::vector<int> partitionTets(const TetMesh& mesh, int pieces, int threads = 0);

}  // namespace tetcast
