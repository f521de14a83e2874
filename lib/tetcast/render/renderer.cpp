#include <tetcast/render/renderer.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include <nlohmann/json.hpp>

#include <tetcast/core/error.h>
#include <tetcast/core/memory.h>
#include <tetcast/core/parallel.h>
#include <tetcast/tet/field_selector.h>
#include <tetcast/tet/folds.h>

#include <tetcast/render/detail/tet_walk.h>

#include <tetcast/render/detail/kernels.h>

namespace tetcast {

using walk::FaceVdfi;

RenderSettings RenderSettings::fromScene(const Scene& scene, int k) {
    RenderSettings s;
    s.camera = scene.frameCamera(k);
    s.width = scene.width;
    s.height = scene.height;
    s.field = scene.field;
    s.transferFunction = scene.transferFunction;
    s.termination = scene.termination;
    s.options = scene.render;
    return s;
}

nlohmann::json RenderStats::toJson() const {
    nlohmann::json j = {
        {"rays", rays},
        {"crossings", crossings},
        {"lost_rays", lostRays},
        {"nan_pixels", nanPixels},
        {"degenerate_exits", degenerateExits},
        {"entries", entries},
        {"inside_starts", insideStarts},
        {"threads", threads},
        {"tile", tile},
        {"method", method},
        {"integrator", integrator},
        {"isa", isa},
        {"setup_seconds", setupSeconds},
        {"cast_seconds", castSeconds},
        {"crossings_per_second", castSeconds > 0 ? double(crossings) / castSeconds : 0.0},
        {"vdfi_bytes", vdfiBytes},
        {"vdfi_bytes_full", vdfiBytesFull},
        {"view_bytes", viewBytes},
        {"peak_rss_bytes", peakRssBytes},
        {"folded_tets", foldedTets},
    };
    if (foldedTets > 0) j["folded_tet_ids"] = foldedTetIds;
    if (method == "lanes") j["lane_steps"] = laneSteps;
    if (method != "bunyk") {
        j["buffer_slots"] = bufferSlots;
        j["buffer_ways"] = bufferWays;
        j["buffer_lookups"] = bufferLookups;
        j["buffer_hits"] = bufferHits;
        j["hit_ratio"] = hitRatio();
    } else {
        j["vdfi_lookups"] = bufferLookups;
        j["vdfi_reuses"] = bufferHits;
    }
    return j;
}

struct Renderer::Impl {
    const TetMesh& mesh;
    // The walk reads the mesh's tets in place, with the adjacency and one byte of orientation
    // bits per tet: 33 bytes a tet in all, and no copy. A mesh in a space-filling order
    // (mortonOrder, as the tools load it) is walked in that order, so neighbouring rays touch
    // nearby memory and the faces a tile needs have nearby ids (half-face codes), which the
    // index hash spreads over distinct slots.
    TetAdjacency adjacency;
    std::vector<std::uint8_t> flags;           ///< walk::WalkTet::sortedOutward
    std::vector<walk::BoundaryFace> boundary;  ///< by ascending face id
    Bounds3d bounds;
    double typicalEdge = 0;  ///< edge of a regular tet of the mean volume
    // bunyk: a dense slot per face, built on its first render.
    std::vector<Index> faceSlot;
    std::vector<FaceVdfi> fullVdfi;
    std::unique_ptr<std::atomic<std::uint8_t>[]> fullState;
    std::vector<walk::ThreadScratch> scratch;
    // lanes: the view's projection of every vertex, rebuilt per frame.
    std::vector<walk::LaneVertex> laneVertices;
    // The scalar of the frame when the scene names a vector's magnitude or a component.
    ScalarField selected;

