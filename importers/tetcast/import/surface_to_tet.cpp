// The mesh2tet conversion shared by the tool and the Python module.
#include <tetcast/import/surface_to_tet.h>

#include <chrono>
#include <cmath>

#include <nlohmann/json.hpp>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/tetgen/tetgen_bridge.h>

namespace tetcast {
namespace {

/// Above this many predicted tets we refuse rather than let TetGen exhaust memory.
constexpr double kMaxPredictedTets = kMaxSurfaceToTetTets;
/// Tries of the volume bound when aiming at a tet count.
constexpr int kTargetRuns = 6;

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double sumTetVolumes(const TetMesh& mesh) {
    double sum = 0;
    for (const Tet& t : mesh.tets)
        sum += orient3dFast(mesh.points[std::size_t(t[0])], mesh.points[std::size_t(t[1])],
                            mesh.points[std::size_t(t[2])], mesh.points[std::size_t(t[3])]);
    return sum / 6.0;
}

void checkOptions(const SurfaceToTetOptions& o) {
    if (o.quality != 0 && !(o.quality >= 1))
        fail<ValueError>("quality must be >= 1 (radius-edge ratio), got ", o.quality);
    if (!(o.maxVolume >= 0)) fail<ValueError>("max volume must be positive, got ", o.maxVolume);
    if (o.targetTets < 0) fail<ValueError>("target tets must be positive, got ", o.targetTets);
    if (o.maxVolume > 0 && o.targetTets > 0)
        fail<ValueError>("max volume and target tets exclude each other");
    if (double(o.targetTets) > kMaxPredictedTets)
        fail<ValueError>("target tets ", o.targetTets, " is above the limit of ",
                         kMaxPredictedTets);
    for (const auto& [name, kind] : o.analyticFields)
        if (kind != "radial" && kind != "linear" && kind != "noise")
            fail<ValueError>("field '", name, "': unknown analytic field '", kind,
                             "' (expected radial, linear or noise)");
}

/// Tetrahedralizes; with a target, adjusts the volume bound until the count is within 20% (the
/// count is roughly inversely proportional to the bound) and keeps the closest run.
TetMesh tetrahedralizeToTarget(const SurfaceMesh& surface, const SurfaceToTetOptions& o,
                               double enclosed, SurfaceToTetReport& r) {
    TetgenOptions tg;
    tg.radiusEdgeRatio = o.quality;
    tg.preserveSurface = o.preserveSurface;
    tg.maxVolume = o.maxVolume;
    if (o.maxVolume > 0 && enclosed / o.maxVolume > kMaxPredictedTets)
        fail<ValueError>("max volume ", o.maxVolume, " would give more than ", kMaxPredictedTets,
                         " tets for an enclosed volume of ", enclosed);
    if (o.targetTets <= 0) {
        r.tetgenRuns = 1;
        r.maxVolume = tg.maxVolume;
        return tetrahedralize(surface, tg);
    }
    // TetGen's tets average about half the bound, hence the factor 2 in the first guess.
    const double target = double(o.targetTets);
    tg.maxVolume = 2.0 * enclosed / target;
    TetMesh best;
    double bestRatio = 0.0, bestMiss = 1e300;
    for (int run = 0; run < kTargetRuns; ++run) {
        TetMesh mesh = tetrahedralize(surface, tg);
        ++r.tetgenRuns;
        const double ratio = double(mesh.numTets()) / target;
        const double miss = std::fabs(std::log(ratio));
        if (miss < bestMiss) {
            bestMiss = miss;
            bestRatio = ratio;
            r.maxVolume = tg.maxVolume;
            best = std::move(mesh);
        }
        if (ratio > 0.8 && ratio < 1.2) break;
        tg.maxVolume *= ratio;
    }
    if (!(bestRatio > 0.8 && bestRatio < 1.2)) {
        r.targetMissed = true;
        r.targetMessage =
            "target of " + std::to_string(o.targetTets) +
            " tets not reached: " + std::to_string(best.numTets()) + " tets, the closest of " +
            std::to_string(r.tetgenRuns) + " TetGen runs" +
            (bestRatio > 1.0 ? " (the surface's triangles" +
                                   std::string(o.quality > 0 ? " and the quality bound" : "") +
                                   " need more tets than that)"
                             : "");
    }
    return best;
}

}  // namespace

nlohmann::json SurfaceToTetReport::toJson(const TetMesh& mesh,
                                          const SurfaceToTetOptions& options) const {
    return {{"surface_points", check.numPoints},
            {"surface_triangles", check.numTriangles},
            {"enclosed_volume", std::fabs(check.enclosedVolume)},
            {"tets", mesh.numTets()},
            {"vertices", mesh.numPoints()},
            {"volume", volume},
            {"volume_rel_error", volumeError},
            {"quality", options.quality},
            {"max_volume", maxVolume},
            {"target_tets", options.targetTets},
            {"target_missed", targetMissed},
            {"tetgen_runs", tetgenRuns},
            {"preserve_surface", options.preserveSurface},
            {"fields", mesh.fieldNames()},
            {"repairs",
             {{"merged_points", repair.mergedPoints},
              {"collapsed_triangles", repair.collapsedTriangles},
              {"zero_area_triangles", repair.zeroAreaTriangles},
              {"unused_points", repair.unusedPoints},
              {"flipped_triangles", repair.flippedTriangles},
              {"components", repair.components},
              {"components_turned", repair.componentsTurned},
              {"notes", repair.notes}}}};
}

TetMesh surfaceToTet(const SurfaceMesh& surface, const std::string& what,
                     const SurfaceToTetOptions& o, SurfaceToTetReport* report) {
    checkOptions(o);
    SurfaceToTetReport r;
    auto t0 = std::chrono::steady_clock::now();
    RepairedSurface repaired;
    SurfaceCheckOptions co;
    co.threads = o.threads;
    if (o.repair) {
        repaired = repairSurface(surface);
        r.repair = repaired.report;
        co.pointNames = &repaired.pointOrigin;
        co.triangleNames = &repaired.triangleOrigin;
    }
    const SurfaceMesh& checked = r.repair.changed() ? repaired.surface : surface;
    r.secondsRepair = secondsSince(t0);
    t0 = std::chrono::steady_clock::now();
    r.check = requireValidSurface(checked, what, co);
    r.secondsCheck = secondsSince(t0);

    t0 = std::chrono::steady_clock::now();
    const double enclosed = std::fabs(r.check.enclosedVolume);
    TetMesh mesh;
    try {
        mesh = tetrahedralizeToTarget(checked, o, enclosed, r);
    } catch (const ConversionError& e) {
        fail<ConversionError>(what, ": ", e.what());
    }
    r.secondsTetgen = secondsSince(t0);

    // The tets must fill exactly what the surface encloses.
    r.volume = sumTetVolumes(mesh);
    r.volumeError = std::fabs(r.volume - enclosed) / enclosed;
    if (!(r.volumeError <= 0.01))
        fail<ConversionError>(what, ": the tets' volume ", r.volume,
                              " differs from the enclosed volume ", enclosed, " by more than 1%");

    t0 = std::chrono::steady_clock::now();
    for (const auto& [name, kind] : o.analyticFields) addAnalyticField(mesh, name, kind, o.threads);
    r.secondsFields = secondsSince(t0);
    if (report) *report = std::move(r);
    return mesh;
}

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

}  // namespace tetcast
