#include <tetcast/render/prepare_mesh.h>

#include <chrono>
#include <utility>

#include <tetcast/core/error.h>
#include <tetcast/tet/detail/validate_and_order.h>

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
    // Errors name the file's elements, so the order comes after validation's checks of the tets;
    // the faces are matched in the new order (validate_and_order.h), which the renderer walks.
    auto t0 = std::chrono::steady_clock::now();
    if (options.reorder) {
        detail::ValidateAndOrderTimes times;
        p.validation = detail::validateAndMortonOrder(mesh, vo, p.adjacency, &times);
        const double all = secondsSince(t0);
        p.topologySeconds = times.faces;
        p.reorderSeconds = times.order;
        p.validateSeconds = all - times.faces - times.order;
    } else {
        p.validation = validateMesh(mesh, vo, nullptr, &p.adjacency);
        p.topologySeconds = p.validation.faceSeconds;
        p.validateSeconds = secondsSince(t0) - p.validation.faceSeconds;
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
