// tetcast vdb2tet IN.vdb OUT.vtu: one region of a VDB volume to a tet grid with sampled fields.
// tetcast example-vdb OUT.vdb: writes a procedural VDB for the demo.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <tetcast/core/error.h>
#include <tetcast/core/memory.h>
#include <tetcast/core/parallel.h>
#include <tetcast/import/vdb_example.h>
#include <tetcast/import/vdb_import.h>
#include <tetcast/io/mesh_io.h>

#include "commands.h"

namespace tetcast::cli {

namespace {

struct Vdb2TetArgs {
    std::string input, output;
    std::string grid;
    std::vector<std::string> sample;
    std::optional<double> iso, cutoff;
    std::string tolerance = "1%";
    std::string transferFunction;
    long long maxTets = 2'000'000;  // signed: a size_t option would take "-1" as 2^64 - 1
    double adaptivity = 0.0;
    std::string mode = "adaptive";
    std::string boundary = "auto";
    int threads = 0;
    bool quiet = false;
    bool json = false;
    std::string collapse = "auto";
};

bool hasMeshExtension(const std::string& path) {
    for (const char* ext : {".vtu", ".vtk", ".node", ".ele"}) {
        const std::string e(ext);
        if (path.size() > e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0)
            return true;
    }
    return false;
}

nlohmann::json toJson(const Vdb2TetArgs& a, const VdbToTetReport& r) {
    nlohmann::json j = r.toJson();
    j["input"] = a.input;
    j["output"] = a.output;
    j["mode"] = a.mode;
    j["transfer_function"] = a.transferFunction;
    j["peak_rss_bytes"] = peakRssBytes();
    return j;
}

void runVdb2Tet(const Vdb2TetArgs& a) {
    if (!hasMeshExtension(a.output))
        fail<ValueError>(a.output, ": unknown output format (use .vtu, .vtk, .node or .ele)");
    VdbToTetOptions o;
    o.grid = a.grid;
    o.sampleGrids = a.sample;
    if (a.iso) o.isoValue = *a.iso;
    o.cutoff = a.cutoff;
    try {
        o.tolerance = parseVdbTolerance(a.tolerance);
    } catch (const ValueError& e) {
        fail<ValueError>("--", e.what());  // "--tolerance '0': expected ..."
    }
    if (!a.transferFunction.empty()) loadTransferFunction(a.transferFunction, o);
    if (a.maxTets < 1) fail<ValueError>("--max-tets ", a.maxTets, ": must be >= 1");
    o.maxTets = std::size_t(a.maxTets);
    o.adaptivity = a.adaptivity;
    o.collapse = a.collapse == "on"    ? VdbToTetOptions::Collapse::On
                 : a.collapse == "off" ? VdbToTetOptions::Collapse::Off
                                       : VdbToTetOptions::Collapse::Auto;
    o.mode = a.mode == "voxels" ? VdbToTetOptions::Mode::Voxels : VdbToTetOptions::Mode::Adaptive;
    o.boundary = a.boundary == "cells"     ? VdbToTetOptions::Boundary::Cells
                 : a.boundary == "surface" ? VdbToTetOptions::Boundary::Surface
                                           : VdbToTetOptions::Boundary::Auto;
    if (a.threads < 0) fail<ValueError>("--threads: ", a.threads, " must be >= 0");
    o.threads = capThreadCount(a.threads, "tetcast vdb2tet");
    const bool showProgress = !a.quiet && isatty(STDERR_FILENO);
    // Only conversions that take a while show it (none of the quick ones flicker a line).
    const auto start = std::chrono::steady_clock::now();
    bool shown = false;
    if (showProgress)
        o.progress = [&](double p) {
            if (std::chrono::steady_clock::now() - start < std::chrono::seconds(2)) return;
            shown = true;
            std::fprintf(stderr, "\rvdb2tet: %3d%%", int(p * 100.0));
        };
    VdbToTetReport r;
    TetMesh mesh;
    try {
        mesh = vdbToTet(a.input, o, &r);
    } catch (...) {
        if (shown) std::fputc('\n', stderr);
        throw;
    }
    if (shown) std::fputc('\n', stderr);
    writeMesh(mesh, a.output);
    // Whatever else is asked (--quiet, --json), a missed tolerance is said on stderr.
    const std::string warning = r.warning();
    if (!warning.empty()) std::fprintf(stderr, "vdb2tet: warning: %s\n", warning.c_str());
    if (a.json) {
        std::cout << toJson(a, r).dump(2) << "\n";
        return;
    }
    if (a.quiet) return;
    std::printf("vdb2tet: %s grid '%s' (%s, region %s %g) -> %s\n", a.input.c_str(),
                r.gridName.c_str(), r.levelSet ? "level set" : "fog",
                r.levelSet ? "phi <" : "value >", r.meshedIso, a.output.c_str());
    std::printf("  %zu tets, %zu vertices (%s", r.tets, r.vertices, a.mode.c_str());
    if (o.mode == VdbToTetOptions::Mode::Adaptive && r.boundary == "cells")
        std::printf(", cells boundary, %s; the voxel split: %zu tets, %.2fx as many",
                    r.voxelFallback ? "the voxel split (fewer tets than bisection)"
                    : r.collapses > 0 ? "bisection of Kuhn cubes, edge collapses"
                                      : "bisection of Kuhn cubes",
                    r.voxelSplitTets, double(r.voxelSplitTets) / double(r.tets));
    else if (o.mode == VdbToTetOptions::Mode::Adaptive)
        std::printf(
            ", %zu from lattice blocks, %zu boundary triangles, %zu interior + %zu repair points, "
            "%d TetGen run%s",
            r.templatedTets, r.surfaceTriangles, r.interiorPoints, r.repairPoints, r.tetgenRuns,
            r.tetgenRuns == 1 ? "" : "s");
    std::printf(")%s\n", r.capped ? ", stopped at the tet cap" : "");
    std::printf(
        "  error at the VDB's samples (%s%s): max %.3g, rms %.3g over %zu samples (tolerance %s = "
        "%.3g, %zu samples over)\n",
        r.measure.c_str(),
        r.measure == "samples after the transfer function" ? ", and between them" : "", r.maxError,
        r.rmsError, r.errorSamples, r.toleranceText.c_str(), r.tolerance, r.samplesOverTolerance);
    std::printf("  volume %.6g, %.2f s, peak memory %.0f MiB\n", r.volume, r.seconds,
                double(peakRssBytes()) / (1024.0 * 1024.0));
}

}  // namespace

void addVdb2TetCommand(CLI::App& app) {
    auto a = std::make_shared<Vdb2TetArgs>();
    auto* cmd = app.add_subcommand(
        "vdb2tet", "Convert the region of an OpenVDB grid to a tet grid with sampled fields");
    cmd->add_option("input", a->input, "Input .vdb file")->required();
    cmd->add_option("output", a->output, "Output tet grid (.vtu, .vtk, .node)")->required();
    cmd->add_option("--grid", a->grid, "Grid that defines the region (default: first scalar grid)");
    cmd->add_option("--sample", a->sample, "Grids to sample onto the vertices (default: --grid)")
        ->delimiter(',');
    cmd->add_option("--iso", a->iso, "Level sets: the region is phi < ISO (default 0)");
    cmd->add_option("--cutoff", a->cutoff,
                    "Fog volumes: the region is value > CUTOFF (default: > 0)");
    cmd->add_option("--tolerance", a->tolerance,
                    "Max |linear interpolation - voxel value| at the samples in each tet: value "
                    "units (0.05) or a percentage of each grid's value range (1%); with "
                    "--transfer-function, opacity and premultiplied colour (a percentage: of "
                    "the most a ray through one voxel cell sees)")
        ->capture_default_str();
    cmd->add_option("--transfer-function", a->transferFunction,
                    "Scene file: measure the error after its transfer function (on its field), "
                    "at the samples and between them against the voxel split's interpolation, "
                    "and end the region where it is transparent (adaptive, cells boundary)");
    cmd->add_option("--max-tets", a->maxTets, "Cap on the tet count")->capture_default_str();
    cmd->add_option("--adaptivity", a->adaptivity, "Boundary mesh adaptivity in [0, 1]")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1.0));
    cmd->add_option("--mode", a->mode,
                    "adaptive (as coarse as the tolerance allows) or voxels (5 tets per voxel "
                    "cell: exact, the finest)")
        ->capture_default_str()
        ->check(CLI::IsMember({"adaptive", "voxels"}));
    cmd->add_option("--boundary", a->boundary,
                    "adaptive mode: cells (those the voxel split covers), surface (the iso-surface "
                    "at the cutoff, with TetGen) or auto (cells for fog at the default cutoff)")
        ->capture_default_str()
        ->check(CLI::IsMember({"auto", "cells", "surface"}));
    cmd->add_option("--collapse", a->collapse,
                    "adaptive mode, cells boundary: edge collapses that stretch the bisection "
                    "mesh's tets along the field, within the tolerance: on, off, or auto (on "
                    "without --transfer-function)")
        ->capture_default_str()
        ->check(CLI::IsMember({"auto", "on", "off"}));
    cmd->add_option("--threads", a->threads, "Threads (0 = all cores)")->capture_default_str();
    cmd->add_flag("--quiet", a->quiet, "No progress and no summary");
    cmd->add_flag("--json", a->json, "Print the report as JSON");
    cmd->callback([a] { runVdb2Tet(*a); });
}

