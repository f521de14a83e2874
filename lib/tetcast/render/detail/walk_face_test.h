#pragma once
/// @file walk_face_test.h
/// @brief Internal: the walk's face tests: float Pluecker sides with their rounding bounds and the
/// exact fallback (rules 1-2), hit points from barycentrics (rules 3, 9), and the double hit point
/// of entries and exits (rule 3b).
///
/// A header of the walk kernel unit tet_walk.cpp (of no other unit): included after
/// detail/isa_begin.h, its code is in walk::TETCAST_ISA_NS and carries the unit's level; the
/// baseline headers it uses (tet_walk.h, exact_side.h, integrator.h, the standard library) the
/// unit includes before isa_begin.h. The numbered rules it cites are in tet_walk.cpp's header.
#if !defined(TETCAST_ISA_REGION)
#error "walk_face_test.h: a kernel unit's header, included after detail/isa_begin.h"
#endif

namespace tetcast::walk {
namespace TETCAST_ISA_NS {
// Internal linkage, as when the walk was one file (tet_walk.cpp alone includes this): GCC
// inlines a function of internal linkage that is called once, whatever its size.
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

// Where the ray enters (or leaves) a boundary face, in double. A face seen nearly edge-on (a
// silhouette) leaves the float sides few correct digits of its barycentrics, and at high extinction
// the entry value is what the pixel shows; entries are once per ray, so they get the full
// precision.
// Returns false if even the double barycentrics are within their rounding bound of zero (the
// ray lies in the face's plane).
inline bool preciseHit(const View& V, const Triangle& tri, double X, double Y, int orient,
                       double& t, double& v) {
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

}  // namespace
}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::walk
