#pragma once
/// @file vtk_legacy_io.h
/// @brief Legacy VTK (.vtk) UNSTRUCTURED_GRID files, ASCII and BINARY (big-endian).
///
/// Reads POINTS of any numeric type, CELLS in the classic form (`CELLS n size` followed by
/// "npts id..." records) and in the VTK 5.1+ form (`OFFSETS`/`CONNECTIVITY` arrays),
/// CELL_TYPES (only VTK_TETRA is accepted; another type is an error naming the cell),
/// POINT_DATA/CELL_DATA SCALARS (with or without LOOKUP_TABLE) and FIELD arrays with one
/// component, which become fields. VECTORS, NORMALS, TENSORS, TEXTURE_COORDINATES,
/// COLOR_SCALARS, multi-component arrays and METADATA blocks are skipped.
///
/// Writes version 4.2 (classic CELLS, readable by every VTK since 4), POINTS double, fields
/// as SCALARS double (or float) with LOOKUP_TABLE default.
#include <string>

#include <tetcast/io/mesh_io.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// Reads a legacy .vtk file. @throws IoError naming the file, the section and the problem.
TetMesh readVtkLegacy(const std::string& path);

/// Parses the contents of a legacy .vtk file; `name` labels the messages.
/// @throws IoError as readVtkLegacy.
TetMesh readVtkLegacyBytes(const std::string& bytes, const std::string& name);

/// The bytes of a legacy .vtk file holding `mesh` (legacyBinary and float64Fields apply).
std::string vtkLegacyBytes(const TetMesh& mesh, const MeshWriteOptions& options = {});

/// Writes a legacy .vtk file atomically. @throws IoError naming the file.
void writeVtkLegacy(const TetMesh& mesh, const std::string& path,
                    const MeshWriteOptions& options = {});

}  // namespace tetcast
