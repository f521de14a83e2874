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
//    Each lane's arithmetic is its own, so the order changes no bits. Where the compiler has
//    AVX-512, the double arithmetic of a step, its commit and its segments' integral take a
//    group's eight lanes in one register instead of two: the same operations, so the same
//    bits, except where a register's lanes need a Gauss-Legendre tier (one rule per register).
// 9. Hit points are as exact as the signs (issue 23). (a) A symbolic side (rule 2's shifted-eye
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
// entry points (castTile, computeVdfi) by the level that runs. Below AVX2 the lanes walk takes
// group's step for every crossing.
#include "tet_walk.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include "exact_side.h"

#include <tetcast/render/detail/kernels.h>

#include <tetcast/render/detail/isa_begin.h>

#include "simd_lanes.h"
#include "simd_transpose.h"

TETCAST_DECLARE_KERNELS(TETCAST_ISA_NS)

namespace tetcast::walk {
namespace TETCAST_ISA_NS {

// ---------------------------------------------------------------------------------------------
// VDFI

namespace {
// Scale of the shifted-eye / tilted-view functions (kEyeShift) that stand in for identically
// zero edge functions: far below any real side.
constexpr double kPerturbScale = 1e-9;

inline void storeEdge(FaceVdfi& out, int k, double e0, double ex, double ey) {
    out.coef[0][k] = float(e0);
    out.coef[1][k] = float(ex);
    out.coef[2][k] = float(ey);
}
}  // namespace

namespace {
// The function of an edge whose view-frame coefficients vanish identically (an edge through a
// perspective eye, or parallel to an orthographic view): that of a shifted eye or tilted view,
// from the corners' world offsets A, B from the eye.
__attribute__((noinline)) void degenerateEdge(const View& V, const Vec3d& A, const Vec3d& B,
                                              FaceVdfi& out, int k) {
    out.symbolic = float(int(out.symbolic) | (1 << k));
    if (!V.ortho) {
        const Vec3d S =
            cross(B - A, kEyeShift) * (V.eyeShiftSign * kPerturbScale * (length(A) + length(B)));
        storeEdge(out, k, dot(V.f, S), dot(V.r, S), dot(V.u, S));
        return;
    }
    const Vec3d q = V.r + V.u * kEyeShift.y;  // tilt of the view direction
    const Vec3d Dq = cross(q, B - A);
    const double s = kPerturbScale;
    storeEdge(out, k, s * dot(q, cross(A, B)), s * dot(V.r, Dq), s * dot(V.u, Dq));
}
}  // namespace

// Corners in the view frame: the (r, u, f) components of their offsets from the eye. An edge's
// world coefficients (f, r, u) . (A x B) are the components (z, x, y) of B' x A' in that frame
// (times View::handedness, 1 for the renderer's mirrored frame, r x u = -f): a miss costs three
// cross products, not nine dot products of world cross products. The AVX2 path computes the
// same expressions in the same order as the scalar one (same bits).
void computeVdfi(const View& V, Index face, const Triangle& tri, FaceVdfi& out) {
    static constexpr int kEdge[3][2] = {{0, 1}, {1, 2}, {0, 2}};
    out.symbolic = 0;
#if TETCAST_SIMD_AVX2
    if (!V.ortho) {
        const __m256d cx = _mm256_load_pd(V.frame[0]), cy = _mm256_load_pd(V.frame[1]),
                      cz = _mm256_load_pd(V.frame[2]), o = _mm256_load_pd(V.frame[3]),
                      hand = _mm256_set1_pd(V.handedness);
        __m256d P[3], Pyzx[3], Pzxy[3];
        for (int k = 0; k < 3; ++k) {
            // Lane 3 is not loaded (0): the frame's dot products ignore it.
            const __m256d d = _mm256_sub_pd(
                _mm256_maskload_pd(&V.points[tri[k]].x, _mm256_setr_epi64x(-1, -1, -1, 0)), o);
            const __m256d p =
                _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_permute4x64_pd(d, 0x00), cx),
                                            _mm256_mul_pd(_mm256_permute4x64_pd(d, 0x55), cy)),
                              _mm256_mul_pd(_mm256_permute4x64_pd(d, 0xAA), cz));
            P[k] = p;
            Pyzx[k] = _mm256_permute4x64_pd(p, 0xC9);
            Pzxy[k] = _mm256_permute4x64_pd(p, 0xD2);
        }
        float e[4][4];
        int zeros = 0;
        for (int k = 0; k < 3; ++k) {
            const int a = kEdge[k][0], b = kEdge[k][1];
            const __m256d W = _mm256_mul_pd(
                _mm256_sub_pd(_mm256_mul_pd(Pyzx[b], Pzxy[a]), _mm256_mul_pd(Pzxy[b], Pyzx[a])),
                hand);
            zeros |= int((_mm256_movemask_pd(_mm256_cmp_pd(W, _mm256_setzero_pd(), _CMP_EQ_OQ)) &
                          7) == 7)
                     << k;
            const __m128 w = _mm256_cvtpd_ps(W);
            _mm_storeu_ps(e[k], _mm_shuffle_ps(w, w, _MM_SHUFFLE(3, 1, 0, 2)));
        }
        for (int k = 0; k < 3; ++k)
            for (int c = 0; c < 3; ++c) out.coef[c][k] = e[k][c];
        for (int k = 0; k < 3; ++k) {
            out.z[k] = _mm_cvtsd_f64(_mm256_extractf128_pd(P[k], 1));
            out.val[k] = float(V.valueAt(tri[k]));
        }
        if (__builtin_expect(zeros != 0, 0))
            for (int k = 0; k < 3; ++k)
                if ((zeros >> k) & 1)
                    degenerateEdge(V, V.points[tri[kEdge[k][0]]] - V.O,
                                   V.points[tri[kEdge[k][1]]] - V.O, out, k);
        out.face = face;
        return;
    }
#endif
    const Vec3d D[3] = {V.points[tri[0]] - V.O, V.points[tri[1]] - V.O, V.points[tri[2]] - V.O};
    Vec3d P[3];
    for (int k = 0; k < 3; ++k) P[k] = {dot(V.r, D[k]), dot(V.u, D[k]), dot(V.f, D[k])};
    for (int k = 0; k < 3; ++k) {
        const int a = kEdge[k][0], b = kEdge[k][1];
        const Vec3d& A = P[a];
        const Vec3d& B = P[b];
        double e0, ex, ey;
        if (!V.ortho) {
            const Vec3d W = cross(B, A);
            e0 = W.z * V.handedness, ex = W.x * V.handedness, ey = W.y * V.handedness;
        } else {
            e0 = (B.x * A.y - B.y * A.x) * V.handedness;
            ex = (B.y - A.y) * V.handedness;
            ey = (A.x - B.x) * V.handedness;
        }
        if (e0 == 0 && ex == 0 && ey == 0)
            degenerateEdge(V, D[a], D[b], out, k);
        else
            storeEdge(out, k, e0, ex, ey);
    }
    for (int k = 0; k < 3; ++k) {
        out.z[k] = P[k].z;
        out.val[k] = float(V.valueAt(tri[k]));
    }
    out.face = face;
}

// ---------------------------------------------------------------------------------------------
// Face tests

namespace {

// Sides of the ray against the cycle a->b->c of a face, and the crossing pattern:
// +1 the ray passes the face with the cycle counter-clockwise seen from where it goes,
// -1 the other way, 0 it misses (or rounding made an impossible pattern).
struct FaceHit {
    float s[3];  // oriented sides: (a,b), (b,c), (c,a)
    float m;     // sum of the magnitudes of the terms of the three sides (their rounding scale)
    int pattern;
};

// Relative rounding bound of the float side: three operations on coefficients that are
// themselves rounded to float (4 ulps), and the rounding of the bound itself.
constexpr float kSideUlps = 6.0f * 0x1p-24f;

// Rule 1 and 2 with a filter: a float side whose magnitude is within its error bound (the
// float evaluation's plus the coefficients' double rounding, View::sideSlack) gets its sign
// from the exact predicate, so the ray's signs are those of a real line. The bound depends on
// the edge's coefficients and the ray only: every face holding the edge decides alike.
// The bound below which a float side's sign is not trusted: m is the sum of its terms' magnitudes.
inline float sideBound(float m, float raySlack) {
    return kSideUlps * m + raySlack;
}

inline bool sideSign(const View& V, const Triangle& tri, int edge, float s, float m, float X,
                     float Y, float raySlack) {
    if (!(std::fabs(s) <= sideBound(m, raySlack))) return s > 0.f;  // also NaN: negative
    static constexpr int kEdge[3][2] = {{0, 1}, {1, 2}, {0, 2}};
    return exactEdgeSign(V, V.points[tri[kEdge[edge][0]]], V.points[tri[kEdge[edge][1]]], X, Y) > 0;
}

// View::sideSlack scaled for the ray at (X, Y): the coefficients' error term of every side bound.
inline float raySlack(const View& V, float X, float Y) {
    return V.sideSlack * (1 + std::fabs(X) + std::fabs(Y));
}

// F: the VDFI of face k of T. raySlack: raySlack(V, X, Y), computed once per ray. Branch-free
// unless a side is within its rounding bound of zero (rare: then rule 2 decides it exactly, from
// the corners T gives). The three edges go in the lanes of one SSE register (lane 3 is ignored):
// each lane does the scalar expression's operations in its order, so the sides and bounds are
// the same bits as one edge at a time.
inline FaceHit testFace(const View& V, const FaceVdfi& F, const WalkTet& T, int k, float X, float Y,
                        float raySlack) {
    FaceHit h;
    float s[4], m[4];
    int nearMask, posMask;
#if defined(__SSE2__)
    {
        // The loads read one float past each row: within the record (the next row, or the
        // padding before z).
        const __m128 e0 = _mm_loadu_ps(F.coef[0]), ex = _mm_loadu_ps(F.coef[1]),
                     ey = _mm_loadu_ps(F.coef[2]);
        const __m128 abs = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
        const __m128 xe = _mm_mul_ps(_mm_set1_ps(X), ex), ye = _mm_mul_ps(_mm_set1_ps(Y), ey);
        const __m128 sv = _mm_add_ps(_mm_add_ps(e0, xe), ye);
        const __m128 mv =
            _mm_add_ps(_mm_add_ps(_mm_and_ps(e0, abs), _mm_and_ps(xe, abs)), _mm_and_ps(ye, abs));
        const __m128 bound =
            _mm_add_ps(_mm_mul_ps(_mm_set1_ps(kSideUlps), mv), _mm_set1_ps(raySlack));
        nearMask = _mm_movemask_ps(_mm_cmple_ps(_mm_and_ps(sv, abs), bound)) & 7;
        posMask = _mm_movemask_ps(_mm_cmpgt_ps(sv, _mm_setzero_ps())) & 7;  // NaN: negative
        _mm_storeu_ps(s, sv);
        _mm_storeu_ps(m, mv);
    }
#else
    nearMask = posMask = 0;
    for (int e = 0; e < 3; ++e) {
        const float xe = X * F.coef[1][e], ye = Y * F.coef[2][e];
        s[e] = F.coef[0][e] + xe + ye;
        m[e] = std::fabs(F.coef[0][e]) + std::fabs(xe) + std::fabs(ye);
        nearMask |= int(std::fabs(s[e]) <= sideBound(m[e], raySlack)) << e;
        posMask |= int(s[e] > 0.f) << e;  // NaN: negative, as sideSign
    }
#endif
    if (__builtin_expect(nearMask != 0, 0)) {
        const Triangle tri = faceCorners(T, k);
        posMask = int(sideSign(V, tri, 0, s[0], m[0], X, Y, raySlack)) |
                  int(sideSign(V, tri, 1, s[1], m[1], X, Y, raySlack)) << 1 |
                  int(sideSign(V, tri, 2, s[2], m[2], X, Y, raySlack)) << 2;
    }
    // The oriented sides (a,b), (b,c), (c,a): the last edge is stored as (a,c), reversed.
    const int cycle = posMask ^ 4;
    h.m = m[0] + m[1] + m[2];
    h.s[0] = s[0];
    h.s[1] = s[1];
    h.s[2] = -s[2];
    h.pattern = int(cycle == 7) - int(cycle == 0);
    return h;
}

// Barycentric weights of a hit from the (unnormalised) signed sides opposite each corner:
// clamped to the face, equal if they all vanish; a point is (la a + lb b + lc c) * inv.
struct HitWeights {
    double la, lb, lc, inv;
    double sum;  ///< before the equal-weight fallback
};

inline HitWeights hitWeights(double la, double lb, double lc) {
    la = la > 0 ? la : 0;
    lb = lb > 0 ? lb : 0;
    lc = lc > 0 ? lc : 0;
    const double sum = la + lb + lc;
    if (!(sum > 0) || !std::isfinite(sum)) return {1.0, 1.0, 1.0, 1.0 / 3.0, sum};
    return {la, lb, lc, 1.0 / sum, sum};
}

// Below this many times their error bound, barycentrics leave the float hit point fewer than
// about 16 good bits: the point is taken in double instead (rule 9).
constexpr double kWellConditioned = 0x1p16;

// The point where the ray meets the face: its t and field value, from the barycentrics
// (lambda_a ~ side(b,c), lambda_b ~ side(c,a), lambda_c ~ side(a,b)); clamped to the face. A
// symbolic side (FaceVdfi::symbolic) counts as zero. Returns false if the barycentrics are
// within kWellConditioned times their error bound (the float evaluation's and the coefficients',
// raySlack) of zero: the face is seen nearly edge-on, or the ray lies in its plane.
__attribute__((always_inline)) inline bool hitPoint(const FaceVdfi& F, const FaceHit& h, int orient,
                                                    float raySlack, double& t, double& v) {
    const int symbolic = int(F.symbolic);
    const double s0 = (symbolic & 1) ? 0.0 : double(h.s[0]);
    const double s1 = (symbolic & 2) ? 0.0 : double(h.s[1]);
    const double s2 = (symbolic & 4) ? 0.0 : double(h.s[2]);
    const HitWeights w = hitWeights(s1 * orient, s2 * orient, s0 * orient);
    t = (w.la * F.z[0] + w.lb * F.z[1] + w.lc * F.z[2]) * w.inv;
    v = (w.la * F.val[0] + w.lb * F.val[1] + w.lc * F.val[2]) * w.inv;
    const double bound = double(kSideUlps) * h.m + 3.0 * double(raySlack);
    return w.sum > kWellConditioned * bound && std::isfinite(w.sum);
}

// ---------------------------------------------------------------------------------------------
// VDFI stores (the method's policy)

// bunyk: one record per face for the whole frame, computed by whichever thread needs it first.
class FullStore {
  public:
    FullStore(const View& v, WalkCounters& c) : mView(v), mC(c) {}
    const FaceVdfi& get(const WalkTet& T, int k) {
        ++mC.lookups;
        const Index f = T.face[k], slot = mView.faceSlot[f];
        std::atomic<std::uint8_t>& st = mView.fullState[slot];
        std::uint8_t s = st.load(std::memory_order_acquire);
        if (s == 2) {
            ++mC.hits;
            return mView.fullVdfi[slot];
        }
        if (s == 0 && st.compare_exchange_strong(s, 1, std::memory_order_acq_rel)) {
            computeVdfi(mView, f, faceCorners(T, k), mView.fullVdfi[slot]);
            st.store(2, std::memory_order_release);
            return mView.fullVdfi[slot];
        }
        computeVdfi(mView, f, faceCorners(T, k), mLocal);  // another thread is writing it
        return mLocal;
    }

