// tetcast mesh2tet SURFACE OUT: a closed triangle surface (OFF/OBJ/PLY/STL) to a tet grid.
// Parses options, reads the surface, and leaves the repairs, checks, TetGen and the demo fields to
// surfaceToTet (importers/tetcast/import/surface_to_tet.h); samples VDB grids, writes
// atomically.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/import/surface_reader.h>
#include <tetcast/import/surface_to_tet.h>
#include <tetcast/io/mesh_io.h>
#ifdef TETCAST_HAVE_VDB2TET
#include <tetcast/import/vdb_import.h>
#endif

#include "commands.h"

namespace tetcast::cli {

namespace {

struct Mesh2TetOptions {
    std::string input;
    std::string output;
    double quality = 0;
    double maxVolume = 0;
    std::int64_t targetTets = 0;
    bool preserveSurface = true;
    bool repair = true;
    std::vector<std::string> analytic;  ///< kinds; the field is named after its kind
    std::vector<std::string> fields;    ///< NAME=KIND
    std::string sampleVdb;
    std::vector<std::string> grids;
    bool quiet = false;
    bool json = false;
    int threads = 0;
};

struct Summary {
    SurfaceToTetReport conversion;
    double secondsRead = 0, secondsSample = 0, secondsWrite = 0;
};

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

nlohmann::json toJson(const Mesh2TetOptions& opt, const SurfaceToTetOptions& o, const TetMesh& mesh,
                      const Summary& summary) {
    const SurfaceToTetReport& s = summary.conversion;
    nlohmann::json j = s.toJson(mesh, o);
    j["input"] = opt.input;
    j["output"] = opt.output;
    j["seconds"] = {{"read", summary.secondsRead},
                    {"repair", s.secondsRepair},
                    {"check", s.secondsCheck},
                    {"tetgen", s.secondsTetgen},
                    {"fields", s.secondsFields + summary.secondsSample},
                    {"write", summary.secondsWrite}};
    return j;
}

void printSummary(const Mesh2TetOptions& opt, const TetMesh& mesh, const Summary& summary) {
    const SurfaceToTetReport& s = summary.conversion;
    const double fields = s.secondsFields + summary.secondsSample;
    const double check = s.secondsRepair + s.secondsCheck;
    const double total =
        summary.secondsRead + check + s.secondsTetgen + fields + summary.secondsWrite;
    std::printf("%s -> %s\n", opt.input.c_str(), opt.output.c_str());
    std::printf("  surface   %lld points, %lld triangles, encloses %.9g%s\n",
                (long long)s.check.numPoints, (long long)s.check.numTriangles,
                std::fabs(s.check.enclosedVolume),
                s.check.enclosedVolume < 0 ? " (wound inward)" : "");
    std::printf("  tets      %zu tets, %zu vertices (%d TetGen run%s%s)\n", mesh.numTets(),
                mesh.numPoints(), s.tetgenRuns, s.tetgenRuns == 1 ? "" : "s",
                s.maxVolume > 0 ? (", max volume " + std::to_string(s.maxVolume)).c_str() : "");
    std::printf("  volume    %.9g (relative error %.2e)\n", s.volume, s.volumeError);
    for (const auto& name : mesh.fieldNames()) std::printf("  field     %s\n", name.c_str());
    std::printf(
        "  time      %.3f s (read %.3f, check %.3f, tetgen %.3f, fields %.3f, "
        "write %.3f)\n",
        total, summary.secondsRead, check, s.secondsTetgen, fields, summary.secondsWrite);
}

void checkOptions(const Mesh2TetOptions& opt) {
    const auto dot = opt.output.find_last_of('.');
    const std::string ext = dot == std::string::npos ? "" : opt.output.substr(dot);
    if (ext != ".vtu" && ext != ".vtk" && ext != ".node" && ext != ".ele")
        fail<ValueError>(opt.output, ": unknown output format '", ext,
                         "' (expected .vtu, .vtk, .node or .ele)");
    // The library's checks again, naming the options (and refusing inf, which TetGen cannot take).
    if (opt.quality != 0 && !(opt.quality >= 1 && std::isfinite(opt.quality)))
        fail<ValueError>("--quality ", opt.quality, ": quality must be >= 1 (a radius-edge ratio)");
    if (!(opt.maxVolume >= 0 && std::isfinite(opt.maxVolume)))
        fail<ValueError>("--max-volume ", opt.maxVolume, ": must be > 0 (0: no bound)");
    if (opt.targetTets < 0 || double(opt.targetTets) > kMaxSurfaceToTetTets)
        fail<ValueError>("--target-tets ", opt.targetTets, ": must be in 1..", kMaxSurfaceToTetTets,
                         " (0: no target)");
    if (!opt.grids.empty() && opt.sampleVdb.empty())
        fail<ValueError>("--grids needs --sample FILE.vdb");
}

void runMesh2Tet(const Mesh2TetOptions& opt) {
    checkOptions(opt);
    SurfaceToTetOptions o;
    o.quality = opt.quality;
    o.maxVolume = opt.maxVolume;
    o.targetTets = opt.targetTets;
    o.preserveSurface = opt.preserveSurface;
    if (opt.threads < 0) fail<ValueError>("--threads: ", opt.threads, " must be >= 0");
    const int threads = capThreadCount(opt.threads, "tetcast mesh2tet");
    o.threads = threads;
    o.repair = opt.repair;
    for (const auto& kind : opt.analytic) o.analyticFields.emplace_back(kind, kind);
    for (const auto& spec : opt.fields) {
        const auto eq = spec.find('=');
        if (eq == std::string::npos || eq == 0)
            fail<ValueError>("--field '", spec, "': expected NAME=radial|linear|noise");
        o.analyticFields.emplace_back(spec.substr(0, eq), spec.substr(eq + 1));
    }
    Summary s;
    auto t0 = std::chrono::steady_clock::now();
    const SurfaceMesh surface = readSurface(opt.input);
    s.secondsRead = secondsSince(t0);
    TetMesh mesh = surfaceToTet(surface, opt.input, o, &s.conversion);
    if (!opt.quiet)
        for (const auto& note : s.conversion.repair.notes)
            std::fprintf(stderr, "mesh2tet: note: %s: %s\n", opt.input.c_str(), note.c_str());
    if (s.conversion.targetMissed)
        std::fprintf(stderr, "mesh2tet: warning: --target-tets: %s\n",
                     s.conversion.targetMessage.c_str());
#ifdef TETCAST_HAVE_VDB2TET
    t0 = std::chrono::steady_clock::now();
    if (!opt.sampleVdb.empty()) sampleVdbGrids(mesh, opt.sampleVdb, opt.grids, threads);
    s.secondsSample = secondsSince(t0);
#endif
    t0 = std::chrono::steady_clock::now();
    writeMesh(mesh, opt.output);
    s.secondsWrite = secondsSince(t0);

    if (opt.json)
        std::cout << toJson(opt, o, mesh, s).dump(2) << "\n";
    else if (!opt.quiet)
        printSummary(opt, mesh, s);
}

}  // namespace

void addMesh2TetCommand(CLI::App& app) {
    auto opt = std::make_shared<Mesh2TetOptions>();
    auto* cmd = app.add_subcommand(
        "mesh2tet", "Tetrahedralize a closed surface (OFF, OBJ, PLY, STL) with TetGen");
    cmd->add_option("surface", opt->input, "Closed triangle surface")->required();
    cmd->add_option("output", opt->output, "Tet grid to write (.vtu, .vtk, .node)")->required();
    cmd->add_option("-q,--quality", opt->quality,
                    "Radius-edge ratio bound (>= 1, TetGen -q; default: no quality refinement)");
    cmd->add_option("--max-volume", opt->maxVolume, "Maximum tet volume (TetGen -a)");
    cmd->add_option("--target-tets", opt->targetTets,
                    "Aim for about this many tets (within ~20%) by choosing the volume bound");
    cmd->add_flag("--preserve-surface,!--no-preserve-surface", opt->preserveSurface,
                  "Keep the input triangles as the boundary (default on; TetGen -Y)");
    cmd->add_flag("--repair,!--no-repair", opt->repair,
                  "Merge duplicate points, remove zero-area triangles and fix the winding "
                  "first, with a note on stderr (default on)");
    cmd->add_option("--analytic", opt->analytic,
                    "Add a demo point field named after its kind: radial, linear or noise");
    cmd->add_option("--field", opt->fields,
                    "Add a demo point field NAME=KIND (KIND: radial, linear or noise)");
#ifdef TETCAST_HAVE_VDB2TET
    cmd->add_option("--sample", opt->sampleVdb,
                    "Sample the grids of this VDB file at the vertices");
    cmd->add_option("--grids", opt->grids, "Grids to sample (comma separated; default: the first)")
        ->delimiter(',');
#endif
    cmd->add_option("--threads", opt->threads,
                    "Threads for the surface check and field sampling (0 = all cores)");
    cmd->add_flag("--quiet", opt->quiet, "Print nothing on success");
    cmd->add_flag("--json", opt->json, "Print a JSON summary instead of text");
    cmd->callback([opt] { runMesh2Tet(*opt); });
}

}  // namespace tetcast::cli
