// The tet walk: the hot loop of the renderer.
//
// Algorithm (Bunyk, Kaufman, Silva 1997, with the buffers of Kim 2017). A ray enters the mesh
// through a boundary face, then walks from tet to tet: in the current tet it tests the faces
// it did not come through, leaves through the one its line crosses, integrates the segment
// between entry and exit, and moves to the neighbour across the exit face. At a boundary face
// it leaves the mesh and continues with the next boundary face it enters (its entries are
// sorted by depth), so non-convex and disconnected meshes are exact.
//
// Face tests are Pluecker side tests in screen space: for a canonical edge (a,b), a < b, the
// side of the ray of screen point (X, Y) is the linear function e0 + X ex + Y ey, whose three
// coefficients depend only on the edge and the view. A face's three edge functions, the view
// depths and field values of its corners form its VDFI (view-dependent face information,
// FaceVdfi, 80 bytes). Where the VDFI lives is the method: `bunyk` keeps one record per face
// for the frame; `vf` and `index` keep a small per-thread buffer addressed by a depth hash or
// by the face id; `group` steps the rays of a tile together, one crossing each in turn, so a
// ray finds in the buffer the faces its neighbour just computed. All methods compute a VDFI
// with the same function (View::computeVdfi), so they give the same image bit for bit.
// `lanes` (the default) keeps no VDFI: it steps the rays of a tile eight at a time in the lanes
// of AVX2 registers, testing each lane's tet on the fly against the view's per-vertex screen
// projections: the three edges to the corner opposite the entry face, the entry face's own from
// the step before (rule 8); a lane whose signs it cannot trust takes group's step.
//
// Invariants and robustness rules.
// 1. Watertight: an edge's side is computed from the edge alone (canonical orientation, the same
//    float expression wherever it is evaluated, no FMA contraction), so the tets around an edge
//    agree on which side of it a ray passes; no ray slips between faces.
// 2. Signs of a real line: a float side within its rounding bound of zero (the bound is a
//    function of the edge's coefficients and the ray, so all faces of the edge agree) is
//    replaced by the exact sign (exact_side.h) for the exact ray against the corners' double
//    offsets from the eye. Exact zeros (a ray through an edge or vertex, the common case in
//    axis-aligned views of regular grids) are decided by a symbolic perturbation of the ray:
//    first by the sign of the X coefficient (shift by eps along r), then Y (eps^2 along u).
//    Edges whose function vanishes identically (an edge through a perspective eye, an edge
//    parallel to an orthographic view) use the function of a slightly shifted eye or tilted
//    view instead. So the signs a ray gets are those of one real line against one real
//    configuration: it crosses each tet at most once and leaves it through exactly one face,
//    slivers 1e-9 thick included.
// 3. One exit always: if a flat tet (or an inconsistent orientation) leaves no candidate, the
//    face whose smallest oriented side is largest is taken (counted as a degenerate exit);
//    barycentrics are clamped to the face and t never decreases, so no medium is counted twice
//    or skipped.
// 3b. Points where a ray enters or leaves the mesh are computed in double for the exact screen
//    position (interior crossings telescope, so their float rounding only moves the split
//    between two tets; a chord through a thin corner is all rounding at high extinction).
// 4. Progress: a ray takes at most View::maxSteps crossings; one that needs more is counted as
//    lost (a test asserts that none are).
// Zero-volume tets and slivers need nothing special: they are crossed with zero or tiny length.
// 5. Group traversal keeps the rays of a tile within View::frontDepth of the group's smallest
//    t, so they visit the same tets at about the same time and find their faces in the buffer.
// 6. Group traversal tests first the face the last ray through a tet left by (exit hints).
//    Rules 1-2 give a tet of nonzero volume exactly one exit for a real line, so the order of
//    the tests changes which faces are looked up, never the exit; flat tets keep the fixed
//    order, and so does rule 3's fallback.
// 7. Group traversal integrates a round's segments after all its steps, four to a SIMD register
//    (SegmentIntegrator::integrateBatch, the bits of integrate). The walk reads nothing the
//    integral gives, and a ray's depth and early termination are settled before its next step,
//    so a ray ends at the same crossing with the same pixel as walked alone.
// 8. The lanes walk takes a crossing only where all six float edge signs clear their rounding
//    bound (the entry face's three were tested when the ray came in), so they are the exact
//    signs of rule 2, for the float ray point and for the pixel centre's exact one (the bound
//    has a term for their distance), and its exit is the one group's step would find; anything
//    else (a sign too close to call, a flat tet, a camera inside the mesh) goes to group's step.
//    An exit from the mesh is a lane step like any other (its point in double, as rule 3b asks);
//    the ray's next entry, from the same sorted list as group's, is taken at once, and its
//    first crossing is a lane step where the entry face's signs clear their bound (setLaneFace).
//    The two take the same crossings (tested).
//    Lanes computes its exit points in double for the pixel centre's exact ray, group from float
//    edge functions, so the images differ (within 1e-6 where the transfer function is smooth),
//    lanes' the closer to the double reference. Lanes integrates its round's lane segments as rule
//    7 says, with SegmentIntegrator::integrateLanes (one rule per register, the series with its
//    high-order terms in float or a Gauss-Legendre tier, within 2e-11 relative of integrate, not
//    its bits). A lane's state (hot ray state, entry face, accumulator, cursor) lives in its
//    group's blocks (LaneGroup, LaneIntegrals), the RayState only while group's step works on the
//    ray. Four groups step at once (laneSteps): their loads interleaved phase by phase, so the
//    chains of dependent loads overlap, and each group's arithmetic one phase, in registers.
//    Each lane's arithmetic is its own, so the order changes no bits. The double arithmetic of
//    a step (its exit point), its commit and its segments' integral is written once over the
//    SIMD wrapper's register (detail/simd_lanes.h, simd_mask.h): at AVX-512 a group's eight
//    lanes in one register, below in two; the same operations, and the integral's one rule for
//    the group's eight lanes (its Gauss-Legendre tier included), so the same bits.
// 9. Hit points are as exact as the signs. (a) A symbolic side (rule 2's shifted-eye
//    or tilted-view function, FaceVdfi::symbolic) has a real sign but no real size: a hit point
//    takes it as zero. Case: a Kuhn grid, the perspective eye exactly on an interior vertex, the
//    centre column (odd width) in a lattice plane through the eye: its rays lie in faces through
//    the eye, whose two edges at the eye are symbolic and whose third side is exactly zero; the
//    symbolic sizes made a point far along the face (2.4e-3 wrong on half the column); taken as
//    zero, the point is the eye, or the ray grazes. (b) Where the float barycentrics are within
//    2^16 times their error bound of zero (a face seen nearly edge-on: the ray within float
//    rounding of a vertex or in the plane of a sliver), an interior crossing point is taken in
//    double (preciseHit) for the float screen point, the ray the signs are exact for; only where
//    the double ones vanish too does the ray cross where it is (it lies in the face's plane).
//    Case: TetGen's Delaunay of a 7^3 lattice jittered by 1e-6 to 1e-15, orthographic along an
//    axis with pixel centres on lattice lines: the rays pass 1e-7 to 1e-15 from vertices, float
//    points put crossings out of place or at the entry (rows on lattice planes 1e-4 to 6e-3
//    wrong). For the pixel centre's ray (up to an ulp of X away) the plane of a face can meet
//    the ray outside the face: a vertex 1e-10 from the float ray may lie between the two.
// A VDFI is computed from the corners' components in the view frame (three cross products);
// its coefficients err by less than View::sideSlack, which rule 2's bound assumes (tested).
// Cost: which way of a buffer set hits, which side an edge lies on and which face is the exit are
// data the branch predictor cannot learn, so the set probe and the face test are branch-free;
// the only branches per face are the rare exact-sign path and the exit found.
//
// This unit is compiled once per instruction-set level (detail/isa_begin.h): everything below is
// in namespace walk::TETCAST_ISA_NS or has internal linkage, and kernels.cpp dispatches to its
// entry points (castTile; computeVdfi: tet_walk_vdfi.cpp) by the level that runs. Below AVX2 the
// lanes walk takes group's step for every crossing.
//
// The walk's files (the headers are the kernel units', compiled with them once per level):
// detail/tet_walk.h (the View, the face record FaceVdfi, the counters; baseline),
// tet_walk_vdfi.cpp (the VDFI), detail/walk_face_test.h (face tests and hit points),
// detail/vdfi_store.h (the VDFI stores), detail/walk_ray.h and detail/walk_scratch.h (a ray's and
// a thread's state), detail/ray_walker.h (the walker, the ray-by-ray and group drivers),
// detail/lane_group.h and detail/lane_walk.h (the lanes walk; its SIMD wrapper:
// detail/simd_lanes.h, simd_mask.h, simd_lanes32.h, simd_transpose.h), and this unit: the entries,
// the rays of a tile, and the (store, driver) pair of each method, chosen in one place
// (tileCaster). The rules above are the one statement of the walk's invariants; the other files
// cite them by number.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include <tetcast/render/detail/exact_side.h>

