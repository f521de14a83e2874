// Longest-edge bisection of the Kuhn split of lattice cubes: the dense value cache, the tet test
// (region cells, interpolation error), the diamond closure and the sweep that bisects leaves.
#include <tetcast/import/bisection_mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>

#include "lattice_key.h"
#include "voxel_split_reference.h"

namespace tetcast {
namespace {

using lattice::kBias;
using lattice::Key;
using lattice::pack;
using lattice::unpack;
using Pt = lattice::Coord;

/// Largest extinction of the transfer function over [lo, hi] (piecewise linear: at the ends or
/// a control point).
double maxSigma(const TransferFunction& tf, double lo, double hi) {
    double m = std::max(tf(lo).sigma, tf(hi).sigma);
    const auto& v = tf.values();
    for (std::size_t k = 0; k < v.size(); ++k)
        if (v[k] > lo && v[k] < hi) m = std::max(m, tf.samples()[k].sigma);
    return m;
}

std::int64_t floorDiv(std::int64_t v, std::int64_t d) {
    return v >= 0 ? v / d : -((-v + d - 1) / d);
}
std::int64_t ceilDiv(std::int64_t v, std::int64_t d) {
    return -floorDiv(-v, d);
}

std::int64_t dist2(const Pt& a, const Pt& b) {
    const std::int64_t x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
    return x * x + y * y + z * z;
}

/// A tet as its corners' keys, the longest (refinement) edge first: corners 0 and 1.
struct Leaf {
    std::array<Key, 4> v;
};

/// Puts the longest edge first. The three shapes bisection makes from Kuhn tets (longest edge
/// a cube diagonal, a face diagonal or a cube edge) each have a unique longest edge.
Leaf normalized(const std::array<Pt, 4>& p) {
    static const int kEdges[6][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2},
                                     {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1}};
    int best = 0;
    std::int64_t len = -1;
    for (int e = 0; e < 6; ++e) {
        const std::int64_t d = dist2(p[std::size_t(kEdges[e][0])], p[std::size_t(kEdges[e][1])]);
        if (d > len) len = d, best = e;
    }
    Leaf t;
    for (int k = 0; k < 4; ++k) t.v[std::size_t(k)] = pack(p[std::size_t(kEdges[best][k])]);
    return t;
}

/// Shape and cube size of a tet from its longest edge: 3 s^2 (cube diagonal, depth 0 mod 3),
/// 2 s^2 (face diagonal, 1) or s^2 (cube edge, 2), s the edge of the cube it lies in.
struct Shape {
    int type;
    std::int64_t s;
};
Shape shapeOf(const Leaf& t) {
    const std::int64_t l2 = dist2(unpack(t.v[0]), unpack(t.v[1]));
    int type = 2;
    std::int64_t s2 = l2;
    if (l2 % 3 == 0) {
        type = 0;
        s2 = l2 / 3;
    } else if ((__builtin_ctzll(std::uint64_t(l2)) & 1) != 0) {
        type = 1;
        s2 = l2 / 2;
    }
    return {type, std::int64_t(std::llround(std::sqrt(double(s2))))};
}

/// Open addressing, linear probing, 64-bit keys (never all ones).
class KeySet {
  public:
    KeySet() : mSlots(1024, kEmpty) {}
    bool insert(Key k) {
        if (2 * (mCount + 1) > mSlots.size()) grow();
        std::size_t i = slot(k);
        while (mSlots[i] != kEmpty) {
            if (mSlots[i] == k) return false;
            i = (i + 1) & (mSlots.size() - 1);
        }
        mSlots[i] = k;
        ++mCount;
        return true;
    }
    bool contains(Key k) const {
        for (std::size_t i = slot(k);; i = (i + 1) & (mSlots.size() - 1)) {
            if (mSlots[i] == k) return true;
            if (mSlots[i] == kEmpty) return false;
        }
    }

  private:
    static constexpr Key kEmpty = ~Key(0);
    std::size_t slot(Key k) const {
        k ^= k >> 33;
        k *= 0xff51afd7ed558ccdull;
        k ^= k >> 33;
        return std::size_t(k) & (mSlots.size() - 1);
    }
    void grow() {
        std::vector<Key> old(mSlots.size() * 2, kEmpty);
        old.swap(mSlots);
        mCount = 0;
        for (Key k : old)
            if (k != kEmpty) insert(k);
    }
    std::vector<Key> mSlots;
    std::size_t mCount = 0;
};

/// Pass: every cell the tet meets is in the region; PassBeyond: some are not (but the region
/// may be covered beyond its cells, and the samples there are within the tolerance too).
/// The mesh's lattice is the grid's shifted one voxel along x: its 5-splits then put their
/// central tet on the grid's odd corners, as the voxel split does, so that where a cube is
/// merged its cells interpolate exactly as the voxel split's do (the same image, not only the
/// same samples).
constexpr std::int64_t kShift[3] = {1, 0, 0};

/// FailInside: over the tolerance, every cell it meets in the region (so are its children's).
enum class TestResult : std::uint8_t { Empty, Pass, PassBeyond, Fail, FailInside };
/// Leaf states: not tested (region unknown), not tested but inside the region, kept (inside),
/// kept though it also covers cells outside the region.
enum : std::uint8_t { kUntested = 0, kUntestedInside = 1, kKept = 2, kKeptBeyond = 3 };

}  // namespace

struct BisectionMesh::Impl {
    LatticeRegion region;
    std::vector<const VdbScalarGrid*> grids;
    SampleTolerance tolerance;
    double voxelSize = 0.0;  ///< World units, for the transfer function's tet size.
    std::size_t leafLimit = 0;
    int maxLevel = 0;
    /// Coordinates are in half voxels, so that cell centres are integer points too; tets never
    /// go below one voxel (their corners stay on the lattice).
    static constexpr std::int64_t unit = 2;
    std::int64_t root = 0;  ///< Root cube edge in half voxels.
    int threads = 0;
    // Dense cache over the active box grown by 2 voxels: values per grid, region cells.
    std::array<std::int64_t, 3> boxLo{}, boxN{};
    std::vector<std::vector<float>> values;
    std::vector<float> background;
    std::vector<std::uint8_t> cellIn;  ///< Cell (lower corner voxel) touches the region.
    std::size_t regionCells = 0;       ///< Cells with a corner inside (the voxel split's).
    std::size_t cells = 0;             ///< Cells in cellIn (those the transfer function sees).
    Pt domainLo{}, domainHi{};         ///< The root cubes' box, half voxels.
    KeySet split;                      ///< Split diamond centres.
    std::vector<Leaf> leaves;
    std::vector<std::uint8_t> state;
    bool over = false;
    /// Cubes (keyed by centre) whose 48 Kuhn tets are output as the 40 tets of 8 5-splits.
    std::vector<Key> merged;
    /// Per merged cube, its sub-cubes that are output (bit q = sub-cube q, as fiveSplit orders
    /// them): all 8, or for a 2-voxel cube at the region's edge the cells in the region.
    std::vector<std::uint8_t> mergedMask;
    KeySet mergedSet;
    /// Cubes whose 5-split missed the tolerance (or was undone): never merged again.
    KeySet rejected;
    /// Per tet of the last build: its leaf, or -1 - (index in merged) for a 5-split tet.
    mutable std::vector<std::int64_t> source;
    /// After collapse(): the decimated mesh build() outputs.
    bool collapsed = false;
    collapse::LatticeTets collapsedMesh;

