// VDB region -> tets: region selection, the adaptive (TetGen) and voxel-split conversions, and
// the interpolation-error measurement. No OpenVDB header here: the grids are reached through
// vdb_volume.h, so this file compiles in seconds.
#include <tetcast/import/vdb_import.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include <nlohmann/json.hpp>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/import/bisection_mesh.h>
#include <tetcast/import/lattice_mesh.h>
#include <tetcast/import/vdb_volume.h>
#include <tetcast/tetgen/tetgen_bridge.h>

namespace tetcast {

nlohmann::json VdbToTetReport::toJson() const {
    return {{"grid", gridName},
            {"region", levelSet ? "level set" : "fog"},
            {"meshed_iso", meshedIso},
            {"boundary", boundary},
            {"scheme", scheme},
            {"tets", tets},
            {"vertices", vertices},
            {"surface_triangles", surfaceTriangles},
            {"interior_points", interiorPoints},
            {"repair_points", repairPoints},
            {"templated_tets", templatedTets},
            {"demoted_blocks", demotedBlocks},
            {"octree_leaves", octreeLeaves},
            {"bisection_leaves", bisectionLeaves},
            {"five_split_cubes", fiveSplitCubes},
            {"volume", volume},
            {"max_error", maxError},
            {"rms_error", rmsError},
            {"error_samples", errorSamples},
            {"tets_over_tolerance", tetsOverTolerance},
            {"tetgen_runs", tetgenRuns},
            {"capped", capped},
            {"seconds", seconds}};
}
namespace {

/// splitmix64: a tiny, well-mixed generator; seeded per tet so results never depend on threads.
struct SplitMix {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    /// Uniform in (0, 1].
    double uniform() { return (double(next() >> 11) + 1.0) * 0x1.0p-53; }
};

/// Reports monotone progress, at most every half percent.
class Progress {
  public:
    explicit Progress(const std::function<void(double)>& f) : mF(f) {}
    void operator()(double p) {
        p = std::clamp(p, 0.0, 1.0);
        if (!mF || p < mLast + 0.005) return;
        mLast = p;
        mF(p);
    }

  private:
    const std::function<void(double)>& mF;
    double mLast = -1.0;
};

double tetVolume(const TetMesh& m, const Tet& t) {
    return std::abs(orient3dFast(m.points[std::size_t(t[0])], m.points[std::size_t(t[1])],
                                 m.points[std::size_t(t[2])], m.points[std::size_t(t[3])])) /
           6.0;
}

/// The slot of the calling worker in a per-thread array of `n`.
int workerSlot(int n) {
    if (n == 1) return 0;
    const int i = currentThreadIndex();
    if (i >= n) fail<Error>("vdb2tet: worker index ", i, " outside the arena of ", n);
    return i;
}

/// The region a grid selects: value < iso (level sets) or value > iso (fog).
struct Region {
    bool insideBelow = false;
    double iso = 0.0;        ///< The user's threshold (voxel mode counts voxels against it).
    double meshedIso = 0.0;  ///< Where the boundary surface is extracted.
};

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
        if (!std::isfinite(r.iso)) fail<ValueError>(where, ": iso value must be finite");
        if (bg < r.iso)
            fail<ValueError>(where, ": iso value ", r.iso, " is above the background ", bg,
                             ", so the region phi < iso would be unbounded");
        if (grid.countInsideVoxels(r.iso, true) == 0)
            fail<ValueError>(where, ": iso value ", r.iso,
                             " selects nothing (no voxel has "
                             "phi < iso; active values range over [",
                             range[0], ", ", range[1], "])");
        return r;
    }
    if (o.isoValue != 0.0)
        fail<ValueError>(where, " is a ", grid.info().gridClass,
                         ": its region is value > cutoff; use a cutoff, not an iso value");
    r.insideBelow = false;
    r.iso = o.cutoff.value_or(bg);
    if (!std::isfinite(r.iso)) fail<ValueError>(where, ": cutoff must be finite");
    if (bg > r.iso)
        fail<ValueError>(where, ": cutoff ", r.iso, " is below the background ", bg,
                         ", so the region value > cutoff would be unbounded");
    if (grid.countInsideVoxels(r.iso, false) == 0)
        fail<ValueError>(where, ": cutoff ", r.iso,
                         " selects nothing (no voxel has a value "
                         "above it; active values range over [",
                         range[0], ", ", range[1], "])");
    // At exactly the background the surface would run through the outside voxels themselves
    // and touch itself across one-voxel gaps; a hair above it, it does not.
    r.meshedIso = r.iso;
    if (r.iso <= bg) r.meshedIso = bg + 1e-3 * (range[1] - bg);
    return r;
}

/// Samplers of several grids, one set per worker thread.
class SamplerBank {
  public:
    SamplerBank(const std::vector<const VdbScalarGrid*>& grids, int threads)
        : mThreads(resolveThreadCount(threads)) {
        mSamplers.resize(std::size_t(mThreads));
        for (auto& set : mSamplers)
            for (const auto* g : grids) set.push_back(g->sampler());
    }
    int threads() const { return mThreads; }
    VdbSampler& at(int thread, std::size_t grid) { return mSamplers[std::size_t(thread)][grid]; }

  private:
    int mThreads;
    std::vector<std::vector<VdbSampler>> mSamplers;
};

