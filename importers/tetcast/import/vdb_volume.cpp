// The one translation unit of tetcast that includes OpenVDB (each such unit costs 35-60 s to
// compile): reading grids, sampling, meshing an iso-surface, listing voxels, and writing the
// procedural example volumes.
#include <tetcast/import/vdb_volume.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/import/vdb_example.h>
#include <tetcast/import/vdb_header_check.h>

namespace tetcast {
namespace {

void initOpenVdb() {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

std::string gridClassName(openvdb::GridClass c) {
    switch (c) {
        case openvdb::GRID_LEVEL_SET:
            return "level set";
        case openvdb::GRID_FOG_VOLUME:
            return "fog volume";
        case openvdb::GRID_STAGGERED:
            return "staggered";
        default:
            return "unknown";
    }
}

/// Calls f(grid) with the grid cast to its concrete float or double type.
template <typename F>
decltype(auto) visitScalar(const openvdb::GridBase& base, F&& f) {
    if (const auto* g = dynamic_cast<const openvdb::FloatGrid*>(&base)) return f(*g);
    return f(dynamic_cast<const openvdb::DoubleGrid&>(base));
}

/// A transform that maps voxels to a point or to NaN, or values that are not finite, would
/// make every later step produce degenerate tets or NaN fields: refuse them here.
void checkGridIsUsable(const openvdb::GridBase& grid, const std::string& path,
                       const std::string& name) {
    const openvdb::Vec3d v = grid.voxelSize();
    const double det = grid.transform().baseMap()->determinant();
    for (int k = 0; k < 3; ++k)
        if (!std::isfinite(v[k]) || !(v[k] > 0) || !std::isfinite(det) || det == 0.0)
            fail<IoError>(path, ": grid '", name, "': its transform is degenerate (voxel size ",
                          v[0], " x ", v[1], " x ", v[2], ")");
    visitScalar(grid, [&](const auto& g) {
        const double bg = double(g.background());
        if (!std::isfinite(bg))
            fail<IoError>(path, ": grid '", name, "': the background value is not finite");
        for (auto it = g.cbeginValueOn(); it; ++it)
            if (!std::isfinite(double(*it)))
                fail<IoError>(path, ": grid '", name, "': voxel ", it.getCoord(),
                              " holds a non-finite value (", double(*it), ")");
    });
}

openvdb::Coord toCoord(const VoxelCoord& c) {
    return openvdb::Coord(c[0], c[1], c[2]);
}

}  // namespace

// ---- VdbSampler ----------------------------------------------------------------------------

struct VdbSampler::Impl {
    virtual ~Impl() = default;
    virtual double sample(const Vec3d& world) = 0;
    virtual double voxel(const VoxelCoord& ijk) = 0;
};

namespace {
template <typename GridT>
struct SamplerImpl final : VdbSampler::Impl {
    using Accessor = typename GridT::ConstAccessor;
    // Declaration order matters: the sampler keeps a pointer to the accessor.
    Accessor acc;
    openvdb::tools::GridSampler<Accessor, openvdb::tools::BoxSampler> sampler;

