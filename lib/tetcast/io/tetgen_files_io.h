#pragma once
/// @file tetgen_files_io.h
/// @brief TetGen's .node/.ele file pair.
///
/// `.node`: "n 3 nattr nmarkers" then "id x y z attr... [marker]"; `.ele`: "n 4|10 nattr"
/// then "id v0 v1 v2 v3 [6 more for 10-node tets] attr...". '#' starts a comment. The first
/// point id (0 or 1) sets the numbering of both files. Point attributes become point fields
/// "attr0", "attr1", ...; a boundary marker the point field "marker"; tet (region)
/// attributes the cell fields "region", "region1", ... . Of a 10-node tet only the 4 corners
/// are kept. A comment "# tetcast fields: a b" written by writeTetGenFiles restores the
/// field names.
#include <string>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// Reads `base`.node and `base`.ele. @throws IoError naming the file, the line and the problem.
TetMesh readTetGenFiles(const std::string& nodePath, const std::string& elePath);

/// Parses the contents of a .node and an .ele file; the names label the messages.
/// @throws IoError as readTetGenFiles.
TetMesh readTetGenText(const std::string& nodeText, const std::string& eleText,
                       const std::string& nodeName, const std::string& eleName);

/// The texts of the .node file (point fields as attributes) and .ele file (cell fields as
/// attributes), 1-based as TetGen writes them.
std::pair<std::string, std::string> tetGenTexts(const TetMesh& mesh);

/// Writes both files, each atomically; the .ele file is written first, then the .node file.
/// @throws IoError naming the file.
void writeTetGenFiles(const TetMesh& mesh, const std::string& nodePath, const std::string& elePath);

}  // namespace tetcast
