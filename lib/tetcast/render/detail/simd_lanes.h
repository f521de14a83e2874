#pragma once
/// @file simd_lanes.h
/// @brief Internal: four or eight doubles as one value (Lanes4: AVX2, Lanes8: AVX-512), with the
/// arithmetic of a double, so that one template serves a scalar, four lanes or eight.
///
/// Each operator is the one IEEE operation lane by lane (no contraction: fusedMulAdd is the only
/// fused operation), so a lane has the same bits as the scalar code and as the other width.
/// Shared by the integrator's weights (segment_weights.h) and the lanes walk (tet_walk.cpp). Not
/// part of the API. ISA-specific: in a kernel unit, included after detail/isa_begin.h, and its
/// code is in the unit's inline namespace TETCAST_ISA_NS.
#include <immintrin.h>

#include <tetcast/render/detail/isa_namespace.h>
#if defined(TETCAST_ISA_LEVEL) && !defined(TETCAST_ISA_REGION)
#error "simd_lanes.h: in a kernel unit, include it after detail/isa_begin.h"
#endif

/// Whether the AVX-512 paths (Lanes8, the lanes walk's and integrator's eight-lane registers)
/// are compiled: AVX-512F for the 512-bit operations, VL for the masked 256-bit stores.
#define TETCAST_AVX512 TETCAST_SIMD_AVX512

namespace tetcast::detail {
inline namespace TETCAST_ISA_NS {

#if TETCAST_SIMD_AVX2
/// Four doubles, one Gauss-Legendre node a lane: the same operations as on a double, lane by
/// lane, so a node's value has the same bits in a lane as in scalar code.
struct Lanes4 {
    __m256d v;
    Lanes4() = default;
    Lanes4(double x) : v(_mm256_set1_pd(x)) {}  // NOLINT: a constant broadcasts
    explicit Lanes4(__m256d x) : v(x) {}
    static Lanes4 load(const double* p) { return Lanes4(_mm256_loadu_pd(p)); }
    void store(double* p) const { _mm256_storeu_pd(p, v); }
};
inline Lanes4 operator+(Lanes4 x, Lanes4 y) {
    return Lanes4(_mm256_add_pd(x.v, y.v));
}
inline Lanes4 operator-(Lanes4 x, Lanes4 y) {
    return Lanes4(_mm256_sub_pd(x.v, y.v));
}
inline Lanes4 operator*(Lanes4 x, Lanes4 y) {
    return Lanes4(_mm256_mul_pd(x.v, y.v));
}
inline Lanes4 operator/(Lanes4 x, Lanes4 y) {
    return Lanes4(_mm256_div_pd(x.v, y.v));
}
/// x * y + z in two roundings, as the scalar mulAdd (segment_weights.h): the same bits anywhere.
inline Lanes4 mulAdd(Lanes4 x, Lanes4 y, Lanes4 z) {
    return x * y + z;
}
/// x * y + z in one rounding where there is FMA (the lanes integrator's rules), else in two (the
/// SSE level's emulated lanes).
inline Lanes4 fusedMulAdd(Lanes4 x, Lanes4 y, Lanes4 z) {
#if TETCAST_SIMD_FMA
    return Lanes4(_mm256_fmadd_pd(x.v, y.v, z.v));
#else
    return x * y + z;
#endif
}
#endif

#if TETCAST_AVX512
/// Eight doubles: Lanes4's operations on one AVX-512 register (the same bits lane by lane).
struct Lanes8 {
    __m512d v;
    Lanes8() = default;
    Lanes8(double x) : v(_mm512_set1_pd(x)) {}  // NOLINT: a constant broadcasts
    explicit Lanes8(__m512d x) : v(x) {}
};
inline Lanes8 operator+(Lanes8 x, Lanes8 y) {
    return Lanes8(_mm512_add_pd(x.v, y.v));
}
inline Lanes8 operator-(Lanes8 x, Lanes8 y) {
    return Lanes8(_mm512_sub_pd(x.v, y.v));
}
inline Lanes8 operator*(Lanes8 x, Lanes8 y) {
    return Lanes8(_mm512_mul_pd(x.v, y.v));
}
inline Lanes8 operator/(Lanes8 x, Lanes8 y) {
    return Lanes8(_mm512_div_pd(x.v, y.v));
}
/// _mm512_cvtpd_ps and _mm512_cvtps_pd through their masked forms: GCC 12 warns on the unmasked
/// ones' undefined source (-Wmaybe-uninitialized, GCC bug 105593). The same instructions.
inline __m256 toFloat8(__m512d x) {
    return _mm512_mask_cvtpd_ps(_mm256_setzero_ps(), __mmask8(0xff), x);
}
inline __m512d toDouble8(__m256 x) {
    return _mm512_mask_cvtps_pd(_mm512_setzero_pd(), __mmask8(0xff), x);
}
inline Lanes8 mulAdd(Lanes8 x, Lanes8 y, Lanes8 z) {
    return x * y + z;
}
inline Lanes8 fusedMulAdd(Lanes8 x, Lanes8 y, Lanes8 z) {
    return Lanes8(_mm512_fmadd_pd(x.v, y.v, z.v));
}
#endif

}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::detail
