#pragma once
/// @file vdb_import.h
/// @brief OpenVDB volumes to tet grids: mesh the region a grid selects, tetrahedralize it with
/// tets sized by how fast the field varies, and sample grids onto the vertices.
///
/// @code
///   tetcast::VdbToTetOptions opts;
///   opts.grid = "density";       // a fog volume: the region is density > 0
///   opts.tolerance = 0.01;       // max |linear interpolation - VDB| inside each tet
///   tetcast::VdbToTetReport report;
///   tetcast::TetMesh mesh = tetcast::vdbToTet("smoke.vdb", opts, &report);
///   tetcast::writeMesh(mesh, "smoke.vtu");
/// @endcode
///
/// @details The region of a level set is phi < iso, that of any other grid (fog volumes)
/// value > cutoff. Adaptive mode meshes the region's boundary (OpenVDB volumeToMesh), hands it
/// to TetGen and lets TetGen split every tet whose linear interpolation misses the VDB's
/// trilinear value by more than 0.75 x the tolerance at 11 check points (edge midpoints, face
/// centroids, centroid; tets under a quarter voxel are left alone), then measures the error at
/// random interior points of every tet and re-runs TetGen with extra points where it still misses.
/// Voxel mode splits every dual voxel cell that touches the region into 5 tets (exact at voxel
/// centres, conforming). Positions are world space (the grid's transform).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <tetcast/import/vdb_example.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

struct VdbToTetOptions {
    /// The grid that defines the region ("" = the first float or double grid, in name order).
    std::string grid;
    /// Grids sampled onto the vertices, each a point field named after its grid; "" stands for
    /// the region grid. Empty = just the region grid.
    std::vector<std::string> sampleGrids;
    /// Level sets: the region is phi < isoValue (world units).
    double isoValue = 0.0;
    /// Fog volumes (any grid not classed as level set): the region is value > cutoff. Unset =
    /// > the background (0); meshed a hair above it (1e-3 of the value range), where the
    /// boundary surface cannot touch itself.
    std::optional<double> cutoff;
    /// volumeToMesh adaptivity in [0, 1]: 0 = a voxel-sized boundary, higher = coarser.
    double adaptivity = 0.0;
    /// Max |linear interpolation - VDB value| inside each tet, for every sampled grid.
    double tolerance = 0.01;
    /// Cap on the number of tets; adaptive refinement stops early to stay under it, the voxel
    /// split fails above it.
    std::size_t maxTets = 2'000'000;
    enum class Mode {
        Adaptive,  ///< TetGen, refined to the tolerance.
        Voxels     ///< 5 tets per dual voxel cell (the naive baseline).
    } mode = Mode::Adaptive;
    /// Random interior points per tet for the error measurement.
    int errorSamplesPerTet = 8;
    /// Extra TetGen runs that add points where the measured error exceeds the tolerance.
    int repairPasses = 2;
    /// Threads for sampling and measuring (as parallelFor; TetGen itself is serial).
    int threads = 0;
    /// Called with the fraction done, 0..1, from the calling thread.
    std::function<void(double)> progress;
};

struct VdbToTetReport {
    std::string gridName;
    bool levelSet = false;
    /// The threshold the region's boundary was meshed at.
    double meshedIso = 0.0;
    std::size_t surfaceTriangles = 0;  ///< Boundary triangles handed to TetGen (adaptive).
    std::size_t tets = 0;
    std::size_t vertices = 0;
    double volume = 0.0;           ///< Sum of tet volumes, world units.
    double maxError = 0.0;         ///< Max |interpolation - VDB| at the measured points, all grids.
    double rmsError = 0.0;         ///< Volume-weighted RMS of the same, all grids.
    std::size_t errorSamples = 0;  ///< Points measured (per grid).
    /// Tets whose measured error exceeds the tolerance.
    std::size_t tetsOverTolerance = 0;
    int tetgenRuns = 0;
    /// Refinement stopped at the tet cap before the tolerance was met everywhere.
    bool capped = false;
    double seconds = 0.0;
};

/// Converts one region of a VDB file into a tet grid with sampled point fields.
/// @throws IoError naming the file if it is missing, corrupt or truncated; ValueError naming
/// the file and grid (and listing the grids) for an unknown name, a non-scalar or empty grid,
/// an iso value or cutoff that selects nothing or an unbounded region, or bad options;
/// ConversionError if meshing or TetGen fails, or the voxel split exceeds maxTets.
TetMesh vdbToTet(const std::string& vdbPath, const VdbToTetOptions& options = {},
                 VdbToTetReport* report = nullptr);

/// Samples grids of a VDB file (trilinear, world space) at the vertices, each as a point field
/// named after its grid ("" = the first scalar grid).
/// @throws as vdbToTet for the file and grids.
void sampleVdbGrids(TetMesh& mesh, const std::string& vdbPath,
                    const std::vector<std::string>& grids, int threads = 0);

/// The grids of a file as "name (type, class)", for messages.
/// @throws IoError naming the file.
std::vector<std::string> listVdbGrids(const std::string& vdbPath);

/// Error of linear interpolation against a reference field, measured at random interior points.
struct InterpolationError {
    double max = 0.0;
    double rms = 0.0;  ///< Volume-weighted.
    std::size_t samples = 0;
    /// Per tet, the worst error and where it was found.
    std::vector<double> tetMax;
    std::vector<Vec3d> tetWorst;
};

/// Measures |sum of barycentric weights * field values - reference(point)| at `samplesPerTet`
/// random interior points of every tet (seeded by tet index, so any thread count gives the
/// same result). `reference(thread, p)` is called with the worker index in
/// [0, resolveThreadCount(threads)).
/// @throws ValueError if the field is not a point field of the mesh.
InterpolationError measureInterpolationError(
    const TetMesh& mesh, const std::vector<double>& pointValues, int samplesPerTet,
    const std::function<double(int thread, const Vec3d& p)>& reference, int threads = 0,
    std::uint64_t seed = 1);

}  // namespace tetcast
