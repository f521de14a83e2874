#pragma once
// An independent double-precision reference renderer for tests: no traversal. Each ray is
// clipped against every tet (plane tests in double), the intervals are merged along the ray,
// and the render model's integral (docs/render-model.md section 4) is evaluated on each linear
// piece by adaptive Gauss-Kronrod quadrature.
#include <array>
#include <vector>

#include <tetcast/render/renderer.h>

namespace tetcast::reftest {

struct RefInterval {
    double s0, s1;  // world distance along the unit ray direction, s0 <= s1
    double v0, v1;  // field at the ends (equal for cell data)
};

/// Pieces of the ray o + s dir (|dir| = 1, s >= 0) inside the mesh, in order, not overlapping.
std::vector<RefInterval> clipRay(const TetMesh& mesh, const ScalarField& field, const Vec3d& o,
                                 const Vec3d& dir);

/// (R, G, B, A) of the render model's integral over the intervals.
std::array<double, 4> integrateIntervals(const std::vector<RefInterval>& iv,
                                         const TransferFunction& tf);

/// The whole image.
Image referenceImage(const TetMesh& mesh, const RenderSettings& s);

/// Test cameras, shared by the renderer suites.
inline Camera perspective(Vec3d eye, Vec3d target, Vec3d up = {0, 0, 1}, double fov = 40) {
    Camera c;
    c.eye = eye;
    c.target = target;
    c.up = up;
    c.fovY = fov;
    return c;
}
inline Camera ortho(Vec3d eye, Vec3d target, double h, Vec3d up = {0, 1, 0}) {
    Camera c;
    c.eye = eye;
    c.target = target;
    c.up = up;
    c.orthographic = true;
    c.orthoHeight = h;
    return c;
}

/// Largest |a - b| over all channels and pixels (optionally skipping a pixel mask).
double maxAbsDiff(const Image& a, const Image& b, const std::vector<bool>* skip = nullptr);

}  // namespace tetcast::reftest
