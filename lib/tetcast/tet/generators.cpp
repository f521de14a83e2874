#include <tetcast/tet/generators.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>

namespace tetcast {

TetMesh makeSingleTet() {
    TetMesh m;
    m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    m.tets = {{0, 1, 2, 3}};
    return m;
}

namespace {
// Positive orientation of a tet given by positions.
Tet oriented(const TetMesh& m, Tet t) {
    if (orient3dFast(m.points[t[0]], m.points[t[1]], m.points[t[2]], m.points[t[3]]) < 0)
        std::swap(t[2], t[3]);
    return t;
}
}  // namespace

TetMesh makeBoxGrid(int nx, int ny, int nz, const Vec3d& lo, const Vec3d& hi, CubeSplit split) {
    if (nx < 1 || ny < 1 || nz < 1) fail<ValueError>("box grid: cell counts must be >= 1");
    const std::int64_t nv = std::int64_t(nx + 1) * (ny + 1) * (nz + 1);
    const std::int64_t nt = std::int64_t(nx) * ny * nz * (split == CubeSplit::Five ? 5 : 6);
    if (nv > kMaxElements || nt > kMaxElements)
        fail<ValueError>("box grid: ", nt, " tets is more than a 32-bit index can address");
    TetMesh m;
    m.points.resize(std::size_t(nv));
    auto vid = [&](int i, int j, int k) {
        return Index((std::int64_t(k) * (ny + 1) + j) * (nx + 1) + i);
    };
    for (int k = 0; k <= nz; ++k)
        for (int j = 0; j <= ny; ++j)
            for (int i = 0; i <= nx; ++i) {
                // Exact at the ends: lo + (hi-lo)*i/n reproduces lo and hi.
                auto coord = [](double a, double b, int q, int n) {
                    return q == n ? b : a + (b - a) * (double(q) / double(n));
                };
                m.points[std::size_t(vid(i, j, k))] = {
                    coord(lo.x, hi.x, i, nx), coord(lo.y, hi.y, j, ny), coord(lo.z, hi.z, k, nz)};
            }
    m.tets.reserve(std::size_t(nt));
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                // Cube corners c[b] with bit 0 = x, bit 1 = y, bit 2 = z.
                Index c[8];
                for (int b = 0; b < 8; ++b)
                    c[b] = vid(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
                if (split == CubeSplit::Six) {
                    // Kuhn: the six monotone paths from corner 0 to corner 7.
                    static const int paths[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                                    {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
                    for (const auto& p : paths)
                        m.tets.push_back(oriented(m, {c[p[0]], c[p[1]], c[p[2]], c[p[3]]}));
                } else {
                    // Five tets: a central one plus four corners; mirror on odd parity so
                    // the face diagonals of neighbouring cubes match.
                    const bool odd = ((i + j + k) & 1) != 0;
                    static const int even5[5][4] = {
                        {0, 1, 2, 4}, {1, 2, 3, 7}, {1, 4, 5, 7}, {2, 4, 6, 7}, {1, 2, 4, 7}};
                    static const int odd5[5][4] = {
                        {0, 1, 3, 5}, {0, 2, 3, 6}, {0, 4, 5, 6}, {3, 5, 6, 7}, {0, 3, 5, 6}};
                    const auto& s = odd ? odd5 : even5;
                    for (const auto& p : s)
                        m.tets.push_back(oriented(m, {c[p[0]], c[p[1]], c[p[2]], c[p[3]]}));
                }
            }
    return m;
}

void addPointField(TetMesh& mesh, const std::string& name,
                   const std::function<double(const Vec3d&)>& f) {
    std::vector<double> v(mesh.points.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = f(mesh.points[i]);
    mesh.addField(name, FieldAssociation::Point, std::move(v));
}

void addCellField(TetMesh& mesh, const std::string& name,
                  const std::function<double(const Vec3d&)>& f) {
    std::vector<double> v(mesh.tets.size());
    for (std::size_t t = 0; t < v.size(); ++t) {
        Vec3d c{};
        for (Index i : mesh.tets[t]) c += mesh.points[std::size_t(i)];
        v[t] = f(c * 0.25);
    }
    mesh.addField(name, FieldAssociation::Cell, std::move(v));
}

TetMesh makeBall(int n, double radius, const Vec3d& center) {
    if (n < 1 || n > 600) fail<ValueError>("ball: n = ", n, " must be in [1, 600]");
    if (!(radius > 0) || !std::isfinite(radius))
        fail<ValueError>("ball: radius ", radius, " must be positive and finite");
    TetMesh m = makeBoxGrid(2 * n, 2 * n, 2 * n, {-1, -1, -1}, {1, 1, 1}, CubeSplit::Six);
    for (auto& p : m.points) {
        const double inf = std::max({std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)});
        const double two = length(p);
        const Vec3d q = two > 0 ? p * (inf / two) : p;
        p = center + q * radius;
    }
    // The map is continuous and shell-preserving; re-orient defensively (a no-op when the
    // mapping kept every tet positive, which the tests check).
    for (auto& t : m.tets)
        if (orient3dSign(m.points[std::size_t(t[0])], m.points[std::size_t(t[1])],
                         m.points[std::size_t(t[2])], m.points[std::size_t(t[3])]) < 0)
            std::swap(t[2], t[3]);
    return m;
}

}  // namespace tetcast
