#include <tetcast/render/scene_limits.h>

#include <cmath>

#include <sys/resource.h>
#include <unistd.h>

#include <tetcast/core/error.h>
#include <tetcast/render/scene.h>

namespace tetcast {

void checkCamera(const Camera& c, const std::string& source, const std::string& where) {
    auto bad = [&](const std::string& what) {
        fail<ValueError>(source.empty() ? std::string("scene") : source, ": ", where, ": ", what);
    };
    for (const Vec3d* p : {&c.eye, &c.target})
        for (int k = 0; k < 3; ++k)
            if (!(std::fabs((*p)[k]) <= kMaxSceneCoordinate))
                bad("eye and target coordinates must be finite and at most 1e12 in magnitude");
    if (c.orthographic && !(c.orthoHeight <= kMaxSceneCoordinate))
        bad("ortho_height must be at most 1e12");
    if (!c.orthographic && !(c.fovY >= 1e-6))
        bad("fov_y must be in (0, 180) degrees (at least 1e-6)");
    try {
        (void)CameraFrame(c, 1, 1);
    } catch (const ValueError& e) {
        std::string what = e.what();
        const std::string prefix = "camera: ";
        if (what.rfind(prefix, 0) == 0) what = what.substr(prefix.size());
        bad(what);
    }
}

std::uint64_t estimateFrameBytes(const Scene& s) {
    const std::uint64_t pixels = std::uint64_t(s.width) * std::uint64_t(s.height);
    // RGBA floats, the extra channels, and as much again for the EXR writer's frame buffer
    // (and the PNG preview, smaller).
    const std::uint64_t channels =
        4 + (s.render.aovDepth ? 1 : 0) + (s.render.aovCrossings ? 1 : 0);
    return pixels * channels * sizeof(float) * 2;
}

std::uint64_t physicalMemoryBytes() {
    const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
    std::uint64_t bytes = pages > 0 && size > 0 ? std::uint64_t(pages) * std::uint64_t(size) : 0;
    // An address-space limit (ulimit -v, prlimit --as) is the machine this process has.
    struct rlimit rl {};
    if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY &&
        (bytes == 0 || std::uint64_t(rl.rlim_cur) < bytes))
        bytes = std::uint64_t(rl.rlim_cur);
    return bytes;
}

void checkFrameMemory(const Scene& s, std::uint64_t limitBytes) {
    if (limitBytes == 0) limitBytes = physicalMemoryBytes();
    if (limitBytes == 0) return;
    const std::uint64_t need = estimateFrameBytes(s);
    if (need > limitBytes)
        fail<ValueError>(s.sourcePath.empty() ? std::string("scene") : s.sourcePath, ": image ",
                         s.width, "x", s.height, " needs about ", need >> 20,
                         " MiB for its buffers, more than the machine's ", limitBytes >> 20,
                         " MiB");
}

}  // namespace tetcast
