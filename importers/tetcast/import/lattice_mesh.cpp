// The lattice octree: top-down refinement by the block test, 2:1 balance, template flags, and
// the conforming templates (5-split or cone over cut faces) of the templated leaves.
#include <tetcast/import/lattice_mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <unordered_map>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>

#include "lattice_key.h"

namespace tetcast {
namespace {

using lattice::kAxisLimit;
using lattice::kBias;
using lattice::Key;
using lattice::pack;
using lattice::unpack;
using Block = lattice::Coord;

/// Per worker: a sampler of the region grid and one of each matched grid.
struct WorkerSamplers {
    VdbSampler region;
    std::vector<VdbSampler> grids;
};

}  // namespace

enum class BlockResult : std::uint8_t { Empty, Pass, Fail };

class LatticeOctree::BlockTester {
  public:
    BlockTester(const LatticeRegion& region, const std::vector<const VdbScalarGrid*>& grids,
                std::int64_t bias, double tolerance, int threads)
        : mRegion(region), mGrids(grids), mBias(bias), mTolerance(tolerance) {
        const int n = resolveThreadCount(threads);
        mWorkers.resize(std::size_t(n));
        for (auto& w : mWorkers) {
            w.region = region.grid->sampler();
            for (const auto* g : grids) w.grids.push_back(g->sampler());
        }
        for (const auto* g : grids) mSameLattice.push_back(g->sameLattice(*region.grid));
    }

    int workers() const { return int(mWorkers.size()); }

    bool inside(double v) const { return mRegion.insideBelow ? v < mRegion.iso : v > mRegion.iso; }

    VoxelCoord voxel(const Block& offset) const {
        return {std::int32_t(offset[0] - mBias), std::int32_t(offset[1] - mBias),
                std::int32_t(offset[2] - mBias)};
    }

    bool insideAt(int worker, const Block& offset) {
        return inside(mWorkers[std::size_t(worker)].region.voxel(voxel(offset)));
    }

    /// Whether every lattice point of the block is inside. Then so is the whole block (on each
    /// voxel cell the field is trilinear, so above the iso value at the corners is above it
    /// inside), and the boundary surface, whose polygons lie in cells with corners on both
    /// sides, stays out of it.
    bool wellInside(int worker, int level, const Block& b) {
        const std::int64_t s = std::int64_t(1) << level;
        for (std::int64_t i = 0; i <= s; ++i)
            for (std::int64_t j = 0; j <= s; ++j)
                for (std::int64_t k = 0; k <= s; ++k)
                    if (!insideAt(worker, {b[0] * s + i, b[1] * s + j, b[2] * s + k})) return false;
        return true;
    }

    BlockResult test(int worker, int level, const Block& b) {
        WorkerSamplers& w = mWorkers[std::size_t(worker)];
        const std::int64_t s = std::int64_t(1) << level;
        const Block base{b[0] * s, b[1] * s, b[2] * s};
        auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
            return Block{base[0] + i, base[1] + j, base[2] + k};
        };
        if (level == 0) {
            for (int d = 0; d < 8; ++d)
                if (insideAt(worker, at(d & 1, (d >> 1) & 1, (d >> 2) & 1)))
                    return BlockResult::Pass;
            return BlockResult::Empty;
        }
        const std::size_t ng = mGrids.size();
        const bool odd = ((b[0] + b[1] + b[2]) & 1) != 0;
        std::vector<std::array<double, 8>> corners(ng);
        std::vector<std::array<double, 4>> central(ng);
        for (std::size_t g = 0; g < ng; ++g) {
            auto& c = corners[g];
            for (int d = 0; d < 8; ++d)
                c[std::size_t(d)] =
                    value(w, g, at((d & 1) * s, ((d >> 1) & 1) * s, ((d >> 2) & 1) * s));
            central[g] = centralPlane(c, odd);
        }
        bool any = false;
        const double inv = 1.0 / double(s);
        for (std::int64_t i = 0; i <= s; ++i)
            for (std::int64_t j = 0; j <= s; ++j)
                for (std::int64_t k = 0; k <= s; ++k) {
                    const Block p = at(i, j, k);
                    if (!insideAt(worker, p)) continue;
                    any = true;
                    const double u[3] = {double(i) * inv, double(j) * inv, double(k) * inv};
                    for (std::size_t g = 0; g < ng; ++g) {
                        const double lin = fiveSplit(corners[g], central[g], odd, u);
                        if (std::abs(lin - value(w, g, p)) > mTolerance) return BlockResult::Fail;
                    }
                }
        if (!any) return BlockResult::Empty;
        return BlockResult::Pass;
    }

