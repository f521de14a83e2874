#pragma once
/// @file pvtu_io.h
/// @brief Partitioned grids: ParaView's parallel .pvtu, one .vtu file per piece.
///
/// @code
///   tetcast::TetMesh whole = tetcast::readPvtu("grid.pvtu");        // every piece, joined
///   tetcast::TetMesh mine = tetcast::readPvtuPieces("grid.pvtu", {2, 3});  // two of them
///   tetcast::writePvtu(mesh, tetcast::partitionTets(mesh, 4), 4, "out.pvtu");
/// @endcode
/// A piece written here holds its tets, the vertices they use (in ascending global order),
/// every field restricted to them, and two Int64 arrays: point data `GlobalIds` (the vertex's
/// index in the whole grid, marked as VTK's global ids) and cell data `GlobalCellIds` (the
/// tet's). Joining pieces welds their vertices by `GlobalIds` (the same id must have the same
/// coordinates everywhere) and puts the tets back in `GlobalCellIds` order, so a grid
/// partitioned and joined again is the grid it was, arrays and order; pieces without the ids
/// (written by other tools) are welded by exact coordinates and their tets concatenated. The
/// two id arrays are never fields of the joined mesh.
#include <cstdint>
#include <string>
#include <vector>

#include <tetcast/io/mesh_io.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// Names of the id arrays a partitioned piece carries.
inline constexpr const char* kGlobalPointIds = "GlobalIds";
inline constexpr const char* kGlobalCellIds = "GlobalCellIds";

/// The piece files a .pvtu lists, in order, as paths (relative ones resolved against the
/// .pvtu's folder). @throws IoError naming the file and the problem.
std::vector<std::string> pvtuPieceFiles(const std::string& path);

/// Reads every piece of a .pvtu and joins them into one grid.
/// @throws IoError naming the piece file and the problem (also: a field missing from a piece,
/// a global id with two positions).
TetMesh readPvtu(const std::string& path);

/// Reads the pieces `pieces` (indices into pvtuPieceFiles) and joins them. The join keeps
/// the pieces' `GlobalIds` order of vertices, so a ray walks the same tets, in one process or
/// spread over several. @throws IoError as readPvtu, or for an index out of range.
TetMesh readPvtuPieces(const std::string& path, const std::vector<int>& pieces);

/// Writes `mesh` split as `owner` says (owner[t] in 0..pieces-1, one per tet) as a .pvtu and
/// its pieces `<stem>/<stem>_<k>.vtu` beside it (the folder is made if needed), each file
/// atomically, the .pvtu last. @throws ValueError (bad owner), IoError naming the file.
void writePvtu(const TetMesh& mesh, const std::vector<int>& owner, int pieces,
               const std::string& path, const MeshWriteOptions& options = {});

}  // namespace tetcast
