#include <tetcast/render/camera.h>

#include <cmath>

#include <tetcast/core/error.h>

namespace tetcast {

CameraFrame::CameraFrame(const Camera& cam, int w, int h)
    : eye(cam.eye), orthographic(cam.orthographic), width(w), height(h) {
    if (w <= 0 || h <= 0) fail<ValueError>("camera: image size ", w, "x", h, " is empty");
    if (!isFinite(cam.eye) || !isFinite(cam.target) || !isFinite(cam.up))
        fail<ValueError>("camera: eye, target and up must be finite");
    const Vec3d view = cam.target - cam.eye;
    if (length(view) == 0.0) fail<ValueError>("camera: eye and target coincide");
    f = normalize(view);
    const Vec3d side = cross(f, cam.up);
    if (length(side) <= 1e-12 * length(cam.up))
        fail<ValueError>("camera: up vector is parallel to the view direction (or zero)");
    r = normalize(side);
    u = cross(r, f);
    const double aspect = double(w) / double(h);
    if (orthographic) {
        if (!(cam.orthoHeight > 0) || !std::isfinite(cam.orthoHeight))
            fail<ValueError>("camera: ortho_height must be > 0, got ", cam.orthoHeight);
        halfH = cam.orthoHeight / 2;
    } else {
        if (!(cam.fovY > 0 && cam.fovY < 180))
            fail<ValueError>("camera: fov_y must be in (0, 180) degrees, got ", cam.fovY);
        halfH = std::tan(cam.fovY * M_PI / 360.0);
    }
    halfW = halfH * aspect;
}

}  // namespace tetcast