  private:
    const View& mView;
    WalkCounters& mC;
    FaceVdfi mLocal;
};

// Division-free modulo by a constant (Lemire, Kaser, Kurz 2019).
struct FastMod {
    std::uint64_t m = 0;
    std::uint32_t d = 1;
    explicit FastMod(std::uint32_t divisor = 1) : m(~std::uint64_t(0) / divisor + 1), d(divisor) {}
    std::uint32_t operator()(std::uint32_t a) const {
        const std::uint64_t low = m * a;
        __extension__ using U128 = unsigned __int128;
        return std::uint32_t((U128(low) * d) >> 64);
    }
};

}  // namespace

namespace {
struct RayState;

// A group's eight lanes of the lanes walk (Walker::walkLanes): its rays' hot state, a row of
// eight per field, contiguous, so a step loads and stores each row as a vector.
struct alignas(64) LaneGroup {
    std::int32_t tet[8], entryK[8], pattern[8];  // as RayState's
    std::int32_t faceId[3][8];                   // the entry face (laneSteps)
    alignas(32) float rel[9][8];      // the entry face's corners: dx, dy, n + laneSlack (laneSteps)
    alignas(32) float shift[8];       // |X - Xd| + |Y - Yd|, rounded up (the o bound)
    alignas(32) double Xf[8], Yf[8];  // RayState's X, Y (float: the signs' ray) in double
    double t[8], v[8], scale[8], Xd[8], Yd[8];  // RayState's t, v, dscale, Xd, Yd
    double face[12][8];              // the entry face: x - Xd, y - Yd, a, w by corner (laneSteps)
    double t0[8], t1[8], before[8];  // the round's segment (depth)
    std::uint32_t crossings[8];      // as RayState's
    int alive = 0, faceKnown = 0;    // the lanes walking; those whose entry face is known
};
struct PendingSegment;
}  // namespace

namespace {
// Aligned to a cache line: one per thread, written on every buffer lookup (LRU clock).
struct alignas(64) Scratch final : ThreadScratch::State {
    // The hashed buffer: `sets` sets of `ways` slots; keys and ages apart from the records so
    // a lookup scans one short array.
    std::vector<FaceVdfi> slots;
    std::vector<Index> keys;
    std::vector<std::uint32_t> ages;
    int ways = 1;
    std::uint32_t clock = 0;  // LRU ages; persists across the tiles of a frame
    FastMod setOf;
    std::uint32_t sets = 1;
    std::vector<Entry> entries;
    std::vector<std::uint32_t> entryCount;
    std::vector<FaceVdfi> tileFaces;
    std::vector<WalkTet> tileTets;  // the tet of each of tileFaces
    // A tile's rays and the live ones of its group, kept across tiles: a RayState array on
    // the stack would be initialised (its accumulators) for the largest tile on every call.
    std::vector<RayState> rays;
    std::vector<int> active, stepping;
    // Group traversal's segments of a round, integrated together (Walker's kDeferred).
    std::vector<SegmentJob> jobs;
    std::vector<PendingSegment> pending;
    // The lanes walk's ray state, lane by lane (Walker::walkLanes).
    std::vector<LaneGroup> laneGroups;
    std::vector<double> laneIntegrals;  // the rays' accumulators and cursors (LaneIntegrals)
    std::vector<int> groupSegments;     // the lanes with a segment to integrate, per group
    std::vector<int> fellBack;          // the lanes that took group's step this round

    /// Clears the hashed buffer for a new view: `slots` slots in sets of `ways`.
    void resetForView(int slotCount, int wayCount) {
        slotCount = std::max(1, slotCount);
        this->ways = effectiveWays(slotCount, wayCount);
        sets = std::uint32_t(slotCount / this->ways);
        const std::size_t n = std::size_t(sets) * std::size_t(this->ways);
        slots.assign(n, FaceVdfi{});
        keys.assign(n, kNoIndex);
        ages.assign(n, 0);
        setOf = FastMod(sets);
        clock = 0;
    }
};

/// The state of `scratch` for this level, made (or remade, after another level ran) here.
Scratch& scratchOf(ThreadScratch& scratch) {
    if (!scratch.state || scratch.state->level != TETCAST_ISA_LEVEL) {
        scratch.state = std::make_unique<Scratch>();
        scratch.state->level = TETCAST_ISA_LEVEL;
        scratch.reset = true;
    }
    Scratch& S = static_cast<Scratch&>(*scratch.state);
    if (scratch.reset) {
        S.resetForView(scratch.slots, scratch.ways);
        scratch.reset = false;
    }
    return S;
}
}  // namespace

namespace {

// vf / index / group: a small per-thread buffer; a miss computes the VDFI into the least
// recently used slot of its set (with one way per set: the paper's direct-mapped buffer).
template <bool kDepthHash>
class HashStore {
  public:
    HashStore(const View& v, Scratch& s, WalkCounters& c) : mView(v), mS(s), mC(c) {
        mZScale = double(s.sets) / std::max(1e-300, v.zMax - v.zMin);
    }
    __attribute__((always_inline)) const FaceVdfi& get(const WalkTet& T, int k) {
        ++mC.lookups;
        const Index f = T.face[k];
        const std::size_t base = std::size_t(setOf(T, k)) * std::size_t(mS.ways);
        Index* keys = mS.keys.data() + base;
        std::uint32_t* ages = mS.ages.data() + base;
        const std::uint32_t now = ++mS.clock;
        int victim = 0;
        // The common way counts unrolled: a set is scanned without branches (which way hits, and
        // how old each way is, are data the branch predictor cannot learn).
        int w;
        switch (mS.ways) {
            case 4:
                w = probe<4>(keys, ages, 4, f, victim);
                break;
            case 8:
                w = probe<8>(keys, ages, 8, f, victim);
                break;
            case 16:
                w = probe<16>(keys, ages, 16, f, victim);
                break;
            case 32:
                w = probe<32>(keys, ages, 32, f, victim);
                break;
            default:
                w = probe<0>(keys, ages, mS.ways, f, victim);
                break;
        }
        if (__builtin_expect(w >= 0, 1)) {
            ++mC.hits;
            ages[w] = now;
            return mS.slots[base + std::size_t(w)];
        }
        return miss(T, k, base + std::size_t(victim), now);
    }

  private:
    // Out of line: the hit path above is inlined into the walk, the rare miss is not.
    __attribute__((noinline)) const FaceVdfi& miss(const WalkTet& T, int k, std::size_t slot,
                                                   std::uint32_t now) {
        const Index f = T.face[k];
        mS.keys[slot] = f;
        mS.ages[slot] = now;
        FaceVdfi& out = mS.slots[slot];
        computeVdfi(mView, f, faceCorners(T, k), out);
        return out;
    }

    // The way of the set that holds f (-1: none) and the least recently used way (the first
    // of the oldest). Written without data-dependent branches: which way hits, and which is
    // oldest, are data the branch predictor cannot learn.
    template <int kWays>
    static int probe(const Index* keys, const std::uint32_t* ages, int ways, Index f, int& victim) {
#if defined(__SSE4_1__)
        if constexpr (kWays == 4) {
            const __m128i k = _mm_loadu_si128(reinterpret_cast<const __m128i*>(keys));
            const int hitMask =
                _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(k, _mm_set1_epi32(f))));
            const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(ages));
            __m128i m = _mm_min_epu32(a, _mm_shuffle_epi32(a, _MM_SHUFFLE(2, 3, 0, 1)));
            m = _mm_min_epu32(m, _mm_shuffle_epi32(m, _MM_SHUFFLE(1, 0, 3, 2)));
            const int oldMask = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(a, m)));
            victim = __builtin_ctz(unsigned(oldMask));
            return hitMask ? __builtin_ctz(unsigned(hitMask)) : -1;
        }
