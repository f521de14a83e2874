#pragma once
// Helpers shared by the tet tests.
#include <algorithm>
#include <cstdint>
#include <random>

#include <tetcast/tet/generators.h>
#include <tetcast/tet/tet_mesh.h>
#include <tetcast/tet/topology.h>

namespace tetcast::test {

/// The five-tet split of the unit cube.
inline TetMesh cubeFive() {
    return makeBoxGrid(1, 1, 1, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five);
}
/// The six-tet (Kuhn) split of the unit cube.
inline TetMesh cubeSix() {
    return makeBoxGrid(1, 1, 1, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
}

/// The unit tet and two more tets on its face (0, 1, 2), one on each side: three tets share it.
inline TetMesh threeTetsOnOneFace() {
    TetMesh m = makeSingleTet();
    m.points.push_back({0, 0, -1});
    m.points.push_back({0.2, 0.2, 2});
    m.tets.push_back({0, 2, 1, 4});
    m.tets.push_back({0, 1, 2, 5});
    return m;
}

/// Shuffles the tets and rotates each tet's corners (orientation kept: an even permutation).
inline void shuffleTets(TetMesh& m, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::shuffle(m.tets.begin(), m.tets.end(), rng);
    for (auto& t : m.tets) {
        // (0 1 2) cycles are even permutations.
        const int r = int(rng() % 3);
        for (int i = 0; i < r; ++i) t = {t[1], t[2], t[0], t[3]};
    }
}

/// Number of unique faces of an nx*ny*nz box grid split into `perCube` tets per cube.
inline std::int64_t boxFaces(std::int64_t nx, std::int64_t ny, std::int64_t nz, int perCube) {
    const std::int64_t boundary = 4 * (nx * ny + ny * nz + nx * nz);
    return (4 * perCube * nx * ny * nz + boundary) / 2;
}

}  // namespace tetcast::test