  private:
    /// The linear function a + b u + c v + d w of the central tet of the 5-split of the unit
    /// cube with corner values c (the odd-parity corners 1, 2, 4, 7 of an even cube; 0, 3, 5,
    /// 6 of an odd one).
    static std::array<double, 4> centralPlane(const std::array<double, 8>& c, bool odd) {
        if (!odd) {
            const double a = 0.5 * (c[1] + c[2] + c[4] - c[7]);
            return {a, c[1] - a, c[2] - a, c[4] - a};
        }
        const double p = c[3] - c[0], q = c[5] - c[0], r = c[6] - c[0];
        return {c[0], 0.5 * (p + q - r), 0.5 * (p - q + r), 0.5 * (-p + q + r)};
    }

    /// Linear interpolation on the 5-split of the unit cube at u: in the corner tet of a cut-off
    /// corner (even relative corners of an even cube, odd of an odd one) if u is there, else
    /// on the central tet.
    static double fiveSplit(const std::array<double, 8>& c, const std::array<double, 4>& plane,
                            bool odd, const double* u) {
        for (int corner = 0; corner < 8; ++corner) {
            const int bits = (corner & 1) + ((corner >> 1) & 1) + ((corner >> 2) & 1);
            if (((bits & 1) != 0) != odd) continue;
            double d[3], sum = 0.0;
            for (int a = 0; a < 3; ++a) {
                d[a] = std::abs(u[a] - double((corner >> a) & 1));
                sum += d[a];
            }
            if (sum > 1.0) continue;
            const double fc = c[std::size_t(corner)];
            return fc + (c[std::size_t(corner ^ 1)] - fc) * d[0] +
                   (c[std::size_t(corner ^ 2)] - fc) * d[1] +
                   (c[std::size_t(corner ^ 4)] - fc) * d[2];
        }
        return plane[0] + plane[1] * u[0] + plane[2] * u[1] + plane[3] * u[2];
    }

    double value(WorkerSamplers& w, std::size_t g, const Block& offset) {
        const VoxelCoord v = voxel(offset);
        if (mSameLattice[g]) return w.grids[g].voxel(v);
        return w.grids[g].sample(mRegion.grid->indexToWorld(Vec3d(v[0], v[1], v[2])));
    }

    LatticeRegion mRegion;
    std::vector<const VdbScalarGrid*> mGrids;
    std::int64_t mBias;
    double mTolerance;
    std::vector<WorkerSamplers> mWorkers;
    std::vector<bool> mSameLattice;
};

namespace {

int workerSlot(int n) {
    if (n == 1) return 0;
    const int i = currentThreadIndex();
    if (i >= n) fail<Error>("lattice mesh: worker index ", i, " outside the arena of ", n);
    return i;
}

// The voxel split's five tets of a cube (corner bits: 1 = x, 2 = y, 4 = z): the central tet
// on the odd-parity corners plus four corners, mirrored for odd cubes.
const int kEven5[5][4] = {{0, 1, 2, 4}, {1, 2, 3, 7}, {1, 4, 5, 7}, {2, 4, 6, 7}, {1, 2, 4, 7}};
const int kOdd5[5][4] = {{0, 1, 3, 5}, {0, 2, 3, 6}, {0, 4, 5, 6}, {3, 5, 6, 7}, {0, 3, 5, 6}};

}  // namespace