#endif
#if TETCAST_SIMD_AVX2
        if constexpr (kWays > 0 && kWays % 8 == 0) {
            // Chunks of 8 ways: the hit by key compares, the victim by a min over the ages.
            constexpr int kChunks = kWays / 8;
            const __m256i key = _mm256_set1_epi32(f);
            std::uint32_t hitMask = 0;
            __m256i age[kChunks];
            __m256i m = _mm256_set1_epi32(-1);
            for (int c = 0; c < kChunks; ++c) {
                const __m256i k = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(keys) + c);
                hitMask |= std::uint32_t(
                               _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(k, key))))
                           << (8 * c);
                age[c] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ages) + c);
                m = _mm256_min_epu32(m, age[c]);
            }
            m = _mm256_min_epu32(m, _mm256_shuffle_epi32(m, _MM_SHUFFLE(2, 3, 0, 1)));
            m = _mm256_min_epu32(m, _mm256_shuffle_epi32(m, _MM_SHUFFLE(1, 0, 3, 2)));
            m = _mm256_min_epu32(m, _mm256_permute2x128_si256(m, m, 1));
            std::uint32_t oldMask = 0;
            for (int c = 0; c < kChunks; ++c)
                oldMask |= std::uint32_t(_mm256_movemask_ps(
                               _mm256_castsi256_ps(_mm256_cmpeq_epi32(age[c], m))))
                           << (8 * c);
            victim = __builtin_ctz(oldMask);
            return hitMask ? __builtin_ctz(hitMask) : -1;
        }
#endif
        const int n = kWays > 0 ? kWays : ways;
        int hit = -1, v = 0;
        std::uint32_t oldest = ages[0];
        for (int w = 0; w < n; ++w) {
            hit = keys[w] == f ? w : hit;
            const bool older = ages[w] < oldest;
            v = older ? w : v;
            oldest = older ? ages[w] : oldest;
        }
        victim = v;
        return hit;
    }

    std::uint32_t setOf(const WalkTet& T, int k) const {
        if constexpr (kDepthHash) {
            // VF-Ray's Z-hash: the set from the depth of the face's centroid in the view.
            const Triangle t = faceCorners(T, k);
            const Vec3d c =
                (mView.points[t[0]] + mView.points[t[1]] + mView.points[t[2]]) * (1.0 / 3);
            const double z = dot(c - mView.O, mView.f);
            const double s = std::floor((z - mView.zMin) * mZScale);
            return std::uint32_t(std::clamp(s, 0.0, double(mS.sets - 1)));
        } else {
            return mS.setOf(std::uint32_t(T.face[k]));
        }
    }
    const View& mView;
    Scratch& mS;
    WalkCounters& mC;
    double mZScale = 1;
};

// ---------------------------------------------------------------------------------------------
// Rays

// Where the ray enters (or leaves) a boundary face, in double. A face seen nearly edge-on (a
// silhouette) leaves the float sides few correct digits of its barycentrics, and at high extinction
// the entry value is what the pixel shows; entries are once per ray, so they get the full
// precision.
// Returns false if even the double barycentrics are within their rounding bound of zero (the
// ray lies in the face's plane).
bool preciseHit(const View& V, const Triangle& tri, double X, double Y, int orient, double& t,
                double& v) {
    const Vec3d P[3] = {V.points[tri[0]] - V.O, V.points[tri[1]] - V.O, V.points[tri[2]] - V.O};
    const Vec3d D = V.f + V.r * X + V.u * Y;
    const Vec3d shift = V.r * X + V.u * Y;
    const Vec3d Q[3] = {P[0] - shift, P[1] - shift, P[2] - shift};
    // Side of the ray against the directed edge i -> j.
    auto side = [&](int i, int j) {
        if (!V.ortho) return dot(D, cross(P[i], P[j]));
        return dot(V.f, cross(Q[i], Q[j]));
    };
    const HitWeights w = hitWeights(side(1, 2) * orient, side(2, 0) * orient, side(0, 1) * orient);
    t = (w.la * dot(P[0], V.f) + w.lb * dot(P[1], V.f) + w.lc * dot(P[2], V.f)) * w.inv;
    v = V.pointField()
            ? (w.la * V.valueAt(tri[0]) + w.lb * V.valueAt(tri[1]) + w.lc * V.valueAt(tri[2])) *
                  w.inv
            : 0.0;
    // A side errs by a few ulps of |D| |Pi| |Pj|: 2^-48 of their sum covers the three, and
    // |D|_1 (|P0|^2 + |P1|^2 + |P2|^2) bounds that sum without square roots (this runs for
    // every entry and exit).
    const Vec3d* R = V.ortho ? Q : P;
    const Vec3d& S = V.ortho ? V.f : D;
    const double scale = std::fabs(S.x) + std::fabs(S.y) + std::fabs(S.z);
    return w.sum > 0x1p-48 * scale * (dot(R[0], R[0]) + dot(R[1], R[1]) + dot(R[2], R[2])) &&
           std::isfinite(w.sum);
}

struct RayState {
    float X, Y;        // screen position of the pixel centre, as the side tests see it
    double Xd, Yd;     // the same, exact (entry and exit points of the mesh use it)
    float slack;       // raySlack(V, X, Y)
    double dscale;     // world length per unit of t
    Index tet;         // current tet, kNoIndex while outside the mesh
    int entryK;        // corner of the current tet opposite the face the ray came in through
                       // (4: it started inside)
    double t, v;       // parameter and field value where the current segment starts
    int entryPattern;  // crossing pattern of the entry face for this ray (0: unknown)
    std::uint32_t nextEntry, endEntry;
    std::uint64_t steps;
    std::uint32_t crossings;
    RayAccumulator acc;
    TfCursor tf;  // the transfer function's sample where the last segment ended
    float depth;
    bool lost;
    bool alive;  // group traversal: still walking
    // Fragment mode (castTile given a fragment list): the run the ray is in, from runT0.
    bool inRun;
    double runT0;
    std::uint32_t pixel;  // row-major index in the image
};

// Fragment mode: ends R's run at R.t, its accumulator the run's own (a run with no effect,
// transparent, adds nothing to any composite and is left out).
void closeRun(const RayState& R, std::vector<Fragment>& out) {
    const RayAccumulator& a = R.acc;
    if (a.r == 0 && a.g == 0 && a.b == 0 && a.transmittance == 1) return;
    out.push_back({R.pixel, float(a.r), float(a.g), float(a.b), R.runT0, R.t, a.transmittance});
}

// A queued segment's part of the walk's state (kDeferred): what the depth channel needs (queued
// only when it is wanted).
struct PendingSegment {
    RayState* ray;
    double t0, t1, tBefore;
};

// ---------------------------------------------------------------------------------------------
// The lanes walk (method lanes): eight rays, one step each, in the lanes of AVX2 registers.
//
// A lane's ray is in tet T, which it entered through face F = (a, b, c). Each corner's screen
// point p (View::laneVertices) gives, against the ray's screen point (X, Y), the edge functions
// o(i, j) = (p_i - X) x (p_j - X): with a shared eye the Pluecker side of the ray against edge
// (i, j) is z_i z_j o(i, j), so o's sign is the side's. o(j, i) = -o(i, j) exactly (plain
// multiplies and a subtraction, no FMA), so every tet of an edge sees the same sign.
// The lane keeps F's corners in cycle order with o(a, b), o(b, c), o(c, a) all positive (the
// ray's point is inside F's projection): the exit face of the tet it came from. Only the three
// edges to the new corner d are tested. The exit is the face other than F whose projection holds
// the ray's point, i.e. whose three o's are positive in its cycle: (a, b, d) if o(b, d) > 0 and
// o(d, a) > 0, (d, b, c) if o(c, d) > 0 and o(d, b) > 0, (a, d, c) if o(a, d) > 0 and
// o(d, c) > 0. Each is F with one corner replaced by d, in the same cycle order, so it is the next
// tet's entry face as the lane keeps it. This is the six-edge test with the entry face's three o's
// taken from the step before (the same bits: the same points and ray).
// A lane is taken only if its face is known (its last step was a lane step, or the face's three
// o's cleared their bound when group's step left the ray there), the three new o's clear their
// rounding bound (so every sign is the exact sign for the real line, as group's rule 2 gives
// it), exactly one face qualifies and T is not flat; an exit on the boundary leaves the lane's ray
// outside the mesh (tet kNoIndex), for group's step to take its next entry. Any other
// lane (a ray close to an edge or vertex, a tet seen edge-on, a corner at or behind the eye: NaN)
// takes group's step instead, which decides from the same exact signs: the two never disagree
// on a crossing, they differ only in how the hit point is computed.
// The hit point: screen barycentrics b from the exit face's o's recomputed in double (double
// screen points, the exact pixel centre); depth and value are perspective-correct,
// t = 1 / sum(b / z) and v = t sum(b v / z).

// The o bound. The edge tests take each corner relative to the ray's float screen point (X, Y),
// whose real line group's exact signs are for: dx = float(x - X) from the corner's double
// projection x, likewise dy. The double projection errs from the exact one by a bound per view,
// and rounding the difference to float adds u |dx| (u = 2^-24). With n = |dx| + |dy| and
// N = n + K, K = View::laneSlack (u K covers both coordinates' projection error), a corner's
// float offset errs by at most 1.0001 u N in all. The float o = dx_i dy_j - dy_i dx_j is then
// within 2.0003 u N_i N_j of the exact o (the offsets' errors) plus 2.0001 u n_i n_j (two
// products and a difference): |o - o_exact| <= 4.001 u N_i N_j. The exit point is computed for
// the pixel centre's exact point (Xd, Yd), so its barycentrics must have the same signs: moving
// the ray's point by D = |X - Xd| + |Y - Yd| changes o by at most D (n_i + n_j). The bound
// 8 u N_i N_j + D (N_i + N_j) covers both: its first term twice over, its second with D rounded
// up by 2^-20 relative, far more than the bound's own float rounding. An o beyond it has the
// exact sign for both points. The bound is at the scale of the tet and of the point's own
// rounding, not of the view.
constexpr float kLaneUlps = 8.0f * 0x1p-24f;

struct LaneResult {
    alignas(64) double t[8], v[8];
    alignas(32) std::int32_t across[8], want[8];
    int ok = 0;  // bit i: lane i's step is valid
};

// A corner as the float edge tests see it: its offset from the ray's point and N.
struct LaneCorner {
    float dx, dy, N;
};
inline LaneCorner laneCorner(const LaneVertex& p, double X, double Y, float K) {
    const float dx = float(p.x - X), dy = float(p.y - Y);
    return {dx, dy, (std::fabs(dx) + std::fabs(dy)) + K};
}
// o(i, j) when it clears its bound, else 0 (also for NaN): the lanes' expression, one lane.
inline float trustedEdge(const LaneCorner& i, const LaneCorner& j, float shift) {
    const float o = i.dx * j.dy - i.dy * j.dx;
    return std::fabs(o) > kLaneUlps * (i.N * j.N) + shift * (i.N + j.N) ? o : 0.0f;
}