    FoldReport folds;  ///< reported in the stats
    explicit Impl(const TetMesh& m) : mesh(m) {}
    void build(TetAdjacency adj, Renderer::Orientation orientation);
    void binBoundaryFaces(walk::View& V, const CameraFrame& cam, int threads) const;
    void locateEye(walk::View& V, const ScalarField* field, int threads) const;
    void projectVertices(walk::View& V, int threads);
};

namespace {
// Group front width in typical tet edges. On the 3.77M-tet Delaunay grid at 512^2 (tile 4, 32
// slots) the hit ratio was 0.35 with no front, 0.71 at 1 edge, 0.74 at 0.5 and at 0.25.
constexpr double kFrontEdges = 0.5;

// The lanes walk's tile, whatever the tets' size on screen: eight groups of eight rays. Its
// steps interleave four groups (laneSteps), which a 4 x 4 tile (two groups) cannot fill, and a
// tile's lane state (about 30 KB) stays in L1, a 16 x 16 tile's (120 KB) does not. Measured
// (tetcast bench, 2 threads, medians of 3, M crossings/s, autoTile's tile against 8): the
// 4M-tet elephant 82 -> 105 at 512^2 and 110 -> 124 at 1024^2, the 4M-tet box 128 -> 150 at
// 512^2; the other grids of the bench table within noise; 16 no better than 8.
constexpr int kLanesTile = 8;

// The tile edge (pixels) that makes a tile about one typical tet edge wide on screen, as a power
// of two in 4..16: its rays then cross the same tets and the buffer holds their faces. Measured
// on the 3.77M-tet Delaunay grid (32 slots, 2 threads): at 512^2 (4.3 px per edge) tile 4 gives
// hit 0.74, tiles 2 and 8 0.55 and 0.64; at 1024^2 (8.6 px) tile 8 gives 0.89 and 31.5 s, tiles
// 4 and 16 0.85 (36.4 s) and 0.81 (35.3 s).
int autoTile(const Bounds3d& bounds, double typicalEdge, const CameraFrame& cam, int height) {
    // World size of a pixel at the mesh's centre (perspective) or anywhere (orthographic).
    const double depth =
        cam.orthographic ? 1.0 : std::max(length(bounds.center() - cam.eye), typicalEdge);
    const double pixel = 2.0 * cam.halfH * depth / std::max(1, height);
    const double px = pixel > 0 ? typicalEdge / pixel : 0;
    int tile = 4;
    while (tile < 16 && px > tile * std::sqrt(2.0)) tile *= 2;
    return tile;
}

// Bit set when the ascending order of the face's vertices is the given cyclic orientation.
bool sortedMatchesCycle(Index p, Index q, Index r) {
    if (p < q && p < r) return q < r;
    if (q < p && q < r) return r < p;
    return p < q;
}
}  // namespace

namespace {
// The adjacency a topology describes: the neighbour's corner of each face is the one whose face
// there is the same face.
TetAdjacency adjacencyOf(const Topology& topo, std::size_t n, int threads) {
    if (topo.tetFaces.size() != n || topo.tetNeighbors.size() != n)
        fail<ValueError>("renderer: topology does not match the mesh (", topo.tetFaces.size(),
                         " tets vs ", n, ")");
    TetAdjacency adj;
    adj.across.resize(n);
    adj.numFaces = topo.numFaces();
    adj.numBoundaryFaces = topo.boundaryFaces.size();
    parallelFor(
        0, std::int64_t(n), 1 << 14,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t)
                for (int k = 0; k < 4; ++k) {
                    const Index nb = topo.tetNeighbors[std::size_t(t)][std::size_t(k)];
                    std::uint32_t o = TetAdjacency::kBoundary;
                    if (nb != kNoIndex)
                        for (int q = 0; q < 4; ++q)
                            if (topo.tetFaces[std::size_t(nb)][std::size_t(q)] ==
                                topo.tetFaces[std::size_t(t)][std::size_t(k)])
                                o = TetAdjacency::code(nb, q);
                    adj.across[std::size_t(t)][std::size_t(k)] = o;
                }
        },
        threads);
    return adj;
}
}  // namespace

