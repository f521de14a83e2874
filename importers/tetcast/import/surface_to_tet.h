#pragma once
/// @file surface_to_tet.h
/// @brief mesh2tet as a library call: repair and check a closed surface, tetrahedralize it with
/// TetGen (quality, volume bound or a target tet count), verify the volume, add demo fields. The
/// `tetcast mesh2tet` tool and the Python `tetcast.mesh2tet` are thin wrappers around it.
///
/// @code
///   tetcast::SurfaceToTetOptions o;
///   o.targetTets = 20000;
///   o.analyticFields = {{"radial", "radial"}};
///   tetcast::SurfaceToTetReport r;
///   tetcast::TetMesh m = tetcast::surfaceToTet(tetcast::readSurface("bunny.off"), "bunny.off",
///                                              o, &r);
///   if (r.targetMissed) std::fprintf(stderr, "%s\n", r.targetMessage.c_str());
/// @endcode
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_repair.h>
#include <tetcast/tet/surface_mesh.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// The most tets surfaceToTet aims for or predicts (more would exhaust memory in TetGen).
inline constexpr double kMaxSurfaceToTetTets = 2e8;

struct SurfaceToTetOptions {
    /// Radius-edge ratio bound (>= 1, TetGen -q); 0 = no quality refinement.
    double quality = 0.0;
    /// Maximum tet volume (TetGen -a); 0 = none. Excludes targetTets.
    double maxVolume = 0.0;
    /// Aim for about this many tets (within 20%) by choosing the volume bound; 0 = no target.
    std::int64_t targetTets = 0;
    /// Keep the input triangles as the boundary (TetGen -Y).
    bool preserveSurface = true;
    /// Demo point fields as (name, kind), kind one of radial, linear, noise.
    std::vector<std::pair<std::string, std::string>> analyticFields;
    /// Threads for the fields and the self-intersection test (0 = all cores).
    int threads = 0;
    /// Repair what can be repaired safely first (repairSurface: duplicate points, zero-area
    /// triangles, winding); false refuses such a surface instead.
    bool repair = true;
};

struct SurfaceToTetReport {
    /// What repairSurface changed (nothing if options.repair is false).
    SurfaceRepairReport repair;
    /// The check of the surface tetrahedralized (the repaired one).
    SurfaceCheck check;
    double maxVolume = 0.0;  ///< The volume bound of the run kept (0 = none).
    int tetgenRuns = 0;
    double volume = 0.0;       ///< Sum of tet volumes.
    double volumeError = 0.0;  ///< |volume - enclosed| / enclosed.
    /// With a target: the kept count is not within 20% of it (TetGen's quality refinement or
    /// the surface's own triangles can force more tets than asked for, and the volume bound
    /// cannot make fewer than the surface needs).
    bool targetMissed = false;
    /// A sentence about the miss, for a warning; empty if the target was met or not set.
    std::string targetMessage;
    double secondsRepair = 0.0, secondsCheck = 0.0, secondsTetgen = 0.0, secondsFields = 0.0;

    /// The conversion under the JSON keys the tool and the Python module report (no input,
    /// output or timings): `mesh` is the result as written (its fields included), `options`
    /// those of the run.
    nlohmann::json toJson(const TetMesh& mesh, const SurfaceToTetOptions& options) const;
};

/// Converts a closed surface. `what` names it in messages (its path, or "surface").
/// @throws ValueError for bad options or a surface that cannot be tetrahedralized even after
/// the repairs (the problems named, with the ids of the surface given); ConversionError "<what>:
/// <TetGen's reason>" if TetGen fails, or if the tets' volume misses the enclosed volume by more
/// than 1%.
TetMesh surfaceToTet(const SurfaceMesh& surface, const std::string& what,
                     const SurfaceToTetOptions& options = {}, SurfaceToTetReport* report = nullptr);

/// Adds a demo point field over the mesh bounds: radial (0 at the centre, 1 at the corners),
/// linear (0 to 1 along the box diagonal) or noise (smooth, deterministic, in [0, 1]).
/// @throws ValueError naming the kinds for an unknown kind.
void addAnalyticField(TetMesh& mesh, const std::string& name, const std::string& kind,
                      int threads = 0);

}  // namespace tetcast