// Lane `lane` of q takes face k of tet t as the face its ray entered by, if the ray's point is
// inside its projection with all three o's clearing their bound. Returns whether it did. Where
// group's step leaves a ray: the next lane step starts from this face.
inline bool setLaneFace(const View& V, LaneGroup& q, int lane, Index t, int k) {
    const double X = q.Xf[lane], Y = q.Yf[lane];
    if (t == kNoIndex || k < 0 || k > 3 || !V.laneVertices) return false;
    Index c[3];
    for (int j = 0, i = 0; i < 4; ++i)
        if (i != k) c[j++] = V.tetCorners[t][std::size_t(i)];
    LaneCorner p[3];
    for (int j = 0; j < 3; ++j) p[j] = laneCorner(V.laneVertices[c[j]], X, Y, V.laneSlack);
    const float D = q.shift[lane];
    const float o01 = trustedEdge(p[0], p[1], D), o12 = trustedEdge(p[1], p[2], D),
                o20 = trustedEdge(p[2], p[0], D);
    const bool positive = o01 > 0 && o12 > 0 && o20 > 0;
    if (!positive && !(o01 < 0 && o12 < 0 && o20 < 0)) return false;
    if (!positive) {  // the cycle (a, c, b) is positive
        std::swap(c[1], c[2]);
        std::swap(p[1], p[2]);
    }
    for (int j = 0; j < 3; ++j) {
        const LaneVertex& r = V.laneVertices[c[j]];
        q.faceId[j][lane] = c[j];
        q.rel[3 * j][lane] = p[j].dx;
        q.rel[3 * j + 1][lane] = p[j].dy;
        q.rel[3 * j + 2][lane] = p[j].N;
        q.face[4 * j][lane] = r.x - q.Xd[lane];
        q.face[4 * j + 1][lane] = r.y - q.Yd[lane];
        q.face[4 * j + 2][lane] = r.a;
        q.face[4 * j + 3][lane] = r.w;
    }
    return true;
}

// Groups whose lane steps run interleaved (laneSteps): 4 ran 1.06x faster than 2, 8 slower
// (4M-tet box, 1024x1024, alternating pairs).
constexpr int kInterleave = 4;

#if TETCAST_SIMD_AVX2
namespace {
// A lane step's exit point (Lanes4 or Lanes8: the same operations, so the same bits) from the
// exit face's corners: offsets (ex, ey) from the pixel centre's screen point, 1/z (fa) and v/z
// (fw). Barycentrics on the face (p, q, r): b_p = o(q, r), b_q = o(r, p), b_r = o(p, q); one
// division: t = S / SA and v = SV / SA (orthographic: SA / S and SV / S).
template <class L>
inline void exitPoint(const L* ex, const L* ey, const L* fa, const L* fw, bool ortho, L& t, L& v) {
    auto o = [&](int i, int j) { return ex[i] * ey[j] - ey[i] * ex[j]; };
    const L b[3] = {o(1, 2), o(2, 0), o(0, 1)};
    const L sum = (b[0] + b[1]) + b[2];
    const L sa = (b[0] * fa[0] + b[1] * fa[1]) + b[2] * fa[2];
    const L sv = (b[0] * fw[0] + b[1] * fw[1]) + b[2] * fw[2];
    const L inv = L(1.0) / (ortho ? sum : sa);
    t = (ortho ? sa : sum) * inv;
    v = sv * inv;
}

// A lane step's values between its phases (laneSteps).
struct LaneStepState {
    __m256i tet, entryK, corner[4], flags, ok, exitK;
    alignas(32) std::int32_t dIds[8];
    alignas(64) double dRec[4][8];  // d's record by field (x, y, a, w) and lane
};
}  // namespace

// One step of the eight lanes of each of the G groups q[s] (tets tetIn[s], entered through the
// group's faces, opposite corners entryIn[s]). Writes every lane's next entry face back to its
// group (meaningful for the lanes of out[s]->ok only). A step is a chain of dependent loads and
// arithmetic (tet row, corner d's record, the edge tests, the neighbour) longer than the
// out-of-order window can overlap with the next step's; G groups' loads interleaved phase by
// phase (the tets' rows and flags, then d's records) give it independent chains to run side by
// side. The arithmetic of a group (offsets, edge tests, exit, next face, exit point) is one
// phase: handed between phases through memory, its state had cost a quarter of the step's
// instructions.
template <int G>
void laneSteps(const View& V, const std::int32_t* const* tetIn, const std::int32_t* const* entryIn,
               LaneGroup* const* q, LaneResult* const* out) {
    const __m256 absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    LaneStepState st[G];
    // The tets' corner ids, corner by corner (a 4 x 8 transpose of their rows), and the new
    // corner d, opposite the entry face.
    for (int s = 0; s < G; ++s) {
        LaneStepState& S = st[s];
        S.tet = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(tetIn[s]));
        S.entryK = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(entryIn[s]));
        __m128i row[8];
        for (int i = 0; i < 8; ++i)
            row[i] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(V.tetCorners + tetIn[s][i]));
        __m256i pair[4];  // rows i and i + 4
        for (int i = 0; i < 4; ++i) pair[i] = _mm256_set_m128i(row[i + 4], row[i]);
        const __m256i lo01 = _mm256_unpacklo_epi32(pair[0], pair[1]),
                      hi01 = _mm256_unpackhi_epi32(pair[0], pair[1]);
        const __m256i lo23 = _mm256_unpacklo_epi32(pair[2], pair[3]),
                      hi23 = _mm256_unpackhi_epi32(pair[2], pair[3]);
        S.corner[0] = _mm256_unpacklo_epi64(lo01, lo23);
        S.corner[1] = _mm256_unpackhi_epi64(lo01, lo23);
        S.corner[2] = _mm256_unpacklo_epi64(hi01, hi23);
        S.corner[3] = _mm256_unpackhi_epi64(hi01, hi23);
        __m256i dId = S.corner[0];
        for (int k = 1; k < 4; ++k)
            dId = _mm256_blendv_epi8(dId, S.corner[k],
                                     _mm256_cmpeq_epi32(S.entryK, _mm256_set1_epi32(k)));
        _mm256_store_si256(reinterpret_cast<__m256i*>(S.dIds), dId);
        S.flags = _mm256_and_si256(
            _mm256_i32gather_epi32(reinterpret_cast<const int*>(V.tetFlags), S.tet, 1),
            _mm256_set1_epi32(0xff));
    }
    // d's record, by field and lane: loads and a transpose, not gathers (on Zen 3 a gather costs
    // about as much as its loads). The corners' rows are read from memory where they are needed
    // (L1), not kept in registers across the function (they spilled).
    for (int s = 0; s < G; ++s) {
        __m256d r[2][4];
        for (int h = 0; h < 2; ++h) {
            const std::int32_t* d = st[s].dIds + 4 * h;
            for (int i = 0; i < 4; ++i) r[h][i] = _mm256_load_pd(&V.laneVertices[d[i]].x);
            simd::transpose4(r[h][0], r[h][1], r[h][2], r[h][3]);
        }
        for (int f = 0; f < 4; ++f) {
#if TETCAST_AVX512
            // One store a field, which the 512-bit loads of the exit point forward from.
            // (_mm512_insertf64x4 through its masked form: see detail::toFloat8.)
            const __m512d low = _mm512_castpd256_pd512(r[0][f]);
            _mm512_store_pd(st[s].dRec[f],
                            _mm512_mask_insertf64x4(low, __mmask8(0xff), low, r[1][f], 1));
#else
            _mm256_store_pd(st[s].dRec[f], r[0][f]);
            _mm256_store_pd(st[s].dRec[f] + 4, r[1][f]);
#endif
        }
    }
    // Per group, in registers: the corners' offsets from the ray's point and their N (the entry
    // face's from the step before, d's from its double point: one rounding of the double
    // difference), the edge tests, the exit and the next entry face, and the exit point.
    for (int s = 0; s < G; ++s) {
        LaneStepState& S = st[s];
        LaneGroup& g = *q[s];
        LaneResult& res = *out[s];
        __m256 dx[4], dy[4], N[4];
        for (int j = 0; j < 3; ++j) {
            dx[j] = _mm256_load_ps(g.rel[3 * j]);
            dy[j] = _mm256_load_ps(g.rel[3 * j + 1]);
            N[j] = _mm256_load_ps(g.rel[3 * j + 2]);
        }
        auto offset = [&](int f, const double* ray) {
            return _mm256_set_m128(
                _mm256_cvtpd_ps(
                    _mm256_sub_pd(_mm256_load_pd(S.dRec[f] + 4), _mm256_load_pd(ray + 4))),
                _mm256_cvtpd_ps(_mm256_sub_pd(_mm256_load_pd(S.dRec[f]), _mm256_load_pd(ray))));
        };
        dx[3] = offset(0, g.Xf);
        dy[3] = offset(1, g.Yf);
        N[3] = _mm256_add_ps(
            _mm256_add_ps(_mm256_and_ps(dx[3], absMask), _mm256_and_ps(dy[3], absMask)),
            _mm256_set1_ps(V.laneSlack));
        __m256 trusted = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
        const __m256 shift = _mm256_load_ps(g.shift);
        // Whether o(j, d) > 0 (all ones); `trusted` keeps whether it clears its bound (false on
        // NaN).
        auto edge = [&](int j) {
            const int i = 3;
            const __m256 o =
                _mm256_sub_ps(_mm256_mul_ps(dx[j], dy[i]), _mm256_mul_ps(dy[j], dx[i]));
            const __m256 bound =
                _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(kLaneUlps), _mm256_mul_ps(N[j], N[i])),
                              _mm256_mul_ps(shift, _mm256_add_ps(N[j], N[i])));
            trusted =
                _mm256_and_ps(trusted, _mm256_cmp_ps(_mm256_and_ps(o, absMask), bound, _CMP_GT_OQ));
            return _mm256_castps_si256(_mm256_cmp_ps(o, _mm256_setzero_ps(), _CMP_GT_OQ));
        };
        const __m256i Q = edge(0), P = edge(1), R = edge(2);  // o(a, d), o(b, d), o(c, d) > 0
        // Which corner d replaces: c for (a, b, d), a for (d, b, c), b for (a, d, c).
        __m256i repl[3];
        repl[0] = _mm256_andnot_si256(P, R);
        repl[1] = _mm256_andnot_si256(R, Q);
        repl[2] = _mm256_andnot_si256(Q, P);
        const __m256i count = _mm256_sub_epi32(
            _mm256_setzero_si256(), _mm256_add_epi32(_mm256_add_epi32(repl[0], repl[1]), repl[2]));
        S.ok = _mm256_and_si256(_mm256_castps_si256(trusted),
                                _mm256_cmpeq_epi32(count, _mm256_set1_epi32(1)));
        // The exit face is opposite the replaced corner: its position among T's corners. The
        // next entry face is the exit face, d in the replaced corner's place (a lane that does
        // not take the step gets its face again from setLaneFace, or is not stepped).
        const __m256i dId = _mm256_load_si256(reinterpret_cast<const __m256i*>(S.dIds));
        __m256i dropped = _mm256_setzero_si256();
        for (int j = 0; j < 3; ++j) {
            const __m256i ids = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.faceId[j]));
            dropped = _mm256_or_si256(dropped, _mm256_and_si256(repl[j], ids));
            _mm256_store_si256(reinterpret_cast<__m256i*>(g.faceId[j]),
                               _mm256_blendv_epi8(ids, dId, repl[j]));
            const __m256 r = _mm256_castsi256_ps(repl[j]);
            _mm256_store_ps(g.rel[3 * j], _mm256_blendv_ps(dx[j], dx[3], r));
            _mm256_store_ps(g.rel[3 * j + 1], _mm256_blendv_ps(dy[j], dy[3], r));
            _mm256_store_ps(g.rel[3 * j + 2], _mm256_blendv_ps(N[j], N[3], r));
        }
        S.exitK = _mm256_setzero_si256();
        for (int k = 1; k < 4; ++k)
            S.exitK = _mm256_or_si256(
                S.exitK,
                _mm256_and_si256(_mm256_cmpeq_epi32(S.corner[k], dropped), _mm256_set1_epi32(k)));