    /// The leaves' tets as corner keys, the merged cubes' 5-splits in place of their Kuhn tets
    /// (source says which is which).
    void keyTets(std::vector<std::array<Key, 4>>& tets) const;

    std::size_t boxIndex(std::int64_t x, std::int64_t y, std::int64_t z) const {
        return std::size_t((x * boxN[1] + y) * boxN[2] + z);
    }
    bool inBox(std::int64_t x, std::int64_t y, std::int64_t z) const {
        return x >= 0 && y >= 0 && z >= 0 && x < boxN[0] && y < boxN[1] && z < boxN[2];
    }

    /// Cached value of grid g at a voxel (box-relative), the background outside.
    double voxelValue(std::size_t g, std::int64_t x, std::int64_t y, std::int64_t z) const {
        return inBox(x, y, z) ? double(values[g][boxIndex(x, y, z)]) : double(background[g]);
    }

    /// Whether the cell with this lower corner (box-relative voxel coordinates) touches the
    /// region.
    bool cellInside(std::int64_t x, std::int64_t y, std::int64_t z) const {
        return inBox(x, y, z) && cellIn[boxIndex(x, y, z)] != 0;
    }

    /// Bisecting a one-voxel cube's tets would put vertices between the samples.
    bool refinable(const Leaf& t) const { return shapeOf(t).s > unit; }

    /// Lattice value of grid g at a point in half voxels (biased), the background outside.
    double latticeValue(std::size_t g, const Pt& q) const {
        return voxelValue(g, (q[0] - kBias) / unit - boxLo[0], (q[1] - kBias) / unit - boxLo[1],
                          (q[2] - kBias) / unit - boxLo[2]);
    }

    Pt midpoint(const Leaf& t) const {
        const Pt a = unpack(t.v[0]), b = unpack(t.v[1]);
        return {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
    }

    TestResult test(const Leaf& t, bool knownInside) const;
    bool withinTolerance(const std::array<Pt, 4>& corners) const;
    /// The 8 5-splits of the cube of edge 2 s with this centre.
    std::array<std::array<Pt, 4>, 40> fiveSplit(const Pt& centre, std::int64_t s) const;
    bool fiveSplitPasses(const Pt& centre, std::int64_t s) const;
    Key cubeOf(const Leaf& t, std::int64_t s) const;
    bool cubeInRegion(const Pt& centre, std::int64_t s) const;
    /// The sub-cells of the 2-voxel cube with this centre that are in the region (bit q as
    /// fiveSplit orders them).
    std::uint8_t regionMask(const Pt& centre) const;
    void addWithParents(const Pt& centre);
    /// Splits the 2-voxel cube holding this one-voxel Kuhn tet down to one voxel everywhere, so
    /// that it becomes 8 5-splits (the interpolant measure). False if it already was.
    bool forceVoxelCube(const Leaf& t);
    void sweep();
    void run();
    /// Drops merged cubes that no longer hold their 48 Kuhn tets (their tets go back to the
    /// error test) and merges the cubes whose 48 Kuhn tets are all leaves and whose 5-splits
    /// pass. True if some merge was undone.
    bool settleMerges();
    /// Undoes merges: the cubes are rejected and their tets tested again.
    void unmerge(const std::vector<Key>& cubes);
};

namespace {

/// A tet's corners, box and face planes: integer affine functions of the offset from corner 0,
/// >= 0 inside; plane i at q = 6 * the volume of the tet with corner i moved to q.
struct TetGeometry {
    Pt p[4];
    Pt lo, hi;
    std::array<std::array<std::int64_t, 4>, 4> plane;
    std::int64_t sixVolume;

    explicit TetGeometry(const std::array<Pt, 4>& corners) {
        for (int c = 0; c < 4; ++c) p[c] = corners[std::size_t(c)];
        lo = hi = p[0];
        for (const Pt& q : p)
            for (std::size_t a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], q[a]);
                hi[a] = std::max(hi[a], q[a]);
            }
        auto orient = [](const Pt& a, const Pt& b, const Pt& c, const Pt& d) {
            const std::int64_t bx = b[0] - a[0], by = b[1] - a[1], bz = b[2] - a[2];
            const std::int64_t cx = c[0] - a[0], cy = c[1] - a[1], cz = c[2] - a[2];
            const std::int64_t dx = d[0] - a[0], dy = d[1] - a[1], dz = d[2] - a[2];
            return bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx);
        };
        const std::int64_t sign = orient(p[0], p[1], p[2], p[3]) > 0 ? 1 : -1;
        for (int i = 0; i < 4; ++i) {
            auto at = [&](const Pt& q) {
                Pt r[4] = {p[0], p[1], p[2], p[3]};
                r[i] = q;
                return sign * orient(r[0], r[1], r[2], r[3]);
            };
            const std::int64_t c0 = at(p[0]);
            auto& pl = plane[std::size_t(i)];
            pl[3] = c0;
            for (std::size_t a = 0; a < 3; ++a) {
                Pt q = p[0];
                q[a] += 1;
                pl[a] = at(q) - c0;
            }
        }
        sixVolume = plane[0][3];
    }

    std::int64_t at(int i, std::int64_t x, std::int64_t y, std::int64_t z) const {
        const auto& pl = plane[std::size_t(i)];
        return pl[0] * (x - p[0][0]) + pl[1] * (y - p[0][1]) + pl[2] * (z - p[0][2]) + pl[3];
    }
    bool contains(std::int64_t x, std::int64_t y, std::int64_t z) const {
        return at(0, x, y, z) >= 0 && at(1, x, y, z) >= 0 && at(2, x, y, z) >= 0 &&
               at(3, x, y, z) >= 0;
    }
};

std::array<Pt, 4> corners(const Leaf& t) {
    return {unpack(t.v[0]), unpack(t.v[1]), unpack(t.v[2]), unpack(t.v[3])};
}

}  // namespace