void Renderer::Impl::build(TetAdjacency adj, Renderer::Orientation orientation) {
    const std::size_t n = mesh.numTets();
    if (n == 0) fail<ValueError>("renderer: the mesh has no tets");
    if (std::int64_t(n) > walk::kMaxWalkTets)
        fail<ValueError>("renderer: ", n, " tets, more than ", walk::kMaxWalkTets);
    if (adj.across.size() != n)
        fail<ValueError>("renderer: the adjacency does not match the mesh (", adj.across.size(),
                         " tets vs ", n, ")");
    adjacency = std::move(adj);
    bounds = mesh.bounds();
    // The caller's signs, and the folds from the signs, stand where orient3dSign's filter
    // cannot overflow (its sign then is the exact one, whatever the corners' order).
    const double reach =
        std::max({std::fabs(bounds.lo.x), std::fabs(bounds.lo.y), std::fabs(bounds.lo.z),
                  std::fabs(bounds.hi.x), std::fabs(bounds.hi.y), std::fabs(bounds.hi.z)});
    const bool moderate = reach <= 1e100;  // false for NaN too
    const bool known = orientation == Renderer::Orientation::AllPositive && moderate;

    // One pass: each tet's flags and six times its volume, summed per fixed block and the
    // blocks in order (the same sum for any thread count). Three bytes of padding: the lanes
    // walk gathers a tet's byte as a 4-byte word.
    static_assert(walk::kFlatTet == kFoldFlatTet, "the walk's flags are folds.h's bytes");
    flags.resize(n + 3);
    constexpr std::int64_t kTetBlock = 1 << 14;
    std::vector<double> blockVolume(std::size_t(blockCount(std::int64_t(n), kTetBlock)), 0.0);
    const Vec3d* P = mesh.points.data();
    parallelForBlocks(
        std::int64_t(n), kTetBlock, [&](std::int64_t blk, std::int64_t tb, std::int64_t te) {
            double sixVolume = 0;
            for (std::int64_t t = tb; t < te; ++t) {
                const Tet& tv = mesh.tets[std::size_t(t)];
                const Vec3d &a = P[tv[0]], &b = P[tv[1]], &c = P[tv[2]], &d = P[tv[3]];
                sixVolume += std::fabs(orient3dFast(a, b, c, d));
                flags[std::size_t(t)] =
                    tetOrientationBits(tv, known ? 1 : orient3dSign(a, b, c, d));
            }
            blockVolume[std::size_t(blk)] = sixVolume;
        });
    {
        double sixVolume = 0;
        for (double v : blockVolume) sixVolume += v;
        // A regular tet of edge a has volume a^3 / (6 sqrt 2).
        typicalEdge = std::cbrt(std::sqrt(2.0) * sixVolume / double(n));
    }

    // Folds (folds.h): every method renders the mesh as if cut along its folded faces. Each
    // becomes two boundary faces, one of each tet: a ray leaves the mesh there and goes on from
    // its next boundary entry (entries are sorted by depth, as for any non-convex mesh), so no
    // ray runs back and forth between two tets on one side of a face. Space that overlapping
    // tets cover twice may count twice, or once where an entry lies behind the ray.
    std::vector<std::uint8_t> folded;
    folds = moderate ? findFoldsByOrientation(adjacency, flags.data(), 0, &folded)
                     : findFolds(mesh, adjacency, 0, &folded);
    for (std::size_t t = 0; folds.foldedFaces > 0 && t < n; ++t)
        for (int k = 0; k < 4; ++k)
            if ((folded[t] >> k) & 1u) {
                std::uint32_t& o = adjacency.across[t][std::size_t(k)];
                if (o == TetAdjacency::kBoundary) continue;  // cut from the other side
                adjacency.across[std::size_t(TetAdjacency::tetOf(o))]
                                [std::size_t(TetAdjacency::cornerOf(o))] = TetAdjacency::kBoundary;
                o = TetAdjacency::kBoundary;
                ++adjacency.numFaces;
                adjacency.numBoundaryFaces += 2;
            }

    // Boundary half-faces in code order (t * 4 + k), which is face-id order: counts per fixed
    // block, then each block fills its share.
    {
        constexpr std::int64_t kBlock = 4 << 16;
        auto isBoundary = [&](std::int64_t c) {
            return adjacency.across[std::size_t(c / 4)][std::size_t(c % 4)] ==
                   TetAdjacency::kBoundary;
        };
        const std::int64_t nCodes = 4 * std::int64_t(n);
        const std::vector<std::int64_t> start = blockOffsets(nCodes, kBlock, isBoundary);
        boundary.assign(std::size_t(start.back()), walk::BoundaryFace{});
        parallelForBlocks(nCodes, kBlock, [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
            std::int64_t at = start[std::size_t(blk)];
            for (std::int64_t c = b; c < e; ++c)
                if (isBoundary(c)) boundary[std::size_t(at++)] = {Index(c / 4), int(c % 4)};
        });
    }
    // Validation, the adjacency and the mesh's order freed their scratch before this: without
    // this call glibc kept 48 MiB of it (Python Renderer, 3.95M-tet box) for the process's life.
    releaseFreedMemory();
}

Renderer::Renderer(const TetMesh& mesh, const Topology& topology)
    : mImpl(std::make_unique<Impl>(mesh)) {
    mImpl->build(adjacencyOf(topology, mesh.numTets(), 0), Orientation::Unknown);
}

Renderer::Renderer(const TetMesh& mesh, Topology&& topology) : mImpl(std::make_unique<Impl>(mesh)) {
    TetAdjacency adj = adjacencyOf(topology, mesh.numTets(), 0);
    topology = Topology{};
    mImpl->build(std::move(adj), Orientation::Unknown);
}

Renderer::Renderer(const TetMesh& mesh, TetAdjacency adjacency)
    : mImpl(std::make_unique<Impl>(mesh)) {
    mImpl->build(std::move(adjacency), Orientation::Unknown);
}

