#pragma once
/// @file tet_walk.h
/// @brief Internal: the data the traversal (tet_walk.cpp) shares with the renderer's setup.
///
/// Not installed as API; renderer.cpp builds a View per frame and calls castTile per tile.
#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#if defined(__SSE4_1__)
#include <smmintrin.h>
#endif

#include <tetcast/render/fragment.h>
#include <tetcast/render/image.h>
#include <tetcast/render/integrator.h>
#include <tetcast/render/scene.h>
#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast::walk {

/// A tet as the walk reads it, gathered per step from the mesh's corners (16 bytes), the
/// adjacency (16) and the renderer's orientation bits (1): no per-tet copy of the mesh is made,
/// so a mesh in a space-filling order (mortonOrder) is walked in that order. Ids are the mesh's.
struct WalkTet {
    Index v[4];
    Index nb[4];              ///< across face k (opposite corner k), kNoIndex on the boundary
    Index face[4];            ///< id of face k: TetAdjacency::faceId, the same from both its tets
    std::uint32_t across[4];  ///< TetAdjacency::across: the neighbour's corner of face k too
    /// Bit k set: seen from outside this tet, face k's ascending vertex order (a,b,c) runs
    /// counter-clockwise, i.e. the cycle a->b->c is the outward orientation.
    std::uint32_t sortedOutward;  ///< bits 0-3 as above; kFlatTet: exactly zero volume
    Index id;
};
inline constexpr std::uint32_t kFlatTet = 1u << 4;
/// Most tets the walk addresses: face ids (half-face codes) stay non-negative Index values.
inline constexpr std::int64_t kMaxWalkTets = (std::int64_t(1) << 29) - 1;

/// The ascending corners of face k of T (those other than corner k), as every tet of the face
/// gives them. Sorted with min and max, not swaps: which corner is lowest is data a branch
/// cannot predict.
inline Triangle faceCorners(const WalkTet& T, int k) {
    const Index a = T.v[(k + 1) & 3], b = T.v[(k + 2) & 3], c = T.v[(k + 3) & 3];
    const Index lo = std::min(a, b), hi = std::max(a, b);
    return {std::min(lo, c), std::max(lo, std::min(hi, c)), std::max(hi, c)};
}

/// Direction of the symbolic eye shift (perspective) and, by its y, of the view tilt
/// (orthographic) that give identically vanishing edge functions a sign: generic, so no mesh
/// edge is parallel to it. View::computeVdfi and exactEdgeSign both use it.
inline constexpr Vec3d kEyeShift{1.0, 0.3183098861837907, 0.1591549430918953};

/// View-dependent face information: what a ray needs to test a face and to interpolate on it.
/// For the face's ascending vertices a < b < c, edge k = 0, 1, 2 is the canonical edge (a,b),
/// (b,c), (a,c) and its function is coef[0][k] + X coef[1][k] + Y coef[2][k]: at screen point
/// (X, Y), the Pluecker side of the ray against the edge. Stored by coefficient, so a face test
/// takes its three edges in one SIMD register. Depths are double: float depths lose accuracy
/// at high extinction.
struct FaceVdfi {
    float coef[3][3];  ///< [e0, ex, ey][edge]
    /// Bit k (as a float, 0 to 7: the face test reads it as the last row's unused lane, so it
    /// stays a normal number): edge k's function is the symbolic one of a shifted eye or tilted
    /// view (its true function vanishes identically). Its sign is real, its size is not: hit
    /// points take such a side as zero.
    float symbolic;
    double z[3];   ///< ray parameter of a, b, c along the view axis (t of the plane through it)
    float val[3];  ///< field at a, b, c (point data)
    Index face;    ///< which face this is
};
static_assert(sizeof(FaceVdfi) == 80, "FaceVdfi layout");
// The face test loads each coefficient row as four floats: the last row's fourth is `symbolic`.
static_assert(offsetof(FaceVdfi, symbolic) == 9 * sizeof(float), "FaceVdfi: symbolic after coef");

/// A vertex as the lanes walk reads it, one 32-byte record per vertex per view: its screen
/// point (the edge tests round it to float, the exit point uses it as is) and what the walk
/// interpolates in screen-space barycentrics (perspective 1/z and v/z; orthographic z and v).
struct alignas(32) LaneVertex {
    double x, y;
    double a, w;
};

/// A boundary face a ray enters through, at parameter t with field value v.
struct Entry {
    double t;
    double v;
    Index face;
    Index tet;    ///< the tet it enters
    int k;        ///< the corner of that tet opposite the face
    int pattern;  ///< crossing pattern of the face for this ray
};