bool BisectionMesh::Impl::withinTolerance(const std::array<Pt, 4>& corners) const {
    const TetGeometry tet(corners);
    const Pt* p = tet.p;
    std::int64_t l2 = 0;
    for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) l2 = std::max(l2, dist2(p[a], p[b]));
    const double h = std::sqrt(double(l2)) / double(unit) * voxelSize;
    const double inv = 1.0 / double(tet.sixVolume);
    // Every lattice point in the closed tet, a row (x, y) at a time: each face plane bounds z.
    auto firstLattice = [&](std::int64_t v) { return ceilDiv(v - kBias, unit); };
    auto lastLattice = [&](std::int64_t v) { return floorDiv(v - kBias, unit); };
    for (std::size_t g = 0; g < grids.size(); ++g) {
        if (!tolerance.measured(g)) continue;
        const double tol = tolerance.of(g);
        const double sure = tolerance.surelyWithin(g, h);
        auto within = [&](double lin, double v) {
            const double d = std::abs(lin - v);
            return d <= sure || (tolerance.tf ? tolerance.error(lin, v, h) <= tol : d <= tol);
        };
        double f[4];
        for (int c = 0; c < 4; ++c) f[c] = latticeValue(g, p[c]);
        {
            // The refinement edge's midpoint first: where a tet that fails usually does.
            const Pt m{(p[0][0] + p[1][0]) / 2, (p[0][1] + p[1][1]) / 2, (p[0][2] + p[1][2]) / 2};
            if ((m[0] - kBias) % unit == 0 && (m[1] - kBias) % unit == 0 &&
                (m[2] - kBias) % unit == 0 && !within(0.5 * (f[0] + f[1]), latticeValue(g, m)))
                return false;
        }
        // Between the samples: the voxel split's tets this one cuts, at their outer corners
        // (before the samples inside: for a large tet the cut cells are far fewer).
        vdb_reference::I3 vox[4];
        for (int c = 0; c < 4; ++c)
            for (std::size_t a = 0; a < 3; ++a) vox[c][a] = (p[c][a] - kBias) / unit + kShift[a];
        const bool ok =
            !tolerance.interpolant ||
            vdb_reference::forEachOutsideReferenceCorner(vox, [&](const vdb_reference::I3& q) {
                const std::int64_t x = kBias + (q[0] - kShift[0]) * unit,
                                   y = kBias + (q[1] - kShift[1]) * unit,
                                   z = kBias + (q[2] - kShift[2]) * unit;
                const double lin =
                    (double(tet.at(0, x, y, z)) * f[0] + double(tet.at(1, x, y, z)) * f[1] +
                     double(tet.at(2, x, y, z)) * f[2] + double(tet.at(3, x, y, z)) * f[3]) *
                    inv;
                const double v =
                    voxelValue(g, q[0] - kShift[0] - boxLo[0], q[1] - kShift[1] - boxLo[1],
                               q[2] - kShift[2] - boxLo[2]);
                return within(lin, v);
            });
        if (!ok) return false;
        for (std::int64_t i = firstLattice(tet.lo[0]); kBias + i * unit <= tet.hi[0]; ++i)
            for (std::int64_t j = firstLattice(tet.lo[1]); kBias + j * unit <= tet.hi[1]; ++j) {
                const std::int64_t x = kBias + i * unit, y = kBias + j * unit;
                std::int64_t zLo = tet.lo[2], zHi = tet.hi[2];
                std::int64_t a[4], bz[4];
                for (int c = 0; c < 4 && zLo <= zHi; ++c) {
                    const auto& pl = tet.plane[std::size_t(c)];
                    // Plane c at (x, y, z): a + bz (z - p0z) >= 0.
                    a[c] = pl[0] * (x - p[0][0]) + pl[1] * (y - p[0][1]) + pl[3];
                    bz[c] = pl[2];
                    if (bz[c] > 0)
                        zLo = std::max(zLo, p[0][2] + ceilDiv(-a[c], bz[c]));
                    else if (bz[c] < 0)
                        zHi = std::min(zHi, p[0][2] + floorDiv(a[c], -bz[c]));
                    else if (a[c] < 0)
                        zHi = zLo - 1;
                }
                if (zLo > zHi) continue;
                const std::int64_t vx = i - boxLo[0], vy = j - boxLo[1];
                for (std::int64_t k = firstLattice(zLo); k <= lastLattice(zHi); ++k) {
                    const std::int64_t dz = kBias + k * unit - p[0][2];
                    const double lin =
                        (double(a[0] + bz[0] * dz) * f[0] + double(a[1] + bz[1] * dz) * f[1] +
                         double(a[2] + bz[2] * dz) * f[2] + double(a[3] + bz[3] * dz) * f[3]) *
                        inv;
                    const double v = voxelValue(g, vx, vy, k - boxLo[2]);
                    if (!within(lin, v)) return false;
                }
            }
    }
    return true;
}

TestResult BisectionMesh::Impl::test(const Leaf& t, bool knownInside) const {
    const Shape shape = shapeOf(t);
    if (!knownInside) {
        const TetGeometry tet(corners(t));
        const Pt* p = tet.p;
        // Cells whose interior the tet's interior meets are those with their centre in the
        // closed tet (every finest tet of a cell has the cell's centre on its diagonal).
        bool in = false, out = false;
        if (shape.s <= unit) {
            // Inside one voxel cell; the centroid's coordinates are positive, so / floors.
            std::int64_t c[3];
            for (std::size_t a = 0; a < 3; ++a)
                c[a] = floorDiv((p[0][a] + p[1][a] + p[2][a] + p[3][a]) / 4 - kBias, unit);
            in = cellInside(c[0] - boxLo[0], c[1] - boxLo[1], c[2] - boxLo[2]);
            out = !in;
        } else {
            // Cell centres (kBias + k unit + half) in the closed tet, a row (x, y) at a time:
            // each face plane bounds z, so the row's cells are one run of the cache.
            const std::int64_t half = unit / 2;
            auto first = [&](std::int64_t v) { return ceilDiv(v - kBias - half, unit); };
            auto last = [&](std::int64_t v) { return floorDiv(v - kBias - half, unit); };
            for (std::int64_t i = first(tet.lo[0]); i <= last(tet.hi[0]) && !(in && out); ++i)
                for (std::int64_t j = first(tet.lo[1]); j <= last(tet.hi[1]) && !(in && out); ++j) {
                    const std::int64_t x = kBias + i * unit + half, y = kBias + j * unit + half;
                    std::int64_t zLo = tet.lo[2], zHi = tet.hi[2];
                    for (int c = 0; c < 4 && zLo <= zHi; ++c) {
                        const auto& pl = tet.plane[std::size_t(c)];
                        const std::int64_t a =
                            pl[0] * (x - p[0][0]) + pl[1] * (y - p[0][1]) + pl[3];
                        if (pl[2] > 0)
                            zLo = std::max(zLo, p[0][2] + ceilDiv(-a, pl[2]));
                        else if (pl[2] < 0)
                            zHi = std::min(zHi, p[0][2] + floorDiv(a, -pl[2]));
                        else if (a < 0)
                            zHi = zLo - 1;
                    }
                    if (zLo > zHi) continue;
                    for (std::int64_t k = first(zLo); k <= last(zHi); ++k) {
                        if (cellInside(i - boxLo[0], j - boxLo[1], k - boxLo[2]))
                            in = true;
                        else
                            out = true;
                        if (in && out) break;
                    }
                }
        }
        if (!in) return TestResult::Empty;
        if (out) {
            if (!region.coverBeyond || !refinable(t)) return TestResult::Fail;
            return withinTolerance(corners(t)) ? TestResult::PassBeyond : TestResult::Fail;
        }
    }
    // A one-voxel tet holds no sample but its corners; between them it may still differ from
    // the voxel split (a Kuhn split of the cell, not its 5-split).
    if (!refinable(t) && !tolerance.interpolant) return TestResult::Pass;
    return withinTolerance(corners(t)) ? TestResult::Pass : TestResult::FailInside;
}

