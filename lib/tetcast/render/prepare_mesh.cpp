#include <tetcast/render/prepare_mesh.h>

#include <chrono>
#include <utility>

#include <tetcast/core/error.h>
#include <tetcast/tet/mesh_reorder.h>

namespace tetcast {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

PreparedMesh prepareMesh(TetMesh& mesh, const PrepareOptions& options) {
    PreparedMesh p;
    ValidationOptions vo;
    vo.name = options.name;
    vo.threads = options.threads;
    // Errors name the file's elements, so the order comes after validation (and renumbers the
    // adjacency validation built); the renderer walks the mesh in that order.
    auto t0 = std::chrono::steady_clock::now();
    p.validation = validateMesh(mesh, vo, nullptr, &p.adjacency);
    const double checked = secondsSince(t0);
    p.topologySeconds = p.validation.faceSeconds;
    p.validateSeconds = checked - p.validation.faceSeconds;
    if (options.reorder) {
        t0 = std::chrono::steady_clock::now();
        mortonOrder(mesh, &p.adjacency, options.threads);
        p.reorderSeconds = secondsSince(t0);
    }
    if (!options.buildRenderer) return p;
    t0 = std::chrono::steady_clock::now();
    try {
        // Validation made every tet positive but the zero-volume ones (and those at a
        // non-finite point): without those the renderer needs no test per tet.
        const bool positive = p.validation.zeroVolume == 0 && p.validation.nonFinitePoints == 0;
        p.renderer = std::make_unique<Renderer>(
            mesh, std::move(p.adjacency),
            positive ? Renderer::Orientation::AllPositive : Renderer::Orientation::Unknown);
    } catch (const ValueError& e) {
        if (options.name.empty()) throw;
        fail<ValueError>(options.name, ": ", e.what());  // "the mesh has no tets" names the mesh
    }
    p.adjacency = TetAdjacency{};
    p.buildSeconds = secondsSince(t0);
    return p;
}

}  // namespace tetcast
