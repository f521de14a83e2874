// tetcast bench: render timing side by side (methods, sizes, threads) on generated or given grids.
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <memory>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/core/memory.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/render/isa.h>
#include <tetcast/render/prepare_mesh.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/generators.h>

#include "commands.h"

namespace tetcast::cli {

namespace {

struct BenchOptions {
    std::vector<std::string> meshes;  // files; empty: generated box grids
    std::vector<long> tets{50000, 500000, 4000000};
    std::vector<int> sizes{512, 1024};
    std::vector<int> threads{1, 2};
    std::vector<std::string> methods{"bunyk", "group", "lanes"};
    std::string integrator = "exact";
    std::string field;
    int slots = 32, ways = RenderOptions{}.ways, repeat = 3, tile = 0;
    std::string csv, json;
    /// Levels timed side by side in this process: each repeat renders at each in turn, so their
    /// medians come from interleaved renders (empty: the running level only).
    std::vector<std::string> isas;
};

struct Grid {
    std::string name;
    TetMesh mesh;
};

// A box grid of about n tets (Kuhn split) with a smooth field "f" in [0, 1].
void makeGrid(Grid& g, long n) {
    const int k = std::max(1, int(std::lround(std::cbrt(double(n) / 6.0))));
    g.mesh = makeBoxGrid(k, k, k, {-1, -1, -1}, {1, 1, 1}, CubeSplit::Six);
    addPointField(g.mesh, "f", [](const Vec3d& p) {
        return 0.5 + 0.25 * std::sin(3 * p.x) * std::cos(2 * p.y) + 0.2 * p.z;
    });
    g.name = "box" + std::to_string(g.mesh.numTets());
}

TransferFunction benchTf(const TetMesh& mesh, const std::string& field) {
    const ScalarField* f = mesh.findField(field);
    if (!f) fail<ValueError>("bench: field '", field, "' not found");
    auto [lo, hi] = std::minmax_element(f->values.begin(), f->values.end());
    const double a = *lo, b = *hi > *lo ? *hi : *lo + 1;
    const Bounds3d bb = mesh.bounds();
    const double s = 2.0 / std::max(1e-300, length(bb.diagonal()));  // optical depth ~ 1-2 across
    return TransferFunction(
        {a, a + 0.5 * (b - a), b},
        {{0.1, 0.3, 0.9, 0.5 * s}, {0.9, 0.7, 0.2, 1.5 * s}, {1.0, 0.2, 0.1, 2.5 * s}});
}

// CPU seconds of this process (all threads): less disturbed than wall time where other work
// shares the cores.
double processCpuSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

void run(const BenchOptions& o) {
    nlohmann::json rows = nlohmann::json::array();
    std::ostringstream csv;
    csv << "mesh,tets,width,threads,method,slots,setup_s,cast_s,crossings,mcrossings_per_s,hit_"
           "ratio,"
           "vdfi_bytes,vdfi_bytes_full,peak_rss_bytes,isa\n";
    std::printf("Render kernels: %s\n\n", isaName(activeIsa()));
    std::printf(
        "| mesh | tets | image | threads | method | isa | setup s | cast s | CPU s | crossings | M "
        "cross/s | hit ratio | VDFI MB | peak RSS MB |\n");
    std::printf("|---|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    const IsaLevel running = activeIsa();
    std::vector<IsaLevel> levels;
    for (const std::string& name : o.isas) levels.push_back(parseIsa(name));
    if (levels.empty()) levels.push_back(running);
    std::vector<std::function<void(Grid&)>> makers;
    if (!o.meshes.empty()) {
        for (const std::string& path : o.meshes)
            makers.push_back([path](Grid& g) {
                g.mesh = readMesh(path);
                g.name = path.substr(path.find_last_of('/') + 1);
            });
    } else {
        for (long n : o.tets) makers.push_back([n](Grid& g) { makeGrid(g, n); });
    }
    auto printRow = [&](const Grid& g, int size, int th, const std::string& m, const char* isa,
                        const std::vector<double>& setup, const std::vector<double>& cast,
                        const std::vector<double>& cpu, const RenderStats& st) {
        const double ms = median(setup), mc = median(cast);
        const double rate = double(st.crossings) / mc / 1e6;
        std::printf(
            "| %s | %zu | %d | %d | %s | %s | %.3f | %.3f | %.3f | %llu | %.1f | %s | %.2f | %.0f "
            "|\n",
            g.name.c_str(), g.mesh.numTets(), size, th, m.c_str(), isa, ms, mc, median(cpu),
            (unsigned long long)st.crossings, rate,
            m == "bunyk" ? "-" : std::to_string(st.hitRatio()).substr(0, 5).c_str(),
            double(st.vdfiBytes) / 1e6, double(peakRssBytes()) / 1e6);
        std::fflush(stdout);
        csv << g.name << "," << g.mesh.numTets() << "," << size << "," << th << "," << m << ","
            << o.slots << "," << ms << "," << mc << "," << st.crossings << "," << rate << ","
            << st.hitRatio() << "," << st.vdfiBytes << "," << st.vdfiBytesFull << ","
            << peakRssBytes() << "," << isa << "\n";
        nlohmann::json row = st.toJson();
        row["mesh"] = g.name;
        row["tets"] = g.mesh.numTets();
        row["width"] = size;
        row["setup_seconds_median"] = ms;
        row["cast_seconds_median"] = mc;
        row["cast_seconds_each"] = cast;
        row["render_cpu_seconds_each"] = cpu;  // the process's CPU time per timed render
        rows.push_back(row);
    };
    for (auto& make : makers) {
        Grid g;
        make(g);
        PrepareOptions po;
        po.name = g.name;
        const std::unique_ptr<Renderer> prepared = prepareMesh(g.mesh, po).renderer;
        Renderer& renderer = *prepared;
        const std::string field = o.field.empty() ? g.mesh.fields.at(0).name : o.field;
        const Bounds3d bb = g.mesh.bounds();
        const Vec3d c = bb.center();
        const double r = length(bb.diagonal());
        for (int size : o.sizes)
            for (int th : o.threads)
                for (const std::string& m : o.methods) {
                    RenderSettings s;
                    s.camera.eye = c + Vec3d{0.9, -1.3, 0.7} * r;
                    s.camera.target = c;
                    s.camera.up = {0, 0, 1};
                    s.camera.fovY = 28;
                    s.width = s.height = size;
                    s.field = field;
                    s.transferFunction = benchTf(g.mesh, field);
                    s.options.method = parseMethod(m);
                    s.options.slots = o.slots;
                    s.options.ways = o.ways;
                    s.options.tile = o.tile;
                    s.options.threads = th;
                    s.options.integrator = IntegratorSpec::parse(o.integrator);
                    const std::size_t nl = levels.size();
                    std::vector<RenderStats> st(nl);
                    for (std::size_t l = 0; l < nl; ++l) {  // warm-up
                        forceIsa(levels[l]);
                        renderer.render(s, &st[l]);
                    }
                    std::vector<std::vector<double>> setup(nl), cast(nl), cpu(nl);
                    for (int k = 0; k < o.repeat; ++k)
                        for (std::size_t l = 0; l < nl; ++l) {
                            forceIsa(levels[l]);
                            const double cpu0 = processCpuSeconds();
                            renderer.render(s, &st[l]);
                            cpu[l].push_back(processCpuSeconds() - cpu0);
                            setup[l].push_back(st[l].setupSeconds);
                            cast[l].push_back(st[l].castSeconds);
                        }
                    forceIsa(running);
                    for (std::size_t l = 0; l < nl; ++l)
                        printRow(g, size, th, m, isaName(levels[l]), setup[l], cast[l], cpu[l],
                                 st[l]);
                }
    }
    if (!o.csv.empty()) writeBytesAtomically(o.csv, csv.str());
    if (!o.json.empty()) writeBytesAtomically(o.json, rows.dump(2) + "\n");
}

}  // namespace

void addBenchCommand(CLI::App& app) {
    auto o = std::make_shared<BenchOptions>();
    auto* cmd = app.add_subcommand(
        "bench",
        "Time renders side by side: methods x image sizes x threads, on box grids or given meshes");
    cmd->add_option("--mesh", o->meshes, "Mesh files to render (default: generated box grids)");
    cmd->add_option("--tets", o->tets, "Sizes of the generated box grids")->delimiter(',');
    cmd->add_option("--sizes", o->sizes, "Image edges in pixels")->delimiter(',');
    cmd->add_option("--threads", o->threads, "Thread counts")->delimiter(',');
    cmd->add_option("--methods", o->methods, "Methods: bunyk, vf, index, group, lanes")
        ->delimiter(',');
    cmd->add_option("--slots", o->slots, "Buffer slots for the buffered methods");
    cmd->add_option("--ways", o->ways, "Slots per set of the buffer (1 = direct-mapped)");
    cmd->add_option("--tile", o->tile, "Tile (group) edge in pixels (0: auto)");
    cmd->add_option("--integrator", o->integrator, "Integrator");
    cmd->add_option("--field", o->field, "Field to render (default: the first)");
    cmd->add_option("--repeat", o->repeat,
                    "Timed renders per row (median reported), after one warm-up");
    cmd->add_option("--isas", o->isas,
                    "Instruction-set levels to time side by side (sse4, avx2, avx512): each "
                    "repeat renders at each level in turn (default: the running level)")
        ->delimiter(',');
    cmd->add_option("--csv", o->csv, "Also write the rows as CSV");
    cmd->add_option("--json", o->json, "Also write the rows (full statistics) as JSON");
    cmd->callback([o] { run(*o); });
}

}  // namespace tetcast::cli