/// A boundary face as its tet and the tet's corner opposite it: the walk derives the face's id,
/// corners and orientation from the tet, so no per-face arrays are kept.
struct BoundaryFace {
    Index tet;
    std::int32_t k;
};

/// Everything the rays of one frame share. Built by the renderer, read-only during casting
/// (except the full-VDFI arrays, filled lazily with a per-face claim).
struct View {
    // Camera: rays of screen point (X, Y) are O + t (f + X r + Y u) (perspective) or
    // (O + X r + Y u) + t f (orthographic); t is the view-axis parameter, world length = t |d|.
    bool ortho = false;
    Vec3d O, f, r, u;
    /// Rows x, y, z: the x, y, z components of (r, u, f); row 3: the eye. Set by setFrame
    /// whenever the camera vectors change; computeVdfi reads it.
    alignas(32) double frame[4][4] = {};
    double handedness = 1;  ///< -det(r, u, f), rounded to +-1; set by setFrame
    void setFrame();
    int width = 0, height = 0;
    double halfW = 1, halfH = 1;

    // Mesh.
    const Tet* tetCorners = nullptr;                       ///< the mesh's tets
    const std::array<std::uint32_t, 4>* across = nullptr;  ///< TetAdjacency::across
    const std::uint8_t* tetFlags = nullptr;                ///< WalkTet::sortedOutward, per tet
    std::size_t numTets = 0;
    /// Tet t as the walk reads it: TetAdjacency's tetOf and faceId of its four faces, in the
    /// lanes of one SSE register.
    WalkTet tet(Index t) const {
        WalkTet T;
#if defined(__SSE4_1__)
        const __m128i o = _mm_loadu_si128(reinterpret_cast<const __m128i*>(across + t));
        const __m128i code =
            _mm_add_epi32(_mm_set1_epi32(int(std::uint32_t(t) * 4u)), _mm_setr_epi32(0, 1, 2, 3));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(T.v),
                         _mm_loadu_si128(reinterpret_cast<const __m128i*>(tetCorners + t)));
        // kBoundary (all ones): the shifted value or'd with the all-ones compare is kNoIndex.
        _mm_storeu_si128(
            reinterpret_cast<__m128i*>(T.nb),
            _mm_or_si128(_mm_srli_epi32(o, 2), _mm_cmpeq_epi32(o, _mm_set1_epi32(-1))));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(T.face), _mm_min_epu32(o, code));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(T.across), o);
#else
        for (int k = 0; k < 4; ++k) {
            const std::uint32_t o = across[t][std::size_t(k)];
            T.v[k] = tetCorners[t][std::size_t(k)];
            T.nb[k] = o == TetAdjacency::kBoundary ? kNoIndex : TetAdjacency::tetOf(o);
            T.face[k] = Index(std::min(o, TetAdjacency::code(t, k)));
            T.across[k] = o;
        }
