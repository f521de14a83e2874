#pragma once
/// @file mesh_io.h
/// @brief Reading and writing tet grids, the format chosen by the file extension.
///
/// @code
///   tetcast::TetMesh mesh = tetcast::readMesh("in.vtu");          // .vtu, .vtk, .node or .ele
///   tetcast::MeshWriteOptions opts;
///   opts.vtuEncoding = tetcast::VtuEncoding::Binary;
///   tetcast::writeMesh(mesh, "out.vtu", opts);                     // atomic
/// @endcode
/// The formats live in vtu_io.h (VTK XML), vtk_legacy_io.h (legacy .vtk) and tetgen_files_io.h
/// (TetGen .node/.ele); this header only dispatches.
#include <string>

#include <tetcast/io/mesh_read_report.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// How the arrays of a .vtu file are stored.
enum class VtuEncoding {
    Ascii,    ///< Numbers as text inside each DataArray.
    Binary,   ///< Inline base64 inside each DataArray.
    Appended  ///< Raw bytes in the AppendedData section (fastest to read).
};

/// Options of writeMesh; each applies only to the formats named.
struct MeshWriteOptions {
    VtuEncoding vtuEncoding = VtuEncoding::Appended;
    bool compress = true;       ///< zlib (vtkZLibDataCompressor) for .vtu binary/appended.
    bool legacyBinary = true;   ///< .vtk legacy: BINARY (else ASCII).
    bool float64Fields = true;  ///< Write fields as Float64 (else Float32, lossy).
};

/// Reads a grid by extension: .vtu, .vts, .vtr, .vti (VTK XML), .pvtu (every piece, joined:
/// pvtu_io.h), .vtk (legacy), .node or .ele (TetGen pair: x.node + x.ele). Cells other than
/// tets become tets (cell_splitter.h); `report`, if given, receives the cell types read, the
/// tets made and a line for each thing left out (not for .pvtu).
/// @throws IoError naming the file and the problem.
TetMesh readMesh(const std::string& path, MeshReadReport* report = nullptr);

/// Writes by extension (.vtu, .vtk, .node/.ele, the latter writing both files); atomic.
/// @throws IoError naming the file and the problem.
void writeMesh(const TetMesh& mesh, const std::string& path, const MeshWriteOptions& options = {});

}  // namespace tetcast