#if TETCAST_AVX512
        // The exit point: the exit face's o's recomputed in double, from the double screen points
        // and the pixel centre's exact screen point (the float o's above only decide signs;
        // rounding the corners and the ray to float would move the point by up to ~1e-7 of the
        // view's extent, which a narrow transfer-function spike turns into 1e-5 of colour). The
        // replaced corner takes no part: its value may be NaN or infinite (a tet with a
        // non-finite scalar is transparent, its neighbours are not). Eight lanes a register; the
        // AVX2 code below does the same operations four at a time.
        {
            auto field = [&](int c, int f) {
                return _mm512_loadu_pd(c < 3 ? g.face[4 * c + f] : S.dRec[f]);
            };
            const __m512d dex = _mm512_sub_pd(field(3, 0), _mm512_loadu_pd(g.Xd));
            const __m512d dey = _mm512_sub_pd(field(3, 1), _mm512_loadu_pd(g.Yd));
            using detail::Lanes8;
            Lanes8 ex[3], ey[3], fa[3], fw[3];
            for (int j = 0; j < 3; ++j) {
                const __mmask8 r = __mmask8(_mm256_movemask_ps(_mm256_castsi256_ps(repl[j])));
                ex[j] = Lanes8(_mm512_mask_blend_pd(r, field(j, 0), dex));
                ey[j] = Lanes8(_mm512_mask_blend_pd(r, field(j, 1), dey));
                fa[j] = Lanes8(_mm512_mask_blend_pd(r, field(j, 2), field(3, 2)));
                fw[j] = Lanes8(_mm512_mask_blend_pd(r, field(j, 3), field(3, 3)));
                _mm512_storeu_pd(g.face[4 * j], ex[j].v);
                _mm512_storeu_pd(g.face[4 * j + 1], ey[j].v);
                _mm512_storeu_pd(g.face[4 * j + 2], fa[j].v);
                _mm512_storeu_pd(g.face[4 * j + 3], fw[j].v);
            }
            Lanes8 t, v;
            exitPoint(ex, ey, fa, fw, V.ortho, t, v);
            _mm512_storeu_pd(res.t, t.v);
            _mm512_storeu_pd(res.v, v.v);
        }
#else
        // The exit point as above. Field f of corner c (0-2: the entry face's, 3: d), lanes
        // 4h..4h+3.
        auto field = [&](int c, int f, int h) {
            return _mm256_load_pd((c < 3 ? g.face[4 * c + f] : S.dRec[f]) + 4 * h);
        };
        for (int h = 0; h < 2; ++h) {
            // The entry face keeps its corners' offsets from (Xd, Yd); d's are taken here.
            const __m256d dex = _mm256_sub_pd(field(3, 0, h), _mm256_load_pd(g.Xd + 4 * h));
            const __m256d dey = _mm256_sub_pd(field(3, 1, h), _mm256_load_pd(g.Yd + 4 * h));
            using detail::Lanes4;
            Lanes4 ex[3], ey[3], fa[3], fw[3];
            for (int j = 0; j < 3; ++j) {
                const __m256d r = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(
                    h ? _mm256_extracti128_si256(repl[j], 1) : _mm256_castsi256_si128(repl[j])));
                ex[j] = Lanes4(_mm256_blendv_pd(field(j, 0, h), dex, r));
                ey[j] = Lanes4(_mm256_blendv_pd(field(j, 1, h), dey, r));
                fa[j] = Lanes4(_mm256_blendv_pd(field(j, 2, h), field(3, 2, h), r));
                fw[j] = Lanes4(_mm256_blendv_pd(field(j, 3, h), field(3, 3, h), r));
                _mm256_store_pd(g.face[4 * j] + 4 * h, ex[j].v);
                _mm256_store_pd(g.face[4 * j + 1] + 4 * h, ey[j].v);
                _mm256_store_pd(g.face[4 * j + 2] + 4 * h, fa[j].v);
                _mm256_store_pd(g.face[4 * j + 3] + 4 * h, fw[j].v);
            }
            Lanes4 t, v;
            exitPoint(ex, ey, fa, fw, V.ortho, t, v);
            _mm256_store_pd(res.t + 4 * h, t.v);
            _mm256_store_pd(res.v + 4 * h, v.v);
        }
#endif
    }
    // The neighbours across the exits, and which lanes take the step.
    for (int s = 0; s < G; ++s) {
        LaneStepState& S = st[s];
        LaneResult& res = *out[s];
        const __m256i across =
            _mm256_i32gather_epi32(reinterpret_cast<const int*>(V.across),
                                   _mm256_add_epi32(_mm256_slli_epi32(S.tet, 2), S.exitK), 4);
        const __m256i ok = _mm256_and_si256(
            S.ok, _mm256_cmpeq_epi32(_mm256_and_si256(S.flags, _mm256_set1_epi32(int(kFlatTet))),
                                     _mm256_setzero_si256()));
        res.ok = _mm256_movemask_ps(_mm256_castsi256_ps(ok));
        const __m256i bit =
            _mm256_and_si256(_mm256_srlv_epi32(S.flags, S.exitK), _mm256_set1_epi32(1));
        _mm256_store_si256(reinterpret_cast<__m256i*>(res.want),
                           _mm256_sub_epi32(_mm256_add_epi32(bit, bit), _mm256_set1_epi32(1)));
        _mm256_store_si256(reinterpret_cast<__m256i*>(res.across), across);
    }
}
#else
template <int G>
void laneSteps(const View&, const std::int32_t* const*, const std::int32_t* const*,
               LaneGroup* const*, LaneResult* const* out) {
    for (int s = 0; s < G; ++s) out[s]->ok = 0;  // without AVX2 every ray takes group's step
}
#endif

#if TETCAST_SIMD_AVX2
// TetAdjacency::tetOrNone of eight half-faces (kBoundary is all ones).
inline __m256i nextTets(__m256i across) {
    const __m256i boundary = _mm256_cmpeq_epi32(across, _mm256_set1_epi32(-1));
    return _mm256_or_si256(_mm256_srli_epi32(across, 2), boundary);
}
#endif

// The lanes i of the eight half-faces at `across` with across[i] == kBoundary, as bits.
inline int boundaryLanes(const std::int32_t* across) {
#if TETCAST_SIMD_AVX2
    const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(across));
    return _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(a, _mm256_set1_epi32(-1))));
#else
    int m = 0;
    for (int i = 0; i < 8; ++i) m |= int(std::uint32_t(across[i]) == TetAdjacency::kBoundary) << i;
    return m;
#endif
}

// The lanes i of the eight doubles at x with x[i] < limit (not NaN), as bits.
inline int lanesBelow(const double* x, double limit) {
#if TETCAST_AVX512
    return _mm512_cmp_pd_mask(_mm512_loadu_pd(x), _mm512_set1_pd(limit), _CMP_LT_OQ);
#elif TETCAST_SIMD_AVX2
    const __m256d l = _mm256_set1_pd(limit);
    return _mm256_movemask_pd(_mm256_cmp_pd(_mm256_loadu_pd(x), l, _CMP_LT_OQ)) |
           (_mm256_movemask_pd(_mm256_cmp_pd(_mm256_loadu_pd(x + 4), l, _CMP_LT_OQ)) << 4);
#else
    int m = 0;
    for (int i = 0; i < 8; ++i) m |= int(x[i] < limit) << i;
    return m;
#endif
}

// laneSteps<1> .. laneSteps<kInterleave>, by the number of groups stepping less one.
template <std::size_t... I>
constexpr auto laneStepTable(std::index_sequence<I...>) {
    return std::array{&laneSteps<int(I) + 1>...};
}
constexpr auto kLaneSteps = laneStepTable(std::make_index_sequence<kInterleave>{});
// The lanes of eight rays (their tets and entry corners) that laneSteps may take: inside the mesh
// and entered through a face. tIn and kIn get their tet and corner, 0 elsewhere.
inline int eligibleLanes(const std::int32_t* tet, const std::int32_t* entryK, std::int32_t* tIn,
                         std::int32_t* kIn) {
#if TETCAST_SIMD_AVX2
    const __m256i t = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(tet));
    const __m256i k = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(entryK));
    const __m256i bad = _mm256_or_si256(_mm256_cmpeq_epi32(t, _mm256_set1_epi32(-1)),
                                        _mm256_cmpeq_epi32(k, _mm256_set1_epi32(4)));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(tIn), _mm256_andnot_si256(bad, t));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(kIn), _mm256_andnot_si256(bad, k));
    return ~_mm256_movemask_ps(_mm256_castsi256_ps(bad)) & 0xff;
#else
    int mask = 0;
    for (int i = 0; i < 8; ++i) {
        const bool e = tet[i] != kNoIndex && entryK[i] != 4;
        mask |= int(e) << i;
        tIn[i] = e ? tet[i] : 0;
        kIn[i] = e ? entryK[i] : 0;
    }
    return mask;
#endif
}

// The faces a ray may leave a tet by, in the order it tests them: order[e][h] lists the faces
// other than the entry face e (4: none, the ray started inside), the hinted face h first (4: no
// hint, the fixed ascending order), then the rest ascending; -1 pads.
struct CandidateOrders {
    std::int8_t order[5][5][4];
    constexpr CandidateOrders() : order{} {
        for (int e = 0; e < 5; ++e)
            for (int h = 0; h < 5; ++h) {
                int n = 0;
                if (h != 4 && h != e) order[e][h][n++] = std::int8_t(h);
                for (int k = 0; k < 4; ++k)
                    if (k != e && k != h) order[e][h][n++] = std::int8_t(k);
                while (n < 4) order[e][h][n++] = -1;
            }
    }
};
constexpr CandidateOrders kCandidateOrders{};

// kHints: group traversal's exit hints (rule 6). Rays walked one by one gain nothing from them:
// the last ray through a tet left it long ago (bunyk, measured: +2% instructions, +22% branch
// mispredicts).
// kDeferred (group traversal): step queues its segment of point data instead of integrating it;
// finishRound integrates the round's segments together (one ray each, so four go to a SIMD
// register) and sets the depth channel, and endOfRound applies early ray termination. The walk
// never reads the accumulated colour, so the image is the same bits (rule 7).
template <class Store, bool kHints, bool kDeferred = false>
class Walker {
  public:
    /// kDeferred: `jobs` and `pending` hold a segment for every ray of the tile.
    /// `fragments`: fragment mode, each run of a ray inside the mesh goes there (the walk then
    /// never terminates a ray early).
    Walker(const View& v, Store& s, const Entry* entries, WalkCounters& c,
           SegmentJob* jobs = nullptr, PendingSegment* pending = nullptr,
           std::vector<Fragment>* fragments = nullptr)
        : V(v),
          mStore(s),
          mEntries(entries),
          mC(c),
          mJobs(jobs),
          mPending(pending),
          mFragments(fragments) {}