    explicit SamplerImpl(const GridT& grid)
        : acc(grid.getConstAccessor()), sampler(acc, grid.transform()) {}
    double sample(const Vec3d& w) override {
        return double(sampler.wsSample(openvdb::Vec3R(w.x, w.y, w.z)));
    }
    double voxel(const VoxelCoord& ijk) override { return double(acc.getValue(toCoord(ijk))); }
};
}  // namespace

VdbSampler::VdbSampler() = default;
VdbSampler::~VdbSampler() = default;
VdbSampler::VdbSampler(VdbSampler&&) noexcept = default;
VdbSampler& VdbSampler::operator=(VdbSampler&&) noexcept = default;
VdbSampler::VdbSampler(std::unique_ptr<Impl> impl) : mImpl(std::move(impl)) {}
double VdbSampler::sample(const Vec3d& world) {
    return mImpl->sample(world);
}
double VdbSampler::voxel(const VoxelCoord& ijk) {
    return mImpl->voxel(ijk);
}

// ---- VdbScalarGrid -------------------------------------------------------------------------

struct VdbScalarGrid::Impl {
    std::string path;
    VdbGridInfo info;
    openvdb::GridBase::Ptr grid;
};

VdbScalarGrid::VdbScalarGrid() = default;
VdbScalarGrid::~VdbScalarGrid() = default;
VdbScalarGrid::VdbScalarGrid(VdbScalarGrid&&) noexcept = default;
VdbScalarGrid& VdbScalarGrid::operator=(VdbScalarGrid&&) noexcept = default;
VdbScalarGrid::VdbScalarGrid(std::unique_ptr<Impl> impl) : mImpl(std::move(impl)) {}

const std::string& VdbScalarGrid::name() const {
    return mImpl->info.name;
}
const std::string& VdbScalarGrid::path() const {
    return mImpl->path;
}
const VdbGridInfo& VdbScalarGrid::info() const {
    return mImpl->info;
}
bool VdbScalarGrid::isLevelSet() const {
    return mImpl->grid->getGridClass() == openvdb::GRID_LEVEL_SET;
}

double VdbScalarGrid::background() const {
    return visitScalar(*mImpl->grid, [](const auto& g) { return double(g.background()); });
}

std::array<double, 2> VdbScalarGrid::activeRange() const {
    return visitScalar(*mImpl->grid, [](const auto& g) {
        const auto mm = openvdb::tools::minMax(g.tree());
        return std::array<double, 2>{double(mm.min()), double(mm.max())};
    });
}

std::uint64_t VdbScalarGrid::activeVoxelCount() const {
    return mImpl->grid->activeVoxelCount();
}

double VdbScalarGrid::voxelSize() const {
    const openvdb::Vec3d v = mImpl->grid->voxelSize();
    return std::max({v[0], v[1], v[2]});
}

Bounds3d VdbScalarGrid::worldBounds() const {
    const openvdb::CoordBBox b = mImpl->grid->evalActiveVoxelBoundingBox();
    Bounds3d out;
    // The eight corners, so a rotated transform still gives a box that contains them.
    for (int c = 0; c < 8; ++c) {
        const openvdb::Vec3d ijk((c & 1) ? b.max().x() : b.min().x(),
                                 (c & 2) ? b.max().y() : b.min().y(),
                                 (c & 4) ? b.max().z() : b.min().z());
        const openvdb::Vec3d w = mImpl->grid->indexToWorld(ijk);
        out.extend(Vec3d(w[0], w[1], w[2]));
    }
    return out;
}

std::array<VoxelCoord, 2> VdbScalarGrid::activeIndexBounds() const {
    const openvdb::CoordBBox b = mImpl->grid->evalActiveVoxelBoundingBox();
    return {VoxelCoord{b.min().x(), b.min().y(), b.min().z()},
            VoxelCoord{b.max().x(), b.max().y(), b.max().z()}};
}

Vec3d VdbScalarGrid::indexToWorld(const Vec3d& ijk) const {
    const openvdb::Vec3d w = mImpl->grid->indexToWorld(openvdb::Vec3d(ijk.x, ijk.y, ijk.z));
    return {w[0], w[1], w[2]};
}

Vec3d VdbScalarGrid::worldToIndex(const Vec3d& world) const {
    const openvdb::Vec3d i = mImpl->grid->worldToIndex(openvdb::Vec3d(world.x, world.y, world.z));
    return {i[0], i[1], i[2]};
}

bool VdbScalarGrid::sameLattice(const VdbScalarGrid& other) const {
    return mImpl->grid->transform() == other.mImpl->grid->transform();
}

VdbSampler VdbScalarGrid::sampler() const {
    return visitScalar(*mImpl->grid, [](const auto& g) {
        using GridT = std::decay_t<decltype(g)>;
        return VdbSampler(std::make_unique<SamplerImpl<GridT>>(g));
    });
}

SurfaceMesh VdbScalarGrid::isoSurface(double iso, double adaptivity, bool insideBelow) const {
    (void)insideBelow;  // the orientation is fixed below from the signed volume instead
    std::vector<openvdb::Vec3s> pts;
    std::vector<openvdb::Vec3I> tris;
    std::vector<openvdb::Vec4I> quads;
    try {
        visitScalar(*mImpl->grid, [&](const auto& g) {
            openvdb::tools::volumeToMesh(g, pts, tris, quads, iso, adaptivity, true);
        });
    } catch (const openvdb::Exception& e) {
        fail<ConversionError>(mImpl->path, ": grid '", name(), "': meshing the iso-surface ", iso,
                              " failed: ", e.what());
    }
    SurfaceMesh s;
    s.points.reserve(pts.size());
    for (const auto& p : pts) s.points.push_back({double(p[0]), double(p[1]), double(p[2])});
    s.triangles.reserve(tris.size() + 2 * quads.size());
    auto add = [&](unsigned a, unsigned b, unsigned c) {
        // Collapsed polygons (adaptive meshing can merge corners) would be flat facets.
        if (a == b || b == c || a == c) return;
        s.triangles.push_back({Index(a), Index(b), Index(c)});
    };
    for (const auto& t : tris) add(t[0], t[1], t[2]);
    auto area2 = [&](unsigned a, unsigned b, unsigned c) {
        const Vec3d& pa = s.points[a];
        const Vec3d n = cross(s.points[b] - pa, s.points[c] - pa);
        return dot(n, n);
    };
    for (const auto& q : quads) {
        // Split along the diagonal whose smaller triangle is larger: no sliver (or collinear)
        // triangles where a quad is folded or nearly a triangle.
        const double d02 = std::min(area2(q[0], q[1], q[2]), area2(q[0], q[2], q[3]));
        const double d13 = std::min(area2(q[0], q[1], q[3]), area2(q[1], q[2], q[3]));
        if (d02 >= d13) {
            add(q[0], q[1], q[2]);
            add(q[0], q[2], q[3]);
        } else {
            add(q[0], q[1], q[3]);
            add(q[1], q[2], q[3]);
        }
    }
    // volumeToMesh winds level sets clockwise seen from outside, and fog volumes (inside
    // above iso) the other way; the sign of the enclosed volume settles it in every case.
    double signedVolume6 = 0.0;
    for (const auto& t : s.triangles) {
        const Vec3d& a = s.points[std::size_t(t[0])];
        signedVolume6 += dot(a, cross(s.points[std::size_t(t[1])], s.points[std::size_t(t[2])]));
    }
    if (signedVolume6 < 0)
        for (auto& t : s.triangles) std::swap(t[1], t[2]);
    return s;
}

namespace {
template <typename GridT, typename F>
void forEachValue(const GridT& g, double iso, bool insideBelow, F&& f) {
    for (auto it = g.tree().cbeginValueAll(); it; ++it) {
        const double v = double(*it);
        if (insideBelow ? !(v < iso) : !(v > iso)) continue;
        f(it);
    }
}
}  // namespace

std::uint64_t VdbScalarGrid::countInsideVoxels(double iso, bool insideBelow) const {
    return visitScalar(*mImpl->grid, [&](const auto& g) {
        std::uint64_t n = 0;
        forEachValue(g, iso, insideBelow, [&](const auto& it) { n += it.getVoxelCount(); });
        return n;
    });
}

std::vector<VoxelCoord> VdbScalarGrid::insideVoxels(double iso, bool insideBelow,
                                                    std::uint64_t limit) const {
    const std::uint64_t n = countInsideVoxels(iso, insideBelow);
    if (n > limit)
        fail<ConversionError>(mImpl->path, ": grid '", name(), "': ", n,
                              " voxels inside the region, more than the limit ", limit);
    std::vector<VoxelCoord> out;
    out.reserve(std::size_t(n));
    visitScalar(*mImpl->grid, [&](const auto& g) {
        forEachValue(g, iso, insideBelow, [&](const auto& it) {
            if (it.isVoxelValue()) {
                const openvdb::Coord c = it.getCoord();
                out.push_back({c.x(), c.y(), c.z()});
                return;
            }
            openvdb::CoordBBox box;
            it.getBoundingBox(box);
            for (auto c = box.begin(); c; ++c) out.push_back({(*c).x(), (*c).y(), (*c).z()});
        });
    });
    std::sort(out.begin(), out.end());
    return out;
}

// ---- VdbFile -------------------------------------------------------------------------------

struct VdbFile::Impl {
    std::string path;
    std::unique_ptr<openvdb::io::File> file;
    std::vector<VdbGridInfo> grids;
};

VdbFile::VdbFile(const std::string& path) : mImpl(std::make_unique<Impl>()) {
    initOpenVdb();
    mImpl->path = path;
    checkVdbFileLayout(path);
    try {
        mImpl->file = std::make_unique<openvdb::io::File>(path);
        // No delayed loading: a truncated file must fail here or in readGrid, not later
        // while sampling.
        mImpl->file->open(false);
        const openvdb::GridPtrVecPtr meta = mImpl->file->readAllGridMetadata();
        for (const auto& g : *meta)
            mImpl->grids.push_back(
                {g->getName(), g->valueType(), gridClassName(g->getGridClass())});
        if (mImpl->grids.empty())
            fail<IoError>(path, ": holds no grids (an empty or truncated VDB file)");
    } catch (const openvdb::Exception& e) {
        fail<IoError>(path, ": not a readable VDB file (", e.what(), ")");
    } catch (const IoError&) {
        throw;
    } catch (const std::exception& e) {
        fail<IoError>(path, ": not a readable VDB file (", e.what(), ")");
    }
}

VdbFile::~VdbFile() {
    if (mImpl && mImpl->file && mImpl->file->isOpen()) {
        try {
            mImpl->file->close();
        } catch (...) {
            // Closing a file opened for reading cannot lose data; nothing to report.
        }
    }
}
VdbFile::VdbFile(VdbFile&&) noexcept = default;
VdbFile& VdbFile::operator=(VdbFile&&) noexcept = default;

const std::string& VdbFile::path() const {
    return mImpl->path;
}
const std::vector<VdbGridInfo>& VdbFile::grids() const {
    return mImpl->grids;
}

std::string VdbFile::describeGrids() const {
    if (mImpl->grids.empty()) return "(no grids)";
    std::ostringstream os;
    for (std::size_t i = 0; i < mImpl->grids.size(); ++i) {
        const auto& g = mImpl->grids[i];
        os << (i ? ", " : "") << (g.name.empty() ? "(unnamed)" : g.name) << " (" << g.valueType
           << ", " << g.gridClass << ")";
    }
    return os.str();
}

VdbScalarGrid VdbFile::readScalarGrid(const std::string& name) const {
    const std::string& path = mImpl->path;
    const VdbGridInfo* info = nullptr;
    for (const auto& g : mImpl->grids) {
        if (name.empty() ? g.isScalar() : g.name == name) {
            info = &g;
            break;
        }
    }
    if (!info) {
        if (name.empty())
            fail<ValueError>(path, ": no float or double grid; grids: ", describeGrids());
        fail<ValueError>(path, ": no grid named '", name, "'; grids: ", describeGrids());
    }
    if (!info->isScalar())
        fail<ValueError>(path, ": grid '", info->name, "' holds ", info->valueType,
                         " values; vdb2tet needs a float or double grid; grids: ", describeGrids());
    auto impl = std::make_unique<VdbScalarGrid::Impl>();
    impl->path = path;
    impl->info = *info;
    try {
        impl->grid = mImpl->file->readGrid(info->name);
    } catch (const std::exception& e) {
        fail<IoError>(path, ": grid '", info->name, "': corrupt or truncated data (", e.what(),
                      ")");
    }
    if (!impl->grid) fail<IoError>(path, ": grid '", info->name, "' could not be read");
    if (impl->grid->activeVoxelCount() == 0)
        fail<ValueError>(path, ": grid '", info->name, "' is empty (no active voxels)");
    checkGridIsUsable(*impl->grid, path, info->name);
    return VdbScalarGrid(std::move(impl));
}

// ---- Example volumes -----------------------------------------------------------------------

ExampleVdbKind parseExampleVdbKind(const std::string& text) {
    if (text == "smoke") return ExampleVdbKind::Smoke;
    if (text == "cloud") return ExampleVdbKind::Cloud;
    if (text == "blobs") return ExampleVdbKind::Blobs;
    if (text == "sphere") return ExampleVdbKind::Sphere;
    if (text == "torus") return ExampleVdbKind::Torus;
    fail<ValueError>("unknown example kind '", text,
                     "' (expected smoke, cloud, blobs, sphere or torus)");
}

namespace {

/// Smooth, deterministic "noise" in [-1.5, 1.5]: a few products of sines (no RNG, so the demo
/// volume is the same everywhere).
double smoothNoise(double x, double y, double z) {
    return std::sin(2.1 * x + 0.3) * std::sin(1.7 * y + 1.1) * std::sin(1.9 * z + 0.7) +
           0.5 * std::sin(2.3 * x + 1.9 * y + 1.9) * std::sin(2.1 * z - 1.3 * x);
}

/// Calls fn(coord, x, y, z) for every voxel of spacing h whose centre lies inside the ball of
/// `radius` about the origin, with (x, y, z) the centre in units of the radius (|.| < 1).
template <class Fn>
void forEachVoxelInBall(double radius, double h, Fn&& fn) {
    const int n = int(std::ceil(radius / h)) + 1;
    for (int i = -n; i <= n; ++i)
        for (int j = -n; j <= n; ++j)
            for (int k = -n; k <= n; ++k) {
                const double x = i * h / radius, y = j * h / radius, z = k * h / radius;
                if (x * x + y * y + z * z < 1.0) fn(openvdb::Coord(i, j, k), x, y, z);
            }
}

openvdb::GridPtrVec makeSmoke(double radius, double h) {
    auto density = openvdb::FloatGrid::create(0.0f);
    auto temperature = openvdb::FloatGrid::create(0.0f);
    const auto xform = openvdb::math::Transform::createLinearTransform(h);
    density->setTransform(xform);
    temperature->setTransform(xform->copy());
    auto da = density->getAccessor();
    auto ta = temperature->getAccessor();
    forEachVoxelInBall(radius, h, [&](const openvdb::Coord& c, double x, double y, double z) {
        const double r2 = x * x + y * y + z * z;
        const double falloff = (1.0 - r2) * (1.0 - r2);
        const double d = falloff * (0.7 + 0.3 * smoothNoise(x, y, z));
        // Fades out with the density, so it too is continuous at the region's edge.
        const double t =
            falloff * std::clamp(0.6 - 0.4 * y + 0.15 * std::sin(2.0 * x + 1.3 * z), 0.0, 1.0);
        da.setValue(c, float(d));
        ta.setValue(c, float(t));
    });
    density->setName("density");
    density->setGridClass(openvdb::GRID_FOG_VOLUME);
    temperature->setName("temperature");
    temperature->setGridClass(openvdb::GRID_FOG_VOLUME);
    return {density, temperature};
}

openvdb::FloatGrid::Ptr makeCloud(double radius, double h, double edgeWidth) {
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setTransform(openvdb::math::Transform::createLinearTransform(h));
    auto acc = density->getAccessor();
    const double edge = edgeWidth / radius;  // in units of the radius
    forEachVoxelInBall(radius, h, [&](const openvdb::Coord& c, double x, double y, double z) {
        const double r = std::sqrt(x * x + y * y + z * z);
        // The boundary radius depends on the direction only: a bumpy, star-shaped puff.
        const double inv = r > 0 ? 1.0 / r : 0.0;
        const double bound =
            0.92 + 0.08 / 1.5 * smoothNoise(1.3 * x * inv, 1.3 * y * inv, 1.3 * z * inv);
        const double t = std::clamp((bound - r) / edge, 0.0, 1.0);
        if (t <= 0.0) return;
        const double soft = t * t * t * (t * (6.0 * t - 15.0) + 10.0);
        const double d = soft * (0.75 + 0.25 / 1.5 * smoothNoise(x, y, z));
        acc.setValue(c, float(d));
    });
    density->setName("density");
    density->setGridClass(openvdb::GRID_FOG_VOLUME);
    return density;
}

openvdb::FloatGrid::Ptr makeBlobs(double radius, double h) {
    struct Blob {
        double x, y, z, sigma, peak;
    };
    // Centres and widths in units of the radius; the sum's 0.005 level stays inside r < 0.9.
    static const Blob kBlobs[5] = {{0.0, 0.0, 0.0, 0.24, 0.8},
                                   {0.32, 0.1, -0.05, 0.17, 0.6},
                                   {-0.28, 0.2, 0.1, 0.17, 0.5},
                                   {0.05, -0.3, 0.18, 0.15, 0.45},
                                   {-0.1, 0.0, -0.35, 0.14, 0.4}};
    constexpr double kShift = 0.005;
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setTransform(openvdb::math::Transform::createLinearTransform(h));
    auto acc = density->getAccessor();
    forEachVoxelInBall(radius, h, [&](const openvdb::Coord& c, double x, double y, double z) {
        double d = -kShift;
        for (const Blob& b : kBlobs) {
            const double r2 = (x - b.x) * (x - b.x) + (y - b.y) * (y - b.y) + (z - b.z) * (z - b.z);
            d += b.peak * std::exp(-0.5 * r2 / (b.sigma * b.sigma));
        }
        if (d > 0.0) acc.setValue(c, float(d));
    });
    density->setName("density");
    density->setGridClass(openvdb::GRID_FOG_VOLUME);
    return density;
}

openvdb::FloatGrid::Ptr makeTorusLevelSet(double majorR, double minorR, double h) {
    const float band = float(3.0 * h);
    auto sdf = openvdb::FloatGrid::create(band);
    sdf->setTransform(openvdb::math::Transform::createLinearTransform(h));
    auto acc = sdf->getAccessor();
    const int nxy = int(std::ceil((majorR + minorR) / h)) + 4;
    const int nz = int(std::ceil(minorR / h)) + 4;
    for (int i = -nxy; i <= nxy; ++i)
        for (int j = -nxy; j <= nxy; ++j)
            for (int k = -nz; k <= nz; ++k) {
                const double x = i * h, y = j * h, z = k * h;
                const double q = std::sqrt(x * x + y * y) - majorR;
                const double d = std::sqrt(q * q + z * z) - minorR;
                if (std::abs(d) < band) acc.setValue(openvdb::Coord(i, j, k), float(d));
            }
    openvdb::tools::signedFloodFill(sdf->tree());
    sdf->setGridClass(openvdb::GRID_LEVEL_SET);
    return sdf;
}

}  // namespace

void writeExampleVdb(const std::string& path, const ExampleVdbOptions& options) {
    initOpenVdb();
    const double r = options.radius, h = options.voxelSize;
    if (!(r > 0) || !(h > 0) || !std::isfinite(r) || !std::isfinite(h))
        fail<ValueError>(path, ": example volume needs a positive radius and voxel size (got ", r,
                         ", ", h, ")");
    const double perAxis = 2.0 * r / h * (options.kind == ExampleVdbKind::Torus ? 1.34 : 1.0);
    if (perAxis * perAxis * perAxis > 5e7)
        fail<ValueError>(path, ": example volume of radius ", r, " at voxel size ", h,
                         " would hold more than 50M voxels");
    openvdb::GridPtrVec grids;
    if (options.kind == ExampleVdbKind::Smoke) {
        grids = makeSmoke(r, h);
    } else if (options.kind == ExampleVdbKind::Cloud) {
        if (!(options.edge > 0) || !std::isfinite(options.edge))
            fail<ValueError>(path, ": the cloud's soft edge must be positive (got ", options.edge,
                             ")");
        grids = {makeCloud(r, h, options.edge)};
    } else if (options.kind == ExampleVdbKind::Blobs) {
        grids = {makeBlobs(r, h)};
    } else {
        openvdb::FloatGrid::Ptr sdf =
            options.kind == ExampleVdbKind::Sphere
                ? openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
                      float(r), openvdb::Vec3f(0, 0, 0), float(h), 3.0f)
                : makeTorusLevelSet(r, r / 3.0, h);
        sdf->setName("sdf");
        auto fog = sdf->deepCopy();
        openvdb::tools::sdfToFogVolume(*fog);
        fog->setName("density");
        grids = {sdf, fog};
    }
    writeFileAtomically(path, [&](const std::string& tmp) {
        try {
            openvdb::io::File f(tmp);
            f.write(grids);
            f.close();
        } catch (const openvdb::Exception& e) {
            fail<IoError>(path, ": cannot write VDB: ", e.what());
        }
    });
}

}  // namespace tetcast
