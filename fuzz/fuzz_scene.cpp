/// @file fuzz_scene.cpp
/// @brief Scene JSON (render's input): the strict parser, the scene's ranges and cameras,
/// then what render computes from a scene before it reads a mesh (the frame memory estimate,
/// each frame's camera and mesh path, the render settings).
#include <tetcast/render/renderer.h>
#include <tetcast/render/scene.h>
#include <tetcast/render/scene_limits.h>

#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace tetcast;
    fuzz::expectTypedErrors([&] {
        const Scene s = parseScene(fuzz::bytes(data, size), "fuzz.json", "/fuzz");
        checkFrameMemory(s, std::uint64_t(2048) << 20);
        const int n = s.frameCount();
        if (n < 1) fuzz::invariantBroken("fuzz.json: a scene of " + std::to_string(n) + " frames");
        for (int k : {0, n / 2, n - 1}) {
            const RenderSettings settings = RenderSettings::fromScene(s, k);
            checkCamera(settings.camera, "fuzz.json", "frame " + std::to_string(k));
            (void)s.meshPath(s.firstFrame + k);
        }
    });
    return 0;
}