bool BisectionMesh::Impl::forceVoxelCube(const Leaf& t) {
    // The 2-voxel cube's centre, face centres and edge midpoints: split, they leave its 48
    // one-voxel Kuhn tets, which merge into the voxel split's 5-splits.
    const Pt c = unpack(cubeOf(t, unit));
    bool added = false;
    for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dz = -1; dz <= 1; ++dz) {
                if (dx != 0 && dy != 0 && dz != 0) continue;
                const Pt q{c[0] + dx * unit, c[1] + dy * unit, c[2] + dz * unit};
                if (split.contains(pack(q))) continue;
                addWithParents(q);
                added = true;
            }
    return added;
}

std::array<std::array<Pt, 4>, 40> BisectionMesh::Impl::fiveSplit(const Pt& centre,
                                                                 std::int64_t s) const {
    // The central tet on the corners of even parity on the lattice of edge s, in each of the 8
    // cubes: every face diagonal then joins even corners, as the outer faces of the 48 Kuhn
    // tets do (their diagonals run from the big cube's corners to its face centres).
    static const int kEven5[5][4] = {
        {0, 1, 2, 4}, {1, 2, 3, 7}, {1, 4, 5, 7}, {2, 4, 6, 7}, {1, 2, 4, 7}};
    static const int kOdd5[5][4] = {
        {0, 1, 3, 5}, {0, 2, 3, 6}, {0, 4, 5, 6}, {3, 5, 6, 7}, {0, 3, 5, 6}};
    std::array<std::array<Pt, 4>, 40> out{};
    std::size_t n = 0;
    for (int q = 0; q < 8; ++q) {
        const Pt base{centre[0] - s + (q & 1) * s, centre[1] - s + ((q >> 1) & 1) * s,
                      centre[2] - s + ((q >> 2) & 1) * s};
        const bool evenBase = (((base[0] + base[1] + base[2]) / s) & 1) == 0;
        for (const auto& t : evenBase ? kOdd5 : kEven5) {
            for (int c = 0; c < 4; ++c) {
                const int d = t[c];
                out[n][std::size_t(c)] = {base[0] + (d & 1) * s, base[1] + ((d >> 1) & 1) * s,
                                          base[2] + ((d >> 2) & 1) * s};
            }
            ++n;
        }
    }
    return out;
}

bool BisectionMesh::Impl::fiveSplitPasses(const Pt& centre, std::int64_t s) const {
    for (const auto& t : fiveSplit(centre, s))
        if (!withinTolerance(t)) return false;
    return true;
}

Key BisectionMesh::Impl::cubeOf(const Leaf& t, std::int64_t s) const {
    // The centre of the cube of edge 2 s that holds a Kuhn tet of a cube of edge s.
    Pt lo = unpack(t.v[0]);
    for (const Key k : t.v) {
        const Pt q = unpack(k);
        for (std::size_t a = 0; a < 3; ++a) lo[a] = std::min(lo[a], q[a]);
    }
    Pt c;
    for (std::size_t a = 0; a < 3; ++a) c[a] = lo[a] - (lo[a] % (2 * s)) + s;
    return pack(c);
}

void BisectionMesh::Impl::addWithParents(const Pt& centre) {
    std::vector<Pt> stack{centre};
    while (!stack.empty()) {
        const Pt c = stack.back();
        stack.pop_back();
        if (!split.insert(pack(c))) continue;
        // The finest power of two among the coordinates fixes the diamond: half its cube edge.
        int tz[3], t = 63;
        for (int a = 0; a < 3; ++a) {
            tz[a] = c[std::size_t(a)] == 0 ? 63 : __builtin_ctzll(std::uint64_t(c[std::size_t(a)]));
            t = std::min(t, tz[a]);
        }
        const std::int64_t h = std::int64_t(1) << t, s = 2 * h;
        int n = 0, single = 0, other = 0;
        for (int a = 0; a < 3; ++a)
            if (tz[a] == t) {
                ++n;
                single = a;
            } else {
                other = a;
            }
        auto push = [&](const Pt& q) {
            for (int a = 0; a < 3; ++a)
                if (q[std::size_t(a)] < domainLo[std::size_t(a)] ||
                    q[std::size_t(a)] > domainHi[std::size_t(a)])
                    return;
            stack.push_back(q);
        };
        if (n == 3) {
            // A cube's centre: its parents are the cube's 3 corners that are edge midpoints of
            // the cubes of twice the size (one coordinate an odd multiple of s). Root cubes have
            // none.
            if (s >= root) continue;
            for (int a = 0; a < 3; ++a) {
                Pt q = c;
                for (int b = 0; b < 3; ++b) {
                    const std::int64_t up = c[std::size_t(b)] + h;
                    const bool upOdd = ((up / s) & 1) != 0;
                    q[std::size_t(b)] = (b == a) == upOdd ? up : c[std::size_t(b)] - h;
                }
                push(q);
            }
        } else if (n == 2) {
            // A face's centre: the centres of the two cubes on either side.
            for (std::int64_t d : {-h, h}) {
                Pt q = c;
                q[std::size_t(other)] += d;
                push(q);
            }
        } else {
            // A cube edge's midpoint: the centres of the four faces round the edge.
            for (int b = 0; b < 3; ++b) {
                if (b == single) continue;
                for (std::int64_t d : {-h, h}) {
                    Pt q = c;
                    q[std::size_t(b)] += d;
                    push(q);
                }
            }
        }
    }
}

void BisectionMesh::Impl::sweep() {
    std::vector<Leaf> out;
    std::vector<std::uint8_t> outState;
    out.reserve(leaves.size() + leaves.size() / 4);
    outState.reserve(out.capacity());
    std::vector<std::pair<Leaf, std::uint8_t>> stack;
    for (std::size_t i = 0; i < leaves.size(); ++i) {
        stack.push_back({leaves[i], state[i]});
        while (!stack.empty()) {
            const auto [t, st] = stack.back();
            stack.pop_back();
            if (!refinable(t) || !split.contains(pack(midpoint(t)))) {
                out.push_back(t);
                outState.push_back(st);
                continue;
            }
            const Pt m = midpoint(t);
            const std::array<Pt, 4> a{unpack(t.v[0]), m, unpack(t.v[2]), unpack(t.v[3])};
            const std::array<Pt, 4> b{m, unpack(t.v[1]), unpack(t.v[2]), unpack(t.v[3])};
            const std::uint8_t child =
                st == kUntested || st == kKeptBeyond ? kUntested : kUntestedInside;
            stack.push_back({normalized(b), child});
            stack.push_back({normalized(a), child});
        }
    }
    leaves.swap(out);
    state.swap(outState);
}

