#pragma once
/// @file scene.h
/// @brief The scene file (render-model.md sections 5 and 7): mesh, field, camera(s), image,
/// transfer function, termination, and tetcast's own "render" options.
#include <optional>
#include <string>
#include <vector>

#include <tetcast/render/camera.h>
#include <tetcast/render/integrator.h>
#include <tetcast/render/transfer_function.h>

namespace tetcast {

enum class TraversalMethod {
    Bunyk,  ///< full VDFI: one record per face, computed lazily per view
    Vf,     ///< per-thread hashed buffer, depth hash (Z-hash), ray by ray
    Index,  ///< per-thread hashed buffer, index hash, ray by ray
    Group,  ///< index hash + group traversal of a pixel tile
    /// The default: group traversal with eight rays of a tile in the lanes of AVX2 registers:
    /// edge tests on the fly (the three edges to the corner opposite the entry face) against
    /// the view's per-vertex screen projections, no VDFI; a lane whose signs are too close to
    /// call (or that enters, leaves or meets a flat tet) takes group's step. Exact like group,
    /// not the same bits.
    Lanes,
};
TraversalMethod parseMethod(const std::string& text);  ///< @throws ValueError
const char* methodName(TraversalMethod m);

/// Tetcast's own options, under "render" in the scene.
struct RenderOptions {
    TraversalMethod method = TraversalMethod::Lanes;
    int slots = 32;  ///< VDFI buffer slots per thread (1..1024)
    /// Slots per set of the buffer (LRU within a set); 1 = direct-mapped, as in the paper.
    /// 16 by measurement: at 32 slots on d1 (3.77M tets) at 1024^2 the hit ratio is 0.902
    /// against 0.889 with 4 ways and 0.898 with 8, at the same render time (bench/paper).
    int ways = 16;
    /// Group traversal tests first the face the last ray through a tet left by (rule 6 of
    /// tet_walk.cpp): a third fewer lookups on d1 at 1024^2. Off: the paper's lookup stream,
    /// for its hit-ratio figures. Never changes the image.
    bool exitHints = true;
    /// Tile (group) edge in pixels; 0 = auto: the power of two (4..16) nearest to a typical
    /// tet edge's size on screen, so that the rays of a tile share tets (Renderer::autoTile);
    /// 8 for lanes (where its SIMD steps are compiled), which keeps no buffer to share.
    int tile = 0;
    int threads = 0;  ///< 0 = all cores
    IntegratorSpec integrator;
    bool aovDepth =
        false;  ///< extra channel "Z": distance where alpha first reaches depthThreshold
    double depthThreshold = 0.5;
    bool aovCrossings = false;  ///< extra channel "crossings": tets crossed by the ray
};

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
