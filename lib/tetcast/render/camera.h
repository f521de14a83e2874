#pragma once
/// @file camera.h
/// @brief Pinhole (perspective) and orthographic cameras, docs/render-model.md section 1.
#include <tetcast/core/vec3.h>

namespace tetcast {

struct Camera {
    Vec3d eye{0, 0, 5};
    Vec3d target{0, 0, 0};
    Vec3d up{0, 1, 0};
    bool orthographic = false;
    double fovY = 30.0;        ///< degrees, vertical (perspective)
    double orthoHeight = 2.0;  ///< world units (orthographic)
};

/// The orthonormal frame and per-pixel ray generation of a camera for a W x H image.
/// A ray of pixel (i, j) is origin(i, j) + s * direction(i, j) with |direction| = 1 and
/// screen coordinates X(i), Y(j): perspective rays go along f + X r + Y u from the eye,
/// orthographic ones along f from eye + X r + Y u.
struct CameraFrame {
    Vec3d eye, f, r, u;
    bool orthographic = false;
    double halfW = 1, halfH = 1;  ///< screen half-extent (tan or world units)
    int width = 1, height = 1;

    /// @throws ValueError for a degenerate camera (eye == target, up parallel to view,
    /// fov outside (0, 180), non-positive ortho height, non-positive image size).
    CameraFrame(const Camera& cam, int width, int height);

    double screenX(int i) const { return (2.0 * (i + 0.5) / width - 1.0) * halfW; }
    double screenY(int j) const { return (1.0 - 2.0 * (j + 0.5) / height) * halfH; }
    /// Continuous pixel coordinate of a screen coordinate (inverse of screenX/Y).
    double pixelX(double X) const { return ((X / halfW) + 1.0) * 0.5 * width - 0.5; }
    double pixelY(double Y) const { return (1.0 - (Y / halfH)) * 0.5 * height - 0.5; }

    Vec3d origin(double X, double Y) const { return orthographic ? eye + r * X + u * Y : eye; }
    /// Unnormalised direction f + X r + Y u (perspective) or f (orthographic).
    Vec3d rawDirection(double X, double Y) const { return orthographic ? f : f + r * X + u * Y; }
};

}  // namespace tetcast
