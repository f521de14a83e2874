// bench_paper: the measurements of Kim 2017 ("Memory Efficient Parallel Ray-casting Algorithm
// for Unstructured Grid Volume Rendering", EuroVis 2017 poster) with tetcast's renderer.
//
// The grids are irregular Delaunay tetrahedralizations (TetGen) of uniform random points in a
// ball, as the paper's dataset 1 (3.77M tets); a larger one stands for its dataset 2. A grid is
// generated once and cached as an uncompressed appended .vtu, in TetGen's order and in Morton
// order, so reruns and the per-method memory processes only read it.
//
// Experiments (one process, methods side by side, CSV rows on stdout or --csv):
//   fig1     hit ratio vs buffer slots for vf, index, group; 1 thread, one render each (the
//            counts do not depend on timing; a second render checks they repeat).
//   fig3     setup and cast time vs slots for vf and group; bunyk and lanes once each (flat
//            lines: bunyk keeps no buffer, lanes' buffer serves only the crossings its SIMD
//            lanes leave to group's step, see lane_steps); median of --runs renders after one
//            warm-up render per method.
//   scaling  group (32 slots) and bunyk (or --methods) with 1 and 2 threads, median of --runs.
//   memory   --only METHOD: one method in this process, so that the (monotone, process-wide)
//            peak RSS belongs to it; "none" loads and prepares without rendering.
//   generate only makes (or finds) the cached grid.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/core/memory.h>
#include <tetcast/core/parallel.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/render/prepare_mesh.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_reorder.h>
#include <tetcast/tet/validation.h>
#include <tetcast/tetgen/tetgen_bridge.h>

#include "support/bench_timing.h"