void BisectionMesh::Impl::run() {
    for (;;) {
        if (leaves.size() > leafLimit) {
            over = true;
            return;
        }
        std::vector<std::size_t> pending;
        for (std::size_t i = 0; i < leaves.size(); ++i)
            if (state[i] < kKept) pending.push_back(i);
        if (pending.empty() && !settleMerges()) return;
        if (pending.empty()) continue;
        // A one-voxel Kuhn tet of a merged cube is the cube's business.
        auto voxelKuhn = [&](const Leaf& t) {
            const Shape sh = shapeOf(t);
            return sh.type == 0 && sh.s == unit;
        };
        std::vector<TestResult> result(pending.size());
        parallelFor(
            0, std::int64_t(pending.size()), 64,
            [&](std::int64_t b, std::int64_t e) {
                for (std::int64_t i = b; i < e; ++i) {
                    const std::size_t id = pending[std::size_t(i)];
                    const Leaf& t = leaves[id];
                    result[std::size_t(i)] = voxelKuhn(t) && mergedSet.contains(cubeOf(t, unit))
                                                 ? TestResult::Pass
                                                 : test(t, state[id] == kUntestedInside);
                }
            },
            threads);
        bool added = false;
        std::vector<char> drop(leaves.size(), 0);
        for (std::size_t i = 0; i < pending.size(); ++i) {
            const std::size_t id = pending[i];
            const Leaf& t = leaves[id];
            if (result[i] == TestResult::Empty) {
                drop[id] = 1;
            } else if (result[i] == TestResult::PassBeyond) {
                state[id] = kKeptBeyond;
            } else if (result[i] >= TestResult::Fail && !refinable(t) &&
                       !mergedSet.contains(cubeOf(t, unit)) && forceVoxelCube(t)) {
                added = true;
            } else if (result[i] == TestResult::Pass || !refinable(t) ||
                       (voxelKuhn(t) && mergedSet.contains(cubeOf(t, unit)))) {
                state[id] = kKept;
            } else {
                if (result[i] == TestResult::FailInside) state[id] = kUntestedInside;
                addWithParents(midpoint(t));
                added = true;
            }
        }
        std::size_t n = 0;
        for (std::size_t i = 0; i < leaves.size(); ++i)
            if (!drop[i]) {
                leaves[n] = leaves[i];
                state[n++] = state[i];
            }
        leaves.resize(n);
        state.resize(n);
        if (added) sweep();
    }
}

bool BisectionMesh::Impl::cubeInRegion(const Pt& centre, std::int64_t s) const {
    // Every cell of the cube touches the region.
    const std::int64_t lo[3] = {floorDiv(centre[0] - s - kBias, unit),
                                floorDiv(centre[1] - s - kBias, unit),
                                floorDiv(centre[2] - s - kBias, unit)};
    const std::int64_t n = std::max<std::int64_t>(1, 2 * s / unit);
    for (std::int64_t i = 0; i < n; ++i)
        for (std::int64_t j = 0; j < n; ++j)
            for (std::int64_t k = 0; k < n; ++k)
                if (!cellInside(lo[0] + i - boxLo[0], lo[1] + j - boxLo[1], lo[2] + k - boxLo[2]))
                    return false;
    return true;
}

void BisectionMesh::Impl::unmerge(const std::vector<Key>& cubes) {
    if (cubes.empty()) return;
    KeySet undo;
    std::vector<std::int64_t> scales;
    for (Key c : cubes) {
        undo.insert(c);
        rejected.insert(c);
        const Pt p = unpack(c);
        scales.push_back(std::int64_t(1) << __builtin_ctzll(std::uint64_t(p[0])));
    }
    std::sort(scales.begin(), scales.end());
    scales.erase(std::unique(scales.begin(), scales.end()), scales.end());
    for (std::size_t i = 0; i < leaves.size(); ++i) {
        Pt sum{};
        for (const Key k : leaves[i].v) {
            const Pt q = unpack(k);
            for (std::size_t a = 0; a < 3; ++a) sum[a] += q[a];
        }
        for (std::int64_t s : scales) {
            Pt c;
            for (std::size_t a = 0; a < 3; ++a) c[a] = (sum[a] / 4) - ((sum[a] / 4) % (2 * s)) + s;
            if (undo.contains(pack(c))) state[i] = kUntestedInside;
        }
    }
    std::vector<Key> keep;
    std::vector<std::uint8_t> keepMask;
    KeySet keepSet;
    for (std::size_t i = 0; i < merged.size(); ++i)
        if (!undo.contains(merged[i])) {
            keep.push_back(merged[i]);
            keepMask.push_back(mergedMask[i]);
            keepSet.insert(merged[i]);
        }
    merged.swap(keep);
    mergedMask.swap(keepMask);
    mergedSet = std::move(keepSet);
}

std::uint8_t BisectionMesh::Impl::regionMask(const Pt& centre) const {
    std::uint8_t mask = 0;
    for (int q = 0; q < 8; ++q) {
        const std::int64_t x = (centre[0] - unit + (q & 1) * unit - kBias) / unit;
        const std::int64_t y = (centre[1] - unit + ((q >> 1) & 1) * unit - kBias) / unit;
        const std::int64_t z = (centre[2] - unit + ((q >> 2) & 1) * unit - kBias) / unit;
        if (cellInside(x - boxLo[0], y - boxLo[1], z - boxLo[2])) mask |= std::uint8_t(1u << q);
    }
    return mask;
}

bool BisectionMesh::Impl::settleMerges() {
    // Cubes of edge 2 s holding Kuhn tets of cubes of edge s, and (s = one voxel) the other
    // tets inside a 2-voxel cube.
    struct Entry {
        Key cube;
        std::int64_t s;
        bool kuhn;
        bool operator<(const Entry& o) const {
            return cube != o.cube ? cube < o.cube : s != o.s ? s < o.s : kuhn < o.kuhn;
        }
    };
    std::vector<Entry> cubes;
    for (const Leaf& t : leaves) {
        const Shape sh = shapeOf(t);
        if (sh.type == 0 && sh.s < root)
            cubes.push_back({cubeOf(t, sh.s), sh.s, true});
        else if (sh.s == 2 * unit)
            cubes.push_back({cubeOf(t, unit), unit, false});
    }
    std::sort(cubes.begin(), cubes.end());
    // A cube all of whose 48 Kuhn tets are leaves merges whole. A 2-voxel cube merges its cells
    // in the region when they hold all of its tets (6 Kuhn tets each): its other cells are
    // empty, so the 5-splits' inner faces meet nothing.
    struct Candidate {
        Key cube;
        std::int64_t s;
        std::uint8_t mask;
    };
    std::vector<Candidate> full;
    for (std::size_t i = 0, j = 0; i < cubes.size(); i = j) {
        std::size_t kuhn = 0, other = 0;
        for (j = i; j < cubes.size() && cubes[j].cube == cubes[i].cube && cubes[j].s == cubes[i].s;
             ++j)
            (cubes[j].kuhn ? kuhn : other) += 1;
        if (kuhn == 48 && other == 0) {
            full.push_back({cubes[i].cube, cubes[i].s, 0xFF});
        } else if (cubes[i].s == unit && other == 0 && kuhn > 0) {
            const std::uint8_t mask = regionMask(unpack(cubes[i].cube));
            if (kuhn == 6 * std::size_t(__builtin_popcount(mask)))
                full.push_back({cubes[i].cube, cubes[i].s, mask});
        }
    }
    KeySet fullSet;
    for (const auto& c : full) fullSet.insert(c.cube);
    std::vector<Key> broken;
    for (Key c : merged)
        if (!fullSet.contains(c)) broken.push_back(c);
    unmerge(broken);
    if (!broken.empty()) return true;
    std::vector<Candidate> fresh;
    for (const auto& c : full)
        if (!mergedSet.contains(c.cube) && !rejected.contains(c.cube)) fresh.push_back(c);
    std::vector<char> passes(fresh.size(), 0);
    parallelFor(
        0, std::int64_t(fresh.size()), 16,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i) {
                const Candidate& c = fresh[std::size_t(i)];
                // One-voxel 5-splits hold no lattice point but their corners: exact.
                passes[std::size_t(i)] = c.s == unit || fiveSplitPasses(unpack(c.cube), c.s);
            }
        },
        threads);
    for (std::size_t i = 0; i < fresh.size(); ++i)
        if (passes[i]) {
            merged.push_back(fresh[i].cube);
            mergedMask.push_back(fresh[i].mask);
            mergedSet.insert(fresh[i].cube);
        } else {
            rejected.insert(fresh[i].cube);
        }
    return false;
}