/// Samples every grid at the vertices (world space, trilinear).
void sampleFields(TetMesh& mesh, const std::vector<const VdbScalarGrid*>& grids, SamplerBank& bank,
                  int threads) {
    for (std::size_t g = 0; g < grids.size(); ++g) {
        std::vector<double> v(mesh.points.size());
        parallelFor(
            0, std::int64_t(v.size()), 4096,
            [&](std::int64_t b, std::int64_t e) {
                VdbSampler& s = bank.at(workerSlot(bank.threads()), g);
                for (std::int64_t i = b; i < e; ++i)
                    v[std::size_t(i)] = s.sample(mesh.points[std::size_t(i)]);
            },
            threads);
        const std::string name = grids[g]->name().empty() ? "grid" : grids[g]->name();
        mesh.addField(name, FieldAssociation::Point, std::move(v));
    }
}

/// Errors of all grids combined: max over grids per tet, RMS over grids of the RMS.
struct CombinedError {
    double max = 0.0, rms = 0.0;
    std::size_t samples = 0;
    std::vector<double> tetMax;
    std::vector<Vec3d> tetWorst;
};

CombinedError measureAll(const TetMesh& mesh, const std::vector<const VdbScalarGrid*>& grids,
                         SamplerBank& bank, const VdbToTetOptions& o) {
    CombinedError c;
    c.tetMax.assign(mesh.tets.size(), 0.0);
    c.tetWorst.assign(mesh.tets.size(), Vec3d{});
    double sumSq = 0.0;
    for (std::size_t g = 0; g < grids.size(); ++g) {
        const std::string name = grids[g]->name().empty() ? "grid" : grids[g]->name();
        const ScalarField* f = mesh.findField(name);
        InterpolationError e = measureInterpolationError(
            mesh, f->values, o.errorSamplesPerTet,
            [&](int thread, const Vec3d& p) { return bank.at(thread, g).sample(p); }, o.threads,
            1 + g);
        c.max = std::max(c.max, e.max);
        sumSq += e.rms * e.rms;
        c.samples = e.samples;
        for (std::size_t t = 0; t < mesh.tets.size(); ++t)
            if (e.tetMax[t] > c.tetMax[t]) {
                c.tetMax[t] = e.tetMax[t];
                c.tetWorst[t] = e.tetWorst[t];
            }
    }
    c.rms = std::sqrt(sumSq / double(std::max<std::size_t>(1, grids.size())));
    return c;
}

// ---- Voxel split ---------------------------------------------------------------------------