#include <tetcast/render/detail/kernels.h>
#include <tetcast/render/detail/tet_walk.h>

#include <tetcast/render/detail/isa_begin.h>

TETCAST_DECLARE_KERNELS(TETCAST_ISA_NS)

#include <tetcast/render/detail/lane_walk.h>
#include <tetcast/render/detail/ray_walker.h>
#include <tetcast/render/detail/vdfi_store.h>
#include <tetcast/render/detail/walk_face_test.h>
#include <tetcast/render/detail/walk_scratch.h>
#include <tetcast/render/detail/walk_vdfi.h>

namespace tetcast::walk {
namespace TETCAST_ISA_NS {

namespace {

// Gathers, for every pixel of a tile, the boundary faces its ray enters through, sorted by
// (t, face id). Entry VDFI is computed directly (not through the method's store).
void gatherEntries(const View& V, int tx, int ty, int x0, int y0, int w, int h, Scratch& S,
                   std::vector<std::uint32_t>& offsets) {
    const int bin = ty * V.tilesX + tx;
    const std::uint32_t b0 = V.binStart[std::size_t(bin)], b1 = V.binStart[std::size_t(bin) + 1];
    S.tileFaces.resize(b1 - b0);
    S.tileTets.resize(b1 - b0);
    for (std::uint32_t i = b0; i < b1; ++i) {
        const BoundaryFace& bf = V.binFaces[i];
        const WalkTet& T = S.tileTets[i - b0] = V.tet(bf.tet);
        computeVdfi(V, T.face[bf.k], faceCorners(T, bf.k), S.tileFaces[i - b0]);
    }
    const int n = w * h;
    S.entryCount.assign(std::size_t(n), 0);
    S.entries.clear();
    // Per pixel, test every face of the bin; collect hits then sort each pixel's run.
    offsets.assign(std::size_t(n) + 1, 0);
    for (int j = 0; j < h; ++j) {
        const double Yd = (1.0 - 2.0 * (y0 + j + 0.5) / V.height) * V.halfH;
        const float Y = float(Yd);
        for (int i = 0; i < w; ++i) {
            const double Xd = (2.0 * (x0 + i + 0.5) / V.width - 1.0) * V.halfW;
            const float X = float(Xd);
            const float slack = raySlack(V, X, Y);
            const std::size_t begin = S.entries.size();
            for (std::uint32_t q = 0; q < b1 - b0; ++q) {
                const FaceVdfi& F = S.tileFaces[q];
                const BoundaryFace& bf = V.binFaces[b0 + q];
                const WalkTet& T = S.tileTets[q];
                const FaceHit hit = testFace(V, F, T, bf.k, X, Y, slack);
                if (hit.pattern == 0) continue;
                // Entering: the pattern opposite to the outward orientation from its tet.
                const int outward = ((T.sortedOutward >> bf.k) & 1u) ? 1 : -1;
                if (hit.pattern != -outward) continue;
                Entry e;
                preciseHit(V, faceCorners(T, bf.k), Xd, Yd, -outward, e.t, e.v);
                e.face = F.face;
                e.tet = bf.tet;
                e.k = bf.k;
                e.pattern = hit.pattern;
                if (!V.ortho && e.t < 0) continue;  // behind a perspective eye
                S.entries.push_back(e);
            }
            std::sort(S.entries.begin() + std::ptrdiff_t(begin), S.entries.end(),
                      [](const Entry& a, const Entry& b) {
                          return a.t < b.t || (a.t == b.t && a.face < b.face);
                      });
            offsets[std::size_t(j * w + i) + 1] = std::uint32_t(S.entries.size());
        }
    }
}

// A tile's pixels.
struct TileRect {
    int x0, y0, w, h;
};

// The rays of `tile` into S.rays: their screen points, entries (`offsets`), and start.
void startRays(const View& V, const TileRect& tile, Scratch& S,
               const std::vector<std::uint32_t>& offsets, WalkCounters& C) {
    const int x0 = tile.x0, y0 = tile.y0, w = tile.w, h = tile.h;
    const int n = w * h;
    if (S.rays.size() < std::size_t(n)) {
        S.rays.resize(std::size_t(n));
        S.jobs.resize(std::size_t(n));
        S.pending.resize(std::size_t(n));
    }
    RayState* R = S.rays.data();
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            RayState& r = R[j * w + i];
            r.Xd = (2.0 * (x0 + i + 0.5) / V.width - 1.0) * V.halfW;
            r.Yd = (1.0 - 2.0 * (y0 + j + 0.5) / V.height) * V.halfH;
            r.X = float(r.Xd);
            r.Y = float(r.Yd);
            r.slack = raySlack(V, r.X, r.Y);
            r.dscale = V.ortho ? 1.0 : std::sqrt(1.0 + double(r.X) * r.X + double(r.Y) * r.Y);
            r.nextEntry = offsets[std::size_t(j * w + i)];
            r.endEntry = offsets[std::size_t(j * w + i) + 1];
            r.steps = 0;
            r.crossings = 0;
            r.acc = RayAccumulator{};
            r.tf = TfCursor{};
            r.depth = -1.f;
            r.lost = false;
            r.entryPattern = 0;
            r.inRun = V.startTet != kNoIndex;
            r.runT0 = 0;
            r.pixel =
                std::uint32_t(std::size_t(y0 + j) * std::size_t(V.width) + std::size_t(x0 + i));
            if (V.startTet != kNoIndex) {
                r.tet = V.startTet;
                r.entryK = 4;
                r.t = 0;
                r.v = V.startValue;
                ++C.insideStarts;
            } else {
                r.tet = kNoIndex;
                r.entryK = 4;
                r.t = V.ortho ? -std::numeric_limits<double>::infinity() : 0.0;
                r.v = 0;
            }
        }
}

// The rays' pixels into `image` (or their last runs into `fragments`), and the counts.
void finishRays(const View& V, const TileRect& tile, Scratch& S, Image& image, WalkCounters& C,
                std::vector<Fragment>* fragments) {
    const int x0 = tile.x0, y0 = tile.y0, w = tile.w, h = tile.h, n = w * h;
    const RayState* R = S.rays.data();
    if (fragments) {
        for (int i = 0; i < n; ++i) {
            if (R[i].inRun) closeRun(R[i], *fragments);
            if (R[i].lost) ++C.lostRays;
        }
        C.rays += std::uint64_t(n);
        return;
    }
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            const RayState& r = R[j * w + i];
            float* px = image.pixel(x0 + i, y0 + j);
            px[0] = float(r.acc.r);
            px[1] = float(r.acc.g);
            px[2] = float(r.acc.b);
            px[3] = float(1.0 - r.acc.transmittance);
            if (!(std::isfinite(px[0]) && std::isfinite(px[1]) && std::isfinite(px[2]) &&
                  std::isfinite(px[3])))
                ++C.nanPixels;
            if (r.lost) ++C.lostRays;
            const std::size_t idx =
                std::size_t(y0 + j) * std::size_t(V.width) + std::size_t(x0 + i);
            if (V.depthOut) V.depthOut[idx] = r.depth < 0 ? INFINITY : r.depth;
            if (V.crossingsOut) V.crossingsOut[idx] = float(r.crossings);
        }
    C.rays += std::uint64_t(n);
}

// How a method's rays walk: one by one (bunyk, vf, index), breadth first in a group (group), or
// in SIMD lanes with group's step as the fallback (lanes).
enum class Driver { Rays, Group, Lanes };

// The rays of a tile, walked by driver D over store Store (kHints: rule 6's exit hints).
template <class Store, Driver D, bool kHints>
void castWith(const View& V, const TileRect& tile, Scratch& S,
              const std::vector<std::uint32_t>& offsets, Image& image, WalkCounters& C,
              std::vector<Fragment>* fragments) {
    startRays(V, tile, S, offsets, C);
    Store store(V, S, C);
    RayState* R = S.rays.data();
    const int n = tile.w * tile.h;
    if constexpr (D == Driver::Rays) {
        Walker<Store, false> walker(V, store, S.entries.data(), C, nullptr, nullptr, fragments);
        walkRays(walker, R, n);
    } else {
        Walker<Store, kHints, true> walker(V, store, S.entries.data(), C, S.jobs.data(),
                                           S.pending.data(), fragments);
        if constexpr (D == Driver::Group)
            walkGroup(walker, R, n, S);
        else  // keeps no buffer to share, so no group front: every live ray steps every round
            LaneWalk<decltype(walker)>(walker).walkLanes(R, n, S);
    }
    finishRays(V, tile, S, image, C, fragments);
}

using TileCaster = void (*)(const View&, const TileRect&, Scratch&,
                            const std::vector<std::uint32_t>&, Image&, WalkCounters&,
                            std::vector<Fragment>*);

// The (store, driver) pair of the view's method: the one place it is chosen. Exit hints serve
// the grouped drivers only (Walker's kHints).
TileCaster tileCaster(const View& V) {
    switch (V.method) {
        case TraversalMethod::Bunyk:
            return &castWith<FullStore, Driver::Rays, false>;
        case TraversalMethod::Vf:
            return &castWith<HashStore<true>, Driver::Rays, false>;
        case TraversalMethod::Index:
            return &castWith<HashStore<false>, Driver::Rays, false>;
        case TraversalMethod::Group:
            return V.exitHints ? &castWith<HashStore<false>, Driver::Group, true>
                               : &castWith<HashStore<false>, Driver::Group, false>;
        case TraversalMethod::Lanes:
            break;
    }
    return V.exitHints ? &castWith<HashStore<false>, Driver::Lanes, true>
                       : &castWith<HashStore<false>, Driver::Lanes, false>;
}

}  // namespace