Renderer::Renderer(const TetMesh& mesh, TetAdjacency adjacency, Orientation orientation)
    : mImpl(std::make_unique<Impl>(mesh)) {
    mImpl->build(std::move(adjacency), orientation);
}

Renderer::~Renderer() = default;

std::size_t Renderer::memoryBytes() const {
    const Impl& I = *mImpl;
    return I.adjacency.memoryBytes() + I.flags.capacity() +
           I.boundary.capacity() * sizeof(walk::BoundaryFace) +
           I.faceSlot.capacity() * sizeof(Index) + I.fullVdfi.capacity() * (sizeof(FaceVdfi) + 1) +
           I.laneVertices.capacity() * sizeof(walk::LaneVertex);
}

// Bins the boundary faces a ray can enter through by screen tile: front-facing faces (with a
// tolerance, the exact test is per ray), projected after clipping to the half-space in front
// of a perspective eye, bounding box widened by a pixel.
void Renderer::Impl::binBoundaryFaces(walk::View& V, const CameraFrame& cam, int threads) const {
    const std::vector<walk::BoundaryFace>& bf = boundary;
    const std::size_t nb = bf.size();
    std::vector<std::array<int, 4>> box(nb);
    const double scale =
        std::max(1e-300, length(bounds.diagonal()) + length(V.O - bounds.center()));
    const double wEps = 1e-12 * scale;
    parallelFor(0, std::int64_t(nb), 4096, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) {
            const Index tet = bf[std::size_t(i)].tet;
            const int k = bf[std::size_t(i)].k;
            const Tet& tv = mesh.tets[std::size_t(tet)];
            const int* c = kTetFaceCorners[k];
            const Vec3d* pts = mesh.points.data();
            Vec3d P[3] = {pts[tv[c[0]]] - V.O, pts[tv[c[1]]] - V.O, pts[tv[c[2]]] - V.O};
            Vec3d n = cross(P[1] - P[0], P[2] - P[0]);
            const bool bit = ((flags[std::size_t(tet)] >> k) & 1u) != 0;
            if (bit != sortedMatchesCycle(tv[c[0]], tv[c[1]], tv[c[2]]))
                n = -n;  // an inverted tet: its outward normal is the other way round
            const double facing = V.ortho ? dot(n, V.f) : dot(n, P[0]);
            const double tol = 1e-6 * length(n) * (V.ortho ? 1.0 : length(P[0]));
            std::array<int, 4>& bx = box[std::size_t(i)];
            bx = {1, 1, 0, 0};  // empty
            if (facing > tol) continue;
            double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
            auto addScreen = [&](double X, double Y) {
                const double px = cam.pixelX(X), py = cam.pixelY(Y);
                xmin = std::min(xmin, px);
                xmax = std::max(xmax, px);
                ymin = std::min(ymin, py);
                ymax = std::max(ymax, py);
            };
            if (V.ortho) {
                for (const Vec3d& p : P) addScreen(dot(p, V.r), dot(p, V.u));
            } else {
                // Clip the triangle to w >= wEps (homogeneous coordinates x, y, w).
                Vec3d h[3];
                for (int q = 0; q < 3; ++q) h[q] = {dot(P[q], V.r), dot(P[q], V.u), dot(P[q], V.f)};
                int kept = 0;
                for (int q = 0; q < 3; ++q) {
                    const Vec3d& a = h[q];
                    const Vec3d& bq = h[(q + 1) % 3];
                    const bool ina = a.z >= wEps, inb = bq.z >= wEps;
                    if (ina) {
                        addScreen(a.x / a.z, a.y / a.z);
                        ++kept;
                    }
                    if (ina != inb) {
                        const double s = (wEps - a.z) / (bq.z - a.z);
                        const Vec3d m = a + (bq - a) * s;
                        addScreen(m.x / wEps, m.y / wEps);
                        ++kept;
                    }
                }
                if (kept == 0) continue;
            }
            if (!(xmax >= -1.5 && ymax >= -1.5 && xmin <= V.width + 0.5 && ymin <= V.height + 0.5))
                continue;
            const double lim = 1e9;
            const int i0 = int(std::floor(std::clamp(xmin, -1.0, lim))) - 1;
            const int i1 = int(std::ceil(std::clamp(xmax, -1.0, double(V.width)))) + 1;
            const int j0 = int(std::floor(std::clamp(ymin, -1.0, lim))) - 1;
            const int j1 = int(std::ceil(std::clamp(ymax, -1.0, double(V.height)))) + 1;
            const int ci0 = std::max(0, i0), ci1 = std::min(V.width - 1, i1);
            const int cj0 = std::max(0, j0), cj1 = std::min(V.height - 1, j1);
            if (ci0 > ci1 || cj0 > cj1) continue;
            bx = {ci0 / V.tile, cj0 / V.tile, ci1 / V.tile, cj1 / V.tile};
        }
    });
    const std::size_t nTiles = std::size_t(V.tilesX) * std::size_t(V.tilesY);
    std::vector<std::uint32_t> count(nTiles + 1, 0);
    for (const auto& bx : box)
        for (int ty = bx[1]; ty <= bx[3]; ++ty)
            for (int tx = bx[0]; tx <= bx[2]; ++tx) ++count[std::size_t(ty) * V.tilesX + tx];
    V.binStart.assign(nTiles + 1, 0);
    for (std::size_t t = 0; t < nTiles; ++t) V.binStart[t + 1] = V.binStart[t] + count[t];
    V.binFaces.resize(V.binStart[nTiles]);
    std::vector<std::uint32_t> cursor(V.binStart.begin(), V.binStart.end() - 1);
    for (std::size_t i = 0; i < nb; ++i) {
        const auto& bx = box[i];
        for (int ty = bx[1]; ty <= bx[3]; ++ty)
            for (int tx = bx[0]; tx <= bx[2]; ++tx)
                V.binFaces[cursor[std::size_t(ty) * V.tilesX + tx]++] = bf[i];
    }
}

