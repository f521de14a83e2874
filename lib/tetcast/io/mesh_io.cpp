#include <tetcast/io/mesh_io.h>

#include <algorithm>
#include <cctype>

#include <tetcast/core/error.h>
#include <tetcast/io/pvtu_io.h>
#include <tetcast/io/tetgen_files_io.h>
#include <tetcast/io/vtk_legacy_io.h>
#include <tetcast/io/vtu_io.h>

namespace tetcast {

namespace {
std::string extensionOf(const std::string& path) {
    const std::size_t slash = path.find_last_of('/');
    const std::size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
    std::string ext = path.substr(dot);
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}
std::string stem(const std::string& path) {
    return path.substr(0, path.find_last_of('.'));
}
}  // namespace

TetMesh readMesh(const std::string& path, MeshReadReport* report) {
    const std::string ext = extensionOf(path);
    if (ext == ".vtu" || ext == ".vts" || ext == ".vtr" || ext == ".vti")
        return readVtu(path, report);
    if (ext == ".pvtu") return readPvtu(path);
    if (ext == ".vtk") return readVtkLegacy(path, report);
    if (ext == ".node" || ext == ".ele")
        return readTetGenFiles(stem(path) + ".node", stem(path) + ".ele");
    fail<IoError>(path, ": unknown mesh file extension '", ext,
                  "' (expected .vtu, .pvtu, .vts, .vtr, .vti, .vtk, .node or .ele)");
}

void writeMesh(const TetMesh& mesh, const std::string& path, const MeshWriteOptions& options) {
    const std::string ext = extensionOf(path);
    if (ext == ".vtu") return writeVtu(mesh, path, options);
    if (ext == ".vtk") return writeVtkLegacy(mesh, path, options);
    if (ext == ".node" || ext == ".ele")
        return writeTetGenFiles(mesh, stem(path) + ".node", stem(path) + ".ele");
    fail<IoError>(path, ": unknown mesh file extension '", ext,
                  "' (expected .vtu, .vtk, .node or .ele)");
}

}  // namespace tetcast
