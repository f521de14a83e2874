#pragma once
/// @file mesh_broadcast.h
/// @brief One rank's loaded grid (mesh and adjacency) sent to every rank of a job.
///
/// For the image-space render: one rank reads, validates and orders the grid with the node's
/// cores while the others wait, then every rank gets the same arrays, bit for bit, in one
/// broadcast (on a node, ~0.1 s for a 3.8M-tet grid, against seconds to load it again).
#include <mpi.h>

#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast::mpi {

/// Collective: `root`'s `mesh` (points, tets, every field) and `adjacency` replace the other
/// ranks'. Arrays of any size (sent in chunks under MPI's int counts). On one node (and
/// `sharedMemory`) through one shared buffer (shared_window.h), else with MPI_Bcast.
void broadcastMesh(MPI_Comm comm, int root, TetMesh& mesh, TetAdjacency& adjacency,
                   bool sharedMemory = true);

}  // namespace tetcast::mpi
