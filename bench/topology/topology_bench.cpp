// bench_topology: tets per second of validateMesh with the adjacency (what `tetcast render`
// runs), of buildAdjacency alone and of buildTopology, with 1 and 2 threads, on Kuhn box grids
// of about 50K, 500K, 4M and 40M tets; median of several runs; bytes per tet of the result and
// the peak resident memory of a validation beyond the mesh (the kernel's high-water mark, reset
// through /proc/self/clear_refs before it). Prints a markdown table.
// Usage: bench_topology [max_tets (default 40000000)] [min_tets (default 0)] [runs (default:
// 9, 7, 5, 3 by size)] [topology: 1 (default) or 0 to skip buildTopology] [order: file (default)
// or morton: the grid in Morton order first, as prepareMesh matches it].
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

#include <tetcast/core/memory.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_reorder.h>
#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>

#include "support/bench_timing.h"

namespace {

// Resets the peak RSS to the current RSS (Linux 4.0+); false where it cannot.
bool resetPeakRss() {
    std::ofstream f("/proc/self/clear_refs");
    f << "5";
    return bool(f.flush());
}

}  // namespace

int main(int argc, char** argv) {
    using namespace tetcast;
    using Clock = std::chrono::steady_clock;
    reuseFreedMemory();  // as the tetcast tool does
    const double maxTets = argc > 1 ? std::atof(argv[1]) : 4.0e7;
    const double minTets = argc > 2 ? std::atof(argv[2]) : 0.0;
    const int runsOverride = argc > 3 ? std::atoi(argv[3]) : 0;
    const bool withTopology = argc > 4 ? std::atoi(argv[4]) != 0 : true;
    const bool morton = argc > 5 && std::string(argv[5]) == "morton";
    struct Size {
        int n;     // cubes per axis (6 tets each)
        int runs;  // timed runs per thread count
    };
    const Size sizes[] = {{20, 9}, {44, 7}, {87, 5}, {188, 3}};
    // CPU seconds (all threads) beside the wall time: on a shared machine the wall time
    // includes waiting for a core.
    std::printf(
        "| tets | threads | validate+adjacency s | CPU s | Mtets/s | adjacency s | Mtets/s | "
        "topology s | adjacency B/tet | validation peak B/tet beyond mesh |\n");
    std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const Size& s : sizes) {
        if (6.0 * s.n * s.n * s.n > maxTets) break;
        if (6.0 * s.n * s.n * s.n < minTets) continue;
        const int runs = runsOverride > 0 ? runsOverride : s.runs;
        TetMesh mesh = makeBoxGrid(s.n, s.n, s.n, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
        if (morton) mortonOrder(mesh);
        const double nt = double(mesh.numTets());
        {
            // Untimed: the heap's first large blocks cost page faults, the later runs reuse them.
            TetAdjacency warm;
            validateMesh(mesh, {}, nullptr, &warm);
        }
        for (int threads : {1, 2}) {
            std::vector<double> validate, cpu, adjacency, topology;
            std::size_t bytes = 0;
            double peak = 0;
            ValidationOptions vo;
            vo.threads = threads;
            for (int r = 0; r < runs; ++r) {
                releaseFreedMemory();
                const std::uint64_t before = currentRssBytes();
                const bool reset = resetPeakRss();
                auto t0 = Clock::now();
                const std::clock_t c0 = std::clock();
                TetAdjacency adj;
                validateMesh(mesh, vo, nullptr, &adj);
                const std::clock_t c1 = std::clock();
                validate.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
                cpu.push_back(double(c1 - c0) / CLOCKS_PER_SEC);
                if (reset) peak = std::max(peak, double(peakRssBytes() - before) / nt);
                bytes = adj.memoryBytes();
                adj = TetAdjacency{};
                t0 = Clock::now();
                adj = buildAdjacency(mesh, threads);
                adjacency.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
                adj = TetAdjacency{};
                if (withTopology && r < 2) {
                    t0 = Clock::now();
                    const Topology topo = buildTopology(mesh, threads);
                    topology.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
                }
            }
            const double v = tetcast::bench::median(validate),
                         a = tetcast::bench::median(adjacency);
            std::printf("| %zu | %d | %.4f | %.4f | %.1f | %.4f | %.1f | %.4f | %.1f | %.1f |\n",
                        mesh.numTets(), threads, v, tetcast::bench::median(cpu), nt / v / 1e6, a,
                        nt / a / 1e6, topology.empty() ? 0.0 : tetcast::bench::median(topology),
                        double(bytes) / nt, peak);
            std::fflush(stdout);
        }
    }
    return 0;
}