    // One crossing of ray R (taking its next boundary entry first if it is outside).
    // Returns false once the ray is finished: left for good, terminated, or lost. Not inlined
    // into the loops that call it (measured: inlined into the ray-by-ray loop, its branches
    // mispredicted twice as often under callgrind).
    __attribute__((noinline)) bool step(RayState& R) {
        if (R.tet == kNoIndex) {
            const Entry* e = nextEntry(R, R.t);
            if (!e) return false;
            // Fragment mode: a new run. The last one's segments are integrated by now (group
            // traversal integrates a round's before the next; the lanes walk takes re-entries
            // here, never in enterLane, see walkLanes).
            if (mFragments) {
                if (R.inRun) closeRun(R, *mFragments);
                R.acc = RayAccumulator{};
                R.runT0 = std::max(e->t, R.t);
                R.inRun = true;
            }
            R.tet = e->tet;
            R.entryK = e->k;
            R.t = std::max(e->t, R.t);
            R.v = e->v;
            R.entryPattern = e->pattern;
        }
        const WalkTet T = V.tet(R.tet);
        // Orientation of a flat (zero-volume) tet is not geometry's to say: the ray leaves it
        // going the way it came in, so the entry face's pattern fixes which way is "out".
        int sigma = 1;
        if ((T.sortedOutward & kFlatTet) && R.entryPattern != 0 && R.entryK != 4)
            sigma = -R.entryPattern * (((T.sortedOutward >> R.entryK) & 1u) ? 1 : -1);

        // Find the exit face among the faces the ray did not come through (in ascending k; a
        // ray that started inside has all four). A store's record is only valid until its next
        // lookup, so the fallback looks its faces up again.
        const int entryK = R.entryK;
        const std::int8_t* cand = kCandidateOrders.order[entryK][4];
        const int numCand = entryK == 4 ? 4 : 3;
        // Rule 6 (group traversal): the face the last ray through this tet left by, a neighbour
        // of this one a moment ago, is tested first. A tet of nonzero volume has exactly one
        // exit for a real line, so the order changes which faces are looked up (fewer, and
        // fewer buffer misses), never which one is the exit. Flat tets keep the fixed order.
        ExitHint* hint = nullptr;
        const std::int8_t* order = cand;
        if constexpr (kHints) {
            // Selected, not branched on: whether the hint holds is data a predictor cannot learn.
            hint = &mHints[std::uint32_t(R.tet) & (kHintSlots - 1)];
            int hintK = hint->tet == R.tet ? hint->k : 4;
            hintK = (T.sortedOutward & kFlatTet) || hintK == entryK ? 4 : hintK;
            order = kCandidateOrders.order[entryK][hintK];
        }
        auto wantOf = [&](int k) { return sigma * (((T.sortedOutward >> k) & 1u) ? 1 : -1); };
        int exitK = -1;
        double tExit = 0, vExit = 0;
        bool conditioned = true;
        for (int i = 0; i < numCand; ++i) {
            const int k = order[i];
            const FaceVdfi& F = mStore.get(T, k);
            const FaceHit h = testFace(V, F, T, k, R.X, R.Y, R.slack);
            const int want = wantOf(k);
            if (h.pattern == want) {
                exitK = k;
                conditioned = hitPoint(F, h, want, R.slack, tExit, vExit);
                break;
            }
        }
        if (exitK < 0) {  // Rule 3: the face whose smallest oriented side is largest
            float bestScore = -std::numeric_limits<float>::infinity();
            for (int i = 0; i < numCand; ++i) {
                const int k = cand[i];
                const FaceHit h = testFace(V, mStore.get(T, k), T, k, R.X, R.Y, R.slack);
                const float w = float(wantOf(k));
                const float score = std::min(std::min(h.s[0] * w, h.s[1] * w), h.s[2] * w);
                if (score > bestScore || exitK < 0) {
                    bestScore = score;
                    exitK = k;
                }
            }
            const FaceVdfi& F = mStore.get(T, exitK);
            conditioned = hitPoint(F, testFace(V, F, T, exitK, R.X, R.Y, R.slack), wantOf(exitK),
                                   R.slack, tExit, vExit);
            ++mC.degenerateExits;
        }
        if constexpr (kHints) *hint = {R.tet, std::int32_t(exitK)};
        const int exitWant = wantOf(exitK);
        // Leaving the mesh: as the entries, in double. A thin corner's chord at high extinction
        // shows its float rounding (interior exits telescope, these do not). An interior exit
        // whose float barycentrics are ill-conditioned is taken in double too, for the ray the
        // signs are exact for, the float screen point (rule 9).
        bool grazing = false;
        if (T.nb[exitK] == kNoIndex)
            grazing = !preciseHit(V, faceCorners(T, exitK), R.Xd, R.Yd, exitWant, tExit, vExit);
        else if (!conditioned)
            grazing = !preciseHit(V, faceCorners(T, exitK), R.X, R.Y, exitWant, tExit, vExit);
        // A ray in the exit face's plane: inside this tet it runs within that face, where this
        // tet and the next interpolate alike, so it may cross right where it is.
        if (grazing) {
            tExit = R.t;
            vExit = R.v;
        }
        return advance(R, T.id, T.across[exitK], exitWant, tExit, vExit);
    }

    // The lanes walk of a tile: ray i is lane i % 8 of group i / 8 for the whole walk, its hot
    // state (tet, entry corner and pattern, t, v, entry face) in its LaneGroup, and its
    // accumulator and cursor in LaneIntegrals, so a group's step reads and writes them as
    // vectors. A ray outside the mesh (at the start, or having left it in a lane step) takes its
    // next entry in its lane (enterLane). Each round every group with a live ray takes one lane
    // step (laneSteps); a lane it declines, or a ray just started inside, takes step on its
    // RayState (the state synced both ways). The round's lane segments are integrated together,
    // group's steps' segments as group's. Every live ray steps once a round, so its step count
    // (maxSteps) is the round's.
    void walkLanes(RayState* R, int n, Scratch& S) {
        const int groups = (n + 7) / 8, n8 = 8 * groups;
        S.laneGroups.resize(std::size_t(groups));
        S.groupSegments.assign(std::size_t(groups), 0);
        S.fellBack.resize(std::size_t(n8));
        S.laneIntegrals.resize(LaneIntegrals::size(std::size_t(n8)));
        LaneGroup* G = S.laneGroups.data();
        int* segments = S.groupSegments.data();
        // Each ray's accumulator and cursor, lane by lane; its RayState holds them only while
        // group's step works on it.
        const SegmentIntegrator& I = *V.integrator;
        const LaneIntegrals integ{S.laneIntegrals.data()};
        auto transmittance = [&](int i) { return integ.at(LaneIntegrals::T, std::size_t(i)); };
        // A round's lane segments, integrated together (a tight loop, a group at a time);
        // then their rays' depth.
        auto integrateSegments = [&] {
            if (!V.pointField()) return;
            if (V.wantDepth)
                for (int g = 0; g < groups; ++g)
                    for (int m = segments[g]; m; m &= m - 1) {
                        const int k = __builtin_ctz(unsigned(m));
                        G[g].before[k] = transmittance(8 * g + k);
                    }
            tetcast::TETCAST_ISA_NS::integrateLanes(I, integ, segments, std::size_t(groups));
            for (int g = 0; g < groups; ++g) {
                if (V.wantDepth)
                    for (int m = segments[g]; m; m &= m - 1) {
                        const int k = __builtin_ctz(unsigned(m)), i = 8 * g + k;
                        updateDepth(R[i], G[g].t0[k], G[g].t1[k], G[g].before[k], transmittance(i));
                    }
                segments[g] = 0;
            }
        };
        std::uint64_t round = 0;  // every live ray's step count (see above)
        auto fromRay = [&](int i) {
            const RayState& r = R[i];
            LaneGroup& q = G[i / 8];
            const int k = i % 8;
            q.tet[k] = r.tet;
            q.entryK[k] = r.entryK;
            q.pattern[k] = r.entryPattern;
            q.t[k] = r.t;
            q.v[k] = r.v;
            q.crossings[k] = r.crossings;
        };
        auto toRay = [&](int i) {
            RayState& r = R[i];
            const LaneGroup& q = G[i / 8];
            const int k = i % 8;
            r.tet = q.tet[k];
            r.entryK = q.entryK[k];
            r.entryPattern = q.pattern[k];
            r.t = q.t[k];
            r.v = q.v[k];
            r.steps = round;
            r.crossings = q.crossings[k];
        };
        for (int g = 0; g < groups; ++g) {
            G[g].alive = 0;
            G[g].faceKnown = 0;
        }
        for (int i = 0; i < n8; ++i) {
            LaneGroup& q = G[i / 8];
            const int k = i % 8;
            if (i < n) {
                fromRay(i);
                I.loadLane(integ, std::size_t(i), R[i].acc, R[i].tf);
                q.Xf[k] = double(R[i].X);
                q.Yf[k] = double(R[i].Y);
                q.shift[k] = float(std::fabs(q.Xf[k] - R[i].Xd) + std::fabs(q.Yf[k] - R[i].Yd)) *
                             (1 + 0x1p-20f);
                q.Xd[k] = R[i].Xd;
                q.Yd[k] = R[i].Yd;
                q.scale[k] = R[i].dscale;
                q.alive |= 1 << k;
                if (q.tet[k] == kNoIndex && !enterLane(R[i], q, k, q.faceKnown))
                    q.alive &= ~(1 << k);
            } else {
                q.tet[k] = kNoIndex;
                q.entryK[k] = 4;
                q.pattern[k] = 0;
                q.Xf[k] = q.Yf[k] = 0;
                q.shift[k] = 0;
                q.Xd[k] = q.Yd[k] = 0;
                q.t[k] = q.v[k] = 0;
                q.scale[k] = 1;
                q.crossings[k] = 0;
                I.loadLane(integ, std::size_t(i), RayAccumulator{}, TfCursor{});
            }
        }
        const bool noLanes = !V.laneVertices;
        bool any = n > 0;
        while (any) {
            any = false;
            int fell = 0;
            // kInterleave groups at a time: their lane steps interleaved (laneSteps), then each
            // group's fallbacks and commits in order.
            for (int g0 = 0; g0 < groups; g0 += kInterleave) {
                const int chunk = std::min(kInterleave, groups - g0);
                // Lanes the SIMD step may take (live, inside the mesh, entered through a face
                // they know); the others get tet 0 and corner 0, and their result is unused.
                alignas(32) std::int32_t tIn[kInterleave][8], kIn[kInterleave][8];
                LaneResult L[kInterleave];
                int eligible[kInterleave] = {};
                const std::int32_t *tets[kInterleave], *ks[kInterleave];
                LaneGroup* qs[kInterleave];
                LaneResult* outs[kInterleave];
                int stepping = 0;
                for (int p = 0; p < chunk; ++p) {
                    LaneGroup& q = G[g0 + p];
                    if (!q.alive) continue;
                    eligible[p] =
                        q.alive & q.faceKnown & eligibleLanes(q.tet, q.entryK, tIn[p], kIn[p]);
                    if (!eligible[p] || noLanes) continue;
                    tets[stepping] = tIn[p];
                    ks[stepping] = kIn[p];
                    qs[stepping] = &q;
                    outs[stepping++] = &L[p];
                }
                if (stepping) kLaneSteps[std::size_t(stepping - 1)](V, tets, ks, qs, outs);
                for (int p = 0; p < chunk; ++p) {
                    const int g = g0 + p;
                    LaneGroup& q = G[g];
                    int alive = q.alive;
                    if (!alive) continue;
                    const int base = 8 * g;
                    const int ok = L[p].ok & eligible[p];
                    int known = ok;
                    for (int m = alive & ~ok; m; m &= m - 1) {
                        const int k = __builtin_ctz(unsigned(m)), i = base + k;
                        toRay(i);
                        I.storeLane(integ, std::size_t(i), R[i].acc, R[i].tf);
                        if (!step(R[i])) alive &= ~(1 << k);
                        fromRay(i);
                        S.fellBack[std::size_t(fell++)] = i;
                        if (!noLanes && setLaneFace(V, q, k, q.tet[k], q.entryK[k]))
                            known |= 1 << k;
                    }
                    if (ok) {
                        alive &=
                            commitLanes(R, base, ok, L[p], tIn[p], q, integ, segments[g], round);
                        // Lanes that left the mesh take their next entry now, so that their next
                        // crossing can be a lane step. Fragment mode: in step, next round, once
                        // the run's last segment is integrated.
                        const int left = mFragments ? 0 : ok & alive & boundaryLanes(L[p].across);
                        for (int m = left; m; m &= m - 1) {
                            const int k = __builtin_ctz(unsigned(m));
                            if (!enterLane(R[base + k], q, k, known)) alive &= ~(1 << k);
                        }
                    }
                    q.alive = alive;
                    q.faceKnown = known;
                    any |= alive != 0;
                }
            }
            integrateSegments();
            finishRound();  // group's steps' segments, then their rays' lanes take them back
            for (int f = 0; f < fell; ++f) {
                const int i = S.fellBack[std::size_t(f)];
                I.loadLane(integ, std::size_t(i), R[i].acc, R[i].tf);
            }
            // endOfRound's rule: a ray whose segment took it below the threshold ends here.
            if (V.termination > 0)
                for (int g = 0; g < groups; ++g) {
                    if (!G[g].alive) continue;
                    const int ended =
                        G[g].alive &
                        lanesBelow(&integ.at(LaneIntegrals::T, std::size_t(8 * g)), V.termination);
                    for (int m = ended; m; m &= m - 1)
                        R[8 * g + __builtin_ctz(unsigned(m))].lost = false;
                    G[g].alive &= ~ended;
                }
            ++round;
        }
        for (int i = 0; i < n; ++i) {
            I.storeLane(integ, std::size_t(i), R[i].acc, R[i].tf);
            toRay(i);
        }
        // As endOfRound rules for group: a ray whose last segment took it below the
        // termination threshold ended there, and is not lost however many steps it took.
        for (int i = 0; i < n; ++i)
            if (R[i].lost && terminated(R[i])) R[i].lost = false;
    }

