#include <support/real_meshes.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace tetcast::test {
namespace {

bool listed(const std::string& name) {
    std::istringstream names(TETCAST_REAL_MESH_NAMES);  // comma-separated
    for (std::string n; std::getline(names, n, ',');)
        if (n == name) return true;
    return false;
}

std::string pathOf(const std::string& name) {
    return std::string(TETCAST_REAL_MESH_DIR) + "/" + name;
}

}  // namespace

bool haveRealMesh(const std::string& name) {
    return listed(name) && std::string(TETCAST_REAL_MESH_DIR) != "" &&
           std::ifstream(pathOf(name)).good();
}

std::string realMeshPath(const std::string& name) {
    if (!haveRealMesh(name)) throw std::runtime_error(realMeshMissing(name));
    return pathOf(name);
}

std::string realMeshMissing(const std::string& name) {
    if (!listed(name))
        return "real mesh '" + name +
               "' is not in TETCAST_REAL_MESHES (tests/support/CMakeLists.txt)";
    if (std::string(TETCAST_REAL_MESH_DIR).empty())
        return "real mesh '" + name +
               "' needs CGAL's data set: install the Debian package libcgal-demo "
               "(scripts/setup.sh does) and re-run cmake";
    return "real mesh '" + name + "' was not extracted to " + pathOf(name) + "; re-run cmake";
}

}  // namespace tetcast::test
