#pragma once
/// @file topology.h
/// @brief Derived connectivity of a TetMesh: unique faces, face-tet and tet-face incidences,
/// neighbours and boundary faces. Built once per mesh, as flat arrays.
#include <array>
#include <cstddef>
#include <vector>

#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

struct Topology {
    /// Vertex ids of each unique face, ascending.
    std::vector<Triangle> faceVertices;
    /// The one or two tets of each face; faceTets[f][1] == kNoIndex on the boundary.
    std::vector<std::array<Index, 2>> faceTets;
    /// tetFaces[t][k]: the face opposite local corner k of tet t.
    std::vector<std::array<Index, 4>> tetFaces;
    /// tetNeighbors[t][k]: the tet across tetFaces[t][k], or kNoIndex on the boundary.
    std::vector<std::array<Index, 4>> tetNeighbors;
    /// Faces with a single tet, ascending.
    std::vector<Index> boundaryFaces;

    std::size_t numFaces() const { return faceVertices.size(); }
    /// Bytes held by the arrays.
    std::size_t memoryBytes() const;
};

/// Builds the topology. `threads` as in parallelFor.
/// @throws ValueError naming the face and its tets if a face is shared by more than two tets,
/// or if the mesh has more elements than `Index` can address.
Topology buildTopology(const TetMesh& mesh, int threads = 0);
/// The same from the mesh's adjacency (buildAdjacency or validateMesh gave it).
/// @throws ValueError if the adjacency has another number of tets or too many faces.
Topology buildTopology(const TetMesh& mesh, const TetAdjacency& adjacency, int threads = 0);

/// Number of connected components (tets joined through shared faces).
std::size_t countComponents(const TetMesh& mesh, const Topology& topo);

}  // namespace tetcast
