#pragma once
// Helpers shared by the surface tests: building surfaces by hand, comparing face sets.
#include <algorithm>
#include <array>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <support/real_surfaces.h>
#include <tetcast/import/surface_shapes.h>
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

/// The icosphere with every triangle above z = 0 wound the other way.
inline SurfaceMesh halfFlippedSphere(std::size_t* flipped = nullptr) {
    SurfaceMesh s = makeIcosphere({0, 0, 0}, 1, 2);
    std::size_t n = 0;
    for (Triangle& t : s.triangles) {
        const double z = s.points[std::size_t(t[0])].z + s.points[std::size_t(t[1])].z +
                         s.points[std::size_t(t[2])].z;
        if (z > 0) std::swap(t[1], t[2]), ++n;
    }
    if (flipped) *flipped = n;
    return s;
}

inline SurfaceMesh inverted(SurfaceMesh s) {
    for (Triangle& t : s.triangles) std::swap(t[1], t[2]);
    return s;
}

/// Every triangle with its own three points (a triangle soup, as STL stores it).
inline SurfaceMesh soup(const SurfaceMesh& s) {
    SurfaceMesh out;
    for (const Triangle& t : s.triangles) {
        const auto base = Index(out.points.size());
        for (Index v : t) out.points.push_back(s.points[std::size_t(v)]);
        out.triangles.push_back({base, base + 1, base + 2});
    }
    return out;
}

/// The icosphere with (1) edge 0-q collapsed by moving q onto point 0 (its two triangles have
/// zero area, and a repeated point once merged) and (2) a sliver: triangle (p, r, s) split at
/// the midpoint m of its edge p-r into two, the gap closed by the zero-area triangle (p, r, m).
inline SurfaceMesh damagedSphere() {
    SurfaceMesh s = makeIcosphere({0, 0, 0}, 1, 2);
    // (1) A neighbour q of point 0, moved onto it: its point stays, as a duplicate.
    const Triangle first = s.triangles[0];
    const Index zero = first[0], q = first[1];
    s.points[std::size_t(q)] = s.points[std::size_t(zero)];
    // (2) Split a triangle far from point 0 at the midpoint of an edge.
    std::size_t far = 0;
    for (std::size_t t = 0; t < s.triangles.size(); ++t) {
        bool touches = false;
        for (Index v : s.triangles[t]) touches = touches || v == zero || v == q;
        if (!touches && s.points[std::size_t(s.triangles[t][0])].z < -0.5) far = t;
    }
    const Triangle t = s.triangles[far];
    const Vec3d& p = s.points[std::size_t(t[0])];
    const Vec3d& r = s.points[std::size_t(t[1])];
    const auto m = Index(s.points.size());
    s.points.push_back(p + (r - p) * 0.5);
    s.triangles[far] = {t[0], m, t[2]};
    s.triangles.push_back({m, t[1], t[2]});
    // The halves run p->m and m->r, the neighbour r->p: the sliver runs p->r, r->m, m->p.
    s.triangles.push_back({t[0], t[1], m});
    return s;
}

inline void writePly(const SurfaceMesh& s, const std::string& path) {
    std::ofstream f(path);
    f.precision(17);
    f << "ply\nformat ascii 1.0\nelement vertex " << s.points.size()
      << "\nproperty double x\nproperty double y\nproperty double z\nelement face "
      << s.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
    for (const auto& p : s.points) f << p.x << " " << p.y << " " << p.z << "\n";
    for (const auto& t : s.triangles) f << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
}

inline void writeStl(const SurfaceMesh& s, const std::string& path) {
    std::ofstream f(path);
    f.precision(17);
    f << "solid damaged\n";
    for (const auto& t : s.triangles) {
        f << "facet normal 0 0 0\nouter loop\n";
        for (Index v : t) {
            const Vec3d& p = s.points[std::size_t(v)];
            f << "vertex " << p.x << " " << p.y << " " << p.z << "\n";
        }
        f << "endloop\nendfacet\n";
    }
    f << "endsolid damaged\n";
}

inline bool mentions(const std::vector<std::string>& notes, const std::string& what) {
    for (const auto& n : notes)
        if (n.find(what) != std::string::npos) return true;
    return false;
}

/// Temp file `name` of this test binary.
inline std::string tmpPath(const std::string& name) {
    return std::string(TETCAST_TEST_TMP) + "/" + name;
}

}  // namespace tetcast::test
