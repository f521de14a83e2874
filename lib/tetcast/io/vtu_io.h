#pragma once
/// @file vtu_io.h
/// @brief VTK XML UnstructuredGrid (.vtu) files, as VTK 9 and ParaView write them.
///
/// Reads every encoding VTK writes: ascii, inline base64 ("binary"), appended raw and
/// appended base64; uncompressed or vtkZLibDataCompressor; header_type UInt32 or UInt64;
/// either byte order; any numeric type for points, cells and fields. Only VTK_TETRA cells are
/// accepted (any other type is an error naming the cell). PointData/CellData arrays with one
/// component become fields; arrays with several components, and String/Bit arrays, are
/// skipped. Several pieces are concatenated. Every size in the file is checked against the
/// bytes actually there (or, compressed, against zlib's maximum ratio) before anything is
/// allocated.
///
/// Writes VTK 9 style: header_type UInt64, Int64 connectivity/offsets, UInt8 types, Float64
/// points, with ascii, inline base64 or appended raw arrays, optionally zlib-compressed.
#include <string>

#include <tetcast/io/mesh_io.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// Reads a .vtu file. @throws IoError naming the file, the array or cell, and the problem.
TetMesh readVtu(const std::string& path);

/// Parses the contents of a .vtu file; `name` labels the messages.
/// @throws IoError as readVtu.
TetMesh readVtuBytes(std::string bytes, const std::string& name);

/// The bytes of a .vtu file holding `mesh` (vtuEncoding, compress and float64Fields apply).
std::string vtuBytes(const TetMesh& mesh, const MeshWriteOptions& options = {});

/// Writes a .vtu file atomically. @throws IoError naming the file.
void writeVtu(const TetMesh& mesh, const std::string& path, const MeshWriteOptions& options = {});

}  // namespace tetcast
