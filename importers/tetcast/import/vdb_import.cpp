// vdb2tet's dispatcher: options, the region, the sampled grids and their tolerances, the choice
// of conversion (voxel_split.cpp, bisection_mesh.cpp, surface_region_mesh.cpp), the error
// measurement (sample_error.cpp) and the report. No OpenVDB header here: the grids are reached
// through vdb_volume.h.
#include <tetcast/import/vdb_import.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/import/bisection_mesh.h>
#include <tetcast/import/sample_error.h>
#include <tetcast/import/vdb_volume.h>
#include <tetcast/render/scene.h>

#include "vdb_import_detail.h"

namespace tetcast {

nlohmann::json VdbToTetReport::toJson() const {
    return {{"grid", gridName},
            {"region", levelSet ? "level set" : "fog"},
            {"meshed_iso", meshedIso},
            {"boundary", boundary},
            {"scheme", scheme},
            {"voxel_fallback", voxelFallback},
            {"measure", measure},
            {"tolerance_text", toleranceText},
            {"tolerance", tolerance},
            {"cap_loosening", capLoosening},
            {"capped", capped},
            {"tets", tets},
            {"vertices", vertices},
            {"voxel_split_tets", voxelSplitTets},
            {"surface_triangles", surfaceTriangles},
            {"interior_points", interiorPoints},
            {"repair_points", repairPoints},
            {"templated_tets", templatedTets},
            {"demoted_blocks", demotedBlocks},
            {"octree_leaves", octreeLeaves},
            {"bisection_leaves", bisectionLeaves},
            {"five_split_cubes", fiveSplitCubes},
            {"bisection_tets", bisectionTets},
            {"collapses", collapses},
            {"collapse_rounds", collapseRounds},
            {"collapse_seconds", collapseSeconds},
            {"collapse_budget_spent", collapseBudgetSpent},
            {"tetgen_runs", tetgenRuns},
            {"volume", volume},
            {"max_error", maxError},
            {"rms_error", rmsError},
            {"max_error_ratio", maxErrorRatio},
            {"error_samples", errorSamples},
            {"samples_over_tolerance", samplesOverTolerance},
            {"tets_over_tolerance", tetsOverTolerance},
            {"seconds", seconds}};
}

std::string VdbToTetReport::warning() const {
    if (!capped && samplesOverTolerance == 0) return "";
    std::ostringstream w;
    w.precision(4);
    if (capped) {
        w << "the tet cap stopped the conversion";
        if (capLoosening > 1) w << " (tolerance loosened " << capLoosening << "x)";
        w << "; ";
    }
    w << samplesOverTolerance << " of " << errorSamples << " samples (in " << tetsOverTolerance
      << " tets) over the tolerance " << toleranceText << " = " << tolerance << ", max error "
      << maxError << " (" << maxErrorRatio << "x the tolerance)";
    return w.str();
}

VdbToTetOptions::Tolerance parseVdbTolerance(const std::string& text) {
    VdbToTetOptions::Tolerance t;
    std::string s = text;
    t.relative = !s.empty() && s.back() == '%';
    if (t.relative) s.pop_back();
    char* end = nullptr;
    const double v = s.empty() ? 0.0 : std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !(v > 0) || !std::isfinite(v))
        fail<ValueError>("tolerance '", text,
                         "': expected a positive number (value units, e.g. 0.05) or a percentage "
                         "of the value range (e.g. 1%)");
    t.value = t.relative ? v / 100.0 : v;
    return t;
}

void loadTransferFunction(const std::string& scenePath, VdbToTetOptions& o) {
    const Scene scene = loadScene(scenePath);
    o.transferFunction = scene.transferFunction;
    o.transferFunctionField = scene.field;
}

