#pragma once
/// @file piece_grids.h
/// @brief The grids the partitioned-render suites (fragments, MPI pieces and image space, the
/// MPI tool) cut into pieces: a box and a strongly non-convex torus knot, each with a point
/// field "f" and a cell field "cell", and the suites' view settings.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <support/keep_tets.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/generators.h>

namespace tetcast::testdata {

/// A torus knot (p, q) = (2, 3) as the cells of an n x n x n/2 box grid within a tube around
/// it: strongly non-convex, most rays enter it several times.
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

/// voxelKnot(n) with its fields.
inline TetMesh fieldKnot(int n) {
    TetMesh knot = voxelKnot(n);
    addPointField(knot, "f", [](const Vec3d& q) { return 0.5 + 0.5 * std::sin(3 * q.x) * q.y; });
    addCellField(knot, "cell", [](const Vec3d& q) { return 0.5 + 0.4 * q.x; });
    return knot;
}

/// A 9 x 8 x 7 box grid over [-1, 1]^2 x [-0.6, 0.6] with its fields.
inline TetMesh fieldBox() {
    TetMesh box = makeBoxGrid(9, 8, 7, {-1, -1, -0.6}, {1, 1, 0.6});
    addPointField(box, "f", [](const Vec3d& q) { return 0.5 + 0.4 * std::sin(2 * q.x) * q.y; });
    addCellField(box, "cell", [](const Vec3d& q) { return 0.5 + 0.3 * q.z; });
    return box;
}

/// The partitioned-render suites' view of `field`: a width x height image and a dense
/// three-stop transfer function (extinction 2 to 5).
inline RenderSettings pieceGridSettings(const Camera& cam, const std::string& field, int width,
                                        int height) {
    RenderSettings s;
    s.camera = cam;
    s.width = width;
    s.height = height;
    s.field = field;
    s.transferFunction = TransferFunction(
        {0.0, 0.5, 1.0}, {{0.1, 0.2, 0.9, 2.0}, {0.9, 0.6, 0.2, 5.0}, {1.0, 1.0, 0.3, 3.0}});
    return s;
}

}  // namespace tetcast::testdata