// A perspective eye inside the mesh: the tet that contains it (the eye symbolically shifted
// along the walk's kEyeShift direction decides ties on faces, edges and vertices), and the
// field there.
void Renderer::Impl::locateEye(walk::View& V, const ScalarField* field, int threads) const {
    const Vec3d& O = V.O;
    const Vec3d lo = bounds.lo, hi = bounds.hi;
    if (O.x < lo.x || O.y < lo.y || O.z < lo.z || O.x > hi.x || O.y > hi.y || O.z > hi.z) return;
    // The lowest tet that contains the eye shifted by eps * shift (ties: the sign of the shift's
    // component along the face normal), or n if none.
    auto search = [&](const Vec3d& shift) {
        std::atomic<std::int64_t> found{std::int64_t(mesh.numTets())};
        parallelFor(
            0, std::int64_t(mesh.numTets()), 1 << 14,
            [&](std::int64_t b, std::int64_t e) {
                for (std::int64_t t = b; t < e && t < found.load(std::memory_order_relaxed); ++t) {
                    const Tet& tv = mesh.tets[std::size_t(t)];
                    const Vec3d* P = mesh.points.data();
                    const int orient = orient3dSign(P[tv[0]], P[tv[1]], P[tv[2]], P[tv[3]]);
                    if (orient == 0) continue;
                    bool inside = true;
                    for (int k = 0; k < 4 && inside; ++k) {
                        const int* c = kTetFaceCorners[k];
                        Vec3d a = P[tv[c[0]]], bb = P[tv[c[1]]], cc = P[tv[c[2]]];
                        if (orient < 0) std::swap(bb, cc);
                        int sgn = orient3dSign(a, bb, cc, O);  // > 0: outside this face
                        if (sgn == 0) sgn = dot(cross(bb - a, cc - a), shift) > 0 ? 1 : -1;
                        inside = sgn < 0;
                    }
                    if (inside) {
                        std::int64_t cur = found.load();
                        while (t < cur && !found.compare_exchange_weak(cur, t)) {
                        }
                        return;
                    }
                }
            },
            threads);
        return found.load();
    };
    const Vec3d& shift = walk::kEyeShift;
    std::int64_t t = search(shift);
    if (t >= std::int64_t(mesh.numTets())) {
        // An eye on the boundary, shifted outwards: shift it the other way, into the mesh.
        t = search(-shift);
        if (t >= std::int64_t(mesh.numTets())) return;
        V.eyeShiftSign = -1.0;
    }
    V.startTet = Index(t);
    if (field && field->association == FieldAssociation::Point) {
        const Tet& tv = mesh.tets[std::size_t(t)];
        const Vec3d* P = mesh.points.data();
        const double vol = orient3dFast(P[tv[0]], P[tv[1]], P[tv[2]], P[tv[3]]);
        double v = 0;
        for (int k = 0; k < 4; ++k) {
            Vec3d q[4] = {P[tv[0]], P[tv[1]], P[tv[2]], P[tv[3]]};
            q[k] = O;
            const double w = orient3dFast(q[0], q[1], q[2], q[3]) / vol;
            v += std::clamp(w, 0.0, 1.0) * field->values[std::size_t(tv[k])];
        }
        V.startValue = v;
    }
}

