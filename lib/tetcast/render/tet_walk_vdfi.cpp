// View-dependent face information (VDFI), compiled once per instruction-set level
// (detail/isa_begin.h): the edge functions of a face's three canonical edges in the view, their
// symbolic stand-ins where they vanish identically (rule 2; the numbered rules are in
// tet_walk.cpp's header), and the corners' depths and values. Every method's face records come
// from here, so all give one image.
#include <cmath>

#include <tetcast/render/detail/kernels.h>
#include <tetcast/render/detail/tet_walk.h>

#include <tetcast/render/detail/isa_begin.h>

#include <tetcast/render/detail/walk_vdfi.h>

TETCAST_DECLARE_KERNELS(TETCAST_ISA_NS)

namespace tetcast::walk {
namespace TETCAST_ISA_NS {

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
            // Lane 3 is not loaded (0): the frame's dot products ignore it. SIMDe's maskload
            // reads all four lanes, past the last point's end, so the SSE level sets the lanes.
#if TETCAST_ISA_LEVEL == 0
            const Vec3d& q = V.points[tri[k]];
            const __m256d d = _mm256_sub_pd(_mm256_setr_pd(q.x, q.y, q.z, 0.0), o);
#else
            const __m256d d = _mm256_sub_pd(
                _mm256_maskload_pd(&V.points[tri[k]].x, _mm256_setr_epi64x(-1, -1, -1, 0)), o);
#endif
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

}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::walk

namespace tetcast::TETCAST_ISA_NS {
void computeVdfi(const walk::View& view, Index face, const Triangle& corners, walk::FaceVdfi& out) {
    walk::TETCAST_ISA_NS::computeVdfi(view, face, corners, out);
}
}  // namespace tetcast::TETCAST_ISA_NS

#include <tetcast/render/detail/isa_end.h>