int LatticeOctree::containing(int level, const Block& b) const {
    for (int m = level; m <= mMaxLevel; ++m) {
        const int shift = m - level;
        const Block a{b[0] >> shift, b[1] >> shift, b[2] >> shift};
        if (mLeaves[std::size_t(m)].count(pack(a))) return m;
    }
    return -1;
}

LatticeOctree::~LatticeOctree() = default;
LatticeOctree::LatticeOctree(LatticeOctree&&) noexcept = default;

LatticeOctree::LatticeOctree(const LatticeRegion& region,
                             const std::vector<const VdbScalarGrid*>& grids, double tolerance,
                             int maxLevel, int threads)
    : mRegion(region), mMaxLevel(maxLevel), mThreads(threads), mGrids(grids) {
    if (!(tolerance > 0) || !std::isfinite(tolerance))
        fail<ValueError>("lattice mesh: tolerance must be positive (got ", tolerance, ")");
    if (maxLevel < 0 || maxLevel > 10)
        fail<ValueError>("lattice mesh: maxLevel must be in [0, 10] (got ", maxLevel, ")");
    if (region.grid == nullptr) fail<ValueError>("lattice mesh: no region grid");
    mLeaves.resize(std::size_t(maxLevel + 1));
    mTemplate.resize(std::size_t(maxLevel + 1));

    // One voxel of margin around the active box: inside voxels can sit on its faces.
    const auto bounds = region.grid->activeIndexBounds();
    Block lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
        lo[std::size_t(a)] = std::int64_t(bounds[0][std::size_t(a)]) - 1 + kBias;
        hi[std::size_t(a)] = std::int64_t(bounds[1][std::size_t(a)]) + 1 + kBias;
        if (lo[std::size_t(a)] < (std::int64_t(4) << maxLevel) ||
            hi[std::size_t(a)] + (std::int64_t(4) << maxLevel) >= kAxisLimit)
            fail<ConversionError>(region.grid->path(), ": grid '", region.grid->name(),
                                  "': the region reaches beyond 2^20 voxels from the origin");
    }
    mTester = std::make_unique<BlockTester>(region, grids, kBias, tolerance, threads);
    BlockTester& tester = *mTester;

    std::vector<Block> current;
    for (std::int64_t x = lo[0] >> maxLevel; x <= hi[0] >> maxLevel; ++x)
        for (std::int64_t y = lo[1] >> maxLevel; y <= hi[1] >> maxLevel; ++y)
            for (std::int64_t z = lo[2] >> maxLevel; z <= hi[2] >> maxLevel; ++z)
                current.push_back({x, y, z});
    for (int level = maxLevel; level >= 0 && !current.empty(); --level) {
        std::vector<BlockResult> result(current.size());
        parallelFor(
            0, std::int64_t(current.size()), 16,
            [&](std::int64_t b, std::int64_t e) {
                const int w = workerSlot(tester.workers());
                for (std::int64_t i = b; i < e; ++i)
                    result[std::size_t(i)] = tester.test(w, level, current[std::size_t(i)]);
            },
            threads);
        std::vector<Block> next;
        for (std::size_t i = 0; i < current.size(); ++i) {
            const Block& b = current[i];
            if (result[i] == BlockResult::Pass) mLeaves[std::size_t(level)].insert(pack(b));
            if (result[i] != BlockResult::Fail) continue;
            for (int d = 0; d < 8; ++d)
                next.push_back(
                    {2 * b[0] + (d & 1), 2 * b[1] + ((d >> 1) & 1), 2 * b[2] + ((d >> 2) & 1)});
        }
        current = std::move(next);
    }

    balance();
    finish();
}