TetMesh voxelSplit(const VdbScalarGrid& region, const Region& r, const VdbToTetOptions& o,
                   const std::vector<const VdbScalarGrid*>& grids, SamplerBank& bank,
                   Progress& progress) {
    const std::string where = region.path() + ": grid '" + region.name() + "'";
    const std::uint64_t inside = region.countInsideVoxels(r.iso, r.insideBelow);
    // Every inside voxel is a corner of at least one cell, and a cell gives 5 tets.
    const std::uint64_t cellLimit = o.maxTets / 5;
    if (inside > cellLimit)
        fail<ConversionError>(where, ": the voxel split needs at least ", inside * 5, " tets (",
                              inside, " voxels inside the region), more than the cap ", o.maxTets,
                              "; raise the tet cap or use the adaptive mode");
    const std::vector<VoxelCoord> voxels = region.insideVoxels(r.iso, r.insideBelow, cellLimit);
    progress(0.2);

    // Dual cells (corners at voxel centres) keyed by their lowest corner, packed 21 bits an
    // axis relative to the box of the inside voxels grown by one.
    VoxelCoord lo = voxels.front(), hi = voxels.front();
    for (const auto& v : voxels)
        for (int a = 0; a < 3; ++a) {
            lo[std::size_t(a)] = std::min(lo[std::size_t(a)], v[std::size_t(a)]);
            hi[std::size_t(a)] = std::max(hi[std::size_t(a)], v[std::size_t(a)]);
        }
    for (int a = 0; a < 3; ++a) {
        lo[std::size_t(a)] -= 1;
        if (std::int64_t(hi[std::size_t(a)]) + 1 - lo[std::size_t(a)] >= (1 << 21))
            fail<ConversionError>(where, ": the region spans more than 2^21 voxels on one axis");
    }
    auto pack = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
        return (std::uint64_t(x - lo[0]) << 42) | (std::uint64_t(y - lo[1]) << 21) |
               std::uint64_t(z - lo[2]);
    };
    auto unpack = [&](std::uint64_t k) {
        return VoxelCoord{std::int32_t(std::int64_t(k >> 42) + lo[0]),
                          std::int32_t(std::int64_t((k >> 21) & 0x1FFFFF) + lo[1]),
                          std::int32_t(std::int64_t(k & 0x1FFFFF) + lo[2])};
    };
    std::vector<std::uint64_t> cells;
    cells.reserve(voxels.size() * 2);
    for (const auto& v : voxels)
        for (int d = 0; d < 8; ++d)
            cells.push_back(pack(v[0] - (d & 1), v[1] - ((d >> 1) & 1), v[2] - ((d >> 2) & 1)));
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    if (cells.size() * 5 > o.maxTets)
        fail<ConversionError>(where, ": the voxel split needs ", cells.size() * 5,
                              " tets, more than the cap ", o.maxTets,
                              "; raise the tet cap or use the adaptive mode");
    if (cells.size() * 5 > std::size_t(kMaxElements))
        fail<ConversionError>(where, ": the voxel split exceeds the 32-bit element index");

    std::vector<std::uint64_t> corners;
    corners.reserve(cells.size() * 2);
    for (std::uint64_t c : cells) {
        const VoxelCoord v = unpack(c);
        for (int d = 0; d < 8; ++d)
            corners.push_back(pack(v[0] + (d & 1), v[1] + ((d >> 1) & 1), v[2] + ((d >> 2) & 1)));
    }
    std::sort(corners.begin(), corners.end());
    corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
    progress(0.4);

    TetMesh mesh;
    mesh.points.resize(corners.size());
    for (std::size_t i = 0; i < corners.size(); ++i) {
        const VoxelCoord v = unpack(corners[i]);
        mesh.points[i] = region.indexToWorld(Vec3d(v[0], v[1], v[2]));
    }
    auto vid = [&](std::uint64_t k) {
        return Index(std::lower_bound(corners.begin(), corners.end(), k) - corners.begin());
    };
    // Five tets: a central one plus four corners, mirrored on odd parity so the face
    // diagonals of neighbouring cells match (corner bits: 1 = x, 2 = y, 4 = z).
    static const int even5[5][4] = {
        {0, 1, 2, 4}, {1, 2, 3, 7}, {1, 4, 5, 7}, {2, 4, 6, 7}, {1, 2, 4, 7}};
    static const int odd5[5][4] = {
        {0, 1, 3, 5}, {0, 2, 3, 6}, {0, 4, 5, 6}, {3, 5, 6, 7}, {0, 3, 5, 6}};
    mesh.tets.reserve(cells.size() * 5);
    for (std::uint64_t c : cells) {
        const VoxelCoord v = unpack(c);
        Index cv[8];
        for (int d = 0; d < 8; ++d)
            cv[d] = vid(pack(v[0] + (d & 1), v[1] + ((d >> 1) & 1), v[2] + ((d >> 2) & 1)));
        const bool odd = ((v[0] + v[1] + v[2]) & 1) != 0;
        for (const auto& p : odd ? odd5 : even5) {
            Tet t{cv[p[0]], cv[p[1]], cv[p[2]], cv[p[3]]};
            if (orient3dFast(mesh.points[std::size_t(t[0])], mesh.points[std::size_t(t[1])],
                             mesh.points[std::size_t(t[2])], mesh.points[std::size_t(t[3])]) < 0)
                std::swap(t[2], t[3]);
            mesh.tets.push_back(t);
        }
    }
    progress(0.5);

    // Values: exact voxel values on the region's lattice, trilinear samples on other lattices.
    for (std::size_t g = 0; g < grids.size(); ++g) {
        std::vector<double> values(corners.size());
        const bool exact = grids[g]->sameLattice(region);
        parallelFor(
            0, std::int64_t(corners.size()), 4096,
            [&](std::int64_t b, std::int64_t e) {
                VdbSampler& s = bank.at(workerSlot(bank.threads()), g);
                for (std::int64_t i = b; i < e; ++i)
                    values[std::size_t(i)] = exact ? s.voxel(unpack(corners[std::size_t(i)]))
                                                   : s.sample(mesh.points[std::size_t(i)]);
            },
            o.threads);
        const std::string name = grids[g]->name().empty() ? "grid" : grids[g]->name();
        mesh.addField(name, FieldAssociation::Point, std::move(values));
    }
    return mesh;
}

// ---- Adaptive (TetGen) ---------------------------------------------------------------------

/// Removes needle triangles (three nearly collinear corners, which TetGen rejects) by flipping
/// their longest edge with the neighbour across it; the surface stays closed and covers the same
/// region. Returns how many could not be fixed.
std::size_t flipNeedles(SurfaceMesh& s) {
    auto needle = [&](const Triangle& t) {
        const Vec3d& a = s.points[std::size_t(t[0])];
        const Vec3d& b = s.points[std::size_t(t[1])];
        const Vec3d& c = s.points[std::size_t(t[2])];
        const Vec3d n = cross(b - a, c - a);
        const double e2 = std::max({dot(b - a, b - a), dot(c - b, c - b), dot(a - c, a - c)});
        return !(std::sqrt(dot(n, n)) > 1e-9 * e2);
    };
    std::size_t unfixed = 0;
    // Each flip replaces a needle by two proper triangles, so the rounds end.
    for (bool changed = true; changed;) {
        changed = false;
        unfixed = 0;
        std::map<std::pair<Index, Index>, std::vector<std::size_t>> edgeTris;
        for (std::size_t t = 0; t < s.triangles.size(); ++t)
            for (int k = 0; k < 3; ++k) {
                const Index u = s.triangles[t][std::size_t(k)];
                const Index v = s.triangles[t][std::size_t((k + 1) % 3)];
                edgeTris[{std::min(u, v), std::max(u, v)}].push_back(t);
            }
        std::vector<char> touched(s.triangles.size(), 0);
        for (std::size_t t = 0; t < s.triangles.size(); ++t) {
            if (!needle(s.triangles[t])) continue;
            // Longest edge (a, b); the apex lies (nearly) on it.
            const Triangle tri = s.triangles[t];
            int k = 0;
            double best = -1;
            for (int e = 0; e < 3; ++e) {
                const Vec3d d = s.points[std::size_t(tri[std::size_t((e + 1) % 3)])] -
                                s.points[std::size_t(tri[std::size_t(e)])];
                if (dot(d, d) > best) best = dot(d, d), k = e;
            }
            const Index a = tri[std::size_t(k)], b = tri[std::size_t((k + 1) % 3)],
                        apex = tri[std::size_t((k + 2) % 3)];
            const auto& share = edgeTris[{std::min(a, b), std::max(a, b)}];
            std::size_t other = t;
            for (std::size_t o : share)
                if (o != t) other = o;
            if (share.size() != 2 || other == t || touched[t] || touched[other]) {
                ++unfixed;
                continue;
            }
            Index d = kNoIndex;
            for (Index v : s.triangles[other])
                if (v != a && v != b) d = v;
            // (a, b, apex) and (b, a, d) become (a, d, apex) and (d, b, apex).
            const Triangle t1{a, d, apex}, t2{d, b, apex};
            if (d == kNoIndex || d == apex || needle(t1) || needle(t2)) {
                ++unfixed;
                continue;
            }
            s.triangles[t] = t1;
            s.triangles[other] = t2;
            touched[t] = touched[other] = 1;
            changed = true;
        }
    }
    return unfixed;
}