BisectionMesh::~BisectionMesh() = default;
BisectionMesh::BisectionMesh(BisectionMesh&&) noexcept = default;

BisectionMesh::BisectionMesh(const LatticeRegion& region,
                             const std::vector<const VdbScalarGrid*>& grids,
                             const SampleTolerance& tolerance, std::size_t leafLimit, int maxLevel,
                             int threads)
    : mImpl(std::make_unique<Impl>()) {
    if (region.grid == nullptr) fail<ValueError>("bisection mesh: no region grid");
    if (grids.empty()) fail<ValueError>("bisection mesh: no grid to match");
    if (!tolerance.tf && tolerance.absolute.size() != grids.size())
        fail<ValueError>("bisection mesh: ", tolerance.absolute.size(), " tolerances for ",
                         grids.size(), " grids");
    if (tolerance.tf && tolerance.tfGrid >= grids.size())
        fail<ValueError>("bisection mesh: no grid ", tolerance.tfGrid,
                         " for the transfer function");
    for (std::size_t g = 0; g < grids.size(); ++g)
        if (tolerance.measured(g) && !(tolerance.of(g) > 0))
            fail<ValueError>("bisection mesh: tolerance must be positive (got ", tolerance.of(g),
                             ")");
    if (maxLevel < 1 || maxLevel > 10)
        fail<ValueError>("bisection mesh: maxLevel must be in [1, 10] (got ", maxLevel, ")");
    Impl& m = *mImpl;
    m.region = region;
    m.grids = grids;
    // The cache holds floats: a hair of margin keeps the exact (double) measure within it too.
    m.tolerance = tolerance.scaled(1.0 - 1e-4);
    m.voxelSize = region.grid->voxelSize();
    m.leafLimit = leafLimit;
    m.maxLevel = maxLevel;
    m.root = m.unit << maxLevel;
    m.threads = threads;

    const auto bounds = region.grid->activeIndexBounds();
    std::int64_t cubeLo[3], cubeHi[3];
    std::uint64_t boxVoxels = 1;
    const std::int64_t rootVoxels = std::int64_t(1) << maxLevel;
    for (int a = 0; a < 3; ++a) {
        const std::int64_t lo = std::int64_t(bounds[0][std::size_t(a)]) - 2 - kShift[a];
        const std::int64_t hi = std::int64_t(bounds[1][std::size_t(a)]) + 2 - kShift[a];
        const std::int64_t limit = (kBias / m.unit) - 2 * rootVoxels;
        if (lo < -limit || hi > limit)
            fail<ConversionError>(region.grid->path(), ": grid '", region.grid->name(),
                                  "': the region reaches beyond ", limit,
                                  " voxels from the origin (bisection scheme)");
        m.boxLo[std::size_t(a)] = lo;
        m.boxN[std::size_t(a)] = hi - lo + 1;
        boxVoxels *= std::uint64_t(hi - lo + 1);
        // Root cubes covering the box's lattice points, in units of the root edge.
        cubeLo[a] = floorDiv(lo, rootVoxels);
        cubeHi[a] = floorDiv(hi, rootVoxels);
        m.domainLo[std::size_t(a)] = kBias + cubeLo[a] * m.root;
        m.domainHi[std::size_t(a)] = kBias + (cubeHi[a] + 1) * m.root;
    }
    if (boxVoxels > (std::uint64_t(1) << 28))
        fail<ConversionError>(region.grid->path(), ": grid '", region.grid->name(),
                              "': the active box holds ", boxVoxels,
                              " voxels, more than the adaptive mode caches (2^28); use --mode "
                              "voxels");

    // The cache: values of every grid at the region's lattice points, and the region's cells.
    const std::int64_t nx = m.boxN[0], ny = m.boxN[1], nz = m.boxN[2];
    std::vector<std::uint8_t> insideVoxel(std::size_t(boxVoxels), 0);
    m.values.assign(grids.size(), std::vector<float>(std::size_t(boxVoxels)));
    for (const auto* g : grids) m.background.push_back(float(g->background()));
    auto inside = [&](double v) { return region.insideBelow ? v < region.iso : v > region.iso; };
    parallelFor(
        0, nx, 4,
        [&](std::int64_t b, std::int64_t e) {
            VdbSampler rs = region.grid->sampler();
            std::vector<VdbSampler> gs;
            std::vector<bool> same;
            for (const auto* g : grids) {
                gs.push_back(g->sampler());
                same.push_back(g->sameLattice(*region.grid));
            }
            for (std::int64_t x = b; x < e; ++x)
                for (std::int64_t y = 0; y < ny; ++y)
                    for (std::int64_t z = 0; z < nz; ++z) {
                        const VoxelCoord v{std::int32_t(x + m.boxLo[0] + kShift[0]),
                                           std::int32_t(y + m.boxLo[1] + kShift[1]),
                                           std::int32_t(z + m.boxLo[2] + kShift[2])};
                        const std::size_t i = m.boxIndex(x, y, z);
                        insideVoxel[i] = inside(rs.voxel(v)) ? 1 : 0;
                        for (std::size_t g = 0; g < gs.size(); ++g)
                            m.values[g][i] =
                                float(same[g] ? gs[g].voxel(v)
                                              : gs[g].sample(region.grid->indexToWorld(Vec3d(
                                                    double(v[0]), double(v[1]), double(v[2])))));
                    }
        },
        threads);
    m.cellIn.assign(std::size_t(boxVoxels), 0);
    const TransferFunction* tf = tolerance.tf;
    parallelFor(
        0, nx - 1, 4,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t x = b; x < e; ++x)
                for (std::int64_t y = 0; y + 1 < ny; ++y)
                    for (std::int64_t z = 0; z + 1 < nz; ++z) {
                        bool any = false;
                        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
                        for (int d = 0; d < 8; ++d) {
                            const std::size_t i =
                                m.boxIndex(x + (d & 1), y + ((d >> 1) & 1), z + ((d >> 2) & 1));
                            any = any || insideVoxel[i] != 0;
                            if (tf) {
                                lo = std::min(lo, double(m.values[tolerance.tfGrid][i]));
                                hi = std::max(hi, double(m.values[tolerance.tfGrid][i]));
                            }
                        }
                        // Where the transfer function is transparent over all the values of
                        // the cell, a ray sees nothing: the region ends there.
                        const std::uint8_t in = any && (!tf || maxSigma(*tf, lo, hi) > 0) ? 1 : 0;
                        m.cellIn[m.boxIndex(x, y, z)] = in;
                    }
        },
        threads);
    for (std::uint8_t c : m.cellIn) m.cells += c;
    if (!tf) {
        m.regionCells = m.cells;
    } else {
        for (std::int64_t x = 0; x + 1 < nx; ++x)
            for (std::int64_t y = 0; y + 1 < ny; ++y)
                for (std::int64_t z = 0; z + 1 < nz; ++z) {
                    bool any = false;
                    for (int d = 0; d < 8 && !any; ++d)
                        any = insideVoxel[m.boxIndex(x + (d & 1), y + ((d >> 1) & 1),
                                                     z + ((d >> 2) & 1))] != 0;
                    m.regionCells += any ? 1 : 0;
                }
    }

    // Root cubes, each split into the 6 tets round the diagonal through the centre of the cube
    // of twice its size (the corner whose coordinates are odd multiples of the root edge).
    static const int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                    {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (std::int64_t i = cubeLo[0]; i <= cubeHi[0]; ++i)
        for (std::int64_t j = cubeLo[1]; j <= cubeHi[1]; ++j)
            for (std::int64_t k = cubeLo[2]; k <= cubeHi[2]; ++k) {
                const std::int64_t idx[3] = {i, j, k};
                Pt from{}, to{};
                for (int a = 0; a < 3; ++a) {
                    const std::int64_t lo = kBias + idx[a] * m.root;
                    const bool odd = (idx[a] & 1) != 0;
                    from[std::size_t(a)] = odd ? lo : lo + m.root;
                    to[std::size_t(a)] = odd ? lo + m.root : lo;
                }
                for (const auto& perm : kPerm) {
                    std::array<Pt, 4> c{from, from, from, to};
                    for (int step = 0; step < 2; ++step) {
                        c[std::size_t(step + 1)] = c[std::size_t(step)];
                        c[std::size_t(step + 1)][std::size_t(perm[step])] =
                            to[std::size_t(perm[step])];
                    }
                    m.leaves.push_back(normalized(c));
                    m.state.push_back(kUntested);
                }
            }
    m.run();
}