namespace {

using namespace tetcast;
using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

struct Options {
    std::string grid = "d1";
    long points = 560000;
    std::string order = "morton";  // morton | tetgen
    std::string cacheDir = "/tmp/tetcast-bench";
    std::string experiment = "fig3";
    std::string only = "group";
    std::string csv;
    std::vector<int> slots = {1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024};
    std::vector<std::string> methods;
    int width = 1024, height = 1024;
    int runs = 3;
    int threads = 2;
    int scalingSlots = 32;
    int tile = RenderOptions{}.tile;  // the renderer's default
    bool exitHints = RenderOptions{}.exitHints;
    int ways = RenderOptions{}.ways;
    unsigned seed = 2017;
};

// The smooth point field: a few low-frequency waves over the unit ball, in [0, 1].
double smoothField(const Vec3d& p) {
    const double v = 0.5 + 0.22 * std::sin(3.1 * p.x + 0.4) * std::cos(2.3 * p.y - 0.2) +
                     0.18 * std::sin(2.7 * p.z + 1.3 * p.x) +
                     0.08 * (p.x * p.x + p.y * p.y + p.z * p.z);
    return std::clamp(v, 0.0, 1.0);
}

std::vector<Vec3d> ballPoints(long n, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Vec3d> pts;
    pts.reserve(std::size_t(n));
    while (long(pts.size()) < n) {
        const Vec3d p{u(rng), u(rng), u(rng)};
        if (p.x * p.x + p.y * p.y + p.z * p.z <= 1.0) pts.push_back(p);
    }
    return pts;
}

std::string cachePath(const Options& o, const std::string& order) {
    return o.cacheDir + "/ball_" + std::to_string(o.points) + "_seed" + std::to_string(o.seed) +
           "_" + order + ".vtu";
}

struct Grid {
    TetMesh mesh;
    TetAdjacency adjacency;
    double loadSeconds = 0, generateSeconds = 0, mortonSeconds = 0, validateSeconds = 0;
    bool cached = false;
};

void writeCache(const TetMesh& mesh, const std::string& path) {
    MeshWriteOptions w;
    w.compress = false;  // raw appended: reads at disk speed
    writeMesh(mesh, path, w);
}

// The grid in the requested order, from the cache when there, else generated and cached.
Grid loadGrid(const Options& o, bool log = true) {
    Grid g;
    std::filesystem::create_directories(o.cacheDir);
    const std::string path = cachePath(o, o.order);
    const std::string rawPath = cachePath(o, "tetgen");
    auto t0 = Clock::now();
    if (std::filesystem::exists(path)) {
        g.mesh = readMesh(path);
        g.cached = true;
        g.loadSeconds = seconds(t0, Clock::now());
    } else {
        if (std::filesystem::exists(rawPath)) {
            g.mesh = readMesh(rawPath);
            g.loadSeconds = seconds(t0, Clock::now());
        } else {
            if (log)
                std::fprintf(stderr, "[bench_paper] TetGen: %ld points in a ball...\n", o.points);
            g.mesh = tetrahedralizePoints(ballPoints(o.points, o.seed));
            addPointField(g.mesh, "f", smoothField);
            g.generateSeconds = seconds(t0, Clock::now());
            if (log)
                std::fprintf(stderr, "[bench_paper] %zu tets in %.1f s\n", g.mesh.tets.size(),
                             g.generateSeconds);
            writeCache(g.mesh, rawPath);
        }
        if (o.order == "morton") {
            const auto m0 = Clock::now();
            mortonOrder(g.mesh);
            g.mortonSeconds = seconds(m0, Clock::now());
            writeCache(g.mesh, path);
        }
    }
    const auto v0 = Clock::now();
    // The cache holds the mesh in the order studied: validated and its adjacency kept as the
    // tool does it, the renderers built per method below.
    PrepareOptions po;
    po.name = path;
    po.threads = o.threads;
    po.reorder = false;
    po.buildRenderer = false;
    PreparedMesh prepared = prepareMesh(g.mesh, po);
    g.adjacency = std::move(prepared.adjacency);
    const ValidationReport& rep = prepared.validation;
    g.validateSeconds = seconds(v0, Clock::now());
    if (log)
        std::fprintf(stderr,
                     "[bench_paper] %s: %zu points, %zu tets, %zu faces (%s order); load %.1f s, "
                     "validate+adjacency %.1f s; inverted fixed %zu, zero volume %zu\n",
                     path.c_str(), g.mesh.points.size(), g.mesh.tets.size(), g.adjacency.numFaces,
                     o.order.c_str(), g.loadSeconds, g.validateSeconds, rep.invertedFixed,
                     rep.zeroVolume);
    return g;
}

// A camera that sees the whole unit ball from a generic direction, with a margin.
Camera benchCamera() {
    Camera c;
    c.fovY = 30.0;
    const Vec3d dir = normalize(Vec3d{0.62, -0.71, 0.33});
    const double dist = 1.08 / std::sin(0.5 * c.fovY * 3.14159265358979 / 180.0);
    c.eye = dir * dist;
    c.target = {0, 0, 0};
    c.up = {0, 0, 1};
    return c;
}

// Moderate opacity: along a diameter (length 2) the optical depth is about 1.5-3.
TransferFunction benchTf() {
    return TransferFunction(
        {0.0, 0.35, 0.6, 1.0},
        {{0.05, 0.1, 0.6, 0.4}, {0.2, 0.7, 0.4, 0.9}, {0.9, 0.8, 0.2, 1.6}, {1.0, 0.3, 0.1, 0.8}});
}

RenderSettings benchSettings(const Options& o, TraversalMethod m, int slots, int threads) {
    RenderSettings s;
    s.camera = benchCamera();
    s.width = o.width;
    s.height = o.height;
    s.field = "f";
    s.transferFunction = benchTf();
    s.termination = 0.0;  // no early termination
    s.options.method = m;
    s.options.slots = slots;
    s.options.tile = o.tile;
    s.options.ways = o.ways;
    s.options.exitHints = o.exitHints;
    s.options.threads = threads;
    s.options.integrator.kind = IntegratorKind::Exact;
    return s;
}

struct Row {
    std::string experiment, method;
    int slots = 0, threads = 0, runs = 0;
    double setup = 0, cast = 0, total = 0, castMin = 0, warmupTotal = 0;
    double cpu =
        0;  ///< process CPU seconds of one render, all threads (robust to a loaded machine)
    RenderStats st;
};

class Bench {
  public:
    Bench(const Options& o, const Grid& g) : mO(o), mG(g), mR(g.mesh, g.adjacency) {}

