// validateAndMortonOrder (prepareMesh's path) against validateMesh then mortonOrder: the same
// mesh, adjacency and report bit for bit, and on a bad mesh the same message with the mesh left
// as it was.
#include <tetcast/tet/detail/validate_and_order.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include <tetcast/core/error.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_reorder.h>
#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/validation.h>

#include "tet/tet_test_util.h"

namespace tetcast {
namespace {

// A shuffled Kuhn grid with fields of 1 and 3 components, unused vertices, some inverted tets
// (corners swapped) and, with `flat`, zero-volume tets on vertices of their own.
TetMesh testGrid(int n, std::uint32_t seed, bool flat) {
    TetMesh m = makeBoxGrid(n, n + 1, n + 2, {-1, 0, 0.5}, {2, 1.5, 3}, CubeSplit::Six);
    addPointField(m, "p", [](const Vec3d& x) { return x.x * x.y - x.z; });
    addCellField(m, "c", [](const Vec3d& x) { return std::sin(x.x) + x.z; });
    ScalarField v;
    v.name = "v";
    v.association = FieldAssociation::Point;
    v.components = 3;
    for (std::size_t i = 0; i < m.points.size() * 3; ++i) v.values.push_back(double(i % 101) * 0.25);
    m.fields.push_back(std::move(v));
    test::shuffleTets(m, seed);
    std::mt19937 rng(seed + 1);
    for (auto& t : m.tets)
        if (rng() % 7 == 0) std::swap(t[0], t[1]);
    auto addPoint = [&](const Vec3d& p) {
        m.points.push_back(p);
        for (auto& f : m.fields)
            if (f.association == FieldAssociation::Point)
                for (int c = 0; c < f.components; ++c) f.values.push_back(0.5 * c);
        return Index(m.points.size() - 1);
    };
    addPoint({7, 7, 7});  // unused
    if (flat)
        for (int k = 0; k < 20; ++k) {
            const double z = 5 + k;
            const Index a = addPoint({0, 0, z}), b = addPoint({1, 0, z}), c = addPoint({0, 1, z}),
                        d = addPoint({1, 1, z});
            const std::size_t at = rng() % m.tets.size();
            m.tets.insert(m.tets.begin() + std::ptrdiff_t(at), Tet{a, b, c, d});
            for (auto& f : m.fields)
                if (f.association == FieldAssociation::Cell)
                    f.values.insert(f.values.begin() + std::ptrdiff_t(at), double(k));
        }
    return m;
}

// Bit for bit (a NaN equals itself).
template <typename T>
bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expectSameMesh(const TetMesh& a, const TetMesh& b, const std::string& what) {
    EXPECT_EQ(a.tets, b.tets) << what;
    EXPECT_TRUE(sameBytes(a.points, b.points)) << what;
    ASSERT_EQ(a.fields.size(), b.fields.size()) << what;
    for (std::size_t f = 0; f < a.fields.size(); ++f)
        EXPECT_TRUE(sameBytes(a.fields[f].values, b.fields[f].values))
            << what << ": " << a.fields[f].name;
}

void expectSameAsSeparate(const TetMesh& input, const ValidationOptions& vo,
                          const std::string& what) {
    TetMesh want = input;
    TetAdjacency wantAdj;
    const ValidationReport wr = validateMesh(want, vo, nullptr, &wantAdj);
    mortonOrder(want, &wantAdj, vo.threads);
    TetMesh got = input;
    TetAdjacency gotAdj;
    detail::ValidateAndOrderTimes times;
    const ValidationReport gr = detail::validateAndMortonOrder(got, vo, gotAdj, &times);
    expectSameMesh(got, want, what);
    EXPECT_EQ(gotAdj.across, wantAdj.across) << what;
    EXPECT_EQ(gotAdj.numFaces, wantAdj.numFaces) << what;
    EXPECT_EQ(gotAdj.numBoundaryFaces, wantAdj.numBoundaryFaces) << what;
    EXPECT_EQ(gr.invertedFixed, wr.invertedFixed) << what;
    EXPECT_EQ(gr.zeroVolume, wr.zeroVolume) << what;
    EXPECT_EQ(gr.zeroVolumeTets, wr.zeroVolumeTets) << what;
    EXPECT_EQ(gr.nonFinitePoints, wr.nonFinitePoints) << what;
    EXPECT_EQ(gr.nonFiniteValues, wr.nonFiniteValues) << what;
}

TEST(ValidateAndOrder, SameMeshAdjacencyAndReportAsValidationThenOrder) {
    for (int threads : {1, 2, 3}) {
        ValidationOptions vo;
        vo.threads = threads;
        // 16 x 17 x 18 cubes: 29376 tets (one radix block); 24 x 25 x 26: 93600 (the radix sort,
        // several blocks of the passes).
        expectSameAsSeparate(testGrid(16, 1, false), vo, "small " + std::to_string(threads));
        expectSameAsSeparate(testGrid(24, 2, true), vo, "flat " + std::to_string(threads));
        expectSameAsSeparate(test::cubeFive(), vo, "cube " + std::to_string(threads));
        expectSameAsSeparate(makeSingleTet(), vo, "tet " + std::to_string(threads));
    }
    const TetMesh m = testGrid(24, 3, true);
    TetMesh got = m;
    TetAdjacency adj;
    const ValidationReport r = detail::validateAndMortonOrder(got, {}, adj);
    EXPECT_GT(r.invertedFixed, 0u);
    EXPECT_EQ(r.zeroVolume, 20u);
    EXPECT_EQ(adj.across, buildAdjacency(got).across);
}

TEST(ValidateAndOrder, NonFinitePointsAllowedTakeTheFilesPath) {
    TetMesh m = testGrid(6, 4, false);
    m.points[5].y = std::nan("");
    ValidationOptions vo;
    vo.allowNonFinite = true;
    expectSameAsSeparate(m, vo, "non-finite");
}

// The message validateMesh gives, and the mesh validateAndMortonOrder leaves after its throw.
void expectSameError(const TetMesh& input, const ValidationOptions& vo, const std::string& what) {
    std::string want;
    try {
        TetMesh m = input;
        TetAdjacency adj;
        validateMesh(m, vo, nullptr, &adj);
    } catch (const ValueError& e) {
        want = e.what();
    }
    ASSERT_FALSE(want.empty()) << what << ": not an error";
    TetMesh got = input;
    TetAdjacency adj;
    try {
        detail::validateAndMortonOrder(got, vo, adj);
        ADD_FAILURE() << what << ": no error";
    } catch (const ValueError& e) {
        EXPECT_EQ(std::string(e.what()), want) << what;
    }
    expectSameMesh(got, input, what);
}

TEST(ValidateAndOrder, BadMeshesGiveValidationsMessageAndStayAsTheyWere) {
    const TetMesh base = testGrid(24, 5, true);
    for (int threads : {1, 2}) {
        ValidationOptions vo;
        vo.name = "grid.vtu";
        vo.threads = threads;
        {
            TetMesh m = base;  // two duplicates, the second pair lower
            m.tets.push_back(m.tets[70000]);
            m.tets.push_back({m.tets[900][1], m.tets[900][0], m.tets[900][2], m.tets[900][3]});
            for (auto& f : m.fields)
                if (f.association == FieldAssociation::Cell) f.values.resize(m.tets.size(), 1.0);
            expectSameError(m, vo, "duplicates");
        }
        {
            TetMesh m = base;  // a face of three tets
            const Tet t = m.tets[1234];
            m.points.push_back({9, 9, 9});
            for (auto& f : m.fields)
                if (f.association == FieldAssociation::Point)
                    f.values.resize(m.points.size() * std::size_t(f.components), 2.0);
            m.tets.push_back({t[0], t[1], t[2], Index(m.points.size() - 1)});
            for (auto& f : m.fields)
                if (f.association == FieldAssociation::Cell) f.values.resize(m.tets.size(), 1.0);
            expectSameError(m, vo, "shared face");
        }
        {
            TetMesh m = base;
            m.tets[4321][2] = Index(m.points.size());
            expectSameError(m, vo, "out of range");
        }
        {
            TetMesh m = base;
            m.tets[4321][2] = m.tets[4321][0];
            expectSameError(m, vo, "repeated vertex");
        }
        {
            TetMesh m = base;
            m.points[17].z = std::nan("");
            expectSameError(m, vo, "non-finite");
        }
        {
            ValidationOptions strict = vo;
            strict.fixOrientation = false;
            expectSameError(base, strict, "inverted");
        }
        expectSameError(test::threeTetsOnOneFace(), vo, "three tets");
    }
}

}  // namespace
}  // namespace tetcast
