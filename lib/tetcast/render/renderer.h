#pragma once
/// @file renderer.h
/// @brief Renderer: ray casting of a TetMesh (docs/render-model.md sections 1-4), with the
/// traversal methods of Bunyk (full VDFI) and of Kim 2017 (per-thread hashed VDFI buffers, group
/// traversal).
///
/// @code
///   tetcast::TetAdjacency adj;
///   tetcast::validateMesh(mesh, options, nullptr, &adj);  // errors name the file's elements
///   tetcast::mortonOrder(mesh, &adj);                      // locality for the walk
///   tetcast::Renderer r(mesh, std::move(adj));            // built once, 17 bytes a tet
///   tetcast::RenderStats stats;
///   tetcast::Image img = r.render(settings, &stats);
/// @endcode
/// prepareMesh (prepare_mesh.h) does the first three steps in one call.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include <tetcast/render/camera.h>
#include <tetcast/render/fragment.h>
#include <tetcast/render/image.h>
#include <tetcast/render/scene.h>
#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/tet_mesh.h>
#include <tetcast/tet/topology.h>

namespace tetcast {

/// Everything one frame needs besides the mesh.
struct RenderSettings {
    Camera camera;
    int width = 512, height = 512;
    std::string field;
    TransferFunction transferFunction;
    double termination = 0.0;
    RenderOptions options;
    /// Polled between tiles; returning true aborts the render with InterruptedError.
    std::function<bool()> interrupted;
    /// When set, deals the frame's tiles instead of the threads splitting them: each thread
    /// calls takeTiles(numTiles, begin, end) for its next range of tile indices (row-major,
    /// tiles of RenderStats::tile pixels) until it returns false. Tiles never dealt stay 0 in
    /// the image; a dealt tile's pixels are those of a normal render, bit for bit. For sharing
    /// one frame's tiles among processes (image-space distribution). Called concurrently.
    std::function<bool(std::int64_t numTiles, std::int64_t& begin, std::int64_t& end)> takeTiles;
    /// Called after each tile with the fraction of tiles done, from the worker threads.
    std::function<void(double)> progress;

    /// Settings of frame index k of a scene.
    static RenderSettings fromScene(const Scene& scene, int k = 0);
};

/// Statistics of one render (docs/render-model.md section 6 keys, plus more).
struct RenderStats {
    std::uint64_t rays = 0;
    std::uint64_t crossings = 0;
    std::uint64_t lostRays = 0;
    std::uint64_t nanPixels = 0;
    std::uint64_t degenerateExits = 0;  ///< exits chosen by the fallback rule
    std::uint64_t entries = 0;          ///< boundary entries (re-entries included)
    std::uint64_t insideStarts = 0;     ///< rays that started inside the mesh
    int threads = 0;
    std::string method;
    std::string integrator;
    std::string isa;  ///< the instruction-set level the kernels ran at (isaName)
    double setupSeconds = 0, castSeconds = 0;
    std::uint64_t vdfiBytes = 0, vdfiBytesFull = 0, viewBytes = 0;
    std::uint64_t peakRssBytes = 0;
    int bufferSlots = 0;
    int bufferWays = 0;
    int tile = 0;  ///< tile (group) edge used, pixels
    std::uint64_t bufferLookups = 0, bufferHits = 0;
    /// lanes: crossings taken in SIMD lanes; the others took group's step (and its buffer).
    std::uint64_t laneSteps = 0;
    /// Folded tets of the mesh (folds.h: overlapping a neighbour), the lowest ids listed. Every
    /// method renders the mesh as if cut along its folded faces (a ray leaves the mesh there and
    /// goes on from its next boundary entry).
    std::uint64_t foldedTets = 0;
    std::vector<Index> foldedTetIds;
    double hitRatio() const {
        return bufferLookups ? double(bufferHits) / double(bufferLookups) : 0.0;
    }

    nlohmann::json toJson() const;
};

class Renderer {
  public:
    /// Keeps a reference to the mesh, which must outlive the renderer (and not change). The
    /// topology is read here only: the renderer keeps its adjacency (16 bytes per tet).
    /// @throws ValueError if the mesh is empty or has more than walk::kMaxWalkTets tets.
    Renderer(const TetMesh& mesh, const Topology& topology);
    /// The same, freeing the topology once its adjacency is read (it is left empty).
    Renderer(const TetMesh& mesh, Topology&& topology);
    /// From the mesh's adjacency (validateMesh can give it), the lean way: the renderer keeps
    /// it and one byte per tet, and walks the mesh's own arrays in their order. Put the mesh in
    /// a space-filling order first (mortonOrder, which renumbers the adjacency along): an
    /// unordered mesh renders the same image, more slowly.
    Renderer(const TetMesh& mesh, TetAdjacency adjacency);
    /// What the caller knows of the tets' orientations.
    enum class Orientation {
        Unknown,      ///< the renderer finds each tet's sign (an exact test per tet)
        AllPositive,  ///< every tet has orient3dSign > 0 (validateMesh fixed the inverted ones
                      ///< and found no zero-volume tet nor non-finite point): no test per tet
    };
    /// The same, told the orientations (prepareMesh passes validation's verdict). A wrong
    /// AllPositive gives wrong images; meshes with coordinates beyond 1e100 are tested anyway.
    Renderer(const TetMesh& mesh, TetAdjacency adjacency, Orientation orientation);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    /// Renders one frame. @throws ValueError (missing field, bad settings), InterruptedError.
    Image render(const RenderSettings& settings, RenderStats* stats = nullptr);

    /// Fragment mode, for a mesh that is part of a grid (sort-last compositing, fragment.h):
    /// the same walk, but each run of each ray inside this mesh becomes a fragment instead of
    /// going into a pixel; runs that leave a ray unchanged are left out. Fragments come in tile
    /// order, each tile's in its rays' order: deterministic for any thread count. Early ray
    /// termination is off (a run cannot know the light in front of it), and the depth and
    /// crossings channels are not available. Composited (compositeFragments) with the other
    /// parts' fragments, they give render's image of the whole grid within rounding.
    /// @throws ValueError as render, or if an AOV is asked for or the image has 2^32 pixels or
    /// more.
    std::vector<Fragment> renderFragments(const RenderSettings& settings,
                                          RenderStats* stats = nullptr);

    /// Bytes of data the renderer holds beyond the mesh (adjacency, orientation bits, boundary
    /// list, and bunyk's face slots and full VDFI while it is the method).
    std::size_t memoryBytes() const;

  private:
    Image renderImpl(const RenderSettings& settings, RenderStats* stats,
                     std::vector<Fragment>* fragments);
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace tetcast
