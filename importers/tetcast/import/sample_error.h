#pragma once
/// @file sample_error.h
/// @brief vdb2tet's error measure: how far a tet grid's linear interpolation misses the VDB's
/// own samples (its voxel values) at every lattice point inside or on each tet, in value units
/// or, with a transfer function, in what a ray through the tet would see.
///
/// @code
///   tetcast::SampleTolerance tol = tetcast::SampleTolerance::values({0.01});
///   tetcast::SampleError e = tetcast::measureSampleError(mesh, {&density}, tol);
///   // e.max, e.samplesOver, e.tetsOver
/// @endcode
///
/// @details The samples are the data: between them a VDB holds no information, so the measure
/// looks only at lattice points, where the voxel split (tets with corners on the lattice and no
/// other lattice point in them) has zero error. With a transfer function the error of a sample
/// of value v interpolated as l, in a tet whose longest edge is h (world units), is
/// max(|a(l) - a(v)|, max over r, g, b of |c(l) a(l) - c(v) a(v)|), a(x) = 1 - exp(-sigma(x) h):
/// the opacity and the premultiplied colour of a ray crossing the tet at that value, so value
/// ranges the transfer function makes transparent or flat cost nothing. With
/// SampleTolerance::interpolant (vdb2tet sets it with a transfer function) the measure also
/// visits the corners of the voxel split's tets that a tet cuts, against the tet's linear
/// function extended there: a ray sees the interpolation between the samples too, and this
/// bounds its difference to the voxel split's everywhere in the tet (in value units exactly;
/// after the transfer function, at those corners).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include <tetcast/render/transfer_function.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

class VdbScalarGrid;

/// What the interpolation may miss a sample by, per grid.
struct SampleTolerance {
    /// Absolute tolerance per grid, value units; +inf = the grid is not measured.
    std::vector<double> absolute;
    /// If set, grid tfGrid is measured after this transfer function (opacity and premultiplied
    /// colour, tolerance tfTolerance) and the other grids not at all. Not owned.
    const TransferFunction* tf = nullptr;
    std::size_t tfGrid = 0;
    double tfTolerance = 0.0;
    /// Also bound the difference to the voxel split's interpolation between the samples: the
    /// tet's linear function, extended, against the samples at the corners of every voxel-split
    /// tet its interior meets (the two differ linearly on each such piece, so these corners
    /// bound it everywhere in the tet). What a ray sees; on with a transfer function.
    bool interpolant = false;

    static SampleTolerance values(std::vector<double> perGrid) {
        SampleTolerance t;
        t.absolute = std::move(perGrid);
        return t;
    }
    bool measured(std::size_t g) const {
        return tf ? g == tfGrid : absolute[g] < std::numeric_limits<double>::infinity();
    }
    /// The tolerance of grid g in the measure's units.
    double of(std::size_t g) const { return tf ? tfTolerance : absolute[g]; }
    /// The error of one sample: true value v, interpolated l, tet size h (world units).
    double error(double interpolated, double v, double h) const;
    /// A value difference |interpolated - v| at or below which error() is within of(g) for a
    /// tet of size h: of(g) itself without a transfer function, else of(g) over the function's
    /// Lipschitz bound (0 where it has a jump). Lets a test skip the function where it can.
    double surelyWithin(std::size_t g, double h) const;
    /// Every grid's tolerance, loosened by a factor (how the tet cap is met, reported).
    SampleTolerance scaled(double factor) const;
};

/// The measure over a whole mesh.
struct SampleError {
    double max = 0.0;             ///< Largest error, the measure's units.
    double maxRatio = 0.0;        ///< Largest error / tolerance over the grids.
    double rms = 0.0;             ///< RMS over all measured samples (each tet's own).
    std::size_t samples = 0;      ///< Samples measured (a shared lattice point once per tet).
    std::size_t samplesOver = 0;  ///< Samples over the tolerance.
    std::size_t tetsOver = 0;     ///< Tets with a sample over the tolerance.
};

/// Measures every lattice point of the first grid's lattice inside or on each tet (and, with
/// tolerance.interpolant, the corners of the voxel split's tets it meets), for every measured
/// grid; `fields[g]` are the mesh's point values of grid g. Grids on another lattice are
/// measured at the first grid's lattice points against their trilinear value. Parallel; the
/// result is the same for any thread count.
/// @throws ValueError if a field's size is not the mesh's vertex count.
SampleError measureSampleError(const TetMesh& mesh, const std::vector<const VdbScalarGrid*>& grids,
                               const std::vector<const std::vector<double>*>& fields,
                               const SampleTolerance& tolerance, int threads = 0);

/// Error of linear interpolation against a reference field (the VDB's trilinear interpolation,
/// say), measured at random interior points: the old, sub-voxel measure, which the TetGen
/// surface boundary still refines by.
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