    Row measure(const std::string& experiment, TraversalMethod m, int slots, int threads, int runs,
                bool warmup) {
        Row row;
        row.experiment = experiment;
        row.method = methodName(m);
        row.slots = m == TraversalMethod::Bunyk ? 0 : slots;
        row.threads = threads;
        row.runs = runs;
        const RenderSettings s = benchSettings(mO, m, slots, threads);
        if (warmup) {
            RenderStats w;
            mR.render(s, &w);
            row.warmupTotal = w.setupSeconds + w.castSeconds;
        }
        std::vector<double> setup, cast, total, cpu;
        for (int k = 0; k < runs; ++k) {
            RenderStats st;
            const std::clock_t c0 = std::clock();
            mR.render(s, &st);
            cpu.push_back(double(std::clock() - c0) / CLOCKS_PER_SEC);
            if (k > 0 && (st.bufferHits != row.st.bufferHits || st.crossings != row.st.crossings) &&
                threads == 1)
                std::fprintf(stderr, "[bench_paper] warning: %s counts differ between renders\n",
                             row.method.c_str());
            row.st = st;
            setup.push_back(st.setupSeconds);
            cast.push_back(st.castSeconds);
            total.push_back(st.setupSeconds + st.castSeconds);
        }
        row.setup = bench::median(setup);
        row.cast = bench::median(cast);
        row.total = bench::median(total);
        row.cpu = bench::median(cpu);
        row.castMin = *std::min_element(cast.begin(), cast.end());
        if (row.st.lostRays || row.st.nanPixels)
            std::fprintf(stderr, "[bench_paper] warning: %s lost %llu rays, %llu NaN pixels\n",
                         row.method.c_str(), (unsigned long long)row.st.lostRays,
                         (unsigned long long)row.st.nanPixels);
        std::fprintf(
            stderr,
            "[bench_paper] %-7s %-6s slots %4d threads %d: cast %.3f s setup %.3f s hit %.4f\n",
            experiment.c_str(), row.method.c_str(), row.slots, threads, row.cast, row.setup,
            row.st.hitRatio());
        return row;
    }

    static std::string header() {
        return "grid,order,points,tets,faces,width,height,experiment,method,slots,threads,runs,"
               "setup_s,cast_s,total_s,cast_min_s,warmup_total_s,rays,crossings,mcross_per_s,"
               "lookups,"
               "hits,hit_ratio,vdfi_bytes,vdfi_bytes_full,degenerate_exits,lost_rays,cpu_s,tile,"
               "exit_hints,ways,lane_steps\n";
    }

    std::string csv(const Row& r) const {
        char buf[1024];
        std::snprintf(
            buf, sizeof buf,
            "%s,%s,%zu,%zu,%zu,%d,%d,%s,%s,%d,%d,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%llu,%llu,%.3f,%llu,"
            "%llu,%.6f,%llu,%llu,%llu,%llu,%.6f,%d,%d,%d,%llu\n",
            mO.grid.c_str(), mO.order.c_str(), mG.mesh.points.size(), mG.mesh.tets.size(),
            mG.adjacency.numFaces, mO.width, mO.height, r.experiment.c_str(), r.method.c_str(),
            r.slots, r.threads, r.runs, r.setup, r.cast, r.total, r.castMin, r.warmupTotal,
            (unsigned long long)r.st.rays, (unsigned long long)r.st.crossings,
            r.cast > 0 ? double(r.st.crossings) / r.cast * 1e-6 : 0.0,
            (unsigned long long)r.st.bufferLookups, (unsigned long long)r.st.bufferHits,
            r.st.hitRatio(), (unsigned long long)r.st.vdfiBytes,
            (unsigned long long)r.st.vdfiBytesFull, (unsigned long long)r.st.degenerateExits,
            (unsigned long long)r.st.lostRays, r.cpu, r.st.tile, int(mO.exitHints), r.st.bufferWays,
            (unsigned long long)r.st.laneSteps);
        return buf;
    }