/// Merges points at identical positions (volumeToMesh can put two on one voxel centre when the
/// iso value equals a voxel value) and drops the triangles that collapse.
void weldSurface(SurfaceMesh& s) {
    std::map<std::array<double, 3>, Index> ids;
    std::vector<Index> remap(s.points.size());
    for (std::size_t i = 0; i < s.points.size(); ++i)
        remap[i] = ids.emplace(std::array<double, 3>{s.points[i].x, s.points[i].y, s.points[i].z},
                               Index(i))
                       .first->second;
    std::vector<Triangle> kept;
    kept.reserve(s.triangles.size());
    for (Triangle t : s.triangles) {
        for (Index& v : t) v = remap[std::size_t(v)];
        if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) kept.push_back(t);
    }
    s.triangles = std::move(kept);
}

/// Drops points no triangle uses (TetGen would insert them as vertices).
void compactSurface(SurfaceMesh& s) {
    std::vector<Index> remap(s.points.size(), kNoIndex);
    std::vector<Vec3d> pts;
    for (auto& t : s.triangles)
        for (Index& i : t) {
            if (remap[std::size_t(i)] == kNoIndex) {
                remap[std::size_t(i)] = Index(pts.size());
                pts.push_back(s.points[std::size_t(i)]);
            }
            i = remap[std::size_t(i)];
        }
    s.points = std::move(pts);
}

/// Tets per Delaunay vertex, for predicting a mesh's size from its points.
constexpr double kTetsPerVertex = 6.5;
/// Share of the tolerance the octree blocks may use: the tets TetGen makes next to the
/// boundary surface, and the cones next to finer blocks, do a little worse than the blocks.
constexpr double kBlockFraction = 0.8;
/// Octree blocks up to 2^6 = 64 voxels on an edge.
constexpr int kLatticeLevels = 6;
/// TetGen's radius-edge bound while it refines by the error test.
constexpr double kRadiusEdge = 1e3;

/// Decides which tets TetGen must split: those whose linear interpolation misses the VDB by
/// more than the threshold at one of 11 check points, unless already under a quarter voxel,
/// out of split budget, or inside the templated part (where TetGen's tets are dropped).
class RefineCriterion {
  public:
    RefineCriterion(std::vector<VdbSampler>& samplers, double tolerance, double minEdge,
                    std::size_t splitBudget, const LatticeOctree* skip, Progress& progress)
        : mSamplers(samplers),
          mSkip(skip),
          mTolerance(tolerance),
          mMinEdge2(minEdge * minEdge),
          mBudget(splitBudget),
          mProgress(progress) {}

    bool operator()(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
        if ((++mCalls & 0xFFF) == 0)
            mProgress(0.3 + 0.3 * (1.0 - 1.0 / (1.0 + double(mCalls) / 200000.0)));
        const Vec3d p[4] = {a, b, c, d};
        double longest2 = 0.0;
        for (int i = 0; i < 4; ++i)
            for (int j = i + 1; j < 4; ++j)
                longest2 = std::max(longest2, dot(p[i] - p[j], p[i] - p[j]));
        if (longest2 < mMinEdge2) return false;
        if (mSkip && mSkip->inTemplate((a + b + c + d) * 0.25)) return false;
        if (!exceeds(p)) return false;
        if (mSplits >= mBudget) {
            mCapped = true;
            return false;
        }
        ++mSplits;
        return true;
    }
    bool capped() const { return mCapped; }
    std::size_t splits() const { return mSplits; }

