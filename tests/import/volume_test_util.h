#pragma once
// Helpers shared by the VDB import tests: per-process scratch paths and tet-mesh volumes.
#include <unistd.h>

#include <filesystem>
#include <string>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast::test {

/// A scratch file of this process (ctest runs each test as its own process, in parallel).
inline std::string processTmpPath(const std::string& prefix, const std::string& name) {
    return (std::filesystem::path(TETCAST_TEST_TMP) /
            (prefix + "_" + std::to_string(getpid()) + "_" + name))
        .string();
}

/// Signed volume of tet t of m.
inline double tetVolume(const TetMesh& m, const Tet& t) {
    return orient3dFast(m.points[std::size_t(t[0])], m.points[std::size_t(t[1])],
                        m.points[std::size_t(t[2])], m.points[std::size_t(t[3])]) /
           6.0;
}

/// Sum of the signed tet volumes.
inline double meshVolume(const TetMesh& m) {
    double v = 0.0;
    for (const Tet& t : m.tets) v += tetVolume(m, t);
    return v;
}

}  // namespace tetcast::test
