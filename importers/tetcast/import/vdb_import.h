#pragma once
/// @file vdb_import.h
/// @brief OpenVDB volumes to tet grids whose vertices are lattice points carrying the VDB's
/// values: the voxel split (exact), or an adaptive mesh as coarse as the tolerance allows.
///
/// @code
///   tetcast::VdbToTetOptions opts;
///   opts.grid = "density";                                  // the region is density > 0
///   opts.tolerance = tetcast::parseVdbTolerance("1%");      // of the grid's value range
///   tetcast::VdbToTetReport report;
///   tetcast::TetMesh mesh = tetcast::vdbToTet("smoke.vdb", opts, &report);
///   tetcast::writeMesh(mesh, "smoke.vtu");
/// @endcode
///
/// @details The region of a level set is phi < iso, that of any other grid (fog volumes)
/// value > cutoff. The samples are the data: the tolerance bounds |linear interpolation -
/// voxel value| at every lattice point inside or on each tet (sample_error.h), so the voxel
/// split (every dual voxel cell with a corner in the region, 5 tets, `Mode::Voxels`) has zero
/// error and is the finest mesh there is. The adaptive mode (the cells boundary, the default for
/// fog at the default cutoff) covers the same cells by longest-edge bisection of lattice cubes
/// (bisection_mesh.h), never below one voxel; it never makes more tets than the voxel split
/// (where it would, the voxel split is returned). With a transfer function the error is
/// measured after it (opacity and premultiplied colour across the tet), at the samples and
/// between them against the voxel split's interpolation (what a ray sees), and the region ends
/// where it is transparent. The surface boundary (a level set, or fog at a cutoff; needs TetGen)
/// meshes between the region's boundary surface and lattice blocks with TetGen, refined by the
/// older trilinear measure; its result is measured and reported the same way. Positions are
/// world space (the grid's transform).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include <tetcast/import/sample_error.h>
#include <tetcast/import/vdb_example.h>
#include <tetcast/render/transfer_function.h>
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
    /// The tolerance: value units, or a fraction of each grid's value range (the default, 1%);
    /// with a transfer function, opacity and premultiplied colour (relative: of 1).
    struct Tolerance {
        double value = 0.01;
        bool relative = true;
    } tolerance;
    /// Measure the error after this transfer function (a scene's), on the grid named
    /// transferFunctionField ("" = the region grid), and end the region where it is transparent.
    std::optional<TransferFunction> transferFunction;
    std::string transferFunctionField;
    /// Cap on the number of tets: over it the adaptive mode loosens its tolerance (capped,
    /// capLoosening and the error counts in the report say so), the voxel split fails.
    std::size_t maxTets = 2'000'000;
    enum class Mode {
        Adaptive,  ///< As coarse as the tolerance allows.
        Voxels     ///< 5 tets per dual voxel cell: exact, the finest mesh.
    } mode = Mode::Adaptive;
    /// Where the adaptive mesh ends. Cells: the voxel cells that touch the region, as the voxel
    /// split (no TetGen). Surface: the region's boundary surface (volumeToMesh at the iso value
    /// or cutoff), with TetGen's tets between it and lattice blocks (needs TetGen). Auto: cells
    /// for a fog volume at the default cutoff (its region is where the fog is at all), surface
    /// for a level set or a cutoff.
    enum class Boundary { Auto, Cells, Surface } boundary = Boundary::Auto;
    /// Cells boundary: decimate the bisection mesh by edge collapses onto its own lattice
    /// vertices (edge_collapse.h), within the same tolerance: long tets where the field is
    /// linear along them (a soft shell, smoke's sheets). Auto: without a transfer function
    /// (with one, the measure between the samples makes the pass slow), on a work budget of
    /// collapseBudget units (vertex plans, tet tests) per bisection tet, a bound on the pass's
    /// time for fields that keep collapsing (on the measured volumes the pass ends before it,
    /// within about twice the voxel split's time). On: every collapse there is, with
    /// or without a transfer function. Off: the bisection mesh as it is.
    enum class Collapse { Auto, On, Off } collapse = Collapse::Auto;
    double collapseBudget = 2.5;
    /// Surface boundary: random interior points per tet for its repair passes.
    int errorSamplesPerTet = 8;
    /// Surface boundary: extra TetGen runs that add points where the error exceeds the tolerance.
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
    /// The scheme that made the mesh: "voxels", "bisection" or "tetgen".
    std::string scheme;
    /// The adaptive mode would have made more tets than the voxel split, which it returned.
    bool voxelFallback = false;
    /// The threshold the region's boundary was meshed at.
    double meshedIso = 0.0;
    /// What the error is measured in: "samples" (value units) or "samples after the transfer
    /// function" (opacity and premultiplied colour), and the tolerance asked for, as given
    /// ("1%", "0.05") and in those units (the region grid's, or the transfer function's).
    std::string measure;
    std::string toleranceText;
    double tolerance = 0.0;
    /// Over the tet cap, the tolerance was loosened by this factor (1 = not).
    double capLoosening = 1.0;
    /// The tet cap loosened the tolerance or stopped refinement: the mesh may miss the
    /// tolerance asked for (samplesOverTolerance says where).
    bool capped = false;
    std::size_t surfaceTriangles = 0;  ///< Boundary triangles handed to TetGen (surface).
    std::size_t interiorPoints = 0;    ///< Lattice points inside (surface).
    std::size_t repairPoints = 0;      ///< Points added where the measured error missed (surface).
    std::size_t templatedTets = 0;     ///< Tets from the lattice templates (surface).
    std::size_t demotedBlocks = 0;     ///< Templated blocks handed to TetGen (surface).
    int tetgenRuns = 0;
    /// Octree leaves per level (index = log2 of the block edge in voxels; surface).
    std::vector<std::size_t> octreeLeaves;
    /// Tets per bisection depth (0 = the 6 tets of a 64-voxel root cube, 3 per halving of the
    /// cube, 18 = the 6 tets of a voxel cell; bisection).
    std::vector<std::size_t> bisectionLeaves;
    /// Cubes of 2 x 2 x 2 Kuhn-split cubes output as 8 5-splits instead (bisection).
    std::size_t fiveSplitCubes = 0;
    /// Tets of the bisection mesh before the edge collapses, the collapses made and their
    /// rounds (bisection; 0 with the pass off).
    std::size_t bisectionTets = 0;
    std::size_t collapses = 0;
    int collapseRounds = 0;
    double collapseSeconds = 0.0;
    /// Auto's work budget stopped the collapses (`--collapse on` would make more).
    bool collapseBudgetSpent = false;
    /// Tets `--mode voxels` makes of this region (the most an adaptive mesh has).
    std::size_t voxelSplitTets = 0;
    std::size_t tets = 0;
    std::size_t vertices = 0;
    double volume = 0.0;  ///< Sum of tet volumes, world units.
    /// The measure (sample_error.h) over every lattice sample in every tet: max and RMS error
    /// in the measure's units, max error / tolerance, and the samples and tets over tolerance.
    double maxError = 0.0;
    double rmsError = 0.0;
    double maxErrorRatio = 0.0;
    std::size_t errorSamples = 0;
    std::size_t samplesOverTolerance = 0;
    std::size_t tetsOverTolerance = 0;
    double seconds = 0.0;

    /// Every field above under the JSON keys the tool and the Python module report.
    nlohmann::json toJson() const;
    /// The warning to print, "" when the tolerance was met everywhere without the cap.
    std::string warning() const;
};

/// "0.05" (absolute) or "1%" (of the value range).
/// @throws ValueError for anything else or a value that is not positive and finite.
VdbToTetOptions::Tolerance parseVdbTolerance(const std::string& text);

/// The transfer function and field of a scene file, for VdbToTetOptions.
/// @throws IoError, ValueError as loadScene.
void loadTransferFunction(const std::string& scenePath, VdbToTetOptions& o);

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

}  // namespace tetcast
