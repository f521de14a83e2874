// tetcast mesh2tet SURFACE OUT: a closed triangle surface (OFF/OBJ/PLY/STL) to a tet grid.
// Reads with OpenMesh, checks the surface (closed, manifold, oriented, not flat, no
// self-intersections), tetrahedralizes with TetGen, adds demo fields, writes atomically.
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
#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_reader.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/tetgen/tetgen_bridge.h>
#ifdef TETCAST_HAVE_VDB2TET
#include <tetcast/import/vdb_import.h>
#endif

#include "commands.h"

namespace tetcast::cli {

namespace {

/// Above this many predicted tets we refuse rather than let TetGen exhaust memory.
constexpr double kMaxPredictedTets = 2e8;

struct Mesh2TetOptions {
    std::string input;
    std::string output;
    double quality = 0;
    double maxVolume = 0;
    std::int64_t targetTets = 0;
    bool preserveSurface = true;
    std::vector<std::string> analytic;  ///< kinds; the field is named after its kind
    std::vector<std::string> fields;    ///< NAME=KIND
    std::string sampleVdb;
    std::vector<std::string> grids;
    bool quiet = false;
    bool json = false;
    int threads = 0;
};

struct Summary {
    SurfaceCheck check;
    double maxVolume = 0;
    int tetgenRuns = 0;
    double tetVolume = 0;
    double volumeError = 0;
    double secondsRead = 0, secondsCheck = 0, secondsTetgen = 0, secondsFields = 0,
           secondsWrite = 0;
};

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// A demo point field over the mesh bounds: radial (0 at the centre, 1 at the corners),
/// linear (0 to 1 along the box diagonal) or noise (smooth, deterministic, in [0, 1]).
void addAnalyticField(TetMesh& mesh, const std::string& name, const std::string& kind,
                      int threads) {
    if (kind != "radial" && kind != "linear" && kind != "noise")
        fail<ValueError>("field '", name, "': unknown analytic field '", kind,
                         "' (expected radial, linear or noise)");
    const Bounds3d box = mesh.bounds();
    const Vec3d c = box.center(), d = box.diagonal();
    const double r = 0.5 * length(d);
    std::vector<double> values(mesh.numPoints());
    parallelFor(
        0, std::int64_t(values.size()), 4096,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i) {
                const Vec3d& p = mesh.points[std::size_t(i)];
                double v;
                if (kind == "radial") {
                    v = length(p - c) / r;
                } else if (kind == "linear") {
                    v = dot(p - box.lo, d) / dot(d, d);
                } else {
                    // Three incommensurate waves over the box: smooth, but not symmetric.
                    const Vec3d q{(p.x - box.lo.x) / d.x, (p.y - box.lo.y) / d.y,
                                  (p.z - box.lo.z) / d.z};
                    v = 0.5 + (std::sin(7.1 * q.x + 2.3 * q.y) * std::cos(5.3 * q.z - 1.1) +
                               0.5 * std::sin(11.7 * q.y + 3.7 * q.z + 0.4) +
                               0.25 * std::cos(17.3 * q.x - 13.1 * q.z)) /
                                  3.5;
                }
                values[std::size_t(i)] = v;
            }
        },
        threads);
    mesh.addField(name, FieldAssociation::Point, std::move(values));
}

double tetVolume(const TetMesh& mesh) {
    double sum = 0;
    for (const Tet& t : mesh.tets)
        sum += orient3dFast(mesh.points[std::size_t(t[0])], mesh.points[std::size_t(t[1])],
                            mesh.points[std::size_t(t[2])], mesh.points[std::size_t(t[3])]);
    return sum / 6.0;
}

