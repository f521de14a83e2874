#pragma once
// A strongly non-convex test grid: the cells of a box grid within a tube around a torus knot.
#include <algorithm>
#include <cmath>
#include <vector>

#include <support/keep_tets.h>
#include <tetcast/tet/generators.h>

namespace tetcast::testdata {

// A torus knot (p, q) = (2, 3) as the cells of a box grid within a tube around it: strongly
// non-convex, most rays enter it several times.
inline TetMesh voxelKnot(int n) {
    TetMesh g = makeBoxGrid(n, n, n / 2, {-1.4, -1.4, -0.7}, {1.4, 1.4, 0.7});
    std::vector<Vec3d> curve;
    for (int i = 0; i < 600; ++i) {
        const double s = 2 * M_PI * i / 600, r = 0.85 + 0.35 * std::cos(3 * s);
        curve.push_back({r * std::cos(2 * s), r * std::sin(2 * s), 0.35 * std::sin(3 * s)});
    }
    return test::keepTets(g, [&](std::size_t, const Vec3d& c) {
        double d = 1e300;
        for (const Vec3d& p : curve) d = std::min(d, length(c - p));
        return d <= 0.27;
    });
}

}  // namespace tetcast::testdata
