#pragma once
/// @file surface_reader.h
/// @brief Reads a triangle surface (OFF, OBJ, PLY, STL) into a SurfaceMesh, through OpenMesh.
///
/// Polygons are fanned into triangles; STL's repeated corners are merged into shared
/// vertices by OpenMesh, so a closed STL stays closed. Faces that OpenMesh's own mesh cannot
/// hold (non-manifold ones) are kept as they are in the file, so checkSurface can name them.
/// @code
///   tetcast::SurfaceMesh s = tetcast::readSurface("bunny.off");
/// @endcode
#include <string>

#include <tetcast/tet/surface_mesh.h>

namespace tetcast {

/// Reads `path`; the format is chosen by the extension (.off, .obj, .ply, .stl).
/// @throws IoError naming the file if it is missing, unreadable, of an unknown format,
/// malformed, empty, or has a face with fewer than 3 or out-of-range vertices.
SurfaceMesh readSurface(const std::string& path);

}  // namespace tetcast
