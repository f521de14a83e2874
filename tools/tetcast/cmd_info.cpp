// tetcast info MESH: reads and validates a tet grid, builds its topology, prints statistics.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/io/vtk_types.h>
#include <tetcast/tet/mesh_stats.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>

#include "commands.h"

namespace tetcast::cli {

namespace {

struct InfoOptions {
    std::string path;
    bool json = false;
    bool allowNonFinite = false;
    int threads = 0;
};

struct Timings {
    double read = 0, validate = 0, stats = 0;
};

const char* associationName(FieldAssociation a) {
    return a == FieldAssociation::Point ? "point" : "cell";
}

std::string formatBytes(std::size_t bytes) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.1f MiB", double(bytes) / (1024.0 * 1024.0));
    return buf;
}

nlohmann::json toJson(const InfoOptions& opt, const MeshStats& s, const ValidationReport& r,
                      const Timings& t, const MeshReadReport& read) {
    using nlohmann::json;
    json j;
    j["file"] = opt.path;
    j["vertices"] = s.vertices;
    j["tets"] = s.tets;
    j["faces"] = s.faces;
    j["boundary_faces"] = s.boundaryFaces;
    j["components"] = s.components;
    json cells = json::object();
    for (std::size_t type = 0; type < read.cellsOfType.size(); ++type)
        if (read.cellsOfType[type] > 0)
            cells[vtkCellTypeName(std::int64_t(type))] = read.cellsOfType[type];
    j["cells_read"] = cells;
    j["tets_made"] = read.tetsMade;
    j["steiner_points"] = read.steinerPoints;
    j["notes"] = read.notes;
    if (s.bounds.empty())
        j["bounds"] = nullptr;
    else
        j["bounds"] = {{"min", {s.bounds.lo.x, s.bounds.lo.y, s.bounds.lo.z}},
                       {"max", {s.bounds.hi.x, s.bounds.hi.y, s.bounds.hi.z}}};
    j["volume"] = s.totalVolume;
    j["volume_min"] = s.minVolume;
    j["volume_max"] = s.maxVolume;
    j["min_dihedral_deg"] = s.minDihedralDeg;
    j["max_dihedral_deg"] = s.maxDihedralDeg;
    j["zero_volume_tets"] = s.zeroVolumeTets;
    j["inverted_fixed"] = r.invertedFixed;
    j["folded_tets"] = r.folds.foldedTets;
    j["folded_faces"] = r.folds.foldedFaces;
    j["folded_tet_ids"] = r.folds.foldedTetIds;
    j["non_finite_points"] = r.nonFinitePoints;
    j["non_finite_values"] = r.nonFiniteValues;
    json fields = json::array();
    for (const auto& f : s.fields)
        fields.push_back({{"name", f.name},
                          {"association", associationName(f.association)},
                          {"components", f.components},
                          {"min", f.min},
                          {"max", f.max},
                          {"non_finite", f.nonFinite}});
    j["fields"] = fields;
    j["memory_bytes"] = s.meshBytes + s.topologyBytes;
    j["mesh_bytes"] = s.meshBytes;
    j["topology_bytes"] = s.topologyBytes;
    j["seconds"] = {{"read", t.read}, {"validate_and_topology", t.validate}, {"stats", t.stats}};
    return j;
}

void printText(const InfoOptions& opt, const MeshStats& s, const ValidationReport& r,
               const Timings& t, const MeshReadReport& read) {
    std::printf("%s\n", opt.path.c_str());
    std::string cells;
    for (std::size_t type = 0; type < read.cellsOfType.size(); ++type)
        if (read.cellsOfType[type] > 0)
            cells += (cells.empty() ? "" : ", ") + std::to_string(read.cellsOfType[type]) + " " +
                     vtkCellTypeName(std::int64_t(type));
    if (!cells.empty()) {
        std::printf("  cells read       %s\n", cells.c_str());
        std::printf("  tets made        %llu", static_cast<unsigned long long>(read.tetsMade));
        if (read.steinerPoints > 0)
            std::printf(" (%llu Steiner points added)",
                        static_cast<unsigned long long>(read.steinerPoints));
        std::printf("\n");
    }
    for (const std::string& note : read.notes) std::printf("  note             %s\n", note.c_str());
    std::printf("  vertices         %zu\n", s.vertices);
    std::printf("  tets             %zu\n", s.tets);
    std::printf("  faces            %zu (%zu on the boundary)\n", s.faces, s.boundaryFaces);
    std::printf("  components       %zu\n", s.components);
    if (!s.bounds.empty())
        std::printf("  bounds           [%.9g, %.9g, %.9g] - [%.9g, %.9g, %.9g]\n", s.bounds.lo.x,
                    s.bounds.lo.y, s.bounds.lo.z, s.bounds.hi.x, s.bounds.hi.y, s.bounds.hi.z);
    std::printf("  volume           %.9g (tets from %.3g to %.3g)\n", s.totalVolume, s.minVolume,
                s.maxVolume);
    std::printf("  dihedral angles  %.2f to %.2f deg\n", s.minDihedralDeg, s.maxDihedralDeg);
    std::printf("  zero-volume tets %zu\n", s.zeroVolumeTets);
    std::printf("  inverted, fixed  %zu (orientation flipped; harmless)\n", r.invertedFixed);
    if (r.folds.foldedTets > 0) {
        // Not a flip: these tets overlap a neighbour (folds.h); the render says how it draws them.
        std::printf("  FOLDED           %zu tets overlap a neighbour across %zu faces; tets",
                    r.folds.foldedTets, r.folds.foldedFaces);
        for (Index id : r.folds.foldedTetIds) std::printf(" %lld", static_cast<long long>(id));
        if (r.folds.foldedTets > r.folds.foldedTetIds.size()) std::printf(" ...");
        std::printf("\n");
    }
    if (r.nonFinitePoints + r.nonFiniteValues > 0)
        std::printf("  non-finite       %zu vertices, %zu field values\n", r.nonFinitePoints,
                    r.nonFiniteValues);
    std::printf("  fields           %zu\n", s.fields.size());
    for (const auto& f : s.fields) {
        std::printf("    %-14s %-5s [%.9g, %.9g]", f.name.c_str(), associationName(f.association),
                    f.min, f.max);
        if (f.components != 1)
            std::printf(" (%d components; range of the magnitude; name:x|y|z|K for one)",
                        f.components);
        if (f.nonFinite > 0) std::printf(" (%zu non-finite)", f.nonFinite);
        std::printf("\n");
    }
    std::printf("  memory           %s (mesh %s, topology %s)\n",
                formatBytes(s.meshBytes + s.topologyBytes).c_str(),
                formatBytes(s.meshBytes).c_str(), formatBytes(s.topologyBytes).c_str());
    std::printf("  time             read %.3f s, validate+topology %.3f s, stats %.3f s\n", t.read,
                t.validate, t.stats);
}

void runInfo(const InfoOptions& opt) {
    using Clock = std::chrono::steady_clock;
    auto seconds = [](Clock::time_point a, Clock::time_point b) {
        return std::chrono::duration<double>(b - a).count();
    };
    Timings t;
    const auto t0 = Clock::now();
    MeshReadReport read;
    TetMesh mesh = readMesh(opt.path, &read);
    const auto t1 = Clock::now();
    ValidationOptions vopt;
    vopt.name = opt.path;
    vopt.allowNonFinite = opt.allowNonFinite;
    if (opt.threads < 0) fail<ValueError>("--threads: ", opt.threads, " must be >= 0");
    const int threads = capThreadCount(opt.threads, "tetcast info");
    vopt.threads = threads;
    Topology topo;
    vopt.checkFolds = true;
    const ValidationReport report = validateMesh(mesh, vopt, &topo);
    const auto t2 = Clock::now();
    const MeshStats stats = computeMeshStats(mesh, topo, threads);
    const auto t3 = Clock::now();
    t.read = seconds(t0, t1);
    t.validate = seconds(t1, t2);
    t.stats = seconds(t2, t3);
    if (opt.json)
        std::cout << toJson(opt, stats, report, t, read).dump(2) << '\n';
    else
        printText(opt, stats, report, t, read);
}

}  // namespace

void addInfoCommand(CLI::App& app) {
    auto opt = std::make_shared<InfoOptions>();
    auto* cmd = app.add_subcommand(
        "info", "Read and validate a tet grid (.vtu, .vtk, .node/.ele) and print its statistics");
    cmd->add_option("mesh", opt->path, "Mesh file")->required();
    cmd->add_flag("--json", opt->json, "Print one JSON object instead of text");
    cmd->add_option("--threads", opt->threads, "Threads (0 = all cores, 1 = serial)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_flag("--allow-nonfinite", opt->allowNonFinite,
                  "Accept NaN or infinite coordinates and field values (counted)");
    cmd->callback([opt] { runInfo(*opt); });
}

}  // namespace tetcast::cli