namespace vdb_detail {

void Progress::operator()(double p) {
    p = std::clamp(p, 0.0, 1.0);
    if (!mF || p < mLast + 0.005) return;
    mLast = p;
    mF(p);
}

double tetVolume(const TetMesh& m, const Tet& t) {
    return std::abs(orient3dFast(m.points[std::size_t(t[0])], m.points[std::size_t(t[1])],
                                 m.points[std::size_t(t[2])], m.points[std::size_t(t[3])])) /
           6.0;
}

int workerSlot(int n) {
    if (n == 1) return 0;
    const int i = currentThreadIndex();
    if (i >= n) fail<Error>("vdb2tet: worker index ", i, " outside the arena of ", n);
    return i;
}

namespace {

// The checks a level set's iso value and a fog's cutoff share: finite, the background outside
// the region (`region`, as text), and some voxel inside (one that has `inside`).
void checkThreshold(const VdbScalarGrid& grid, const std::string& where, const Region& r,
                    const char* what, const char* region, const char* inside) {
    const double bg = grid.background();
    if (!std::isfinite(r.iso)) fail<ValueError>(where, ": ", what, " must be finite");
    if (r.insideBelow ? bg < r.iso : bg > r.iso)
        fail<ValueError>(where, ": ", what, " ", r.iso, r.insideBelow ? " is above" : " is below",
                         " the background ", bg, ", so the region ", region, " would be unbounded");
    if (grid.countInsideVoxels(r.iso, r.insideBelow) == 0) {
        const auto range = grid.activeRange();
        fail<ValueError>(where, ": ", what, " ", r.iso, " selects nothing (no voxel has ", inside,
                         "; active values range over [", range[0], ", ", range[1], "])");
    }
}

}  // namespace

Region selectRegion(const VdbScalarGrid& grid, const VdbToTetOptions& o) {
    const std::string where = grid.path() + ": grid '" + grid.name() + "'";
    const double bg = grid.background();
    const auto range = grid.activeRange();
    Region r;
    if (grid.isLevelSet()) {
        if (o.cutoff)
            fail<ValueError>(where,
                             " is a level set: its region is phi < iso; use an iso value,"
                             " not a cutoff");
        r.insideBelow = true;
        r.iso = r.meshedIso = o.isoValue;
        checkThreshold(grid, where, r, "iso value", "phi < iso", "phi < iso");
        return r;
    }
    if (o.isoValue != 0.0)
        fail<ValueError>(where, " is a ", grid.info().gridClass,
                         ": its region is value > cutoff; use a cutoff, not an iso value");
    r.insideBelow = false;
    r.iso = o.cutoff.value_or(bg);
    checkThreshold(grid, where, r, "cutoff", "value > cutoff", "a value above it");
    // At exactly the background the surface would run through the outside voxels themselves
    // and touch itself across one-voxel gaps; a hair above it, it does not.
    r.meshedIso = r.iso;
    if (r.iso <= bg) r.meshedIso = bg + 1e-3 * (range[1] - bg);
    return r;
}

SamplerBank::SamplerBank(const std::vector<const VdbScalarGrid*>& grids, int threads)
    : mThreads(resolveThreadCount(threads)) {
    mSamplers.resize(std::size_t(mThreads));
    for (auto& set : mSamplers)
        for (const auto* g : grids) set.push_back(g->sampler());
}

std::string fieldName(const VdbScalarGrid& g) {
    return g.name().empty() ? "grid" : g.name();
}

void sampleFields(TetMesh& mesh, const std::vector<const VdbScalarGrid*>& grids, SamplerBank& bank,
                  int threads) {
    for (std::size_t g = 0; g < grids.size(); ++g) {
        std::vector<double> v(mesh.points.size());
        parallelFor(
            0, std::int64_t(v.size()), 4096,
            [&](std::int64_t b, std::int64_t e) {
                VdbSampler& s = bank.at(workerSlot(bank.threads()), g);
                for (std::int64_t i = b; i < e; ++i) {
                    const Vec3d& p = mesh.points[std::size_t(i)];
                    // A lattice point carries the voxel's own value, not a rounded trilinear one.
                    const Vec3d ijk = grids[g]->worldToIndex(p);
                    const Vec3d r{std::round(ijk.x), std::round(ijk.y), std::round(ijk.z)};
                    const bool onLattice = std::abs(ijk.x - r.x) < 1e-6 &&
                                           std::abs(ijk.y - r.y) < 1e-6 &&
                                           std::abs(ijk.z - r.z) < 1e-6;
                    v[std::size_t(i)] =
                        onLattice
                            ? s.voxel({std::int32_t(r.x), std::int32_t(r.y), std::int32_t(r.z)})
                            : s.sample(p);
                }
            },
            threads);
        mesh.addField(fieldName(*grids[g]), FieldAssociation::Point, std::move(v));
    }
}

#ifndef TETCAST_VDB_HAVE_TETGEN
TetMesh surfaceRegionMesh(const VdbScalarGrid& region, const Region&, const VdbToTetOptions&,
                          double, const std::vector<const VdbScalarGrid*>&, SamplerBank&, Progress&,
                          VdbToTetReport&) {
    fail<ConversionError>(region.path(), ": grid '", region.name(),
                          "': the surface boundary (a level set, or fog at a --cutoff) needs "
                          "TetGen, and this build has none (TETCAST_WITH_TETGEN=OFF); use "
                          "--boundary cells or --mode voxels");
}
#endif

}  // namespace vdb_detail

