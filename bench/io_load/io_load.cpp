// Times readMesh on a ~3.8M-tet box grid (86^3 cubes, 6 tets each) written in several
// encodings, on 1 and on 2 threads (alternating, the file in the page cache): MB/s of the file
// and the per-pair ratio of the two. Usage: bench_io_load [cubes per side = 86]
// [scratch dir = /tmp] [runs = 5] [only the formats whose name contains this, e.g. zlib]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <tbb/global_control.h>

#include <tetcast/core/memory.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/tet/generators.h>

#include "support/bench_timing.h"

int main(int argc, char** argv) {
    using namespace tetcast;
    const int n = argc > 1 ? std::atoi(argv[1]) : 86;
    const std::string dir = argc > 2 ? argv[2] : "/tmp";
    const int runs = argc > 3 ? std::atoi(argv[3]) : 5;
    const std::string only = argc > 4 ? argv[4] : "";

    TetMesh mesh = makeBoxGrid(n, n, n, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    addPointField(mesh, "scalar", [](const Vec3d& p) { return p.x * p.y + p.z; });
    std::printf("mesh: %zu points, %zu tets, 1 point field\n", mesh.numPoints(), mesh.numTets());

    struct Case {
        const char* name;
        const char* file;
        MeshWriteOptions options;
    };
    MeshWriteOptions raw, zlib, legacy;
    raw.vtuEncoding = VtuEncoding::Appended;
    raw.compress = false;
    zlib.vtuEncoding = VtuEncoding::Appended;
    zlib.compress = true;
    legacy.legacyBinary = true;
    MeshWriteOptions inlineBase64;
    inlineBase64.vtuEncoding = VtuEncoding::Binary;
    inlineBase64.compress = false;
    const Case cases[] = {{"vtu appended raw", "bench_io_raw.vtu", raw},
                          {"vtu appended zlib", "bench_io_zlib.vtu", zlib},
                          {"vtu inline base64", "bench_io_base64.vtu", inlineBase64},
                          {"vtk legacy binary", "bench_io_legacy.vtk", legacy}};
    std::printf(
        "| format | MB | write s | read s, 1 thread | read s, 2 threads | CPU s, 2 threads "
        "| MB/s, 1 thread | MB/s, 2 threads | 2 threads / 1 (median of pairs) |\n");
    std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const Case& c : cases) {
        if (std::string(c.name).find(only) == std::string::npos) continue;
        const std::string path = dir + "/" + c.file;
        auto t0 = std::chrono::steady_clock::now();
        writeMesh(mesh, path, c.options);
        const double writeS = bench::secondsSince(t0);
        const double mb = double(std::filesystem::file_size(path)) / 1e6;
        std::vector<double> times[2], cpu, ratios;
        for (int r = 0; r < runs; ++r) {
            double pair[2] = {0, 0};
            for (int threads : {1, 2}) {
                tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                          std::size_t(threads));
                t0 = std::chrono::steady_clock::now();
                const double c0 = bench::processCpuSeconds();
                const TetMesh back = readMesh(path);
                pair[threads - 1] = bench::secondsSince(t0);
                times[threads - 1].push_back(pair[threads - 1]);
                if (threads == 2) cpu.push_back(bench::processCpuSeconds() - c0);
                if (back.numTets() != mesh.numTets() || back.points != mesh.points ||
                    back.tets != mesh.tets) {
                    std::fprintf(stderr, "%s: read back differs\n", c.name);
                    return 1;
                }
            }
            ratios.push_back(pair[0] / pair[1]);
        }
        for (auto& t : times) std::sort(t.begin(), t.end());
        std::sort(cpu.begin(), cpu.end());
        std::sort(ratios.begin(), ratios.end());
        const double t1 = times[0][times[0].size() / 2], t2 = times[1][times[1].size() / 2];
        std::printf("| %s | %.1f | %.3f | %.3f | %.3f | %.3f | %.0f | %.0f | %.2fx |\n", c.name, mb,
                    writeS, t1, t2, cpu[cpu.size() / 2], mb / t1, mb / t2,
                    ratios[ratios.size() / 2]);
        std::filesystem::remove(path);
    }
    std::printf("peak RSS %.0f MB\n", double(peakRssBytes()) / 1e6);
    return 0;
}