void LatticeOctree::balance() {
    // Split leaves until every leaf's 26 same-size neighbours lie in leaves at most one level
    // coarser. Splitting only adds finer leaves, so the sweeps end.
    for (bool changed = true; changed;) {
        changed = false;
        for (int j = 0; j + 2 <= mMaxLevel; ++j) {
            const std::vector<Key> keys(mLeaves[std::size_t(j)].begin(),
                                        mLeaves[std::size_t(j)].end());
            for (Key key : keys) {
                const Block b = unpack(key);
                for (int d = 0; d < 27; ++d) {
                    if (d == 13) continue;
                    const Block nb{b[0] + d % 3 - 1, b[1] + (d / 3) % 3 - 1, b[2] + d / 9 - 1};
                    for (int m = containing(j, nb); m > j + 1; m = containing(j, nb)) {
                        const int shift = m - j;
                        const Block a{nb[0] >> shift, nb[1] >> shift, nb[2] >> shift};
                        mLeaves[std::size_t(m)].erase(pack(a));
                        for (int c = 0; c < 8; ++c)
                            mLeaves[std::size_t(m - 1)].insert(
                                pack({2 * a[0] + (c & 1), 2 * a[1] + ((c >> 1) & 1),
                                      2 * a[2] + ((c >> 2) & 1)}));
                        changed = true;
                    }
                }
            }
        }
    }
}

void LatticeOctree::finish() {
    mCorners.clear();
    std::vector<Leaf> all;
    for (int level = 0; level <= mMaxLevel; ++level)
        for (Key key : mLeaves[std::size_t(level)]) {
            all.push_back({level, key});
            const Block b = unpack(key);
            for (int d = 0; d < 8; ++d)
                mCorners.insert(pack({(b[0] + (d & 1)) << level, (b[1] + ((d >> 1) & 1)) << level,
                                      (b[2] + ((d >> 2) & 1)) << level}));
        }
    std::vector<char> well(all.size(), 0);
    parallelFor(
        0, std::int64_t(all.size()), 64,
        [&](std::int64_t b, std::int64_t e) {
            const int w = workerSlot(mTester->workers());
            for (std::int64_t i = b; i < e; ++i)
                well[std::size_t(i)] = mTester->wellInside(w, all[std::size_t(i)].level,
                                                           unpack(all[std::size_t(i)].block));
        },
        mThreads);
    for (auto& t : mTemplate) t.clear();
    for (std::size_t i = 0; i < all.size(); ++i)
        if (well[i]) mTemplate[std::size_t(all[i].level)].insert(all[i].block);
    std::vector<Key> corners(mCorners.begin(), mCorners.end());
    mInsideCornerKeys.clear();
    mInsideCorners.clear();
    std::sort(corners.begin(), corners.end());
    std::vector<char> inside(corners.size(), 0);
    parallelFor(
        0, std::int64_t(corners.size()), 4096,
        [&](std::int64_t b, std::int64_t e) {
            const int w = workerSlot(mTester->workers());
            for (std::int64_t i = b; i < e; ++i)
                inside[std::size_t(i)] = mTester->insideAt(w, unpack(corners[std::size_t(i)]));
        },
        mThreads);
    for (std::size_t i = 0; i < corners.size(); ++i)
        if (inside[i]) {
            const Block c = unpack(corners[i]);
            mInsideCornerKeys.push_back(corners[i]);
            mInsideCorners.push_back(mRegion.grid->indexToWorld(
                Vec3d(double(c[0] - kBias), double(c[1] - kBias), double(c[2] - kBias))));
        }
}

std::vector<std::size_t> LatticeOctree::leavesPerLevel() const {
    std::vector<std::size_t> n;
    for (const auto& l : mLeaves) n.push_back(l.size());
    return n;
}

std::size_t LatticeOctree::templateLeaves() const {
    std::size_t n = 0;
    for (const auto& l : mTemplate) n += l.size();
    return n;
}