void castTileImpl(const View& V, int tileIndex, ThreadScratch& scratch, Image& image,
                  WalkCounters& C, std::vector<Fragment>* fragments) {
    const int tx = tileIndex % V.tilesX, ty = tileIndex / V.tilesX;
    const int x0 = tx * V.tile, y0 = ty * V.tile;
    const TileRect r{x0, y0, std::min(V.tile, V.width - x0), std::min(V.tile, V.height - y0)};
    Scratch& S = scratchOf(scratch);
    std::vector<std::uint32_t> offsets;
    gatherEntries(V, tx, ty, r.x0, r.y0, r.w, r.h, S, offsets);
    tileCaster(V)(V, r, S, offsets, image, C, fragments);
}

}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::walk

namespace tetcast::TETCAST_ISA_NS {
#if TETCAST_SIMD_AVX2
extern const bool kLaneSteps = true;
#else
extern const bool kLaneSteps = false;
#endif
void castTile(const walk::View& view, int tileIndex, walk::ThreadScratch& scratch, Image& image,
              walk::WalkCounters& counters, std::vector<Fragment>* fragments) {
    walk::TETCAST_ISA_NS::castTileImpl(view, tileIndex, scratch, image, counters, fragments);
}
}  // namespace tetcast::TETCAST_ISA_NS

#include <tetcast/render/detail/isa_end.h>