// lanes: each vertex's screen point (X, Y) and the two quantities the walk interpolates linearly
// in screen-space barycentrics: perspective 1/z and v/z (perspective-correct interpolation:
// t = 1 / sum(b 1/z), v = sum(b v/z) / sum(b 1/z)), orthographic z and v; all double (the edge
// tests round its offset from the ray to float). A vertex at or behind a perspective eye, or
// projected beyond View::kLaneReach (the lanes' error bound assumes less), gets NaN: every lane
// test with it fails, and group's step decides.
void Renderer::Impl::projectVertices(walk::View& V, int threads) {
    const std::size_t n = mesh.points.size();
    laneVertices.resize(n);
    parallelFor(
        0, std::int64_t(n), 1 << 14,
        [&](std::int64_t b, std::int64_t e) {
            constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
            for (std::int64_t i = b; i < e; ++i) {
                const Vec3d d = mesh.points[std::size_t(i)] - V.O;
                const double x = dot(V.r, d), y = dot(V.u, d), z = dot(V.f, d);
                const double v = V.valueAt(Index(i));
                walk::LaneVertex& L = laneVertices[std::size_t(i)];
                L = {kNaN, kNaN, kNaN, kNaN};
                if (V.ortho) {
                    L = {x, y, z, v};
                } else if (z > 0 && std::isfinite(z)) {
                    const double w = 1.0 / z, X = x * w, Y = y * w;
                    if (std::fabs(X) + std::fabs(Y) <= walk::View::kLaneReach) L = {X, Y, w, v * w};
                }
            }
        },
        threads);
    V.laneVertices = laneVertices.data();
}

Image Renderer::render(const RenderSettings& s, RenderStats* statsOut) {
    return renderImpl(s, statsOut, nullptr);
}

std::vector<Fragment> Renderer::renderFragments(const RenderSettings& s, RenderStats* statsOut) {
    std::vector<Fragment> out;
    renderImpl(s, statsOut, &out);
    return out;
}

