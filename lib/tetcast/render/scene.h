#pragma once
/// @file scene.h
/// @brief The scene file (docs/render-model.md sections 5 and 7): mesh, field, camera(s), image,
/// transfer function, termination, and tetcast's own "render" options (render_options.h).
#include <optional>
#include <string>
#include <vector>

#include <tetcast/render/camera.h>
#include <tetcast/render/render_options.h>
#include <tetcast/render/transfer_function.h>

namespace tetcast {

/// The frames of a sequence: explicit cameras, or an orbit.
struct Orbit {
    Vec3d center{0, 0, 0};
    double radius = 1;
    int count = 1;
    Vec3d up{0, 0, 1};
    double elevationDeg = 20;
    double fovY = 30;
    /// Camera of frame k (0-based). Azimuth 0 looks from +X' towards the centre, where X' is
    /// the component of world +X (or +Y if up is along X) orthogonal to up; azimuths grow
    /// counter-clockwise seen from the tip of up.
    Camera camera(int k) const;
};

struct Scene {
    std::string sourcePath;  ///< the scene file, for messages ("" if built in memory)
    std::string mesh;        ///< as written; may contain a '#' frame pattern
    std::string baseDir;     ///< directory the mesh path is relative to
    std::string field;
    std::optional<Camera> camera;
    int width = 512, height = 512;
    TransferFunction transferFunction;
    double termination = 0.0;
    RenderOptions render;
    std::vector<Camera> frames;  ///< empty: a single frame with `camera`
    std::optional<Orbit> orbit;
    int firstFrame = 1;

    /// Number of frames (1 for a still).
    int frameCount() const;
    /// Camera of frame index k (0-based). @throws ValueError if there is none.
    Camera frameCamera(int k) const;
    /// Mesh path of frame number `frame` (pattern applied), resolved against baseDir.
    std::string meshPath(int frame) const;
    /// Checks ranges (image size, slots, tile, termination). @throws ValueError
    void validate() const;
};

/// Parses a scene from JSON text. Unknown keys are errors. `sourceName` names the text in
/// messages, `baseDir` resolves the mesh path. @throws ValueError naming the key.
Scene parseScene(const std::string& jsonText, const std::string& sourceName,
                 const std::string& baseDir);
/// Loads a scene file. @throws IoError, ValueError
Scene loadScene(const std::string& path);

/// Replaces each run of '#' in `pattern` by `frame`, zero-padded to the run's width.
std::string applyFramePattern(const std::string& pattern, int frame);
/// True if `pattern` holds a '#'.
bool hasFramePattern(const std::string& pattern);

}  // namespace tetcast