  private:
    bool exceeds(const Vec3d* p) {
        // Edge midpoints, face centroids and the centroid: where a quadratic field's linear
        // interpolation error peaks.
        static const double w[11][4] = {{.5, .5, 0, 0},
                                        {.5, 0, .5, 0},
                                        {.5, 0, 0, .5},
                                        {0, .5, .5, 0},
                                        {0, .5, 0, .5},
                                        {0, 0, .5, .5},
                                        {0, 1. / 3, 1. / 3, 1. / 3},
                                        {1. / 3, 0, 1. / 3, 1. / 3},
                                        {1. / 3, 1. / 3, 0, 1. / 3},
                                        {1. / 3, 1. / 3, 1. / 3, 0},
                                        {.25, .25, .25, .25}};
        for (VdbSampler& s : mSamplers) {
            double f[4];
            for (int i = 0; i < 4; ++i) f[i] = s.sample(p[i]);
            for (const auto& wi : w) {
                const Vec3d q = p[0] * wi[0] + p[1] * wi[1] + p[2] * wi[2] + p[3] * wi[3];
                const double lin = f[0] * wi[0] + f[1] * wi[1] + f[2] * wi[2] + f[3] * wi[3];
                if (std::abs(s.sample(q) - lin) > mTolerance) return true;
            }
        }
        return false;
    }

    std::vector<VdbSampler>& mSamplers;
    const LatticeOctree* mSkip;
    double mTolerance;
    double mMinEdge2;
    std::size_t mBudget;
    Progress& mProgress;
    std::size_t mCalls = 0;
    std::size_t mSplits = 0;
    bool mCapped = false;
};

/// Calls underCap(tolerance) with `tolerance`, then with it doubled (up to 12 times, rep.capped
/// set) until it returns true: how every scheme loosens itself to stay under the tet cap.
/// False if it is still over.
template <class BuildFn>
bool loosenUnderCap(double tolerance, VdbToTetReport& rep, BuildFn&& underCap) {
    for (int attempt = 0;; ++attempt, tolerance *= 2.0) {
        if (underCap(tolerance)) return true;
        rep.capped = true;
        if (attempt == 12) return false;
    }
}

/// Builds the lattice octree into `tree` and `parts`, loosening the blocks' tolerance while
/// predictedTets(parts) is over the cap. False if still over.
template <class PredictFn>
bool buildUnderCap(const LatticeRegion& lattice, const std::vector<const VdbScalarGrid*>& grids,
                   const VdbToTetOptions& o, PredictFn&& predictedTets,
                   std::optional<LatticeOctree>& tree, LatticeParts& parts, VdbToTetReport& rep) {
    return loosenUnderCap(kBlockFraction * o.tolerance, rep, [&](double blockTolerance) {
        tree.emplace(lattice, grids, blockTolerance, kLatticeLevels, o.threads);
        parts = tree->build();
        return predictedTets(parts) <= double(o.maxTets);
    });
}

/// The cells that touch the region, as lattice blocks only (no TetGen): blocks that miss the
/// tolerance at the measured points are split, down to one voxel.
TetMesh adaptiveCells(const VdbScalarGrid& region, const Region& r, const VdbToTetOptions& o,
                      const std::vector<const VdbScalarGrid*>& grids, SamplerBank& bank,
                      Progress& progress, VdbToTetReport& rep) {
    const std::string where = region.path() + ": grid '" + region.name() + "'";
    LatticeRegion lattice{&region, r.iso, r.insideBelow};
    lattice.cells = true;
    std::optional<LatticeOctree> tree;
    LatticeParts parts;
    // Over the tet cap, loosen the blocks' tolerance (one-voxel blocks are the floor).
    if (!buildUnderCap(
            lattice, grids, o, [](const LatticeParts& p) { return double(p.tets.size()); }, tree,
            parts, rep))
        fail<ConversionError>(where, ": even the coarsest lattice blocks make ", parts.tets.size(),
                              " tets, more than the cap ", o.maxTets);
    progress(0.3);
    TetMesh mesh, previous;
    for (int pass = 0;; ++pass) {
        mesh = TetMesh{};
        mesh.points = parts.points;
        mesh.tets = parts.tets;
        if (mesh.tets.size() > o.maxTets) {
            mesh = std::move(previous);
            rep.capped = true;
            break;
        }
        progress(0.3 + 0.5 * double(pass + 1) / double(o.repairPasses + 1));
        sampleFields(mesh, grids, bank, o.threads);
        if (pass >= o.repairPasses) break;
        const CombinedError err = measureAll(mesh, grids, bank, o);
        std::vector<std::size_t> split;
        for (std::size_t t = 0; t < mesh.tets.size(); ++t)
            if (err.tetMax[t] > o.tolerance) split.push_back(parts.tetLeaf[t]);
        std::sort(split.begin(), split.end());
        split.erase(std::unique(split.begin(), split.end()), split.end());
        std::vector<std::size_t> coarse;
        for (std::size_t id : split)
            if (tree->leafLevel(id) > 0) coarse.push_back(id);
        if (coarse.empty()) break;
        rep.demotedBlocks += coarse.size();
        tree->refine(coarse);
        parts = tree->build();
        previous = std::move(mesh);
    }
    rep.templatedTets = mesh.tets.size();
    rep.interiorPoints = mesh.points.size();
    rep.octreeLeaves = tree->leavesPerLevel();
    return mesh;
}

/// Share of the tolerance the bisection test may use: it checks lattice points and a grid of 31
/// points per tet, and the random points measured afterwards can fall between them.
constexpr double kBisectionFraction = 0.95;
/// Bisection tets shrink to cubes of a quarter voxel at most.
constexpr int kBisectionSubVoxelLevels = 2;