Image Renderer::renderImpl(const RenderSettings& s, RenderStats* statsOut,
                           std::vector<Fragment>* fragments) {
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    Impl& I = *mImpl;

    const ScalarField* field = &selectScalarField(I.mesh, s.field, I.selected);
    if (s.options.slots < 1 || s.options.slots > 1024)
        fail<ValueError>("slots must be in 1..1024, got ", s.options.slots);
    if (s.options.ways < 1 || s.options.ways > 64)
        fail<ValueError>("ways must be in 1..64, got ", s.options.ways);
    if (s.options.tile < 0 || s.options.tile > 256)
        fail<ValueError>("tile must be in 0..256 (0: auto), got ", s.options.tile);
    if (s.transferFunction.size() == 0) fail<ValueError>("the transfer function is empty");
    if (fragments && (s.options.aovDepth || s.options.aovCrossings))
        fail<ValueError>(
            "fragments (a render of grid pieces): the depth and crossings channels "
            "are not available");
    if (fragments && std::uint64_t(s.width) * std::uint64_t(s.height) > 0xffffffffull)
        fail<ValueError>("fragments: ", s.width, "x", s.height, " is more than 2^32-1 pixels");
    const CameraFrame cam(s.camera, s.width, s.height);
    const int threads = resolveThreadCount(s.options.threads);
    const SegmentIntegrator integrator(s.transferFunction, s.options.integrator);
    // The instruction-set level's kernels, one table for the whole frame.
    const kernels::Table& K = kernels::active();

    walk::View V;
    V.ortho = cam.orthographic;
    V.O = cam.eye;
    V.f = cam.f;
    V.r = cam.r;
    V.u = cam.u;
    V.setFrame();
    V.width = s.width;
    V.height = s.height;
    V.halfW = cam.halfW;
    V.halfH = cam.halfH;
    V.tetCorners = I.mesh.tets.data();
    V.across = I.adjacency.across.data();
    V.tetFlags = I.flags.data();
    V.numTets = I.mesh.tets.size();
    V.points = I.mesh.points.data();
    V.numFaces = I.adjacency.numFaces;
    const bool pointField = field->association == FieldAssociation::Point;
    V.pointValues = pointField ? field->values.data() : nullptr;
    if (!pointField) V.cellValues = field->values.data();
    const bool lanes = s.options.method == TraversalMethod::Lanes && K.laneSteps;
    V.tile = s.options.tile > 0 ? s.options.tile
             : lanes            ? kLanesTile
                                : autoTile(I.bounds, I.typicalEdge, cam, s.height);
    V.tilesX = (s.width + V.tile - 1) / V.tile;
    V.tilesY = (s.height + V.tile - 1) / V.tile;
    V.method = s.options.method;
    V.slots = s.options.slots;
    V.ways = s.options.ways;
    V.exitHints = s.options.exitHints;
    V.integrator = &integrator;
    V.termination = fragments ? 0.0 : s.termination;
    V.wantDepth = s.options.aovDepth;
    V.wantCrossings = s.options.aovCrossings;
    V.depthThreshold = s.options.depthThreshold;
    V.maxSteps = 2 * std::uint64_t(V.numTets) + 1024;
    V.frontDepth = kFrontEdges * I.typicalEdge;
    {
        double zmin = INFINITY, zmax = -INFINITY, reach = 0;
        for (int c = 0; c < 8; ++c) {
            const Vec3d p{(c & 1) ? I.bounds.hi.x : I.bounds.lo.x,
                          (c & 2) ? I.bounds.hi.y : I.bounds.lo.y,
                          (c & 4) ? I.bounds.hi.z : I.bounds.lo.z};
            const double z = dot(p - V.O, V.f);
            zmin = std::min(zmin, z);
            zmax = std::max(zmax, z);
            reach = std::max(reach, length(p - V.O));
        }
        V.zMin = zmin;
        V.zMax = zmax;
        // Float edge functions put a hit point within ~1e-7 of the view's extent.
        V.reentryTolerance = 1e-6 * (std::fabs(zmax) + std::fabs(zmin));
        // Coefficients are cross products of corners in the view frame (View::computeVdfi):
        // each component of a corner is a dot product with a unit vector (3 ulps of `reach`),
        // the frame is orthonormal to a few ulps, so a coefficient errs by under 21 ulps of
        // reach^2 (or of reach, orthographic). 16 ulps of (1 + 2 reach)^2 covers both, 3x over.
        const double span = 1 + 2 * reach;
        V.sideSlack = float(16 * DBL_EPSILON * span * span) * 1.001f;
        // The lanes' projections: each coordinate is a dot product with a unit vector over
        // another (3 ulps of |d| each, a frame orthonormal to a few ulps: under 2^-48 |d| / z in
        // all, counting 16 ulps) and a division. Perspective, with |X| + |Y| <= 8 (so
        // |d| / z <= 9): x / z errs by under 2^-48 81 <= 2^-41.6 per coordinate; the two in
        // units of 2^-24 make 2^-16.6. Orthographic: 2^-48 reach per coordinate, 2^-23 reach
        // for both. Each is taken 3-4x over.
        V.laneSlack = V.ortho ? float(0x1p-21 * reach) * 1.001f : 0x1p-15f;
    }

    I.binBoundaryFaces(V, cam, threads);
    if (!V.ortho) I.locateEye(V, field, threads);

    if (V.method == TraversalMethod::Bunyk) {
        if (I.faceSlot.empty()) {
            // Face ids are half-face codes, sparse in [0, 4 n): a dense slot per face.
            I.faceSlot.assign(4 * V.numTets, kNoIndex);
            Index next = 0;
            for (std::size_t t = 0; t < V.numTets; ++t)
                for (int k = 0; k < 4; ++k) {
                    const std::uint32_t f = I.adjacency.faceId(Index(t), k);
                    if (I.faceSlot[f] == kNoIndex) I.faceSlot[f] = next++;
                }
        }
        V.faceSlot = I.faceSlot.data();
        if (I.fullVdfi.size() != V.numFaces) {
            I.fullVdfi.assign(V.numFaces, FaceVdfi{});
            I.fullState.reset(new std::atomic<std::uint8_t>[V.numFaces]);
        }
        parallelFor(
            0, std::int64_t(V.numFaces), 1 << 16,
            [&](std::int64_t b, std::int64_t e) {
                for (std::int64_t f = b; f < e; ++f)
                    I.fullState[std::size_t(f)].store(0, std::memory_order_relaxed);
            },
            threads);
        V.fullVdfi = I.fullVdfi.data();
        V.fullState = I.fullState.get();
    } else {
        // The full array is only for bunyk; don't hold its memory during other methods.
        std::vector<FaceVdfi>().swap(I.fullVdfi);
        std::vector<Index>().swap(I.faceSlot);
        I.fullState.reset();
    }
    if (V.method == TraversalMethod::Lanes && K.laneSteps) {
        I.projectVertices(V, threads);
    } else {
        std::vector<walk::LaneVertex>().swap(I.laneVertices);
    }
    if (I.scratch.size() < std::size_t(threads)) I.scratch.resize(std::size_t(threads));
    for (auto& sc : I.scratch) sc.resetForView(V.slots, V.ways);

    Image image = fragments ? Image() : Image(s.width, s.height);
    const std::size_t npix = std::size_t(s.width) * std::size_t(s.height);
    if (V.wantDepth) V.depthOut = (image.extra["Z"] = std::vector<float>(npix, INFINITY)).data();
    if (V.wantCrossings)
        V.crossingsOut = (image.extra["crossings"] = std::vector<float>(npix, 0.f)).data();

    const auto t1 = Clock::now();
    std::vector<walk::WalkCounters> counters(static_cast<std::size_t>(threads));
    std::atomic<bool> stop{false};
    std::atomic<int> tilesDone{0};
    const int nTiles = V.tilesX * V.tilesY;
    std::vector<std::vector<Fragment>> tileFragments(fragments ? std::size_t(nTiles) : 0);
    // Casts tiles [b, e) on the calling worker; false once the render is to stop.
    auto castTiles = [&](std::int64_t b, std::int64_t e) {
        const int ti = currentThreadIndex();
        for (std::int64_t tile = b; tile < e; ++tile) {
            if (stop.load(std::memory_order_relaxed)) return false;
            if (s.interrupted && s.interrupted()) {
                stop = true;
                return false;
            }
            K.castTile(V, int(tile), I.scratch[std::size_t(ti)], image, counters[std::size_t(ti)],
                       fragments ? &tileFragments[std::size_t(tile)] : nullptr);
            if (s.progress) s.progress(double(++tilesDone) / nTiles);
        }
        return true;
    };
    std::atomic<bool> badDeal{false};
    if (s.takeTiles) {
        parallelFor(
            0, threads, 1,
            [&](std::int64_t b, std::int64_t e) {
                for (std::int64_t w = b; w < e; ++w) {
                    std::int64_t tb = 0, te = 0;
                    while (s.takeTiles(nTiles, tb, te))
                        if (tb < 0 || te > nTiles || tb > te) {
                            badDeal = stop = true;
                            return;
                        } else if (!castTiles(tb, te)) {
                            return;
                        }
                }
            },
            threads);
    } else {
        parallelFor(0, nTiles, 1, castTiles, threads);
    }
    if (badDeal) fail<ValueError>("takeTiles dealt tiles outside 0..", nTiles);
    if (stop) throw InterruptedError("render interrupted");
    if (fragments) {
        std::size_t total = 0;
        for (const auto& f : tileFragments) total += f.size();
        fragments->clear();
        fragments->reserve(total);
        for (auto& f : tileFragments) {
            fragments->insert(fragments->end(), f.begin(), f.end());
            std::vector<Fragment>().swap(f);
        }
    }
    const auto t2 = Clock::now();

    if (statsOut) {
        walk::WalkCounters c;
        for (const auto& k : counters) c.add(k);
        RenderStats& st = *statsOut;
        st = RenderStats{};
        st.rays = c.rays;
        st.crossings = c.crossings;
        st.lostRays = c.lostRays;
        st.nanPixels = c.nanPixels;
        st.degenerateExits = c.degenerateExits;
        st.entries = c.entries;
        st.insideStarts = c.insideStarts;
        st.threads = threads;
        st.method = methodName(V.method);
        st.integrator = s.options.integrator.toString();
        st.isa = isaName(K.level);
        st.setupSeconds = std::chrono::duration<double>(t1 - t0).count();
        st.castSeconds = std::chrono::duration<double>(t2 - t1).count();
        st.vdfiBytesFull = std::uint64_t(V.numFaces) * sizeof(FaceVdfi);
        st.vdfiBytes = V.method == TraversalMethod::Bunyk
                           ? std::uint64_t(V.numFaces) * (sizeof(FaceVdfi) + 1)
                           : std::uint64_t(threads) * walk::hashedBufferBytes(V.slots);
        st.viewBytes = V.binFaces.size() * sizeof(walk::BoundaryFace) + V.binStart.size() * 4 +
                       integrator.memoryBytes() + st.vdfiBytes +
                       I.laneVertices.capacity() * sizeof(walk::LaneVertex);
        st.peakRssBytes = peakRssBytes();
        st.bufferSlots = V.method == TraversalMethod::Bunyk ? 0 : V.slots;
        st.bufferWays =
            V.method == TraversalMethod::Bunyk ? 0 : walk::effectiveWays(V.slots, V.ways);
        st.tile = V.tile;
        st.bufferLookups = c.lookups;
        st.bufferHits = c.hits;
        st.laneSteps = c.laneSteps;
        st.foldedTets = I.folds.foldedTets;
        st.foldedTetIds = I.folds.foldedTetIds;
    }
    return image;
}

}  // namespace tetcast
