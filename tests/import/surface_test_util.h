#pragma once
// Helpers shared by the surface tests: building surfaces by hand, comparing face sets.
#include <algorithm>
#include <array>
#include <fstream>
#include <set>
#include <string>

#include <support/real_surfaces.h>
#include <tetcast/tet/surface_mesh.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast::test {

/// Appends b to a (indices shifted).
inline SurfaceMesh merged(SurfaceMesh a, const SurfaceMesh& b) {
    const auto offset = Index(a.points.size());
    a.points.insert(a.points.end(), b.points.begin(), b.points.end());
    for (const Triangle& t : b.triangles)
        a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    return a;
}

/// The faces used by exactly one tet, each as its sorted vertex triple.
inline std::set<std::array<Index, 3>> boundaryFaces(const TetMesh& mesh) {
    std::multiset<std::array<Index, 3>> all;
    for (const Tet& t : mesh.tets)
        for (const auto& f : kTetFaceCorners) {
            std::array<Index, 3> key{t[std::size_t(f[0])], t[std::size_t(f[1])],
                                     t[std::size_t(f[2])]};
            std::sort(key.begin(), key.end());
            all.insert(key);
        }
    std::set<std::array<Index, 3>> once;
    for (const auto& k : all)
        if (all.count(k) == 1) once.insert(k);
    return once;
}

/// Sum of the signed tet volumes.
inline double totalVolume(const TetMesh& mesh) {
    double v = 0;
    for (const Tet& t : mesh.tets)
        v += orient3dFast(mesh.points[std::size_t(t[0])], mesh.points[std::size_t(t[1])],
                          mesh.points[std::size_t(t[2])], mesh.points[std::size_t(t[3])]) /
             6;
    return v;
}

/// Number of tets with a volume <= 0.
inline std::size_t nonPositiveTets(const TetMesh& mesh) {
    std::size_t n = 0;
    for (const Tet& t : mesh.tets)
        n += !(orient3dFast(mesh.points[std::size_t(t[0])], mesh.points[std::size_t(t[1])],
                            mesh.points[std::size_t(t[2])], mesh.points[std::size_t(t[3])]) > 0);
    return n;
}

/// Writes a surface as an OFF file.
inline void writeOff(const SurfaceMesh& s, const std::string& path) {
    std::ofstream f(path);
    f.precision(17);
    f << "OFF\n" << s.points.size() << " " << s.triangles.size() << " 0\n";
    for (const auto& p : s.points) f << p.x << " " << p.y << " " << p.z << "\n";
    for (const auto& t : s.triangles) f << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
}

}  // namespace tetcast::test