bool LatticeOctree::inTemplate(const Vec3d& world) const {
    const Vec3d p = mRegion.grid->worldToIndex(world);
    const Block cell{std::int64_t(std::floor(p.x)) + kBias, std::int64_t(std::floor(p.y)) + kBias,
                     std::int64_t(std::floor(p.z)) + kBias};
    if (cell[0] < 0 || cell[1] < 0 || cell[2] < 0 || cell[0] >= kAxisLimit ||
        cell[1] >= kAxisLimit || cell[2] >= kAxisLimit)
        return false;
    const int m = containing(0, cell);
    if (m < 0) return false;
    return mTemplate[std::size_t(m)].count(pack({cell[0] >> m, cell[1] >> m, cell[2] >> m})) > 0;
}

void LatticeOctree::demote(const std::vector<std::size_t>& leafIds) {
    for (std::size_t id : leafIds) {
        if (id >= mBuiltLeaves.size())
            fail<ValueError>("lattice mesh: leaf id ", id, " out of range");
        mTemplate[std::size_t(mBuiltLeaves[id].level)].erase(mBuiltLeaves[id].block);
    }
}

LatticeParts LatticeOctree::build() const {
    LatticeParts out;
    mBuiltLeaves.clear();
    // Vertices by lattice key; face and cone centres are lattice points too (blocks with cut
    // faces are at least 2 voxels wide).
    std::unordered_map<Key, Index> ids;
    std::vector<Key> keys;
    auto vertex = [&](const Block& p) {
        const auto [it, added] = ids.emplace(pack(p), Index(keys.size()));
        if (added) keys.push_back(pack(p));
        return it->second;
    };
    auto parity = [](const Block& p, int level) {
        return int(((p[0] >> level) + (p[1] >> level) + (p[2] >> level)) & 1);
    };
    auto has = [&](const Block& p) { return mCorners.count(pack(p)) > 0; };

    // Triangles of one face square (low corner p, edge 2^j along axes u and v); false if the
    // square is not simply two triangles.
    std::vector<std::array<Index, 3>> faceTris;
    std::function<bool(int, const Block&, int, int)> square = [&](int j, const Block& p, int u,
                                                                  int v) -> bool {
        const std::int64_t s = std::int64_t(1) << j;
        auto at = [&](std::int64_t du, std::int64_t dv) {
            Block q = p;
            q[std::size_t(u)] += du;
            q[std::size_t(v)] += dv;
            return q;
        };
        if (j >= 1 && has(at(s / 2, s / 2))) {
            for (int c = 0; c < 4; ++c) square(j - 1, at((c & 1) * s / 2, (c >> 1) * s / 2), u, v);
            return false;
        }
        const Block q[4] = {at(0, 0), at(s, 0), at(s, s), at(0, s)};
        Block loop[8];
        int n = 0;
        bool cut = false;
        for (int c = 0; c < 4; ++c) {
            loop[n++] = q[c];
            if (j < 1) continue;
            const Block& r = q[(c + 1) % 4];
            const Block mid{(q[c][0] + r[0]) / 2, (q[c][1] + r[1]) / 2, (q[c][2] + r[2]) / 2};
            if (has(mid)) {
                loop[n++] = mid;
                cut = true;
            }
        }
        if (!cut) {
            const int o = parity(q[0], j) ? 0 : 1;  // the diagonal joins the odd corners
            const Index a = vertex(q[o]), b = vertex(q[o + 1]), c = vertex(q[o + 2]),
                        d = vertex(q[(o + 3) % 4]);
            faceTris.push_back({a, b, c});
            faceTris.push_back({a, c, d});
            return true;
        }
        const Index centre = vertex(at(s / 2, s / 2));
        for (int c = 0; c < n; ++c)
            faceTris.push_back({centre, vertex(loop[c]), vertex(loop[(c + 1) % n])});
        return false;
    };

    std::map<std::array<Index, 3>, std::pair<int, std::array<Index, 3>>> faceCount;
    std::vector<std::array<Index, 4>> tets;
    for (int level = 0; level <= mMaxLevel; ++level) {
        std::vector<Key> sorted(mTemplate[std::size_t(level)].begin(),
                                mTemplate[std::size_t(level)].end());
        std::sort(sorted.begin(), sorted.end());
        for (Key key : sorted) {
            const Block b = unpack(key);
            const std::int64_t s = std::int64_t(1) << level;
            const Block base{b[0] * s, b[1] * s, b[2] * s};
            faceTris.clear();
            bool simple = true;
            for (int a = 0; a < 3; ++a)
                for (int side = 0; side < 2; ++side) {
                    Block p = base;
                    p[std::size_t(a)] += side * s;
                    simple &= square(level, p, (a + 1) % 3, (a + 2) % 3);
                }
            for (const auto& t : faceTris) {
                std::array<Index, 3> k = t;
                std::sort(k.begin(), k.end());
                auto& e = faceCount[k];
                if (e.first++ == 0) e.second = t;
            }
            const std::size_t leafId = mBuiltLeaves.size();
            mBuiltLeaves.push_back({level, key});
            if (simple) {
                Index c[8];
                for (int d = 0; d < 8; ++d)
                    c[d] = vertex({base[0] + (d & 1) * s, base[1] + ((d >> 1) & 1) * s,
                                   base[2] + ((d >> 2) & 1) * s});
                for (const auto& t : parity(base, level) ? kOdd5 : kEven5) {
                    tets.push_back({c[t[0]], c[t[1]], c[t[2]], c[t[3]]});
                    out.tetLeaf.push_back(leafId);
                }
            } else {
                const Index centre = vertex({base[0] + s / 2, base[1] + s / 2, base[2] + s / 2});
                for (const auto& t : faceTris) {
                    tets.push_back({centre, t[0], t[1], t[2]});
                    out.tetLeaf.push_back(leafId);
                }
            }
        }
    }

    // Boundary vertices first, then the rest.
    std::vector<std::array<Index, 3>> boundary;
    for (const auto& [k, e] : faceCount)
        if (e.first == 1) boundary.push_back(e.second);
    std::vector<Index> remap(keys.size(), kNoIndex);
    std::vector<Key> order;
    for (const auto& t : boundary)
        for (Index v : t)
            if (remap[std::size_t(v)] == kNoIndex) {
                remap[std::size_t(v)] = Index(order.size());
                order.push_back(keys[std::size_t(v)]);
            }
    out.boundaryPoints = order.size();
    for (std::size_t v = 0; v < keys.size(); ++v)
        if (remap[v] == kNoIndex) {
            remap[v] = Index(order.size());
            order.push_back(keys[v]);
        }
    out.points.reserve(order.size());
    for (Key k : order) {
        const Block c = unpack(k);
        out.points.push_back(mRegion.grid->indexToWorld(
            Vec3d(double(c[0] - kBias), double(c[1] - kBias), double(c[2] - kBias))));
    }
    for (const auto& t : boundary)
        out.boundary.push_back(
            {remap[std::size_t(t[0])], remap[std::size_t(t[1])], remap[std::size_t(t[2])]});
    out.tets.reserve(tets.size());
    for (const auto& t : tets) {
        Tet q{remap[std::size_t(t[0])], remap[std::size_t(t[1])], remap[std::size_t(t[2])],
              remap[std::size_t(t[3])]};
        if (orient3dFast(out.points[std::size_t(q[0])], out.points[std::size_t(q[1])],
                         out.points[std::size_t(q[2])], out.points[std::size_t(q[3])]) < 0)
            std::swap(q[2], q[3]);
        out.tets.push_back(q);
    }
    for (std::size_t i = 0; i < mInsideCornerKeys.size(); ++i)
        if (!ids.count(mInsideCornerKeys[i])) out.freePoints.push_back(mInsideCorners[i]);
    return out;
}

}  // namespace tetcast
