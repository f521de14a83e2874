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

void appendMesh(TetMesh& a, const TetMesh& b) {
    const Index base = Index(a.points.size());
    std::vector<ScalarField> kept;
    for (const auto& fa : a.fields) {
        const ScalarField* fb = b.findField(fa.name);
        if (!fb || fb->association != fa.association) continue;
        ScalarField f = fa;
        f.values.insert(f.values.end(), fb->values.begin(), fb->values.end());
        kept.push_back(std::move(f));
    }
    a.points.insert(a.points.end(), b.points.begin(), b.points.end());
    for (Tet t : b.tets) {
        for (Index& i : t) i += base;
        a.tets.push_back(t);
    }
    a.fields = std::move(kept);
}

void translateMesh(TetMesh& mesh, const Vec3d& offset) {
    for (auto& p : mesh.points) p += offset;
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

namespace {
// Spreads the low 21 bits of x to every third bit.
std::uint64_t spreadBits(std::uint64_t x) {
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
}
}  // namespace

void mortonOrder(TetMesh& mesh, TetAdjacency* adjacency, int threads) {
    const std::size_t nt = mesh.tets.size(), nv = mesh.points.size();
    if (std::int64_t(nt) > TetAdjacency::kMaxTets)
        fail<ValueError>("morton order: ", nt, " tets, more than ", TetAdjacency::kMaxTets);
    for (std::size_t t = 0; t < nt; ++t)
        for (Index v : mesh.tets[t])
            if (v < 0 || std::size_t(v) >= nv)
                fail<ValueError>("morton order: tet ", t, " has vertex ", v, " out of range [0, ",
                                 nv, ")");
    // Check the fields first so a bad one leaves the mesh untouched.
    for (const auto& f : mesh.fields) {
        const std::size_t expected = f.association == FieldAssociation::Point ? nv : nt;
        if (f.values.size() != expected)
            fail<ValueError>("morton order: field '", f.name, "' has ", f.values.size(),
                             " values, expected ", expected);
    }
    if (adjacency && adjacency->across.size() != nt)
        fail<ValueError>("morton order: the adjacency has ", adjacency->across.size(),
                         " tets, the mesh ", nt);
    // One 64-bit word per tet does all the work, so the order costs 8 bytes per tet: first the
    // sort key (the centroid's Morton code on a 2^21 lattice over the finite bounds, its top 32
    // bits, then the old id: ties keep the old order), then the old id at each new position
    // (bits 0-29), the new id of each old tet (bits 32-61) and two done marks (62, 63).
    Bounds3d box;
    for (const auto& p : mesh.points)
        if (isFinite(p)) box.extend(p);
    const Vec3d extent = box.empty() ? Vec3d{1, 1, 1} : box.diagonal();
    std::vector<std::uint64_t> word(nt);
    parallelFor(
        0, std::int64_t(nt), 1 << 15,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t) {
                Vec3d c{};
                for (Index v : mesh.tets[std::size_t(t)]) c += mesh.points[std::size_t(v)];
                c = c * 0.25;
                std::uint64_t code = 0;
                for (int a = 0; a < 3; ++a) {
                    const auto ax = std::size_t(a);
                    const double rel = extent[ax] > 0 ? (c[ax] - box.lo[ax]) / extent[ax] : 0.0;
                    // NaN and out-of-range centroids clamp to the lattice.
                    const double q = std::isnan(rel) ? 0.0 : std::clamp(rel, 0.0, 1.0) * 2097151.0;
                    code |= spreadBits(std::uint64_t(q)) << a;
                }
                word[std::size_t(t)] = (code >> 31) << 32 | std::uint64_t(t);
            }
        },
        threads);
    std::sort(word.begin(), word.end());
    constexpr std::uint64_t kId = (std::uint64_t(1) << 30) - 1;
    constexpr std::uint64_t kTetsDone = std::uint64_t(1) << 62, kAdjDone = std::uint64_t(1) << 63;
    auto oldAt = [&](std::size_t i) { return std::size_t(word[i] & kId); };
    for (std::size_t i = 0; i < nt; ++i) word[i] &= 0xffffffffu;
    for (std::size_t i = 0; i < nt; ++i) word[oldAt(i)] |= std::uint64_t(i) << 32;
    auto newOf = [&](std::size_t old) { return std::uint32_t((word[old] >> 32) & kId); };

    // Vertices in order of first use.
    std::vector<Index> newId(nv, kNoIndex);
    std::vector<Index> oldOf;
    oldOf.reserve(nv);
    for (std::size_t i = 0; i < nt; ++i)
        for (Index v : mesh.tets[oldAt(i)])
            if (newId[std::size_t(v)] == kNoIndex) {
                newId[std::size_t(v)] = Index(oldOf.size());
                oldOf.push_back(v);
            }
    for (std::size_t v = 0; v < nv; ++v)
        if (newId[v] == kNoIndex) {
            newId[v] = Index(oldOf.size());
            oldOf.push_back(Index(v));
        }

    // Tets (and adjacency rows) move in place, cycle by cycle: new[i] = old[oldAt(i)].
    auto permute = [&](auto& rows, std::uint64_t done, auto&& move) {
        for (std::size_t i = 0; i < nt; ++i) {
            if (word[i] & done) continue;
            auto first = move(rows[i]);
            std::size_t j = i;
            for (;;) {
                word[j] |= done;
                const std::size_t k = oldAt(j);
                if (k == i) {
                    rows[j] = first;
                    break;
                }
                rows[j] = move(rows[k]);
                j = k;
            }
        }
    };
    permute(mesh.tets, kTetsDone, [&](const Tet& t) {
        return Tet{newId[std::size_t(t[0])], newId[std::size_t(t[1])], newId[std::size_t(t[2])],
                   newId[std::size_t(t[3])]};
    });
    if (adjacency) {
        permute(adjacency->across, kAdjDone, [&](const std::array<std::uint32_t, 4>& row) {
            std::array<std::uint32_t, 4> out;
            for (int k = 0; k < 4; ++k) {
                const std::uint32_t h = row[std::size_t(k)];
                out[std::size_t(k)] =
                    h == TetAdjacency::kBoundary ? h : newOf(std::size_t(h >> 2)) * 4u + (h & 3u);
            }
            return out;
        });
    }
    // Cell fields need the permutation word; it is freed before the point arrays are copied.
    for (auto& f : mesh.fields) {
        if (f.association == FieldAssociation::Point) continue;
        std::vector<double> values(nt);
        for (std::size_t i = 0; i < nt; ++i) values[i] = f.values[oldAt(i)];
        f.values = std::move(values);
    }
    std::vector<std::uint64_t>().swap(word);
    std::vector<Vec3d> points(nv);
    for (std::size_t i = 0; i < nv; ++i) points[i] = mesh.points[std::size_t(oldOf[i])];
    mesh.points = std::move(points);
    for (auto& f : mesh.fields) {
        if (f.association != FieldAssociation::Point) continue;
        std::vector<double> values(nv);
        for (std::size_t i = 0; i < nv; ++i) values[i] = f.values[std::size_t(oldOf[i])];
        f.values = std::move(values);
    }
}

void mortonOrder(TetMesh& mesh) {
    mortonOrder(mesh, nullptr);
}

}  // namespace tetcast
