// VDB region -> tets: region selection, the adaptive (TetGen) and voxel-split conversions, and
// the interpolation-error measurement. No OpenVDB header here: the grids are reached through
// vdb_volume.h, so this file compiles in seconds.
#include <tetcast/import/vdb_import.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/import/vdb_volume.h>
#include <tetcast/tetgen/tetgen_bridge.h>

namespace tetcast {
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

/// Decides which tets TetGen must split: those whose linear interpolation misses the VDB by
/// more than the threshold at one of 11 check points, unless already under a quarter voxel or
/// out of split budget.
class RefineCriterion {
  public:
    RefineCriterion(std::vector<VdbSampler>& samplers, double tolerance, double minEdge,
                    std::size_t splitBudget, Progress& progress)
        : mSamplers(samplers),
          mTolerance(tolerance),
          mMinEdge2(minEdge * minEdge),
          mBudget(splitBudget),
          mProgress(progress) {}

    bool operator()(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
        if ((++mCalls & 0xFFF) == 0)
            mProgress(0.1 + 0.6 * (1.0 - 1.0 / (1.0 + double(mCalls) / 200000.0)));
        const Vec3d p[4] = {a, b, c, d};
        double longest2 = 0.0;
        for (int i = 0; i < 4; ++i)
            for (int j = i + 1; j < 4; ++j)
                longest2 = std::max(longest2, dot(p[i] - p[j], p[i] - p[j]));
        if (longest2 < mMinEdge2) return false;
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
    double mTolerance;
    double mMinEdge2;
    std::size_t mBudget;
    Progress& mProgress;
    std::size_t mCalls = 0;
    std::size_t mSplits = 0;
    bool mCapped = false;
};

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

    std::vector<VdbSampler> callbackSamplers;
    for (const auto* g : grids) callbackSamplers.push_back(g->sampler());
    double minVoxel = region.voxelSize();
    for (const auto* g : grids) minVoxel = std::min(minVoxel, g->voxelSize());

    // About 6.3 tets per Delaunay vertex; leave a margin for TetGen's quality splits.
    std::size_t budget = std::size_t(double(o.maxTets) / 7.0);
    std::vector<Vec3d> extra;
    bool overCap = false;
    TetMesh mesh;
    for (int pass = 0;; ++pass) {
        TetgenOptions to;
        to.radiusEdgeRatio = 2.0;
        // Repair points go in as free vertices of the input rather than through TetGen's -i,
        // which crashes in Debian's 1.5.0 when combined with refinement (insertconstrainedpoints).
        SurfaceMesh input = surface;
        input.points.insert(input.points.end(), extra.begin(), extra.end());
        // 11 check points can miss a tet's worst point, hence the 0.75 margin; below a quarter
        // voxel the trilinear field has nothing left to resolve but its kinks.
        RefineCriterion crit(callbackSamplers, 0.75 * o.tolerance, 0.25 * minVoxel, budget,
                             progress);
        to.refine = [&crit](const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
            return crit(a, b, c, d);
        };
        try {
            mesh = tetrahedralize(input, to);
        } catch (const Error& e) {
            fail<ConversionError>(where, ": tetrahedralizing the region failed: ", e.what());
        }
        ++rep.tetgenRuns;
        rep.capped = crit.capped() || overCap;
        if (mesh.tets.size() > o.maxTets) {
            if (budget == 0)
                fail<ConversionError>(where, ": even without refinement the region needs ",
                                      mesh.tets.size(), " tets, more than the cap ", o.maxTets,
                                      "; raise the tet cap or the adaptivity");
            // Over the cap: shrink the split budget in proportion and run again; the fourth
            // try refines nothing.
            budget = rep.tetgenRuns >= 3
                         ? 0
                         : std::size_t(double(crit.splits()) * 0.8 * double(o.maxTets) /
                                       double(mesh.tets.size()));
            overCap = true;
            --pass;
            continue;
        }
        progress(0.75);
        mesh.fields.clear();
        sampleFields(mesh, grids, bank, o.threads);
        if (pass >= o.repairPasses || rep.capped) break;
        // Where the random points still find an error, add those points and mesh again.
        const CombinedError err = measureAll(mesh, grids, bank, o);
        std::size_t added = 0;
        for (std::size_t t = 0; t < mesh.tets.size(); ++t)
            if (err.tetMax[t] > o.tolerance) {
                extra.push_back(err.tetWorst[t]);
                ++added;
            }
        if (added == 0) break;
    }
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
    TetMesh mesh = o.mode == VdbToTetOptions::Mode::Voxels
                       ? voxelSplit(region, r, o, grids, bank, progress)
                       : adaptive(region, r, o, grids, bank, progress, rep);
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
    owned.reserve(names.size());
    std::vector<const VdbScalarGrid*> grids;
    for (const auto& n : names) {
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
