#pragma once
/// @file lane_walk.h
/// @brief Internal: the lanes walk (rule 8): eight rays a group stepping in SIMD lanes against the
/// view's vertex projections (laneSteps), their commits (LaneWalk::commitLanes) and the driver of a
/// tile (LaneWalk::walkLanes), group's step for every lane it declines.
///
/// A header of the walk kernel unit tet_walk.cpp (of no other unit): included after
/// detail/isa_begin.h, its code is in walk::TETCAST_ISA_NS and carries the unit's level; the
/// baseline headers it uses (tet_walk.h, exact_side.h, integrator.h, the standard library) the unit
/// includes before isa_begin.h. The numbered rules it cites are in tet_walk.cpp's header.
#if !defined(TETCAST_ISA_REGION)
#error "lane_walk.h: a kernel unit's header, included after detail/isa_begin.h"
#endif
#include <tetcast/render/detail/lane_group.h>
#include <tetcast/render/detail/ray_walker.h>
#include <tetcast/render/detail/simd_lanes.h>
#include <tetcast/render/detail/simd_lanes32.h>
#include <tetcast/render/detail/simd_mask.h>
#include <tetcast/render/detail/simd_transpose.h>
#include <tetcast/render/detail/walk_face_test.h>
#include <tetcast/render/detail/walk_ray.h>
#include <tetcast/render/detail/walk_scratch.h>

namespace tetcast::walk {
namespace TETCAST_ISA_NS {
// Internal linkage, as when the walk was one file (tet_walk.cpp alone includes this): GCC
// inlines a function of internal linkage that is called once, whatever its size.
namespace {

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

// A group's exit points (lanes 0-7, parts of L: Lanes4 or Lanes8, the same operations, so the
// same bits): the exit face is the entry face (g.face: its corners' offsets from the pixel
// centre's screen point (Xd, Yd), 1/z and v/z) with the replaced corner (repl: int32 lane masks
// by face position) taken by d (S.dRec: its record), which is also the next entry face g keeps.
template <class L>
__attribute__((always_inline)) inline void exitPoints(LaneGroup& g, const LaneStepState& S,
                                                      const __m256i* repl, bool ortho,
                                                      LaneResult& res) {
    constexpr int W = L::kWidth;
    for (int o = 0; o < 8; o += W) {
        // Field f of corner c (0-2: the entry face's, 3: d), lanes o..o+W-1.
        auto field = [&](int c, int f) {
            return L::load((c < 3 ? g.face[4 * c + f] : S.dRec[f]) + o);
        };
        // The entry face keeps its corners' offsets from (Xd, Yd); d's are taken here.
        const L dex = field(3, 0) - L::load(g.Xd + o);
        const L dey = field(3, 1) - L::load(g.Yd + o);
        L ex[3], ey[3], fa[3], fw[3];
        for (int j = 0; j < 3; ++j) {
            const typename L::Mask r = L::Mask::fromLanes32(repl[j], o / W);
            ex[j] = select(r, dex, field(j, 0));
            ey[j] = select(r, dey, field(j, 1));
            fa[j] = select(r, field(3, 2), field(j, 2));
            fw[j] = select(r, field(3, 3), field(j, 3));
            ex[j].store(g.face[4 * j] + o);
            ey[j].store(g.face[4 * j + 1] + o);
            fa[j].store(g.face[4 * j + 2] + o);
            fw[j].store(g.face[4 * j + 3] + o);
        }
        L t, v;
        exitPoint(ex, ey, fa, fw, ortho, t, v);
        t.store(res.t + o);
        v.store(res.v + o);
    }
}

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
        for (int f = 0; f < 4; ++f) detail::WideLanes::storePair(st[s].dRec[f], r[0][f], r[1][f]);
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

