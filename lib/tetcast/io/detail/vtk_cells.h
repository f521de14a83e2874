#pragma once
/// @file vtk_cells.h
/// @brief The cells of a VTK file (types, offsets, connectivity) as tets: tet-only files as
/// they are, other volume cells through CellSplitter, the rest skipped with a note.
#include <cstdint>
#include <string>
#include <vector>

#include <tetcast/io/mesh_read_report.h>
#include <tetcast/tet/cell_splitter.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// A file's cells as 64-bit integers: cell i has the ids connectivity[offsets[i] ..
/// offsets[i+1]) (offsets has numCells + 1 values, from 0).
struct VtkCellArrays {
    std::vector<std::int64_t> types;
    std::vector<std::int64_t> offsets;
    std::vector<std::int64_t> connectivity;
};

/// Splits the cells into tets over `points`. `where` starts each message ("file.vtu: piece
/// 0: "); counts and notes go to `report` (may be null).
/// @throws IoError naming the cell: a bad offset, an id out of range, a node count that does
/// not match the type, a volume type that cannot be split.
CellSplitter splitVtkCells(const std::vector<Vec3d>& points, const VtkCellArrays& cells,
                           const std::string& where, MeshReadReport* report);

/// Splits the hexahedra of a structured grid of dims[0] x dims[1] x dims[2] points (x
/// fastest, as VTK orders them).
CellSplitter splitStructuredCells(const std::vector<Vec3d>& points, const std::int64_t dims[3],
                                  MeshReadReport* report);

/// Moves the split into `mesh` (applyCellSplit) and records the tets and Steiner points.
/// @throws IoError (prefixed by `where`) if a field does not fit.
void finishSplit(CellSplitter& split, TetMesh& mesh, std::vector<ScalarField> fields,
                 std::size_t numCells, const std::string& where, MeshReadReport* report);

}  // namespace tetcast