  private:
    // Ray R's next boundary entry once it is outside the mesh at depth t, or null (it is done).
    // Entries behind the point where the ray left are skipped, up to rounding: a component
    // touching the one just left starts at the same t, computed on another face.
    const Entry* nextEntry(RayState& R, double t) {
        while (R.nextEntry < R.endEntry && mEntries[R.nextEntry].t < t - V.reentryTolerance)
            ++R.nextEntry;
        if (R.nextEntry >= R.endEntry) return nullptr;
        ++mC.entries;
        return &mEntries[R.nextEntry++];
    }

    // The lanes walk's entry: lane k of q (ray R, outside the mesh) takes R's next entry, and
    // its entry face if setLaneFace trusts it, so its first crossing can be a lane step. Returns
    // whether the ray goes on (it had an entry) and sets lane k of `known` to whether its face
    // is known.
    bool enterLane(RayState& R, LaneGroup& q, int k, int& known) {
        known &= ~(1 << k);
        const Entry* e = nextEntry(R, q.t[k]);
        if (!e) return false;
        q.tet[k] = e->tet;
        q.entryK[k] = e->k;
        q.t[k] = std::max(e->t, q.t[k]);
        q.v[k] = e->v;
        q.pattern[k] = e->pattern;
        if (mFragments) {  // only a ray's first entry comes here in fragment mode
            R.runT0 = q.t[k];
            R.inRun = true;
        }
        if (setLaneFace(V, q, k, q.tet[k], q.entryK[k])) known |= 1 << k;
        return true;
    }

    // advance for the lanes in `ok` of group q (rays base..base+7, their tets in tIn), the
    // arithmetic in registers, four lanes a register (eight with AVX-512): the same operations,
    // so the same bits.
    // Point data: the segments go to the lanes' SegFront, SegBack, SegLength, their lanes to
    // `segments`, for the round's integrateLanes. Returns the lanes that go on.
    int commitLanes(RayState* R, int base, int ok, const LaneResult& L, const std::int32_t* tIn,
                    LaneGroup& q, const LaneIntegrals& integ, int& segments, std::uint64_t round) {
        double* row = integ.data + std::size_t(base) * LaneIntegrals::kFields;
        double *v0s = row + 8 * LaneIntegrals::SegFront, *v1s = row + 8 * LaneIntegrals::SegBack,
               *lens = row + 8 * LaneIntegrals::SegLength, *t0s = q.t0, *t1s = q.t1;
        int mask = 0;  // the lanes with a segment (t1 > 0)
#if TETCAST_AVX512
        {  // the AVX2 code's operations, eight lanes a register
            const __m512d zero = _mm512_setzero_pd();
            const __mmask8 okm = __mmask8(ok);
            const __m512d t0 = _mm512_loadu_pd(q.t), v0 = _mm512_loadu_pd(q.v);
            __m512d t1 = _mm512_loadu_pd(L.t);
            const __m512d v1 = V.pointField() ? _mm512_loadu_pd(L.v) : zero;
            t1 = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(t1, t0, _CMP_GE_OQ), t0, t1);
            const __mmask8 clip = _mm512_cmp_pd_mask(t0, zero, _CMP_LT_OQ);
            __m512d v0c = v0;
            if (V.pointField() && clip) {
                const __m512d frac = _mm512_div_pd(_mm512_sub_pd(zero, t0), _mm512_sub_pd(t1, t0));
                v0c = _mm512_mask_blend_pd(
                    clip, v0, _mm512_add_pd(v0, _mm512_mul_pd(_mm512_sub_pd(v1, v0), frac)));
            }
            const __m512d t0c = _mm512_mask_blend_pd(clip, t0, zero);
            mask = _mm512_cmp_pd_mask(t1, zero, _CMP_GT_OQ) & ok;
            _mm512_storeu_pd(lens, _mm512_mul_pd(_mm512_sub_pd(t1, t0c), _mm512_loadu_pd(q.scale)));
            _mm512_storeu_pd(t0s, t0c);
            _mm512_storeu_pd(t1s, t1);
            _mm512_storeu_pd(v0s, v0c);
            _mm512_storeu_pd(v1s, v1);
            _mm512_mask_storeu_pd(q.t, okm, t1);
            _mm512_mask_storeu_pd(q.v, okm, v1);
            const __m256i across = _mm256_load_si256(reinterpret_cast<const __m256i*>(L.across));
            _mm256_mask_storeu_epi32(q.tet, okm, nextTets(across));
            _mm256_mask_storeu_epi32(q.entryK, okm,
                                     _mm256_and_si256(across, _mm256_set1_epi32(3)));  // cornerOf
            _mm256_mask_storeu_epi32(q.pattern, okm,
                                     _mm256_load_si256(reinterpret_cast<const __m256i*>(L.want)));
            const __m256i crossings = _mm256_loadu_si256(reinterpret_cast<__m256i*>(q.crossings));
            _mm256_mask_storeu_epi32(q.crossings, okm,
                                     _mm256_add_epi32(crossings, _mm256_set1_epi32(1)));
        }
#elif TETCAST_SIMD_AVX2
        const __m256d zero = _mm256_setzero_pd();
        for (int h = 0; h < 2; ++h) {
            const int o = 4 * h;
            const __m256d t0 = _mm256_load_pd(q.t + o), v0 = _mm256_load_pd(q.v + o);
            __m256d t1 = _mm256_load_pd(L.t + o);
            const __m256d v1 = V.pointField() ? _mm256_load_pd(L.v + o) : zero;
            t1 = _mm256_blendv_pd(t0, t1, _mm256_cmp_pd(t1, t0, _CMP_GE_OQ));  // also NaN
            // Nothing behind the ray origin counts.
            const __m256d clip = _mm256_cmp_pd(t0, zero, _CMP_LT_OQ);
            __m256d v0c = v0;
            if (V.pointField() && _mm256_movemask_pd(clip)) {  // rare: the divide costs
                const __m256d frac = _mm256_div_pd(_mm256_sub_pd(zero, t0), _mm256_sub_pd(t1, t0));
                v0c = _mm256_blendv_pd(
                    v0, _mm256_add_pd(v0, _mm256_mul_pd(_mm256_sub_pd(v1, v0), frac)), clip);
            }
            const __m256d t0c = _mm256_blendv_pd(t0, zero, clip);
            mask |= (_mm256_movemask_pd(_mm256_cmp_pd(t1, zero, _CMP_GT_OQ)) << o) & ok;
            _mm256_storeu_pd(lens + o,
                             _mm256_mul_pd(_mm256_sub_pd(t1, t0c), _mm256_load_pd(q.scale + o)));
            _mm256_store_pd(t0s + o, t0c);
            _mm256_store_pd(t1s + o, t1);
            _mm256_storeu_pd(v0s + o, v0c);
            _mm256_storeu_pd(v1s + o, v1);
            // The lane rows are written as vectors: the next round loads them as vectors,
            // which scalar stores would stall (no store forwarding from several stores).
            const __m256d okd = _mm256_castsi256_pd(_mm256_cmpeq_epi64(
                _mm256_and_si256(_mm256_set1_epi64x(ok >> o), _mm256_setr_epi64x(1, 2, 4, 8)),
                _mm256_setr_epi64x(1, 2, 4, 8)));
            _mm256_store_pd(q.t + o, _mm256_blendv_pd(t0, t1, okd));
            _mm256_store_pd(q.v + o, _mm256_blendv_pd(v0, v1, okd));
        }
        {
            const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
            const __m256i ok32 =
                _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(ok), bit), bit);
            const __m256i across = _mm256_load_si256(reinterpret_cast<const __m256i*>(L.across));
            auto update = [&](std::int32_t* p, __m256i value) {
                const __m256i old = _mm256_load_si256(reinterpret_cast<const __m256i*>(p));
                _mm256_store_si256(reinterpret_cast<__m256i*>(p),
                                   _mm256_blendv_epi8(old, value, ok32));
            };
            update(q.tet, nextTets(across));
            update(q.entryK, _mm256_and_si256(across, _mm256_set1_epi32(3)));  // cornerOf
            update(q.pattern, _mm256_load_si256(reinterpret_cast<const __m256i*>(L.want)));
            // One crossing more for each lane taken.
            __m256i* crossings = reinterpret_cast<__m256i*>(q.crossings);
            _mm256_storeu_si256(crossings, _mm256_sub_epi32(_mm256_loadu_si256(crossings), ok32));
        }
