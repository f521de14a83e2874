// Times readMesh on a ~3.8M-tet box grid (86^3 cubes, 6 tets each) written in several
// encodings. Usage: bench_io_load [cubes per side = 86] [scratch dir = /tmp] [runs = 5]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <sys/resource.h>

#include <tetcast/core/memory.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/tet/generators.h>

namespace {

double seconds(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// User + system CPU seconds of this process (all threads): on a loaded shared machine this
// is steadier than the wall clock.
double cpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace tetcast;
    const int n = argc > 1 ? std::atoi(argv[1]) : 86;
    const std::string dir = argc > 2 ? argv[2] : "/tmp";
    const int runs = argc > 3 ? std::atoi(argv[3]) : 5;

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
    const Case cases[] = {{"vtu appended raw", "bench_io_raw.vtu", raw},
                          {"vtu appended zlib", "bench_io_zlib.vtu", zlib},
                          {"vtk legacy binary", "bench_io_legacy.vtk", legacy}};
    std::printf("%-20s %8s %9s %9s %9s %9s %9s\n", "format", "MB", "write s", "read s", "read cpu",
                "MB/s", "Mtets/s");
    for (const Case& c : cases) {
        const std::string path = dir + "/" + c.file;
        auto t0 = std::chrono::steady_clock::now();
        writeMesh(mesh, path, c.options);
        const double writeS = seconds(t0);
        const double mb = double(std::filesystem::file_size(path)) / 1e6;
        std::vector<double> times, cpu;
        for (int r = 0; r < runs; ++r) {
            t0 = std::chrono::steady_clock::now();
            const double c0 = cpuSeconds();
            const TetMesh back = readMesh(path);
            times.push_back(seconds(t0));
            cpu.push_back(cpuSeconds() - c0);
            if (back.numTets() != mesh.numTets() || back.points != mesh.points ||
                back.tets != mesh.tets) {
                std::fprintf(stderr, "%s: read back differs\n", c.name);
                return 1;
            }
        }
        std::sort(times.begin(), times.end());
        std::sort(cpu.begin(), cpu.end());
        const double med = times[times.size() / 2];
        std::printf("%-20s %8.1f %9.3f %9.3f %9.3f %9.0f %9.2f\n", c.name, mb, writeS, med,
                    cpu[cpu.size() / 2], mb / med, double(mesh.numTets()) / med / 1e6);
        std::filesystem::remove(path);
    }
    std::printf("peak RSS %.0f MB\n", double(peakRssBytes()) / 1e6);
    return 0;
}