/// The cells that touch the region, by longest-edge bisection of Kuhn-split lattice cubes (no
/// TetGen): tets that miss the tolerance at the measured points are bisected again.
TetMesh adaptiveCellsBisection(const VdbScalarGrid& region, const Region& r,
                               const VdbToTetOptions& o,
                               const std::vector<const VdbScalarGrid*>& grids, SamplerBank& bank,
                               Progress& progress, VdbToTetReport& rep) {
    const std::string where = region.path() + ": grid '" + region.name() + "'";
    LatticeRegion lattice{&region, r.iso, r.insideBelow};
    lattice.cells = true;
    // Over the tet cap, loosen the test's tolerance (one-voxel cubes at the region's edge are
    // the floor).
    std::optional<BisectionMesh> tree;
    if (!loosenUnderCap(kBisectionFraction * o.tolerance, rep, [&](double tolerance) {
            tree.emplace(lattice, grids, tolerance, o.maxTets, kLatticeLevels,
                         kBisectionSubVoxelLevels, o.threads);
            return !tree->overLimit();
        }))
        fail<ConversionError>(where, ": even the coarsest bisection makes more than ", o.maxTets,
                              " tets (the cap)");
    progress(0.3);
    TetMesh mesh, previous;
    for (int pass = 0;; ++pass) {
        if (tree->overLimit()) {
            mesh = std::move(previous);
            rep.capped = true;
            break;
        }
        BisectionParts parts = tree->build();
        mesh = TetMesh{};
        mesh.points = std::move(parts.points);
        mesh.tets = std::move(parts.tets);
        progress(0.3 + 0.5 * double(pass + 1) / double(o.repairPasses + 1));
        sampleFields(mesh, grids, bank, o.threads);
        if (pass >= o.repairPasses) break;
        const CombinedError err = measureAll(mesh, grids, bank, o);
        std::vector<std::size_t> split;
        for (std::size_t t = 0; t < mesh.tets.size(); ++t)
            if (err.tetMax[t] > o.tolerance) split.push_back(t);
        if (split.empty()) break;
        rep.demotedBlocks += split.size();
        if (tree->refine(split) == 0) break;
        previous = std::move(mesh);
    }
    rep.templatedTets = mesh.tets.size();
    rep.interiorPoints = mesh.points.size();
    rep.bisectionLeaves = tree->leavesPerDepth();
    rep.fiveSplitCubes = tree->fiveSplitCubes();
    return mesh;
}