using namespace vdb_detail;

namespace {

/// Each grid's tolerance in value units, or the transfer function's.
SampleTolerance resolveTolerance(const VdbToTetOptions& o,
                                 const std::vector<const VdbScalarGrid*>& grids,
                                 const std::string& path, VdbToTetReport& rep) {
    SampleTolerance t;
    std::ostringstream text;
    text << (o.tolerance.relative ? o.tolerance.value * 100 : o.tolerance.value)
         << (o.tolerance.relative ? "%" : "");
    rep.toleranceText = text.str();
    if (o.transferFunction) {
        const std::string field =
            o.transferFunctionField.empty() ? fieldName(*grids.front()) : o.transferFunctionField;
        std::size_t g = 0;
        while (g < grids.size() && fieldName(*grids[g]) != field) ++g;
        if (g == grids.size())
            fail<ValueError>(path, ": the transfer function's field '", field,
                             "' is not among the grids converted (use --sample or --grid)");
        t.tf = &*o.transferFunction;
        // A ray sees the interpolation everywhere, not only at the samples.
        t.interpolant = true;
        t.tfGrid = g;
        // Relative: of the largest opacity or premultiplied colour a ray through one voxel cell
        // (its diagonal) can see, the measure's range at the voxel split's scale.
        t.tfTolerance = o.tolerance.value;
        if (o.tolerance.relative) {
            const double h = std::sqrt(3.0) * grids[g]->voxelSize();
            const double alpha = -std::expm1(-o.transferFunction->maxSigma() * h);
            t.tfTolerance *= std::max(1.0, o.transferFunction->maxColour()) * alpha;
            if (!(t.tfTolerance > 0))
                fail<ValueError>(path, ": the transfer function is transparent everywhere");
        }
        rep.measure = "samples after the transfer function";
        rep.tolerance = t.tfTolerance;
        return t;
    }
    for (const VdbScalarGrid* g : grids) {
        double tol = o.tolerance.value;
        if (o.tolerance.relative) {
            const auto range = g->activeRange();
            const double lo = std::min(range[0], g->background());
            const double hi = std::max(range[1], g->background());
            // A constant grid: anything passes, but the tolerance must stay positive.
            tol = std::max(o.tolerance.value * (hi - lo),
                           1e-12 * std::max({1.0, std::abs(lo), std::abs(hi)}));
        }
        t.absolute.push_back(tol);
    }
    rep.measure = "samples";
    rep.tolerance = t.absolute.front();
    return t;
}

/// The cells the voxel split covers, by longest-edge bisection, never more tets than it.
TetMesh adaptiveCells(const VdbScalarGrid& region, const Region& r, const VdbToTetOptions& o,
                      const SampleTolerance& tol, const std::vector<const VdbScalarGrid*>& grids,
                      SamplerBank& bank, Progress& progress, VdbToTetReport& rep) {
    const std::string where = region.path() + ": grid '" + region.name() + "'";
    LatticeRegion lattice{&region, r.iso, r.insideBelow};
    // Fog at the background cutoff: outside the region is the background, data like any other.
    lattice.coverBeyond = !r.insideBelow && r.iso <= region.background();
    std::optional<BisectionMesh> tree;
    if (!loosenUnderCap(rep, [&](double factor) {
            tree.emplace(lattice, grids, tol.scaled(factor), o.maxTets, 6, o.threads);
            return !tree->overLimit();
        }))
        fail<ConversionError>(where, ": even the coarsest bisection makes more than ", o.maxTets,
                              " tets (the cap)");
    progress(0.6);
    rep.voxelSplitTets = 5 * tree->regionCells();
    rep.bisectionLeaves = tree->leavesPerDepth();
    rep.fiveSplitCubes = tree->fiveSplitCubes();
    rep.bisectionTets = tree->size();
    // Auto: without a transfer function (with one, the measure between the samples makes the
    // pass several times the voxel split's time), and on a work budget of collapseBudget units
    // (vertex plans, tet tests) per bisection tet, a bound on the conversion's time (2.5 runs the
    // procedural cloud's and the Mantaflow smoke's passes to the end); On: to the end.
    const bool collapse = o.collapse == VdbToTetOptions::Collapse::On ||
                          (o.collapse == VdbToTetOptions::Collapse::Auto && !tol.tf);
    if (collapse) {
        const auto t0 = std::chrono::steady_clock::now();
        collapse::Options co;
        co.threads = o.threads;
        if (o.collapse == VdbToTetOptions::Collapse::Auto)
            co.maxWork = std::size_t(o.collapseBudget * double(rep.bisectionTets)) + 1;
        const collapse::Stats cs = tree->collapse(co);
        rep.collapses = cs.collapses;
        rep.collapseRounds = cs.rounds;
        rep.collapseBudgetSpent = cs.budgetSpent;
        rep.collapseSeconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    if (tree->size() > rep.voxelSplitTets && rep.voxelSplitTets <= o.maxTets) {
        // Kuhn tets of one-voxel cubes cost 6 a cell where the 5-split cannot replace them (at
        // the region's edge): where that outweighs the coarse parts, the voxel split is smaller.
        tree.reset();
        rep.voxelFallback = true;
        rep.bisectionLeaves.clear();
        rep.fiveSplitCubes = 0;
        rep.bisectionTets = 0;
        rep.collapses = 0;
        rep.collapseRounds = 0;
        rep.collapseSeconds = 0.0;
        rep.collapseBudgetSpent = false;
        return voxelSplit(region, r, o, grids, bank, progress);
    }
    BisectionParts parts = tree->build();
    tree.reset();
    TetMesh mesh;
    mesh.points = std::move(parts.points);
    mesh.tets = std::move(parts.tets);
    progress(0.7);
    sampleFields(mesh, grids, bank, o.threads);
    return mesh;
}

}  // namespace

TetMesh vdbToTet(const std::string& vdbPath, const VdbToTetOptions& o, VdbToTetReport* report) {
    const auto start = std::chrono::steady_clock::now();
    Progress progress(o.progress);
    if (!(o.tolerance.value > 0) || !std::isfinite(o.tolerance.value))
        fail<ValueError>(vdbPath, ": tolerance must be positive (got ", o.tolerance.value, ")");
    if (!(o.adaptivity >= 0 && o.adaptivity <= 1))
        fail<ValueError>(vdbPath, ": adaptivity must be in [0, 1] (got ", o.adaptivity, ")");
    if (o.maxTets < 5) fail<ValueError>(vdbPath, ": the tet cap must be at least 5");

    VdbFile file(vdbPath);
    std::vector<VdbScalarGrid> owned;
    owned.reserve(1 + o.sampleGrids.size());
    owned.push_back(file.readScalarGrid(o.grid));
    const VdbScalarGrid& region = owned.front();
    const Region r = selectRegion(region, o);

    // The sampled grids, region grid for "", each once, in the order asked.
    std::vector<std::string> names = o.sampleGrids;
    if (names.empty()) names.push_back("");
    std::vector<const VdbScalarGrid*> grids;
    std::vector<std::string> seen;
    for (std::string n : names) {
        if (n.empty()) n = region.name();
        if (std::find(seen.begin(), seen.end(), n) != seen.end()) continue;
        seen.push_back(n);
        if (n == region.name()) {
            grids.push_back(&region);
        } else {
            owned.push_back(file.readScalarGrid(n));
            grids.push_back(&owned.back());
        }
    }
    // The measure runs on the region grid's lattice: put it first.
    const bool regionAdded = std::find(grids.begin(), grids.end(), &region) == grids.end();
    if (regionAdded) grids.insert(grids.begin(), &region);
    progress(0.05);
    SamplerBank bank(grids, o.threads);

    VdbToTetReport rep;
    rep.gridName = region.name();
    rep.levelSet = r.insideBelow;
    rep.meshedIso = o.mode == VdbToTetOptions::Mode::Voxels ? r.iso : r.meshedIso;
    const SampleTolerance tol = resolveTolerance(o, grids, vdbPath, rep);
    bool cells = o.boundary == VdbToTetOptions::Boundary::Cells;
    if (o.boundary == VdbToTetOptions::Boundary::Auto) cells = !r.insideBelow && !o.cutoff;
    TetMesh mesh;
    if (o.mode == VdbToTetOptions::Mode::Voxels) {
        rep.scheme = "voxels";
        mesh = voxelSplit(region, r, o, grids, bank, progress);
        rep.voxelSplitTets = mesh.tets.size();
    } else if (cells) {
        rep.boundary = "cells";
        rep.meshedIso = r.iso;
        mesh = adaptiveCells(region, r, o, tol, grids, bank, progress, rep);
        rep.scheme = rep.voxelFallback ? "voxels" : "bisection";
    } else {
        if (o.transferFunction)
            fail<ValueError>(vdbPath, ": grid '", region.name(),
                             "': a transfer function needs the cells boundary (fog at the "
                             "default cutoff, or --boundary cells)");
        rep.boundary = "surface";
        rep.scheme = "tetgen";
        mesh = surfaceRegionMesh(region, r, o, tol.of(0), grids, bank, progress, rep);
    }
    if (mesh.tets.empty())
        fail<ConversionError>(vdbPath, ": grid '", region.name(), "': the conversion made no tets");
    progress(0.85);

    std::vector<const std::vector<double>*> fields;
    for (const VdbScalarGrid* g : grids) fields.push_back(&mesh.findField(fieldName(*g))->values);
    const SampleError err = measureSampleError(mesh, grids, fields, tol, o.threads);
    // The region grid was added for the measure only: its field goes if it was not asked for.
    if (regionAdded) {
        TetMesh kept;
        kept.points = std::move(mesh.points);
        kept.tets = std::move(mesh.tets);
        for (std::size_t g = 1; g < grids.size(); ++g) {
            const std::string n = fieldName(*grids[g]);
            kept.addField(n, FieldAssociation::Point, std::move(mesh.findField(n)->values));
        }
        mesh = std::move(kept);
    }
    rep.tets = mesh.tets.size();
    rep.vertices = mesh.points.size();
    for (const Tet& t : mesh.tets) rep.volume += tetVolume(mesh, t);
    rep.maxError = err.max;
    rep.rmsError = err.rms;
    rep.maxErrorRatio = err.maxRatio;
    rep.errorSamples = err.samples;
    rep.samplesOverTolerance = err.samplesOver;
    rep.tetsOverTolerance = err.tetsOver;
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    progress(1.0);
    if (report) *report = rep;
    return mesh;
}

void sampleVdbGrids(TetMesh& mesh, const std::string& vdbPath,
                    const std::vector<std::string>& names, int threads) {
    VdbFile file(vdbPath);
    std::vector<VdbScalarGrid> owned;
    owned.reserve(std::max<std::size_t>(1, names.size()));
    std::vector<const VdbScalarGrid*> grids;
    // No names: the first float or double grid (an error naming the file if there is none).
    const std::vector<std::string> chosen = names.empty() ? std::vector<std::string>{""} : names;
    for (const auto& n : chosen) {
        owned.push_back(file.readScalarGrid(n));
        grids.push_back(&owned.back());
    }
    SamplerBank bank(grids, threads);
    sampleFields(mesh, grids, bank, threads);
}

std::vector<std::string> listVdbGrids(const std::string& vdbPath) {
    VdbFile file(vdbPath);
    std::vector<std::string> out;
    for (const auto& g : file.grids())
        out.push_back(g.name + " (" + g.valueType + ", " + g.gridClass + ")");
    return out;
}

}  // namespace tetcast