/// Tetrahedralizes; with a tet target, adjusts the volume bound until the count is within 20%
/// (the count is roughly inversely proportional to the bound).
TetMesh tetrahedralizeToTarget(const SurfaceMesh& surface, const Mesh2TetOptions& opt,
                               Summary& summary) {
    const double enclosed = std::fabs(summary.check.enclosedVolume);
    TetgenOptions tg;
    tg.radiusEdgeRatio = opt.quality;
    tg.preserveSurface = opt.preserveSurface;
    tg.maxVolume = opt.maxVolume;
    if (opt.maxVolume > 0 && enclosed / opt.maxVolume > kMaxPredictedTets)
        fail<ValueError>("--max-volume ", opt.maxVolume, " would give more than ",
                         kMaxPredictedTets, " tets for an enclosed volume of ", enclosed);
    if (opt.targetTets <= 0) {
        summary.tetgenRuns = 1;
        summary.maxVolume = tg.maxVolume;
        return tetrahedralize(surface, tg);
    }
    if (double(opt.targetTets) > kMaxPredictedTets)
        fail<ValueError>("--target-tets ", opt.targetTets, " is above the limit of ",
                         kMaxPredictedTets);
    // TetGen's tets average about half the bound, hence the factor 2 in the first guess.
    const double target = double(opt.targetTets);
    tg.maxVolume = 2.0 * enclosed / target;
    TetMesh best;
    double bestMiss = 1e300, bestVolume = tg.maxVolume;
    for (int run = 0; run < 6; ++run) {
        TetMesh mesh = tetrahedralize(surface, tg);
        ++summary.tetgenRuns;
        const double ratio = double(mesh.numTets()) / target;
        const double miss = std::fabs(std::log(ratio));
        if (miss < bestMiss) {
            bestMiss = miss;
            bestVolume = tg.maxVolume;
            best = std::move(mesh);
        }
        if (ratio > 0.8 && ratio < 1.2) break;
        tg.maxVolume *= ratio;
    }
    summary.maxVolume = bestVolume;
    return best;
}

nlohmann::json toJson(const Mesh2TetOptions& opt, const TetMesh& mesh, const Summary& s) {
    nlohmann::json j;
    j["input"] = opt.input;
    j["output"] = opt.output;
    j["surface_points"] = s.check.numPoints;
    j["surface_triangles"] = s.check.numTriangles;
    j["enclosed_volume"] = std::fabs(s.check.enclosedVolume);
    j["tets"] = mesh.numTets();
    j["vertices"] = mesh.numPoints();
    j["volume"] = s.tetVolume;
    j["volume_rel_error"] = s.volumeError;
    j["quality"] = opt.quality;
    j["max_volume"] = s.maxVolume;
    j["target_tets"] = opt.targetTets;
    j["tetgen_runs"] = s.tetgenRuns;
    j["preserve_surface"] = opt.preserveSurface;
    j["fields"] = mesh.fieldNames();
    j["seconds"] = {{"read", s.secondsRead},
                    {"check", s.secondsCheck},
                    {"tetgen", s.secondsTetgen},
                    {"fields", s.secondsFields},
                    {"write", s.secondsWrite}};
    return j;
}

void printSummary(const Mesh2TetOptions& opt, const TetMesh& mesh, const Summary& s) {
    const double total =
        s.secondsRead + s.secondsCheck + s.secondsTetgen + s.secondsFields + s.secondsWrite;
    std::printf("%s -> %s\n", opt.input.c_str(), opt.output.c_str());
    std::printf("  surface   %lld points, %lld triangles, encloses %.9g%s\n",
                (long long)s.check.numPoints, (long long)s.check.numTriangles,
                std::fabs(s.check.enclosedVolume),
                s.check.enclosedVolume < 0 ? " (wound inward)" : "");
    std::printf("  tets      %zu tets, %zu vertices (%d TetGen run%s%s)\n", mesh.numTets(),
                mesh.numPoints(), s.tetgenRuns, s.tetgenRuns == 1 ? "" : "s",
                s.maxVolume > 0 ? (", max volume " + std::to_string(s.maxVolume)).c_str() : "");
    std::printf("  volume    %.9g (relative error %.2e)\n", s.tetVolume, s.volumeError);
    for (const auto& name : mesh.fieldNames()) std::printf("  field     %s\n", name.c_str());
    std::printf(
        "  time      %.3f s (read %.3f, check %.3f, tetgen %.3f, fields %.3f, "
        "write %.3f)\n",
        total, s.secondsRead, s.secondsCheck, s.secondsTetgen, s.secondsFields, s.secondsWrite);
}

