// The steps of `tetcast render SCENE` one by one, as cmd_render.cpp runs them: wall seconds,
// CPU seconds (all threads) and minor page faults of each, so a step's cost can be read on a
// loaded machine (CPU) and its fresh memory seen (faults).
//
//   bench_first_image SCENE.json OUT.exr [threads = scene's (0)] [fused: validation, Morton
//   order, then the faces matched on the ordered mesh (detail::validateAndMortonOrder), instead
//   of prepareMesh's validation on the file's order then the reorder]
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <string>

#include <tetcast/core/memory.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/render/renderer.h>
#include <tetcast/render/scene.h>
#include <tetcast/tet/detail/validate_and_order.h>
#include <tetcast/tet/mesh_reorder.h>
#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/validation.h>

namespace {

struct Mark {
    double wall, cpu, sys;
    long faults;
};

Mark now() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    const double cpu = double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
                       1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    const double sys = double(u.ru_stime.tv_sec) + 1e-6 * double(u.ru_stime.tv_usec);
    return {wall, cpu, sys, u.ru_minflt};
}

struct Phases {
    Mark last = now(), first = last;
    void step(const char* name) {
        const Mark m = now();
        std::printf("%-16s wall %7.3f s  cpu %7.3f s (sys %6.3f)  faults %8ld  peak RSS %5.0f MB\n",
                    name, m.wall - last.wall, m.cpu - last.cpu, m.sys - last.sys,
                    m.faults - last.faults, double(tetcast::peakRssBytes()) / 1e6);
        last = m;
    }
    void total() const {
        std::printf("%-16s wall %7.3f s  cpu %7.3f s (sys %6.3f)  faults %8ld  peak RSS %.0f MB\n",
                    "total", last.wall - first.wall, last.cpu - first.cpu, last.sys - first.sys,
                    last.faults - first.faults, double(tetcast::peakRssBytes()) / 1e6);
    }
};

}  // namespace

int main(int argc, char** argv) {
    using namespace tetcast;
    if (argc < 3) {
        std::fprintf(stderr, "usage: bench_first_image SCENE.json OUT.exr [threads] [fused]\n");
        return 2;
    }
    reuseFreedMemory();
    try {
        Scene scene = loadScene(argv[1]);
        if (argc > 3 && std::stoi(argv[3]) > 0) scene.render.threads = std::stoi(argv[3]);
        const bool fused = argc > 4 && std::string(argv[4]) == "fused";
        const int threads = scene.render.threads;
        Phases ph;
        TetMesh mesh = readMesh(scene.meshPath(scene.firstFrame));
        ph.step("read");
        ValidationOptions vo;
        vo.name = scene.meshPath(scene.firstFrame);
        vo.threads = threads;
        TetAdjacency adjacency;
        ValidationReport report;
        if (!fused) {  // as prepareMesh: validation on the file's order, then the reorder
            report = validateMesh(mesh, vo, nullptr, &adjacency);
            ph.step("validate+topo");
            std::printf("  (faces %.3f s wall)\n", report.faceSeconds);
            mortonOrder(mesh, &adjacency, threads);
            ph.step("reorder");
        } else {  // the faces matched in Morton order (validate_and_order.h)
            detail::ValidateAndOrderTimes times;
            report = detail::validateAndMortonOrder(mesh, vo, adjacency, &times);
            ph.step("validate+order");
            std::printf("  (order %.3f s, faces %.3f s wall)\n", times.order, times.faces);
        }
        const bool positive = report.zeroVolume == 0 && report.nonFinitePoints == 0;
        Renderer renderer(mesh, std::move(adjacency),
                          positive ? Renderer::Orientation::AllPositive
                                   : Renderer::Orientation::Unknown);  // as prepareMesh
        ph.step("renderer build");
        RenderStats stats;
        const Image img = renderer.render(RenderSettings::fromScene(scene, 0), &stats);
        ph.step("render");
        writeExr(argv[2], img);
        ph.step("write");
        ph.total();
        std::printf("%zu tets, %llu crossings\n", mesh.tets.size(),
                    (unsigned long long)stats.crossings);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_first_image: %s\n", e.what());
        return 1;
    }
    return 0;
}
