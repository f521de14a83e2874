// The install test's consumer: includes every installed header (all_tetcast_headers.h), then
// prepares and renders a box grid through the installed API and prints a hash of the image's
// bits, the level the kernels ran at and the EXR header's method. Exits 1 on a render that
// lost rays or crossed nothing.
#include <cinttypes>
#include <cstdio>
#include <cstring>

#include "all_tetcast_headers.h"

int main() {
    using namespace tetcast;
    TetMesh mesh = makeBoxGrid(6, 6, 6, {-1, -1, -1}, {1, 1, 1}, CubeSplit::Six);
    addPointField(mesh, "f", [](const Vec3d& p) { return 0.5 + 0.4 * p.x * p.y + 0.1 * p.z; });
    PrepareOptions po;
    po.name = "box";
    const PreparedMesh prepared = prepareMesh(mesh, po);
    RenderSettings s;
    s.camera.eye = {2.5, -3.0, 2.0};
    s.camera.target = {0, 0, 0};
    s.camera.up = {0, 0, 1};
    s.camera.fovY = 35;
    s.width = s.height = 64;
    s.field = "f";
    s.transferFunction =
        TransferFunction({0.0, 1.0}, {TfSample{0.1, 0.3, 1.0, 1.5}, TfSample{1.0, 0.5, 0.1, 3.0}});
    RenderStats st;
    const Image img = prepared.renderer->render(s, &st);
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the float bits
    for (float v : img.rgba) {
        std::uint32_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        for (int k = 0; k < 4; ++k) h = (h ^ ((bits >> (8 * k)) & 0xffu)) * 1099511628211ull;
    }
    auto attributes = exrAttributes(s, st);
    std::printf("image %016" PRIx64 ", %" PRIu64 " crossings, isa %s, method %s\n", h, st.crossings,
                attributes["tetcast:isa"].c_str(), attributes["tetcast:method"].c_str());
    const bool ok = st.lostRays == 0 && st.crossings > 0;
    std::printf("%s\n", ok ? "consumer ok" : "consumer WRONG");
    return ok ? 0 : 1;
}
