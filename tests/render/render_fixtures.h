#pragma once
// What the renderer suites build their images from: the settings of a small image, and the
// linear field whose exact image is known along any chord.
#include <string>
#include <utility>

#include <support/transfer_functions.h>
#include <tetcast/render/renderer.h>

namespace tetcast::reftest {

/// A w x h image of `field` through `tf` from `cam`, every other option at its default.
inline RenderSettings imageSettings(const Camera& cam, int w, int h, const std::string& field,
                                    TransferFunction tf = test::threeStopTf()) {
    RenderSettings s;
    s.camera = cam;
    s.width = w;
    s.height = h;
    s.field = field;
    s.transferFunction = std::move(tf);
    return s;
}

/// Calls f(i, j, origin, unit direction) for the ray of every pixel (i, j) of `s`.
template <typename F>
void forEachPixelRay(const RenderSettings& s, F&& f) {
    const CameraFrame cam(s.camera, s.width, s.height);
    for (int j = 0; j < s.height; ++j)
        for (int i = 0; i < s.width; ++i)
            f(i, j, cam.origin(cam.screenX(i), cam.screenY(j)),
              normalize(cam.rawDirection(cam.screenX(i), cam.screenY(j))));
}

/// A globally linear field: exact on any tet grid, its integral along a chord in closed form.
inline double linearField(const Vec3d& p) {
    return 0.15 + 0.3 * p.x + 0.45 * p.y + 0.1 * p.z;
}

}  // namespace tetcast::reftest
