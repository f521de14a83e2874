#pragma once
/// @file mesh_stats.h
/// @brief Summary figures of a tet grid: counts, bounds, field ranges, element quality and
/// memory, as printed by `tetcast info`.
///
/// @code
///   tetcast::Topology topo = tetcast::buildTopology(mesh);
///   tetcast::MeshStats s = tetcast::computeMeshStats(mesh, topo);
///   std::cout << s.tets << " tets, " << s.boundaryFaces << " boundary faces\n";
/// @endcode
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <tetcast/core/bounds3.h>
#include <tetcast/tet/tet_mesh.h>
#include <tetcast/tet/topology.h>

namespace tetcast {

/// The range of one field over its finite values (of a vector or tensor: of its magnitude).
struct FieldRange {
    std::string name;
    FieldAssociation association = FieldAssociation::Point;
    int components = 1;
    double min = 0;  ///< 0 when the field has no finite value.
    double max = 0;
    std::size_t nonFinite = 0;  ///< NaN or infinite values (left out of min and max).
};

/// Counts, extent, fields, tet quality and memory of a mesh and its topology.
struct MeshStats {
    std::size_t vertices = 0, tets = 0, faces = 0, boundaryFaces = 0, components = 0;
    Bounds3d bounds;  ///< Empty when the mesh has no vertices.
    std::vector<FieldRange> fields;
    /// Signed tet volumes: smallest, largest, sum (0 for an empty mesh).
    double minVolume = 0, maxVolume = 0, totalVolume = 0;
    /// Smallest and largest dihedral angle over the tets of non-zero volume, in degrees
    /// (0 when there are none).
    double minDihedralDeg = 0, maxDihedralDeg = 0;
    std::size_t zeroVolumeTets = 0;  ///< Exactly zero volume (orient3dSign == 0).
    std::size_t invertedTets = 0;    ///< Negative volume (orient3dSign < 0).
    std::size_t meshBytes = 0;       ///< TetMesh::memoryBytes().
    std::size_t topologyBytes = 0;   ///< Topology::memoryBytes().
};

/// Computes the statistics; the result is the same for any `threads` (as in parallelFor).
/// Tets touching a non-finite vertex are left out of the volume and angle figures.
/// @throws ValueError if `topo` does not belong to `mesh` or a tet has a vertex out of range.
MeshStats computeMeshStats(const TetMesh& mesh, const Topology& topo, int threads = 0);

/// The six dihedral angles of the tet (a, b, c, d), in radians (NaN for a degenerate tet).
std::array<double, 6> dihedralAngles(const Vec3d& a, const Vec3d& b, const Vec3d& c,
                                     const Vec3d& d);

}  // namespace tetcast