/// Templated lattice tets plus TetGen's tets between the region's boundary surface and them.
TetMesh adaptive(const VdbScalarGrid& region, const Region& r, const VdbToTetOptions& o,
                 const std::vector<const VdbScalarGrid*>& grids, SamplerBank& bank,
                 Progress& progress, VdbToTetReport& rep) {
    const std::string where = region.path() + ": grid '" + region.name() + "'";
    SurfaceMesh surface = region.isoSurface(r.meshedIso, o.adaptivity, r.insideBelow);
    weldSurface(surface);
    compactSurface(surface);
    if (flipNeedles(surface) > 0)
        fail<ConversionError>(where, ": the boundary surface at ", r.meshedIso,
                              " has needle triangles that could not be repaired; try another "
                              "adaptivity or iso value");
    if (surface.triangles.empty())
        fail<ValueError>(where, ": no boundary surface at ", r.meshedIso,
                         " (the region is empty or thinner than a voxel)");
    rep.surfaceTriangles = surface.triangles.size();
    progress(0.1);

    // The octree; over the tet cap, loosen the blocks' tolerance.
    const LatticeRegion lattice{&region, r.meshedIso, r.insideBelow};
    std::optional<LatticeOctree> tree;
    LatticeParts parts;
    const auto predicted = [&surface](const LatticeParts& p) {
        return double(p.tets.size()) +
               kTetsPerVertex *
                   double(surface.points.size() + p.boundaryPoints + p.freePoints.size());
    };
    // Nothing but the boundary surface is the smallest mesh there is.
    if (!buildUnderCap(lattice, grids, o, predicted, tree, parts, rep)) parts = LatticeParts{};
    progress(0.3);

    // TetGen meshes between the boundary surface and the templated part's outer faces, which it
    // keeps (-Y) so that both sides conform, with the free lattice points as vertices (free
    // vertices of the input, not TetGen's -i, which crashes in Debian's 1.5.0). Its tets inside
    // the templated part are dropped. Where random interior points then miss the tolerance, a
    // TetGen tet gets its worst point added, a templated block goes over to TetGen; mesh again.
    std::vector<VdbSampler> callbackSamplers;
    for (const auto* g : grids) callbackSamplers.push_back(g->sampler());
    double minVoxel = region.voxelSize();
    for (const auto* g : grids) minVoxel = std::min(minVoxel, g->voxelSize());
    std::size_t budget = std::size_t(double(o.maxTets) / kTetsPerVertex);
    std::vector<Vec3d> repair;
    TetMesh mesh, previous;
    std::size_t templated = 0, previousTemplated = 0;
    for (int pass = 0;; ++pass) {
        const std::size_t ns = surface.points.size();
        SurfaceMesh input = surface;
        input.points.insert(input.points.end(), parts.points.begin(),
                            parts.points.begin() + std::ptrdiff_t(parts.boundaryPoints));
        for (const Triangle& t : parts.boundary)
            input.triangles.push_back({t[0] + Index(ns), t[1] + Index(ns), t[2] + Index(ns)});
        input.points.insert(input.points.end(), parts.freePoints.begin(), parts.freePoints.end());
        input.points.insert(input.points.end(), repair.begin(), repair.end());
        TetgenOptions tg;
        tg.preserveSurface = true;
        // Refinement by the error test (11 check points can miss a tet's worst point, hence the
        // 0.75 margin; below a quarter voxel the trilinear field has nothing left to resolve but
        // its kinks). A loose radius-edge bound: quality splits only add tets the field does not
        // need.
        RefineCriterion crit(callbackSamplers, 0.75 * o.tolerance, 0.25 * minVoxel, budget,
                             parts.tets.empty() ? nullptr : &*tree, progress);
        tg.radiusEdgeRatio = kRadiusEdge;
        tg.refine = [&crit](const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
            return crit(a, b, c, d);
        };
        TetMesh filled;
        try {
            filled = tetrahedralize(input, tg);
        } catch (const Error& e) {
            fail<ConversionError>(where, ": tetrahedralizing the region failed: ", e.what());
        }
        ++rep.tetgenRuns;
        if (crit.capped()) rep.capped = true;
        budget -= std::min(budget, crit.splits());
        for (std::size_t i = 0; i < parts.boundaryPoints; ++i)
            if (!(filled.points[ns + i] == parts.points[i]))
                fail<ConversionError>(where, ": TetGen moved input point ", ns + i);
        // Merge: TetGen's points (input first, in order), then the templated part's inner ones.
        mesh = TetMesh{};
        mesh.points = std::move(filled.points);
        const Index innerBase = Index(mesh.points.size()) - Index(parts.boundaryPoints);
        mesh.points.insert(mesh.points.end(),
                           parts.points.begin() + std::ptrdiff_t(parts.boundaryPoints),
                           parts.points.end());
        std::vector<std::size_t> tetLeaf;
        for (const Tet& t : filled.tets) {
            const Vec3d c = (mesh.points[std::size_t(t[0])] + mesh.points[std::size_t(t[1])] +
                             mesh.points[std::size_t(t[2])] + mesh.points[std::size_t(t[3])]) *
                            0.25;
            if (parts.tets.empty() || !tree->inTemplate(c)) {
                mesh.tets.push_back(t);
                tetLeaf.push_back(std::size_t(-1));
            }
        }
        for (std::size_t i = 0; i < parts.tets.size(); ++i) {
            Tet t = parts.tets[i];
            for (Index& v : t)
                v = std::size_t(v) < parts.boundaryPoints ? v + Index(ns) : v + innerBase;
            mesh.tets.push_back(t);
            tetLeaf.push_back(parts.tetLeaf[i]);
        }
        if (mesh.tets.size() > o.maxTets) {
            if (pass == 0)
                fail<ConversionError>(where, ": even without refinement the region needs ",
                                      mesh.tets.size(), " tets, more than the cap ", o.maxTets,
                                      "; raise the tet cap or the adaptivity");
            mesh = std::move(previous);
            templated = previousTemplated;
            rep.capped = true;
            break;
        }
        templated = parts.tets.size();
        progress(0.3 + 0.5 * double(pass + 1) / double(o.repairPasses + 1));
        sampleFields(mesh, grids, bank, o.threads);
        rep.interiorPoints = parts.points.size() - parts.boundaryPoints + parts.freePoints.size();
        if (pass >= o.repairPasses) break;
        const CombinedError err = measureAll(mesh, grids, bank, o);
        std::vector<Vec3d> added;
        std::vector<std::size_t> demoted;
        for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
            if (!(err.tetMax[t] > o.tolerance)) continue;
            if (tetLeaf[t] != std::size_t(-1)) {
                demoted.push_back(tetLeaf[t]);
                continue;
            }
            added.push_back(err.tetWorst[t]);
        }
        if (added.empty() && demoted.empty()) break;
        // Keep under the cap: each added point makes about kTetsPerVertex tets.
        const double room = (double(o.maxTets) - double(mesh.tets.size())) / kTetsPerVertex;
        if (double(added.size()) > room) {
            rep.capped = true;
            if (room < 1.0) break;
            added.resize(std::size_t(room));
        }
        rep.repairPoints += added.size();
        repair.insert(repair.end(), added.begin(), added.end());
        if (!demoted.empty()) {
            std::sort(demoted.begin(), demoted.end());
            demoted.erase(std::unique(demoted.begin(), demoted.end()), demoted.end());
            rep.demotedBlocks += demoted.size();
            tree->demote(demoted);
            parts = tree->build();
        }
        previous = std::move(mesh);
        previousTemplated = templated;
    }
    rep.templatedTets = templated;
    rep.octreeLeaves = tree->leavesPerLevel();
    return mesh;
}

}  // namespace

// ---- Public functions ----------------------------------------------------------------------

