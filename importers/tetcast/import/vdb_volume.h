#pragma once
/// @file vdb_volume.h
/// @brief The OpenVDB adapter: one scalar grid of a .vdb file, behind types that carry no
/// OpenVDB header (vdb_volume.cpp is the only translation unit that includes OpenVDB).
///
/// @code
///   tetcast::VdbFile file("smoke.vdb");
///   tetcast::VdbScalarGrid density = file.readScalarGrid("density");
///   tetcast::VdbSampler s = density.sampler();      // one per thread
///   double v = s.sample({0.1, 0.2, 0.3});           // trilinear (BoxSampler), world space
/// @endcode
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <tetcast/core/bounds3.h>
#include <tetcast/tet/surface_mesh.h>

namespace tetcast {

/// Name, value type and class of one grid of a file, from its metadata.
struct VdbGridInfo {
    std::string name;
    std::string valueType;  ///< OpenVDB's spelling: "float", "double", "vec3s", ...
    std::string gridClass;  ///< "level set", "fog volume" or "unknown".
    /// A float or double grid (the only kinds vdb2tet reads).
    bool isScalar() const { return valueType == "float" || valueType == "double"; }
};

/// Integer voxel coordinates (index space).
using VoxelCoord = std::array<std::int32_t, 3>;

/// Samples one grid; holds a value accessor, so it is cheap but not thread-safe: use one per
/// thread. Valid while the grid it came from lives.
class VdbSampler {
  public:
    VdbSampler();
    ~VdbSampler();
    VdbSampler(VdbSampler&&) noexcept;
    VdbSampler& operator=(VdbSampler&&) noexcept;

    /// Trilinear (BoxSampler) value at a world-space position.
    double sample(const Vec3d& world);
    /// The stored value of one voxel (active or not; the background outside).
    double voxel(const VoxelCoord& ijk);

    struct Impl;
    explicit VdbSampler(std::unique_ptr<Impl> impl);

  private:
    std::unique_ptr<Impl> mImpl;
};

/// One float or double grid, read completely into memory.
class VdbScalarGrid {
  public:
    VdbScalarGrid();
    ~VdbScalarGrid();
    VdbScalarGrid(VdbScalarGrid&&) noexcept;
    VdbScalarGrid& operator=(VdbScalarGrid&&) noexcept;

    const std::string& name() const;
    /// The file it was read from (for messages).
    const std::string& path() const;
    const VdbGridInfo& info() const;
    bool isLevelSet() const;
    double background() const;
    /// Smallest and largest active value (voxels and tiles).
    std::array<double, 2> activeRange() const;
    std::uint64_t activeVoxelCount() const;
    /// Edge length of a voxel in world units (the largest of the three axes).
    double voxelSize() const;
    /// World-space box of the active voxels.
    Bounds3d worldBounds() const;
    /// Index-space box of the active voxels, inclusive: {min, max}.
    std::array<VoxelCoord, 2> activeIndexBounds() const;
    Vec3d indexToWorld(const Vec3d& ijk) const;
    Vec3d worldToIndex(const Vec3d& world) const;
    /// True if the other grid has the same transform, so voxel coordinates coincide.
    bool sameLattice(const VdbScalarGrid& other) const;

    /// A new sampler of this grid (one per thread).
    VdbSampler sampler() const;

    /// The closed surface where the (trilinear) field crosses `iso`, in world space, triangles
    /// wound counter-clockwise seen from outside the region (`insideBelow`: the region is
    /// value < iso, as for level sets; otherwise value > iso). `adaptivity` in [0, 1] is
    /// volumeToMesh's.
    SurfaceMesh isoSurface(double iso, double adaptivity, bool insideBelow) const;

    /// Number of voxels (active or not, in leaves or tiles, within the stored tree) whose value
    /// is inside the region (< iso if insideBelow, else > iso). Cheap: tiles count whole.
    std::uint64_t countInsideVoxels(double iso, bool insideBelow) const;
    /// The voxels counted by countInsideVoxels, sorted (x, then y, then z).
    /// @throws ConversionError if there are more than `limit`.
    std::vector<VoxelCoord> insideVoxels(double iso, bool insideBelow, std::uint64_t limit) const;

    struct Impl;
    explicit VdbScalarGrid(std::unique_ptr<Impl> impl);

  private:
    std::unique_ptr<Impl> mImpl;
};

/// A .vdb file opened for reading; lists its grids and reads scalar grids by name.
class VdbFile {
  public:
    /// Opens the file and reads its grid descriptors.
    /// @throws IoError naming the file if it is missing, unreadable or not a valid VDB.
    explicit VdbFile(const std::string& path);
    ~VdbFile();
    VdbFile(VdbFile&&) noexcept;
    VdbFile& operator=(VdbFile&&) noexcept;

    const std::string& path() const;
    const std::vector<VdbGridInfo>& grids() const;
    /// "density (float, fog volume), v (vec3s, unknown)" for messages.
    std::string describeGrids() const;

    /// Reads a float or double grid; `name` "" picks the first such grid.
    /// @throws ValueError naming the file and listing its grids if there is no grid of that
    /// name, if it is not a float or double grid, or if it has no active voxels;
    /// IoError if its data is corrupt or truncated.
    VdbScalarGrid readScalarGrid(const std::string& name) const;

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace tetcast
