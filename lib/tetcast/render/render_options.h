#pragma once
/// @file render_options.h
/// @brief Tetcast's own render options (the scene's "render" object): traversal method, VDFI
/// buffer, tile, threads, integrator, extra channels.
#include <string>

#include <tetcast/render/integrator.h>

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

}  // namespace tetcast
