// bench_surface_check SURFACE... [--rounds N] [--threads T] [--cpu]: times, per surface, the
// repair, the topological checks, the BVH self-intersection test and TetGen's -d test (the one the
// check used before), alternating the last two in each round; prints medians and the median
// of the per-round ratios, and whether both tests flag the same triangles. --cpu measures the
// calling thread's CPU time instead of wall time (with --threads 1 everything runs on it),
// which a machine shared with other jobs disturbs less.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_intersections.h>
#include <tetcast/import/surface_reader.h>
#include <tetcast/import/surface_repair.h>
#include <tetcast/import/triangle_bvh.h>
#include <tetcast/tetgen/tetgen_bridge.h>

#include "support/bench_timing.h"

namespace {

bool gCpuTime = false;

double now() {
    if (gCpuTime) return tetcast::bench::threadCpuSeconds();
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

template <typename F>
double seconds(F&& f) {
    const double t0 = now();
    f();
    return now() - t0;
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> files;
    int rounds = 7, threads = 0;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--rounds" && i + 1 < argc)
            rounds = std::atoi(argv[++i]);
        else if (a == "--threads" && i + 1 < argc)
            threads = std::atoi(argv[++i]);
        else if (a == "--cpu")
            gCpuTime = true;
        else
            files.push_back(a);
    }
    if (files.empty()) {
        std::fprintf(stderr,
                     "usage: bench_surface_check SURFACE... [--rounds N] [--threads T] [--cpu]\n");
        return 2;
    }
    if (gCpuTime && threads != 1) {
        std::fprintf(stderr, "bench_surface_check: --cpu needs --threads 1\n");
        return 2;
    }
    std::printf("%-28s %7s %10s %9s %9s %9s %9s %8s %s\n", "surface", "tris", "box_pairs",
                "repair_s", "topo_s", "bvh_s", "tetgen_s", "speedup", "same");
    try {
        for (const std::string& file : files) {
            const tetcast::SurfaceMesh s = tetcast::readSurface(file);
            tetcast::SurfaceCheckOptions topo;
            topo.selfIntersections = false;
            std::vector<double> repair, check, bvh, tetgen, ratio;
            std::vector<tetcast::Index> mine, theirs;
            for (int r = 0; r < rounds; ++r) {
                repair.push_back(seconds([&] { tetcast::repairSurface(s); }));
                check.push_back(seconds([&] { tetcast::checkSurface(s, topo); }));
                const double a =
                    seconds([&] { mine = tetcast::findSelfIntersectingTriangles(s, threads); });
                const double b = seconds([&] { theirs = tetcast::findSelfIntersections(s); });
                bvh.push_back(a), tetgen.push_back(b), ratio.push_back(b / a);
            }
            const tetcast::TriangleBvh tree(s);
            std::size_t candidates = 0;
            for (std::size_t t = 0; t < s.triangles.size(); ++t)
                tree.forEachOverlap(tree.box(tetcast::Index(t)),
                                    [&](tetcast::Index) { ++candidates; });
            const std::string name = file.substr(file.find_last_of('/') + 1);
            std::printf("%-28s %7zu %10zu %9.4f %9.4f %9.4f %9.4f %7.1fx %s\n", name.c_str(),
                        s.triangles.size(), candidates, tetcast::bench::median(repair),
                        tetcast::bench::median(check), tetcast::bench::median(bvh),
                        tetcast::bench::median(tetgen), tetcast::bench::median(ratio),
                        mine == theirs ? "yes" : "NO");
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_surface_check: %s\n", e.what());
        return 1;
    }
    return 0;
}