    Renderer& renderer() { return mR; }

  private:
    const Options& mO;
    const Grid& mG;
    Renderer mR;
};

std::vector<TraversalMethod> methodsOr(const Options& o, std::vector<TraversalMethod> dflt) {
    if (o.methods.empty()) return dflt;
    std::vector<TraversalMethod> out;
    for (const auto& m : o.methods) out.push_back(parseMethod(m));
    return out;
}

void emit(const Options& o, const std::string& text) {
    if (o.csv.empty()) {
        std::fputs(text.c_str(), stdout);
    } else {
        writeBytesAtomically(o.csv, text);
        std::fprintf(stderr, "[bench_paper] wrote %s\n", o.csv.c_str());
    }
}

// One method alone in this process: its peak RSS, and what the renderer says it holds.
void memoryExperiment(const Options& o) {
    const std::uint64_t rss0 = currentRssBytes();
    const Grid g = loadGrid(o, false);
    const std::uint64_t rssLoaded = currentRssBytes(), peakLoaded = peakRssBytes();
    Renderer r(g.mesh, g.adjacency);
    const std::uint64_t rssPrepared = currentRssBytes(), peakPrepared = peakRssBytes();
    RenderStats st;
    double cast = 0;
    if (o.only != "none") {
        const RenderSettings s = benchSettings(o, parseMethod(o.only), o.scalingSlots, o.threads);
        r.render(s, &st);
        cast = st.castSeconds;
    }
    std::ostringstream out;
    out << "grid,order,points,tets,faces,width,height,method,slots,threads,rss_start,rss_loaded,"
           "peak_loaded,rss_prepared,peak_prepared,peak_rss,renderer_bytes,vdfi_bytes,vdfi_bytes_"
           "full,"
           "view_bytes,cast_s\n";
    out << o.grid << ',' << o.order << ',' << g.mesh.points.size() << ',' << g.mesh.tets.size()
        << ',' << g.adjacency.numFaces << ',' << o.width << ',' << o.height << ',' << o.only << ','
        << (o.only == "none" || o.only == "bunyk" ? 0 : o.scalingSlots) << ',' << o.threads << ','
        << rss0 << ',' << rssLoaded << ',' << peakLoaded << ',' << rssPrepared << ','
        << peakPrepared << ',' << peakRssBytes() << ',' << r.memoryBytes() << ',' << st.vdfiBytes
        << ',' << st.vdfiBytesFull << ',' << st.viewBytes << ',' << cast << '\n';
    emit(o, out.str());
}

std::vector<std::string> splitList(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
        if (!item.empty()) out.push_back(item);
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    CLI::App app{"bench_paper: Kim 2017 figures 1 and 3, memory and thread scaling"};
    std::string slotList, methodList;
    app.add_option("--grid", o.grid, "grid label in the CSV (d1, d2, quick)");
    app.add_option("--points", o.points, "random points in the unit ball")
        ->check(CLI::Range(4L, 100000000L));
    app.add_option("--order", o.order, "morton or tetgen")
        ->check(CLI::IsMember({"morton", "tetgen"}));
    app.add_option("--cache", o.cacheDir, "directory of the cached grids");
    app.add_option("--experiment", o.experiment, "generate, fig1, fig3, scaling, memory")
        ->check(CLI::IsMember({"generate", "fig1", "fig3", "scaling", "memory"}));
    app.add_option("--only", o.only,
                   "memory: method to run alone (bunyk, vf, index, group, lanes, none)")
        ->check(CLI::IsMember({"bunyk", "vf", "index", "group", "lanes", "none"}));
    app.add_option("--csv", o.csv, "output CSV (default stdout)");
    app.add_option("--slots", slotList, "comma-separated slot counts");
    app.add_option("--methods", methodList,
                   "comma-separated methods: bunyk, vf, index, group, lanes (default per "
                   "experiment)");
    app.add_option("--size", o.width, "image width and height")->check(CLI::Range(16, 8192));
    app.add_option("--runs", o.runs, "timed renders per point (median)")->check(CLI::Range(1, 100));
    app.add_option("--threads", o.threads, "threads for fig3/memory")->check(CLI::Range(1, 256));
    app.add_option("--buffer", o.scalingSlots, "slots for scaling and memory")
        ->check(CLI::Range(1, 1024));
    app.add_option("--seed", o.seed, "random seed of the points");
    app.add_option("--ways", o.ways, "slots per set of the buffers (LRU within a set)")
        ->check(CLI::Range(1, 1024));
    app.add_option("--exit-hints", o.exitHints,
                   "group tests the last exit through a tet first (1, default) or not (0)");
    app.add_option("--tile", o.tile, "tile (group) edge in pixels (0: auto)")
        ->check(CLI::Range(0, 32));
    CLI11_PARSE(app, argc, argv);
    o.height = o.width;
    try {
        if (!slotList.empty()) {
            o.slots.clear();
            for (const auto& s : splitList(slotList)) o.slots.push_back(std::stoi(s));
        }
        o.methods = splitList(methodList);
        if (o.experiment == "memory") {
            memoryExperiment(o);
            return 0;
        }
        const Grid g = loadGrid(o);
        if (o.experiment == "generate") {
            char line[512];
            std::snprintf(line, sizeof line, "%s,%s,%zu,%zu,%zu,%d,%.3f,%.3f,%.3f,%.3f,%llu,%llu\n",
                          o.grid.c_str(), o.order.c_str(), g.mesh.points.size(), g.mesh.tets.size(),
                          g.adjacency.numFaces, int(g.cached), g.generateSeconds, g.mortonSeconds,
                          g.loadSeconds, g.validateSeconds,
                          (unsigned long long)std::filesystem::file_size(cachePath(o, o.order)),
                          (unsigned long long)peakRssBytes());
            emit(o, std::string("grid,order,points,tets,faces,cached,generate_s,morton_s,load_s,"
                                "validate_s,mesh_file_bytes,peak_rss\n") +
                        line);
            return 0;
        }
        Bench b(o, g);
        std::string out = Bench::header();
        using TM = TraversalMethod;
        if (o.experiment == "fig1") {
            for (TM m : methodsOr(o, {TM::Vf, TM::Index, TM::Group}))
                for (int s : o.slots) out += b.csv(b.measure("fig1", m, s, 1, 1, false));
        } else if (o.experiment == "fig3") {
            for (TM m : methodsOr(o, {TM::Bunyk, TM::Vf, TM::Group})) {
                if (m == TM::Bunyk || m == TM::Lanes) {
                    out += b.csv(b.measure("fig3", m, o.scalingSlots, o.threads, o.runs, true));
                    continue;
                }
                bool first = true;
                for (int s : o.slots) {
                    out += b.csv(b.measure("fig3", m, s, o.threads, o.runs, first));
                    first = false;
                }
            }
        } else if (o.experiment == "scaling") {
            for (TM m : methodsOr(o, {TM::Bunyk, TM::Group}))
                for (int t : {1, 2})
                    out += b.csv(b.measure("scaling", m, o.scalingSlots, t, o.runs, true));
        }
        emit(o, out);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_paper: %s\n", e.what());
        return 1;
    }
    return 0;
}
