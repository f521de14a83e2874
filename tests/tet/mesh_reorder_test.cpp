#include <tetcast/tet/mesh_reorder.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <tetcast/tet/generators.h>
#include <tetcast/tet/tet_adjacency.h>

#include "tet/tet_test_util.h"

namespace tetcast {
namespace {

std::uint64_t spread(std::uint64_t x) {
    std::uint64_t out = 0;
    for (int b = 0; b < 21; ++b) out |= ((x >> b) & 1u) << (3 * b);
    return out;
}

// The order as specified, one element at a time: the centroid's Morton code on a 2^21 lattice
// over the finite bounds (its top 32 bits; ties by old id), vertices by first use.
TetMesh referenceOrder(const TetMesh& m) {
    Bounds3d box;
    for (const auto& p : m.points)
        if (isFinite(p)) box.extend(p);
    const Vec3d extent = box.diagonal();
    std::vector<std::pair<std::uint64_t, std::size_t>> key(m.numTets());
    for (std::size_t t = 0; t < m.numTets(); ++t) {
        Vec3d c{};
        for (Index v : m.tets[t]) c += m.points[std::size_t(v)];
        c = c * 0.25;
        std::uint64_t code = 0;
        for (int a = 0; a < 3; ++a) {
            const auto ax = std::size_t(a);
            const double rel = extent[ax] > 0 ? (c[ax] - box.lo[ax]) / extent[ax] : 0.0;
            code |= spread(std::uint64_t(std::clamp(rel, 0.0, 1.0) * 2097151.0)) << a;
        }
        key[t] = {code >> 31, t};
    }
    std::sort(key.begin(), key.end());
    TetMesh out;
    std::vector<Index> newId(m.numPoints(), kNoIndex);
    std::vector<Index> oldOf;
    for (const auto& [k, t] : key)
        for (Index v : m.tets[t])
            if (newId[std::size_t(v)] == kNoIndex) {
                newId[std::size_t(v)] = Index(oldOf.size());
                oldOf.push_back(v);
            }
    for (std::size_t v = 0; v < m.numPoints(); ++v)
        if (newId[v] == kNoIndex) {
            newId[v] = Index(oldOf.size());
            oldOf.push_back(Index(v));
        }
    for (const auto& [k, t] : key) {
        Tet q = m.tets[t];
        for (Index& v : q) v = newId[std::size_t(v)];
        out.tets.push_back(q);
    }
    for (Index v : oldOf) out.points.push_back(m.points[std::size_t(v)]);
    for (const auto& f : m.fields) {
        ScalarField g{f.name, f.association, {}};
        if (f.association == FieldAssociation::Point)
            for (Index v : oldOf) g.values.push_back(f.values[std::size_t(v)]);
        else
            for (const auto& [k, t] : key) g.values.push_back(f.values[t]);
        out.fields.push_back(std::move(g));
    }
    return out;
}

// Large enough for the radix sort (65536 tets and more) and many blocks of first use, shuffled
// so the order has work to do, with an unused vertex and both kinds of field.
TetMesh shuffledGrid() {
    TetMesh m = makeBoxGrid(26, 24, 22, {0, 0, 0}, {3, 2, 1}, CubeSplit::Six);
    test::shuffleTets(m, 28);
    std::vector<Index> perm(m.numPoints());
    std::iota(perm.begin(), perm.end(), Index(0));
    std::shuffle(perm.begin(), perm.end(), std::mt19937(29));
    std::vector<Vec3d> points(m.numPoints());
    for (std::size_t v = 0; v < perm.size(); ++v) points[std::size_t(perm[v])] = m.points[v];
    m.points = points;
    for (Tet& t : m.tets)
        for (Index& v : t) v = perm[std::size_t(v)];
    m.points.push_back({9, 9, 9});
    addPointField(m, "p", [](const Vec3d& p) { return p.x - 2 * p.y + 5 * p.z; });
    addCellField(m, "c", [](const Vec3d& p) { return p.x * p.y + p.z; });
    return m;
}

TEST(MeshReorder, LargeMeshMatchesTheReferenceForAnyThreadCount) {
    const TetMesh m = shuffledGrid();
    ASSERT_GT(m.numTets(), std::size_t(1) << 16);
    const TetMesh want = referenceOrder(m);
    const TetAdjacency before = buildAdjacency(m);
    for (int threads : {1, 2, 3}) {
        TetMesh got = m;
        TetAdjacency adj = before;
        mortonOrder(got, &adj, threads);
        EXPECT_EQ(got.tets, want.tets) << threads;
        EXPECT_EQ(got.points, want.points) << threads;
        ASSERT_EQ(got.fields.size(), want.fields.size());
        for (std::size_t f = 0; f < got.fields.size(); ++f)
            EXPECT_EQ(got.fields[f].values, want.fields[f].values) << got.fields[f].name;
        EXPECT_EQ(adj.across, buildAdjacency(got).across) << threads;
    }
}

}  // namespace
}  // namespace tetcast