        // The exit point: the exit face's o's recomputed in double, from the double screen points
        // and the pixel centre's exact screen point (the float o's above only decide signs;
        // rounding the corners and the ray to float would move the point by up to ~1e-7 of the
        // view's extent, which a narrow transfer-function spike turns into 1e-5 of colour). The
        // replaced corner takes no part: its value may be NaN or infinite (a tet with a
        // non-finite scalar is transparent, its neighbours are not).
        exitPoints<detail::WideLanes>(g, S, repl, V.ortho, res);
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
#if TETCAST_SIMD_AVX2
    using L = detail::WideLanes;
    int m = 0;
    for (int o = 0; o < 8; o += L::kWidth) m |= (L::load(x + o) < L(limit)).bits() << o;
    return m;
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

// The lanes driver (method lanes) of a tile, over walker W (a Walker with deferred segments):
// the lane steps, their commits and entries here, group's step (W::step) for every lane they
// decline.
template <class W>
class LaneWalk {
  public:
    explicit LaneWalk(W& walker)
        : mW(walker), V(walker.view()), mC(walker.counters()), mFragments(walker.fragments()) {}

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
    bool step(RayState& R) { return mW.step(R); }
    void finishRound() { mW.finishRound(); }
    const Entry* nextEntry(RayState& R, double t) { return mW.nextEntry(R, t); }
    bool terminated(const RayState& R) const { return mW.terminated(R); }
    void updateDepth(RayState& R, double t0, double t1, double tBefore, double tAfter) const {
        mW.updateDepth(R, t0, t1, tBefore, tAfter);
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
    // arithmetic in the unit's widest registers (detail::WideLanes: eight lanes at AVX-512, four
    // below): the same operations, so the same bits.
    // Point data: the segments go to the lanes' SegFront, SegBack, SegLength, their lanes to
    // `segments`, for the round's integrateLanes. Returns the lanes that go on.
    int commitLanes(RayState* R, int base, int ok, const LaneResult& L, const std::int32_t* tIn,
                    LaneGroup& q, const LaneIntegrals& integ, int& segments, std::uint64_t round) {
        double* row = integ.data + std::size_t(base) * LaneIntegrals::kFields;
        double *v0s = row + 8 * LaneIntegrals::SegFront, *v1s = row + 8 * LaneIntegrals::SegBack,
               *lens = row + 8 * LaneIntegrals::SegLength, *t0s = q.t0, *t1s = q.t1;
        int mask = 0;  // the lanes with a segment (t1 > 0)
#if TETCAST_SIMD_AVX2
        using D = detail::WideLanes;
        const D zero(0.0);
        for (int o = 0; o < 8; o += D::kWidth) {
            const D t0 = D::load(q.t + o), v0 = D::load(q.v + o);
            D t1 = D::load(L.t + o);
            const D v1 = V.pointField() ? D::load(L.v + o) : zero;
            t1 = select(t1 >= t0, t1, t0);  // also NaN
            // Nothing behind the ray origin counts.
            const auto clip = t0 < zero;
            D v0c = v0;
            if (V.pointField() && clip.any()) {  // rare: the divide costs
                const D frac = (zero - t0) / (t1 - t0);
                v0c = select(clip, v0 + (v1 - v0) * frac, v0);
            }
            const D t0c = select(clip, zero, t0);
            mask |= ((t1 > zero).bits() << o) & ok;
            ((t1 - t0c) * D::load(q.scale + o)).store(lens + o);
            t0c.store(t0s + o);
            t1.store(t1s + o);
            v0c.store(v0s + o);
            v1.store(v1s + o);
            // The lane rows are written as vectors: the next round loads them as vectors,
            // which scalar stores would stall (no store forwarding from several stores).
            const auto okd = D::Mask::fromBits(ok >> o);
            storeLanes(q.t + o, okd, t1, t0);
            storeLanes(q.v + o, okd, v1, v0);
        }
        {
            using detail::storeLanes32;
            auto lanes32 = [](const std::int32_t* p) {
                return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
            };
            const __m256i across = lanes32(L.across);
            storeLanes32(q.tet, ok, nextTets(across));
            storeLanes32(q.entryK, ok, _mm256_and_si256(across, _mm256_set1_epi32(3)));  // cornerOf
            storeLanes32(q.pattern, ok, lanes32(L.want));
            // One crossing more for each lane taken.
            detail::incrementLanes32(reinterpret_cast<std::int32_t*>(q.crossings), ok);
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

    W& mW;
    const View& V;
    WalkCounters& mC;
    std::vector<Fragment>* mFragments;
};

}  // namespace
}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::walk
