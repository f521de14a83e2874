// findFoldsByOrientation (signs and corner order, no geometry) against findFolds (two exact
// tests per interior face) on seeded random meshes with flipped, flat and folded tets.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include <tetcast/tet/folds.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {
namespace {

// A box grid whose interior vertices move by half-integer multiples of the spacing (so many
// tets come out exactly flat, some inverted: folds), with an odd corner swap in some tets
// (harmless flips, negative signs).
TetMesh randomTangledGrid(std::uint32_t seed, CubeSplit split) {
    constexpr int n = 6;
    TetMesh m =
        makeBoxGrid(n, n - 1, n - 2, {0, 0, 0}, {double(n), double(n - 1), double(n - 2)}, split);
    std::mt19937 rng(seed);
    auto step = [&] { return 0.5 * double(int(rng() % 5) - 2); };  // -1, -0.5, 0, 0.5, 1
    for (Vec3d& p : m.points) {
        const bool interior =
            p.x > 0 && p.y > 0 && p.z > 0 && p.x < n && p.y < n - 1 && p.z < n - 2;
        if (interior && rng() % 3 == 0) p += Vec3d{step(), step(), step()};
    }
    for (Tet& t : m.tets)
        if (rng() % 4 == 0) std::swap(t[1], t[2]);
    return m;
}

TEST(Folds, ByOrientationEqualsExactTestsOnRandomMeshes) {
    std::size_t folded = 0, flat = 0, negative = 0;
    for (std::uint32_t seed = 1; seed <= 12; ++seed) {
        const TetMesh m = randomTangledGrid(seed, seed % 2 ? CubeSplit::Six : CubeSplit::Five);
        const TetAdjacency adj = buildAdjacency(m, 1);
        std::vector<std::uint8_t> orientation(m.tets.size());
        for (std::size_t t = 0; t < m.tets.size(); ++t) {
            const Tet& q = m.tets[t];
            const int s = orient3dSign(m.points[std::size_t(q[0])], m.points[std::size_t(q[1])],
                                       m.points[std::size_t(q[2])], m.points[std::size_t(q[3])]);
            flat += s == 0;
            negative += s < 0;
            orientation[t] = tetOrientationBits(q, s);
        }
        for (int threads : {1, 2}) {
            std::vector<std::uint8_t> exactBits, fastBits;
            const FoldReport exact = findFolds(m, adj, threads, &exactBits);
            const FoldReport fast =
                findFoldsByOrientation(adj, orientation.data(), threads, &fastBits);
            EXPECT_EQ(fast.foldedFaces, exact.foldedFaces) << "seed " << seed;
            EXPECT_EQ(fast.foldedTets, exact.foldedTets) << "seed " << seed;
            EXPECT_EQ(fast.foldedTetIds, exact.foldedTetIds) << "seed " << seed;
            EXPECT_EQ(fastBits, exactBits) << "seed " << seed;
            EXPECT_EQ(exactBits.empty(), exact.foldedFaces == 0);
            if (threads == 1) folded += exact.foldedFaces;
        }
    }
    // The meshes hold every case the fast path decides without geometry.
    EXPECT_GT(folded, 20u);
    EXPECT_GT(flat, 20u);
    EXPECT_GT(negative, 100u);
}

TEST(Folds, OrientationBitsOfAFlippedTetAreTheComplement) {
    const Tet t = {3, 9, 4, 7};
    const std::uint8_t pos = tetOrientationBits(t, 1), neg = tetOrientationBits(t, -1);
    EXPECT_EQ(std::uint8_t(pos ^ neg), 0xFu);
    EXPECT_EQ(tetOrientationBits(t, 0), std::uint8_t(pos | kFoldFlatTet));
    // Swapping two corners flips the sign and keeps each face's outward order.
    const Tet s = {9, 3, 4, 7};
    const std::uint8_t swapped = tetOrientationBits(s, -1);
    // Faces 0 and 1 trade places (they are opposite corners 0 and 1).
    EXPECT_EQ((swapped >> 0) & 1u, (pos >> 1) & 1u);
    EXPECT_EQ((swapped >> 1) & 1u, (pos >> 0) & 1u);
    EXPECT_EQ((swapped >> 2) & 1u, (pos >> 2) & 1u);
    EXPECT_EQ((swapped >> 3) & 1u, (pos >> 3) & 1u);
}

}  // namespace
}  // namespace tetcast