void checkOptions(const Mesh2TetOptions& opt) {
    const auto dot = opt.output.find_last_of('.');
    const std::string ext = dot == std::string::npos ? "" : opt.output.substr(dot);
    if (ext != ".vtu" && ext != ".vtk" && ext != ".node" && ext != ".ele")
        fail<ValueError>(opt.output, ": unknown output format '", ext,
                         "' (expected .vtu, .vtk, .node or .ele)");
    if (opt.quality != 0 && !(opt.quality >= 1))
        fail<ValueError>("--quality must be >= 1 (radius-edge ratio), got ", opt.quality);
    if (!(opt.maxVolume >= 0))
        fail<ValueError>("--max-volume must be positive, got ", opt.maxVolume);
    if (opt.targetTets < 0)
        fail<ValueError>("--target-tets must be positive, got ", opt.targetTets);
    if (opt.maxVolume > 0 && opt.targetTets > 0)
        fail<ValueError>("--max-volume and --target-tets exclude each other");
    if (!opt.grids.empty() && opt.sampleVdb.empty())
        fail<ValueError>("--grids needs --sample FILE.vdb");
}

void runMesh2Tet(const Mesh2TetOptions& opt) {
    checkOptions(opt);
    Summary s;
    auto t0 = std::chrono::steady_clock::now();
    const SurfaceMesh surface = readSurface(opt.input);
    s.secondsRead = secondsSince(t0);

    t0 = std::chrono::steady_clock::now();
    s.check = requireValidSurface(surface, opt.input);
    s.secondsCheck = secondsSince(t0);

    t0 = std::chrono::steady_clock::now();
    TetMesh mesh;
    try {
        mesh = tetrahedralizeToTarget(surface, opt, s);
    } catch (const ConversionError& e) {
        fail<ConversionError>(opt.input, ": ", e.what());
    }
    s.secondsTetgen = secondsSince(t0);

    // The tets must fill exactly what the surface encloses.
    const double enclosed = std::fabs(s.check.enclosedVolume);
    s.tetVolume = tetVolume(mesh);
    s.volumeError = std::fabs(s.tetVolume - enclosed) / enclosed;
    if (!(s.volumeError <= 0.01))
        fail<ConversionError>(opt.input, ": the tets' volume ", s.tetVolume,
                              " differs from the enclosed volume ", enclosed, " by more than 1%");

    t0 = std::chrono::steady_clock::now();
    for (const auto& kind : opt.analytic) addAnalyticField(mesh, kind, kind, opt.threads);
    for (const auto& spec : opt.fields) {
        const auto eq = spec.find('=');
        if (eq == std::string::npos || eq == 0)
            fail<ValueError>("--field '", spec, "': expected NAME=radial|linear|noise");
        addAnalyticField(mesh, spec.substr(0, eq), spec.substr(eq + 1), opt.threads);
    }
#ifdef TETCAST_HAVE_VDB2TET
    if (!opt.sampleVdb.empty()) sampleVdbGrids(mesh, opt.sampleVdb, opt.grids, opt.threads);
#endif
    s.secondsFields = secondsSince(t0);

    t0 = std::chrono::steady_clock::now();
    writeMesh(mesh, opt.output);
    s.secondsWrite = secondsSince(t0);

    if (opt.json)
        std::cout << toJson(opt, mesh, s).dump(2) << "\n";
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
    cmd->add_option("--threads", opt->threads, "Threads for field sampling (0 = all cores)");
    cmd->add_flag("--quiet", opt->quiet, "Print nothing on success");
    cmd->add_flag("--json", opt->json, "Print a JSON summary instead of text");
    cmd->callback([opt] { runMesh2Tet(*opt); });
}

}  // namespace tetcast::cli