bool BisectionMesh::overLimit() const {
    return mImpl->over;
}
std::size_t BisectionMesh::size() const {
    if (mImpl->collapsed) return mImpl->collapsedMesh.tets.size();
    std::size_t n = mImpl->leaves.size();
    for (std::uint8_t mask : mImpl->mergedMask) n -= std::size_t(__builtin_popcount(mask));
    return n;
}

void BisectionMesh::Impl::keyTets(std::vector<std::array<Key, 4>>& tets) const {
    // Tets in leaf order; a merged cube's 40 tets where its first Kuhn tet was.
    tets.reserve(leaves.size());
    source.clear();
    KeySet emitted;
    std::vector<std::pair<Key, std::int64_t>> order;
    for (std::size_t i = 0; i < merged.size(); ++i) order.push_back({merged[i], std::int64_t(i)});
    std::sort(order.begin(), order.end());
    auto indexOf = [&](Key c) {
        return std::lower_bound(order.begin(), order.end(), std::pair<Key, std::int64_t>{c, -1})
            ->second;
    };
    for (std::size_t i = 0; i < leaves.size(); ++i) {
        const Leaf& t = leaves[i];
        const Shape sh = shapeOf(t);
        if (sh.type == 0 && sh.s < root) {
            const Key c = cubeOf(t, sh.s);
            if (mergedSet.contains(c)) {
                if (!emitted.insert(c)) continue;
                const std::int64_t idx = indexOf(c);
                const auto five = fiveSplit(unpack(c), sh.s);
                for (std::size_t k = 0; k < five.size(); ++k) {
                    if (((mergedMask[std::size_t(idx)] >> (k / 5)) & 1) == 0) continue;
                    const auto& q = five[k];
                    tets.push_back({pack(q[0]), pack(q[1]), pack(q[2]), pack(q[3])});
                    source.push_back(-1 - idx);
                }
                continue;
            }
        }
        tets.push_back(t.v);
        source.push_back(std::int64_t(i));
    }
}

namespace {

/// The distinct keys of a tet list, sorted, and each one's position among them (open
/// addressing, linear probing; at most half full).
class KeyIndex {
  public:
    explicit KeyIndex(const std::vector<std::array<Key, 4>>& tets) {
        std::size_t cap = 1024;
        while (cap < tets.size()) cap *= 2;
        resize(cap);
        for (const auto& t : tets)
            for (Key k : t) {
                std::size_t i = slot(k);
                while (mSlots[i] != kEmpty && mSlots[i] != k) i = (i + 1) & mMask;
                if (mSlots[i] == k) continue;
                mSlots[i] = k;
                mKeys.push_back(k);
                if (2 * mKeys.size() > mSlots.size()) rehash();
            }
        std::sort(mKeys.begin(), mKeys.end());
        for (std::size_t n = 0; n < mKeys.size(); ++n) mIndex[find(mKeys[n])] = std::uint32_t(n);
    }
    const std::vector<Key>& keys() const { return mKeys; }
    std::uint32_t of(Key k) const { return mIndex[find(k)]; }

  private:
    static constexpr Key kEmpty = ~Key(0);
    std::size_t slot(Key k) const {
        const std::uint64_t h = k * 0x9E3779B97F4A7C15ull;
        return std::size_t(h >> 32) & mMask;
    }
    std::size_t find(Key k) const {
        std::size_t i = slot(k);
        while (mSlots[i] != k) i = (i + 1) & mMask;
        return i;
    }
    void resize(std::size_t cap) {
        mSlots.assign(cap, kEmpty);
        mIndex.assign(cap, 0);
        mMask = cap - 1;
    }
    void rehash() {
        resize(2 * mSlots.size());
        for (Key k : mKeys) {
            std::size_t i = slot(k);
            while (mSlots[i] != kEmpty) i = (i + 1) & mMask;
            mSlots[i] = k;
        }
    }
    std::vector<Key> mSlots, mKeys;
    std::vector<std::uint32_t> mIndex;
    std::size_t mMask = 0;
};

}  // namespace

