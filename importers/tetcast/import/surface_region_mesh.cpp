// vdb2tet's surface boundary (level sets, or fog at a cutoff): the region's boundary surface
// (OpenVDB volumeToMesh), lattice octree blocks inside it, and TetGen's tets between the two,
// refined by the trilinear measure at sub-voxel points and repaired where random points miss.
// The one part of tetcast::vdb that needs TetGen.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/import/lattice_mesh.h>
#include <tetcast/import/sample_error.h>
#include <tetcast/tetgen/tetgen_bridge.h>

#include "vdb_import_detail.h"

namespace tetcast::vdb_detail {
namespace {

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
        const ScalarField* f = mesh.findField(fieldName(*grids[g]));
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

/// Builds the lattice octree into `tree` and `parts`, loosening the blocks' tolerance while
/// predictedTets(parts) is over the cap. False if still over.
template <class PredictFn>
bool buildUnderCap(const LatticeRegion& lattice, const std::vector<const VdbScalarGrid*>& grids,
                   const VdbToTetOptions& o, double tolerance, PredictFn&& predictedTets,
                   std::optional<LatticeOctree>& tree, LatticeParts& parts, VdbToTetReport& rep) {
    return loosenUnderCap(rep, [&](double factor) {
        tree.emplace(lattice, grids, kBlockFraction * tolerance * factor, kLatticeLevels,
                     o.threads);
        parts = tree->build();
        return predictedTets(parts) <= double(o.maxTets);
    });
}

}  // namespace

TetMesh surfaceRegionMesh(const VdbScalarGrid& region, const Region& r, const VdbToTetOptions& o,
                          double tolerance, const std::vector<const VdbScalarGrid*>& grids,
                          SamplerBank& bank, Progress& progress, VdbToTetReport& rep) {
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
    if (!buildUnderCap(lattice, grids, o, tolerance, predicted, tree, parts, rep))
        parts = LatticeParts{};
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
        RefineCriterion crit(callbackSamplers, 0.75 * tolerance, 0.25 * minVoxel, budget,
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
            if (!(err.tetMax[t] > tolerance)) continue;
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

}  // namespace tetcast::vdb_detail
