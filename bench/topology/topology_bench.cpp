// bench_topology: tets per second of buildTopology and bytes per tet, on Kuhn box grids of
// about 50K, 500K, 4M and 40M tets, with 1 and 2 threads; median of several runs; peak RSS.
// Prints a markdown table. Usage: bench_topology [max_tets] (default 40000000).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include <tetcast/core/memory.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/topology.h>

namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double mib(double bytes) {
    return bytes / (1024.0 * 1024.0);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace tetcast;
    using Clock = std::chrono::steady_clock;
    const double maxTets = argc > 1 ? std::atof(argv[1]) : 4.0e7;
    struct Size {
        int n;     // cubes per axis (6 tets each)
        int runs;  // timed runs per thread count
    };
    const Size sizes[] = {{20, 9}, {44, 7}, {87, 5}, {188, 3}};
    // CPU seconds (all threads) beside the wall time: on a shared machine the wall time
    // includes waiting for a core.
    std::printf(
        "| tets | vertices | threads | median s | median CPU s | runs | Mtets/s | "
        "topology B/tet | faces | peak RSS MiB |\n");
    std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const Size& s : sizes) {
        if (6.0 * s.n * s.n * s.n > maxTets) break;
        const TetMesh mesh = makeBoxGrid(s.n, s.n, s.n, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
        for (int threads : {1, 2}) {
            std::vector<double> times, cpuTimes;
            std::size_t faces = 0, bytes = 0;
            for (int r = 0; r < s.runs; ++r) {
                const auto t0 = Clock::now();
                const std::clock_t c0 = std::clock();
                Topology topo = buildTopology(mesh, threads);
                const std::clock_t c1 = std::clock();
                const auto t1 = Clock::now();
                times.push_back(std::chrono::duration<double>(t1 - t0).count());
                cpuTimes.push_back(double(c1 - c0) / CLOCKS_PER_SEC);
                faces = topo.numFaces();
                bytes = topo.memoryBytes();
            }
            const double med = median(times);
            const double nt = double(mesh.numTets());
            std::printf("| %zu | %zu | %d | %.4f | %.4f | %d | %.1f | %.1f | %zu | %.0f |\n",
                        mesh.numTets(), mesh.numPoints(), threads, med, median(cpuTimes), s.runs,
                        nt / med / 1e6, double(bytes) / nt, faces, mib(double(peakRssBytes())));
            std::fflush(stdout);
        }
    }
    return 0;
}