void addExampleVdbCommand(CLI::App& app) {
    struct Args {
        std::string output;
        std::string kind = "smoke";
        ExampleVdbOptions options;
    };
    auto a = std::make_shared<Args>();
    auto* cmd = app.add_subcommand("example-vdb", "Write a procedural OpenVDB volume");
    cmd->add_option("output", a->output, "Output .vdb file")->required();
    cmd->add_option("--kind", a->kind,
                    "smoke (fog grids density + temperature), cloud (fog density with a soft "
                    "edge), blobs (fog density: overlapping Gaussians), sphere or torus (level "
                    "set sdf + fog density)")
        ->capture_default_str()
        ->check(CLI::IsMember({"smoke", "cloud", "blobs", "sphere", "torus"}));
    cmd->add_option("--radius", a->options.radius, "Radius in world units")->capture_default_str();
    cmd->add_option("--voxel-size", a->options.voxelSize, "Voxel edge in world units")
        ->capture_default_str();
    cmd->add_option("--edge", a->options.edge, "cloud: width of the soft edge in world units")
        ->capture_default_str();
    cmd->callback([a] {
        a->options.kind = parseExampleVdbKind(a->kind);
        writeExampleVdb(a->output, a->options);
        std::string grids;
        for (const auto& g : listVdbGrids(a->output)) grids += (grids.empty() ? "" : ", ") + g;
        std::printf("example-vdb: wrote %s: %s\n", a->output.c_str(), grids.c_str());
    });
}

}  // namespace tetcast::cli