InterpolationError measureInterpolationError(
    const TetMesh& mesh, const std::vector<double>& pointValues, int samplesPerTet,
    const std::function<double(int thread, const Vec3d& p)>& reference, int threads,
    std::uint64_t seed) {
    if (pointValues.size() != mesh.points.size())
        fail<ValueError>("interpolation error: ", pointValues.size(), " values for ",
                         mesh.points.size(), " vertices");
    const int k = std::max(1, samplesPerTet);
    const std::size_t n = mesh.tets.size();
    InterpolationError out;
    out.tetMax.assign(n, 0.0);
    out.tetWorst.assign(n, Vec3d{});
    std::vector<double> tetSumSq(n, 0.0);
    const int nThreads = resolveThreadCount(threads);
    parallelFor(
        0, std::int64_t(n), 1024,
        [&](std::int64_t b, std::int64_t e) {
            const int slot = workerSlot(nThreads);
            for (std::int64_t ti = b; ti < e; ++ti) {
                const Tet& t = mesh.tets[std::size_t(ti)];
                SplitMix rng{seed * 0x2545F4914F6CDD1Dull + std::uint64_t(ti)};
                double worst = -1.0, sumSq = 0.0;
                Vec3d worstP{};
                for (int s = 0; s < k; ++s) {
                    // Uniform in the tet: normalized exponentials are Dirichlet(1,1,1,1).
                    double w[4], sum = 0.0;
                    for (double& wi : w) sum += (wi = -std::log(rng.uniform()));
                    Vec3d p{};
                    double lin = 0.0;
                    for (int c = 0; c < 4; ++c) {
                        const double wc = w[c] / sum;
                        p += mesh.points[std::size_t(t[std::size_t(c)])] * wc;
                        lin += pointValues[std::size_t(t[std::size_t(c)])] * wc;
                    }
                    const double err = std::abs(lin - reference(slot, p));
                    sumSq += err * err;
                    if (err > worst) {
                        worst = err;
                        worstP = p;
                    }
                }
                out.tetMax[std::size_t(ti)] = worst;
                out.tetWorst[std::size_t(ti)] = worstP;
                tetSumSq[std::size_t(ti)] = sumSq / k;
            }
        },
        threads);
    // Serial reduction in tet order: the same sums for any thread count.
    double volSum = 0.0, weighted = 0.0;
    for (std::size_t t = 0; t < n; ++t) {
        const double v = tetVolume(mesh, mesh.tets[t]);
        volSum += v;
        weighted += v * tetSumSq[t];
        out.max = std::max(out.max, out.tetMax[t]);
    }
    out.rms = volSum > 0 ? std::sqrt(weighted / volSum) : 0.0;
    out.samples = n * std::size_t(k);
    return out;
}

TetMesh vdbToTet(const std::string& vdbPath, const VdbToTetOptions& o, VdbToTetReport* report) {
    const auto start = std::chrono::steady_clock::now();
    Progress progress(o.progress);
    if (!(o.tolerance > 0) || !std::isfinite(o.tolerance))
        fail<ValueError>(vdbPath, ": tolerance must be positive (got ", o.tolerance, ")");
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
    progress(0.05);
    SamplerBank bank(grids, o.threads);

    VdbToTetReport rep;
    rep.gridName = region.name();
    rep.levelSet = r.insideBelow;
    rep.meshedIso = o.mode == VdbToTetOptions::Mode::Voxels ? r.iso : r.meshedIso;
    bool cells = o.boundary == VdbToTetOptions::Boundary::Cells;
    if (o.boundary == VdbToTetOptions::Boundary::Auto) cells = !r.insideBelow && !o.cutoff;
    if (o.mode == VdbToTetOptions::Mode::Adaptive && !cells &&
        o.scheme == VdbToTetOptions::Scheme::Bisection)
        fail<ValueError>(vdbPath, ": grid '", region.name(),
                         "': the bisection scheme meshes the cells boundary only (a fog volume at "
                         "the default cutoff, or --boundary cells)");
    TetMesh mesh;
    if (o.mode == VdbToTetOptions::Mode::Voxels) {
        mesh = voxelSplit(region, r, o, grids, bank, progress);
    } else if (cells) {
        rep.boundary = "cells";
        rep.meshedIso = r.iso;
        if (o.scheme != VdbToTetOptions::Scheme::Octree) {
            rep.scheme = "bisection";
            mesh = adaptiveCellsBisection(region, r, o, grids, bank, progress, rep);
        } else {
            rep.scheme = "octree";
            mesh = adaptiveCells(region, r, o, grids, bank, progress, rep);
        }
    } else {
        rep.boundary = "surface";
        mesh = adaptive(region, r, o, grids, bank, progress, rep);
    }
    if (mesh.tets.empty())
        fail<ConversionError>(vdbPath, ": grid '", region.name(), "': the conversion made no tets");
    progress(0.85);

    const CombinedError err = measureAll(mesh, grids, bank, o);
    rep.tets = mesh.tets.size();
    rep.vertices = mesh.points.size();
    for (const Tet& t : mesh.tets) rep.volume += tetVolume(mesh, t);
    rep.maxError = err.max;
    rep.rmsError = err.rms;
    rep.errorSamples = err.samples;
    rep.tetsOverTolerance = std::size_t(std::count_if(err.tetMax.begin(), err.tetMax.end(),
                                                      [&](double e) { return e > o.tolerance; }));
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
