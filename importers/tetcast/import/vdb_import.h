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
/// value > cutoff. Adaptive mode fills the region with an octree on the voxel lattice
/// (lattice_mesh.h): blocks grow where linear interpolation over them stays within the
/// tolerance and stay one voxel where the field bends fast, where their tets are exactly the
/// voxel split's. With the cells boundary (fog volumes at the default cutoff) that is all: the
/// blocks cover the cells the voxel split covers, blocks that miss the tolerance at random
/// interior points are split, and no TetGen runs. With the surface boundary, TetGen meshes
/// between the region's boundary surface (OpenVDB volumeToMesh) and the blocks wholly inside,
/// with the octree's lattice points there as vertices, refining by the error test at 11 check
/// points and no quality bound (which would only add tets the field does not need); TetGen's
/// tets that still miss at random points get their worst point added, blocks that miss go over
/// to TetGen, and TetGen runs again.
/// Voxel mode splits every dual voxel cell that touches the region into 5 tets (exact at voxel
/// centres, conforming). Positions are world space (the grid's transform).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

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
    /// Where the adaptive mesh ends. Cells: the voxel cells that touch the region, as the voxel
    /// split (no TetGen; exactly the voxel split's tets where the field bends fast). Surface:
    /// the region's boundary surface (volumeToMesh at the iso value or cutoff), with TetGen's
    /// tets between it and the lattice blocks. Auto: cells for a fog volume at the default
    /// cutoff (its region is where the fog is at all), surface for a level set or a cutoff.
    enum class Boundary { Auto, Cells, Surface } boundary = Boundary::Auto;
    /// How the adaptive mode meshes the cells boundary (the surface boundary uses the octree).
    enum class Scheme {
        Auto,      ///< Bisection for the cells boundary (fewer tets on every benchmark volume).
        Octree,    ///< Lattice octree blocks: 5-split, cones next to finer ones (lattice_mesh.h).
        Bisection  ///< Longest-edge bisection of Kuhn-split lattice cubes (bisection_mesh.h).
    } scheme = Scheme::Auto;
    /// Random interior points per tet for the error measurement.
    int errorSamplesPerTet = 8;
    /// Extra TetGen runs that add points where the measured error exceeds the tolerance.
    int repairPasses = 3;
    /// Threads for sampling and measuring (as parallelFor; TetGen itself is serial).
    int threads = 0;
    /// Called with the fraction done, 0..1, from the calling thread.
    std::function<void(double)> progress;
};

struct VdbToTetReport {
    std::string gridName;
    bool levelSet = false;
    /// The boundary the adaptive mode used: "cells" or "surface" ("" in voxel mode).
    std::string boundary;
    /// The threshold the region's boundary was meshed at.
    double meshedIso = 0.0;
    std::size_t surfaceTriangles = 0;  ///< Boundary triangles handed to TetGen (adaptive).
    std::size_t interiorPoints = 0;    ///< Octree lattice points inside (adaptive).
    std::size_t repairPoints = 0;      ///< Points added where the measured error missed (adaptive).
    std::size_t templatedTets =
        0;  ///< Tets from the lattice templates (adaptive), the rest TetGen's.
    std::size_t demotedBlocks = 0;  ///< Templated blocks handed to TetGen after missing (adaptive).
    /// The scheme the cells boundary used: "octree" or "bisection" ("" otherwise).
    std::string scheme;
    /// Octree leaves per level (index = log2 of the block edge in voxels; octree scheme).
    std::vector<std::size_t> octreeLeaves;
    /// Tets per bisection depth (0 = the 6 tets of a 64-voxel root cube, 3 per halving of the
    /// cube, 18 = the 6 tets of a voxel cell; bisection scheme).
    std::vector<std::size_t> bisectionLeaves;
    /// Cubes of 2 x 2 x 2 Kuhn-split cubes output as 8 5-splits instead (bisection scheme).
    std::size_t fiveSplitCubes = 0;
    std::size_t tets = 0;
    std::size_t vertices = 0;
    double volume = 0.0;           ///< Sum of tet volumes, world units.
    double maxError = 0.0;         ///< Max |interpolation - VDB| at the measured points, all grids.
    double rmsError = 0.0;         ///< Volume-weighted RMS of the same, all grids.
    std::size_t errorSamples = 0;  ///< Points measured (per grid).
    /// Tets whose measured error exceeds the tolerance.
    std::size_t tetsOverTolerance = 0;
    int tetgenRuns = 0;
    /// The tet cap loosened the octree or stopped the repair before the tolerance was met.
    bool capped = false;
    double seconds = 0.0;

    /// Every field above under the JSON keys the tool and the Python module report.
    nlohmann::json toJson() const;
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