BisectionParts BisectionMesh::build() const {
    const Impl& m = *mImpl;
    if (m.over) fail<ConversionError>("bisection mesh: refinement stopped at the leaf limit");
    BisectionParts out;
    std::vector<Key> keys;
    std::vector<std::array<Key, 4>> tets;
    if (m.collapsed) {
        for (const Pt& p : m.collapsedMesh.points) keys.push_back(pack(p));
        for (const auto& t : m.collapsedMesh.tets)
            tets.push_back({keys[t[0]], keys[t[1]], keys[t[2]], keys[t[3]]});
    } else {
        m.keyTets(tets);
        keys.reserve(tets.size() * 4);
        for (const auto& t : tets) keys.insert(keys.end(), t.begin(), t.end());
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    if (keys.size() > std::size_t(kMaxElements) || tets.size() > std::size_t(kMaxElements))
        fail<ConversionError>("bisection mesh: more elements than a 32-bit index can address");
    out.points.resize(keys.size());
    parallelFor(
        0, std::int64_t(keys.size()), 4096,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i) {
                const Pt p = unpack(keys[std::size_t(i)]);
                out.points[std::size_t(i)] = m.region.grid->indexToWorld(
                    Vec3d(double(p[0] - kBias) / double(m.unit) + double(kShift[0]),
                          double(p[1] - kBias) / double(m.unit) + double(kShift[1]),
                          double(p[2] - kBias) / double(m.unit) + double(kShift[2])));
            }
        },
        m.threads);
    out.tets.resize(tets.size());
    parallelFor(
        0, std::int64_t(tets.size()), 4096,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i) {
                Tet q;
                // The collapsed mesh's points are its keys' order already (compaction keeps it).
                for (int c = 0; c < 4; ++c)
                    q[std::size_t(c)] =
                        m.collapsed ? Index(m.collapsedMesh.tets[std::size_t(i)][std::size_t(c)])
                                    : Index(std::lower_bound(keys.begin(), keys.end(),
                                                             tets[std::size_t(i)][std::size_t(c)]) -
                                            keys.begin());
                if (orient3dFast(out.points[std::size_t(q[0])], out.points[std::size_t(q[1])],
                                 out.points[std::size_t(q[2])], out.points[std::size_t(q[3])]) < 0)
                    std::swap(q[2], q[3]);
                out.tets[std::size_t(i)] = q;
            }
        },
        m.threads);
    return out;
}

collapse::Stats BisectionMesh::collapse(const collapse::Options& options) {
    Impl& m = *mImpl;
    if (m.over) fail<ConversionError>("bisection mesh: refinement stopped at the leaf limit");
    if (m.collapsed) fail<ConversionError>("bisection mesh: already collapsed");
    std::vector<std::array<Key, 4>> tets;
    m.keyTets(tets);
    // The distinct corners through a hash set, then sorted (the points' order): a sort of every
    // corner (four a tet, five times the points) costs several times more.
    const KeyIndex index(tets);
    const std::vector<Key>& keys = index.keys();
    collapse::LatticeTets& lt = m.collapsedMesh;
    lt.points.resize(keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) lt.points[i] = unpack(keys[i]);
    lt.tets.resize(tets.size());
    parallelFor(
        0, std::int64_t(tets.size()), 4096,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i) {
                std::array<std::uint32_t, 4> q;
                for (int c = 0; c < 4; ++c)
                    q[std::size_t(c)] = index.of(tets[std::size_t(i)][std::size_t(c)]);
                if (collapse::orient(lt.points[q[0]], lt.points[q[1]], lt.points[q[2]],
                                     lt.points[q[3]]) < 0)
                    std::swap(q[2], q[3]);
                lt.tets[std::size_t(i)] = q;
            }
        },
        m.threads);
    tets.clear();
    tets.shrink_to_fit();
    m.source.clear();
    // Flat along the edge first: the second difference of each measured grid through a along
    // ab, against its tolerance (long tets go where the field is linear along them).
    auto cost = [&m](const Pt& a, const Pt& b) {
        const Pt c{2 * a[0] - b[0], 2 * a[1] - b[1], 2 * a[2] - b[2]};
        const Pt e{2 * b[0] - a[0], 2 * b[1] - a[1], 2 * b[2] - a[2]};
        double worst = 0.0;
        for (std::size_t g = 0; g < m.grids.size(); ++g) {
            if (!m.tolerance.measured(g)) continue;
            const double fa = m.latticeValue(g, a), fb = m.latticeValue(g, b);
            const double d = std::max(std::abs(fb + m.latticeValue(g, c) - 2.0 * fa),
                                      std::abs(fa + m.latticeValue(g, e) - 2.0 * fb));
            worst = std::max(worst, d / m.tolerance.of(g));
        }
        return worst;
    };
    // A unimodular lattice tet (6 x its volume one voxel cubed; 8 in half voxels) holds no
    // lattice point but its corners, which interpolate exactly: only the measure between the
    // samples has anything to test there.
    const collapse::Wide unimodular = collapse::Wide(m.unit * m.unit * m.unit);
    auto ok = [&m, unimodular](const std::array<Pt, 4>& c) {
        if (!m.tolerance.interpolant && collapse::orient(c[0], c[1], c[2], c[3]) == unimodular)
            return true;
        return m.withinTolerance(c);
    };
    collapse::Options o = options;
    if (o.threads == 0) o.threads = m.threads;
    const collapse::Stats s = collapse::collapseEdges(lt, ok, cost, o);
    m.collapsed = true;
    return s;
}

std::size_t BisectionMesh::refine(const std::vector<std::size_t>& tetIds) {
    Impl& m = *mImpl;
    if (m.over) return 0;
    if (m.collapsed) fail<ConversionError>("bisection mesh: refine() after collapse()");
    std::size_t n = 0;
    std::vector<Key> undo;
    for (std::size_t id : tetIds) {
        if (id >= m.source.size()) fail<ValueError>("bisection mesh: tet id ", id, " out of range");
        const std::int64_t src = m.source[id];
        if (src < 0) {
            // A 5-split tet: back to the cube's Kuhn tets, which are then tested one by one.
            undo.push_back(m.merged[std::size_t(-1 - src)]);
            ++n;
            continue;
        }
        const Leaf& t = m.leaves[std::size_t(src)];
        if (!m.refinable(t)) continue;
        m.addWithParents(m.midpoint(t));
        ++n;
    }
    if (n == 0) return 0;
    std::sort(undo.begin(), undo.end());
    undo.erase(std::unique(undo.begin(), undo.end()), undo.end());
    m.unmerge(undo);
    m.sweep();
    m.run();
    return n;
}

std::size_t BisectionMesh::regionCells() const {
    return mImpl->regionCells;
}
std::size_t BisectionMesh::cells() const {
    return mImpl->cells;
}

std::size_t BisectionMesh::fiveSplitCubes() const {
    return mImpl->merged.size();
}

std::vector<std::size_t> BisectionMesh::leavesPerDepth() const {
    const Impl& m = *mImpl;
    const int deepest = 3 * m.maxLevel + 2;
    std::vector<std::size_t> n(std::size_t(deepest + 1), 0);
    const int rootLog = __builtin_ctzll(std::uint64_t(m.root));
    for (const Leaf& t : m.leaves) {
        const Shape s = shapeOf(t);
        const int depth = 3 * (rootLog - __builtin_ctzll(std::uint64_t(s.s))) + s.type;
        ++n[std::size_t(depth)];
    }
    // A merged cube: 5 tets a sub-cube for 6.
    for (std::size_t i = 0; i < m.merged.size(); ++i) {
        const std::int64_t s = std::int64_t(1)
                               << __builtin_ctzll(std::uint64_t(unpack(m.merged[i])[0]));
        n[std::size_t(3 * (rootLog - __builtin_ctzll(std::uint64_t(s))))] -=
            std::size_t(__builtin_popcount(m.mergedMask[i]));
    }
    while (n.size() > 1 && n.back() == 0) n.pop_back();
    return n;
}

}  // namespace tetcast
