#pragma once
/// @file vtu_io.h
/// @brief VTK XML grids: UnstructuredGrid (.vtu), StructuredGrid (.vts), RectilinearGrid
/// (.vtr) and ImageData (.vti), as VTK 9 and ParaView write them.
///
/// Reads every encoding VTK writes: ascii, inline base64 ("binary"), appended raw and
/// appended base64; uncompressed or vtkZLibDataCompressor; header_type UInt32 or UInt64;
/// either byte order; any numeric type for points, cells and fields. Volume cells other than
/// tets, and the hexahedra of the structured grids, become tets (cell_splitter.h); other cells
/// are skipped with a note. Cell arrays longer than the cells need are read as VTK reads them
/// (their first values). PointData/CellData arrays become fields with their components;
/// String/Bit arrays are skipped with a note. Empty pieces are skipped, the others
/// concatenated. Every size in the file is checked against the bytes actually there (or,
/// compressed, against zlib's maximum ratio) before anything is allocated.
///
/// Writes VTK 9 style: header_type UInt64, Int64 connectivity/offsets, UInt8 types, Float64
/// points, with ascii, inline base64 or appended raw arrays, optionally zlib-compressed.
#include <string>

#include <tetcast/io/mesh_io.h>
#include <tetcast/io/mesh_read_report.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// Reads a .vtu (or .vts, .vtr, .vti) file; `report`, if given, receives the cell types read,
/// the tets made and a line for each thing left out.
/// @throws IoError naming the file, the array or cell, and the problem.
TetMesh readVtu(const std::string& path, MeshReadReport* report = nullptr);

/// Parses the contents of a VTK XML file; `name` labels the messages.
/// @throws IoError as readVtu.
TetMesh readVtuBytes(std::string bytes, const std::string& name, MeshReadReport* report = nullptr);

/// The bytes of a .vtu file holding `mesh` (vtuEncoding, compress and float64Fields apply).
std::string vtuBytes(const TetMesh& mesh, const MeshWriteOptions& options = {});

/// Writes a .vtu file atomically. @throws IoError naming the file.
void writeVtu(const TetMesh& mesh, const std::string& path, const MeshWriteOptions& options = {});

}  // namespace tetcast
