#pragma once
/// @file vtk_legacy_io.h
/// @brief Legacy VTK (.vtk) UNSTRUCTURED_GRID files, ASCII and BINARY (big-endian).
///
/// Reads POINTS of any numeric type, CELLS in the classic form (`CELLS n size` followed by
/// "npts id..." records) and in the VTK 5.1+ form (`OFFSETS`/`CONNECTIVITY` arrays),
/// CELL_TYPES (volume cells other than tets become tets, cell_splitter.h; other cells are
/// skipped with a note), POINT_DATA/CELL_DATA SCALARS (with or without LOOKUP_TABLE),
/// VECTORS, NORMALS, TENSORS, TENSORS6, GLOBAL_IDS, PEDIGREE_IDS and FIELD arrays, which
/// become fields with their components. TEXTURE_COORDINATES, COLOR_SCALARS and lookup tables
/// are skipped with a note; METADATA blocks are skipped.
///
/// Writes version 4.2 (classic CELLS, readable by every VTK since 4), POINTS double, fields
/// as SCALARS double (or float) with LOOKUP_TABLE default.
#include <string>

#include <tetcast/io/mesh_io.h>
#include <tetcast/io/mesh_read_report.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// Reads a legacy .vtk file. @throws IoError naming the file, the section and the problem.
TetMesh readVtkLegacy(const std::string& path, MeshReadReport* report = nullptr);

/// Parses the contents of a legacy .vtk file; `name` labels the messages.
/// @throws IoError as readVtkLegacy.
TetMesh readVtkLegacyBytes(const std::string& bytes, const std::string& name,
                           MeshReadReport* report = nullptr);

/// The bytes of a legacy .vtk file holding `mesh` (legacyBinary and float64Fields apply).
std::string vtkLegacyBytes(const TetMesh& mesh, const MeshWriteOptions& options = {});

/// Writes a legacy .vtk file atomically. @throws IoError naming the file.
void writeVtkLegacy(const TetMesh& mesh, const std::string& path,
                    const MeshWriteOptions& options = {});

}  // namespace tetcast