#endif
        // This round's step is each lane's (round + 1)-th: past maxSteps, the lanes are lost.
        const int lost = round + 1 > V.maxSteps ? ok : 0;
        const int goesOn = ~lost;
        for (int m = lost; m; m &= m - 1) R[base + __builtin_ctz(unsigned(m))].lost = true;
        for (int m = ok; m; m &= m - 1) {
            const int k = __builtin_ctz(unsigned(m));
#if !TETCAST_SIMD_AVX2
            double t1 = L.t[k] >= q.t[k] ? L.t[k] : q.t[k];
            double t0 = q.t[k], v0 = q.v[k];
            const double v1 = V.pointField() ? L.v[k] : 0.0;
            if (t1 > 0 && t0 < 0) {
                if (V.pointField()) v0 = v0 + (v1 - v0) * (-t0 / (t1 - t0));
                t0 = 0;
            }
            t0s[k] = t0, t1s[k] = t1, v0s[k] = v0, v1s[k] = v1, lens[k] = (t1 - t0) * q.scale[k];
#endif
            const std::uint32_t across = std::uint32_t(L.across[k]);
#if !TETCAST_SIMD_AVX2
            mask |= int(t1s[k] > 0) << k;
            q.t[k] = t1s[k];
            q.v[k] = v1s[k];
            q.tet[k] = TetAdjacency::tetOrNone(across);
            q.entryK[k] = TetAdjacency::cornerOf(across);
            q.pattern[k] = L.want[k];
            ++q.crossings[k];
#endif
            if (across != TetAdjacency::kBoundary) V.prefetchTet(TetAdjacency::tetOf(across));
        }
        if (V.pointField()) {
            segments = mask;
        } else {
            for (int m = mask; m; m &= m - 1) {
                const int k = __builtin_ctz(unsigned(m));
                const std::size_t i = std::size_t(base + k);
                RayAccumulator acc{integ.at(LaneIntegrals::R, i), integ.at(LaneIntegrals::G, i),
                                   integ.at(LaneIntegrals::B, i), integ.at(LaneIntegrals::T, i)};
                const double before = acc.transmittance;
                V.integrator->integrateConstant(V.cellValues[tIn[k]], lens[k], acc);
                integ.at(LaneIntegrals::R, i) = acc.r;
                integ.at(LaneIntegrals::G, i) = acc.g;
                integ.at(LaneIntegrals::B, i) = acc.b;
                integ.at(LaneIntegrals::T, i) = acc.transmittance;
                updateDepth(R[i], t0s[k], t1s[k], before, acc.transmittance);
            }
        }
        const int count = __builtin_popcount(unsigned(ok));
        mC.crossings += std::uint64_t(count);
        mC.laneSteps += std::uint64_t(count);
        return goesOn;
    }

    // The rest of a step once the exit is known: integrates [R.t, tExit] (queues it, kDeferred),
    // moves the ray across face `across` (TetAdjacency::across of the exit face of `tet`) and
    // tells whether it goes on.
    __attribute__((always_inline)) bool advance(RayState& R, Index tet, std::uint32_t across,
                                                int exitWant, double tExit, double vExit) {
        if (!(tExit >= R.t)) tExit = R.t;  // also catches NaN

        // Integrate [R.t, tExit]; nothing behind the ray origin counts.
        double t0 = R.t, v0 = R.v;
        const double t1 = tExit, v1 = V.pointField() ? vExit : 0.0;
        if (t1 > 0) {
            if (t0 < 0) {
                if (V.pointField()) v0 = v0 + (v1 - v0) * (-t0 / (t1 - t0));
                t0 = 0;
            }
            const double len = (t1 - t0) * R.dscale;
            const double tBefore = R.acc.transmittance;
            if (kDeferred && V.pointField()) {
                if (V.wantDepth) mPending[mQueued] = {&R, t0, t1, tBefore};
                mJobs[mQueued++] = {v0, v1, len, &R.acc, &R.tf};
            } else {
                if (V.pointField())
                    V.integrator->integrate(v0, v1, len, R.acc, R.tf);
                else
                    V.integrator->integrateConstant(V.cellValues[tet], len, R.acc);
                updateDepth(R, t0, t1, tBefore);
            }
        }
        ++R.crossings;
        ++mC.crossings;

        // Move on.
        R.t = t1;
        R.v = v1;
        R.entryK = TetAdjacency::cornerOf(across);  // on the boundary: unused
        R.entryPattern = exitWant;
        R.tet = TetAdjacency::tetOrNone(across);
        // Group traversal comes back to this ray after the other rays of its tile have stepped:
        // the next tet's cache line is in by then.
        if (R.tet != kNoIndex) V.prefetchTet(R.tet);
        if (!kDeferred && terminated(R)) return false;
        if (++R.steps > V.maxSteps) {
            R.lost = true;
            return false;
        }
        return true;
    }

  public:
    // kDeferred: integrates the segments the steps of a round queued and updates their rays'
    // depth. Then endOfRound tells for each ray stepped whether it goes on.
    void finishRound() {
        if constexpr (kDeferred) {
            tetcast::TETCAST_ISA_NS::integrateBatch(*V.integrator, mJobs, std::size_t(mQueued));
            for (int i = 0; V.wantDepth && i < mQueued; ++i) {
                const PendingSegment& p = mPending[i];
                updateDepth(*p.ray, p.t0, p.t1, p.tBefore);
            }
            mQueued = 0;
        }
    }
    // Whether ray R, stepped this round (step's result in R.alive), goes on: with kDeferred, a
    // ray that terminated ends here, as step would have ended it right after its segment
    // (termination comes before the step count: such a ray is not lost).
    bool endOfRound(RayState& R) const {
        if (kDeferred && terminated(R)) {
            R.alive = false;
            R.lost = false;
        }
        return R.alive;
    }

  private:
    bool terminated(const RayState& R) const {
        return V.termination > 0 && R.acc.transmittance < V.termination;
    }
    void updateDepth(RayState& R, double t0, double t1, double tBefore) const {
        updateDepth(R, t0, t1, tBefore, R.acc.transmittance);
    }
    void updateDepth(RayState& R, double t0, double t1, double tBefore, double tAfter) const {
        if (V.wantDepth && R.depth < 0 && 1.0 - tAfter >= V.depthThreshold)
            R.depth = float(depthInSegment(t0, t1, tBefore, tAfter) * R.dscale);
    }

    // Where inside [t0, t1] alpha reaches the threshold, with optical depth linear in t.
    double depthInSegment(double t0, double t1, double T0, double T1) const {
        const double target = -std::log(1.0 - V.depthThreshold);
        const double d0 = -std::log(std::max(T0, 1e-300)), d1 = -std::log(std::max(T1, 1e-300));
        if (!(d1 > d0)) return t1;
        return t0 + (t1 - t0) * std::clamp((target - d0) / (d1 - d0), 0.0, 1.0);
    }

    struct ExitHint {
        Index tet = kNoIndex;
        std::int32_t k = 4;
    };
    static constexpr std::uint32_t kHintSlots = 64;  // a tile's worth of tets, 512 bytes

    const View& V;
    Store& mStore;
    const Entry* mEntries;
    WalkCounters& mC;
    ExitHint mHints[kHints ? kHintSlots : 1];
    SegmentJob* mJobs;
    PendingSegment* mPending;
    std::vector<Fragment>* mFragments;
    int mQueued = 0;
};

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

template <class Store>
void castRays(const View& V, Store& store, int x0, int y0, int w, int h, Scratch& S,
              const std::vector<std::uint32_t>& offsets, Image& image, WalkCounters& C,
              std::vector<Fragment>* fragments) {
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

    auto walkGroup = [&](auto& walker) {
        // Breadth first: every live ray of the tile near the group's front takes one step in
        // turn. Which rays are near the front is data a branch cannot predict, so a round
        // selects them without branches, and takes the next front from the t of the rays it
        // passed over and of those it stepped. The live list is compacted only in the rare
        // rounds where a ray finished.
        if (S.active.size() < std::size_t(n)) S.active.resize(std::size_t(n));
        if (S.stepping.size() < std::size_t(n)) S.stepping.resize(std::size_t(n));
        int* act = S.active.data();
        int* sel = S.stepping.data();
        int live = n;
        double front = INFINITY;
        for (int i = 0; i < n; ++i) {
            act[i] = i;
            R[i].alive = true;
            front = std::min(front, R[i].t);
        }
        while (live > 0) {
            // The ray at the front always steps, so every round makes progress.
            double limit = front + V.frontDepth;
            if (std::isnan(limit)) limit = INFINITY;  // -inf (ortho start) + inf
            int ns = 0;
            double next = INFINITY;  // the smallest t of the live rays after this round
            for (int a = 0; a < live; ++a) {
                const double t = R[act[a]].t;
                const bool steps = t <= limit;
                sel[ns] = act[a];
                ns += steps;
                next = std::min(next, steps ? INFINITY : t);
            }
            for (int s = 0; s < ns; ++s) {
                RayState& r = R[sel[s]];
                r.alive = walker.step(r);
            }
            walker.finishRound();
            int finished = 0;
            for (int s = 0; s < ns; ++s) {
                RayState& r = R[sel[s]];
                const bool alive = walker.endOfRound(r);
                finished += !alive;
                next = alive ? std::min(next, r.t) : next;
            }
            front = next;
            if (finished) {
                int w2 = 0;
                for (int a = 0; a < live; ++a) {
                    act[w2] = act[a];
                    w2 += R[act[a]].alive;
                }
                live = w2;
            }
        }
    };
    // The lanes walk keeps no buffer to share, so it needs no group front: every live ray
    // steps every round.
    const bool grouped = V.method == TraversalMethod::Group || V.method == TraversalMethod::Lanes;
    if (V.method == TraversalMethod::Lanes && V.exitHints) {
        Walker<Store, true, true> walker(V, store, S.entries.data(), C, S.jobs.data(),
                                         S.pending.data(), fragments);
        walker.walkLanes(R, n, S);
    } else if (V.method == TraversalMethod::Lanes) {
        Walker<Store, false, true> walker(V, store, S.entries.data(), C, S.jobs.data(),
                                          S.pending.data(), fragments);
        walker.walkLanes(R, n, S);
    } else if (grouped && V.exitHints) {
        Walker<Store, true, true> walker(V, store, S.entries.data(), C, S.jobs.data(),
                                         S.pending.data(), fragments);
        walkGroup(walker);
    } else if (grouped) {
        Walker<Store, false, true> walker(V, store, S.entries.data(), C, S.jobs.data(),
                                          S.pending.data(), fragments);
        walkGroup(walker);
    } else {
        Walker<Store, false> walker(V, store, S.entries.data(), C, nullptr, nullptr, fragments);
        for (int i = 0; i < n; ++i)
            while (walker.step(R[i])) {
            }
    }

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

}  // namespace

void castTileImpl(const View& V, int tileIndex, ThreadScratch& scratch, Image& image,
                  WalkCounters& C, std::vector<Fragment>* fragments) {
    const int tx = tileIndex % V.tilesX, ty = tileIndex / V.tilesX;
    const int x0 = tx * V.tile, y0 = ty * V.tile;
    const int w = std::min(V.tile, V.width - x0), h = std::min(V.tile, V.height - y0);
    Scratch& S = scratchOf(scratch);
    std::vector<std::uint32_t> offsets;
    gatherEntries(V, tx, ty, x0, y0, w, h, S, offsets);
    switch (V.method) {
        case TraversalMethod::Bunyk: {
            FullStore store(V, C);
            castRays(V, store, x0, y0, w, h, S, offsets, image, C, fragments);
            break;
        }
        case TraversalMethod::Vf: {
            HashStore<true> store(V, S, C);
            castRays(V, store, x0, y0, w, h, S, offsets, image, C, fragments);
            break;
        }
        case TraversalMethod::Index:
        case TraversalMethod::Group:
        case TraversalMethod::Lanes: {
            HashStore<false> store(V, S, C);
            castRays(V, store, x0, y0, w, h, S, offsets, image, C, fragments);
            break;
        }
    }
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
void computeVdfi(const walk::View& view, Index face, const Triangle& corners, walk::FaceVdfi& out) {
    walk::TETCAST_ISA_NS::computeVdfi(view, face, corners, out);
}
}  // namespace tetcast::TETCAST_ISA_NS

#include <tetcast/render/detail/isa_end.h>