#endif
        T.sortedOutward = tetFlags[t];
        T.id = t;
        return T;
    }
    /// Starts loading tet t.
    void prefetchTet(Index t) const {
        __builtin_prefetch(tetCorners + t);
        __builtin_prefetch(across + t);
        __builtin_prefetch(tetFlags + t);
    }
    const Vec3d* points = nullptr;        ///< the mesh's
    const double* pointValues = nullptr;  ///< the point field's values, or null (cell data)
    /// Vertex i's field value (0 for cell data).
    double valueAt(Index i) const {
        return pointValues ? pointValues[i] : 0.0;
    }
    std::size_t numFaces = 0;
    /// The field is point data (else cellValues holds it).
    bool pointField() const {
        return pointValues != nullptr;
    }
    const double* cellValues = nullptr;  ///< one per tet, or null
    /// lanes: the view's projection of each vertex (NaN for one at or behind a perspective
    /// eye). Null: the lanes walk takes group's step for every ray.
    const LaneVertex* laneVertices = nullptr;

    // Boundary faces that can be entered, binned by screen tile.
    int tile = 8, tilesX = 0, tilesY = 0;
    std::vector<std::uint32_t> binStart;  ///< tilesX*tilesY+1 offsets into binFaces
    std::vector<BoundaryFace> binFaces;

    // A perspective eye inside the mesh: every ray starts in this tet at t = 0.
    Index startTet = kNoIndex;
    double startValue = 0;
    /// Direction of the symbolic eye shift that breaks ties (+1, or -1 for an eye on the
    /// boundary, so that the shifted eye is inside).
    double eyeShiftSign = 1.0;

    double zMin = 0, zMax = 1;  ///< depth range of the mesh (Z-hash)
    /// Bound on the error of every edge coefficient from its double computation, per unit of
    /// (1 + |X| + |Y|). With the float evaluation's own bound it decides when a side is too
    /// close to zero to trust its sign (then it is computed exactly, exact_side.h). One value
    /// per view, so the decision depends on the edge and the ray only, never on the face.
    float sideSlack = 0;
    /// lanes: K of the lanes' edge bound (tet_walk.cpp), the error of a corner's double screen
    /// point in units of 2^-24, both coordinates: 2^-15 perspective (a vertex is projected only
    /// where |X| + |Y| <= View::kLaneReach), 2^-21 of the eye's distance to the farthest corner
    /// of the mesh's box orthographic.
    float laneSlack = 0;
    /// lanes: the largest |X| + |Y| of a perspective vertex's projection (beyond: NaN).
    static constexpr double kLaneReach = 8;
    double reentryTolerance = 0;  ///< in t: entries this far behind the last exit still count

    // Rendering.
    TraversalMethod method = TraversalMethod::Group;
    int slots = 32;
    int ways = 1;
    bool exitHints = true;  ///< group traversal's exit hints (RenderOptions::exitHints)
    const SegmentIntegrator* integrator = nullptr;
    double termination = 0;
    bool wantDepth = false, wantCrossings = false;
    double depthThreshold = 0.5;
    float* depthOut = nullptr;      ///< width*height, when wantDepth
    float* crossingsOut = nullptr;  ///< width*height, when wantCrossings
    std::uint64_t maxSteps = 0;     ///< per ray: more means the walk is lost
    /// Group traversal steps only the rays within this much t of the group's front (the
    /// smallest t), so the rays of a tile stay among the same tets and share faces.
    double frontDepth = INFINITY;

    // Full VDFI (bunyk): one record per face and a claim state (0 empty, 1 busy, 2 ready), at
    // faceSlot[face id] (face ids are sparse in [0, 4 numTets)).
    const Index* faceSlot = nullptr;
    FaceVdfi* fullVdfi = nullptr;
    std::atomic<std::uint8_t>* fullState = nullptr;

    /// The VDFI of face `face` into `out` (a buffer slot), from its ascending corners (the walk
    /// takes them from a tet of the face: faceCorners). The single function every method uses,
    /// so all give one image; every instruction-set level computes the same bits (the running
    /// level's kernel; the walk calls its own level's directly).
    void computeVdfi(Index face, const Triangle& corners, FaceVdfi& out) const;
};

/// Counters one thread accumulates.
/// Aligned to a cache line: the threads' counters sit side by side in one array.
struct alignas(64) WalkCounters {
    std::uint64_t rays = 0, crossings = 0, lostRays = 0, degenerateExits = 0, entries = 0;
    std::uint64_t insideStarts = 0, lookups = 0, hits = 0, nanPixels = 0;
    std::uint64_t laneSteps = 0;  ///< lanes: crossings its SIMD lanes took (the rest: group's step)
    void add(const WalkCounters& o);
};

/// Per-thread scratch (buffers persist across tiles of a frame; reset per frame). Its buffers are
/// the running level's kernel's (State), made by that kernel's castTile.
class ThreadScratch {
  public:
    /// A kernel's per-thread buffers: a type of each level's tet_walk.cpp.
    struct State {
        virtual ~State() = default;
        int level = -1;  ///< TETCAST_ISA_LEVEL of the kernel that made it
    };
    /// Clears the hashed buffer for a new view: `slots` slots in sets of `ways` (done by the
    /// kernel, at its next castTile).
    void resetForView(int slots, int ways);

    std::unique_ptr<State> state;
    int slots = 1, ways = 1;  ///< resetForView's
    bool reset = true;        ///< resetForView called since the kernel last cleared
};

/// Casts every ray of tile `tileIndex` into `image`, with the running level's kernel (the
/// renderer calls its own table's, chosen once per frame); or, given `fragments` (fragment
/// mode), appends each run of each ray inside the mesh to it instead and leaves `image` alone.
/// The walk takes the same crossings either way; fragment mode needs View::termination 0.
void castTile(const View& view, int tileIndex, ThreadScratch& scratch, Image& image,
              WalkCounters& counters, std::vector<Fragment>* fragments = nullptr);

/// The ways per set a buffer of `slots` slots uses when asked for `ways`: the largest divisor of
/// `slots` not above `ways`, so that every slot is used.
int effectiveWays(int slots, int ways);

/// Bytes one thread's hashed buffer holds for `slots` slots (records, keys and ages).
std::size_t hashedBufferBytes(int slots);

/// Whether the running level's lanes walk has its SIMD step (AVX2 and up). Without it every
/// lanes crossing is group's step, and View::laneVertices need not be built.
bool laneStepsCompiled();

}  // namespace tetcast::walk
