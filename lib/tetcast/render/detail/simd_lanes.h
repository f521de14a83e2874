#pragma once
/// @file simd_lanes.h
/// @brief Internal: the SIMD wrapper's registers of doubles, four or eight as one value (Lanes4:
/// AVX2, Lanes8: AVX-512), with the arithmetic of a double, so that one template serves a scalar,
/// four lanes or eight; and loads, stores, compares (giving a Mask, simd_mask.h), selects, masked
/// stores, min and max, so that the lanes walk's step, commit and exit point and the lanes
/// integrator are each written once over the register type. WideLanes is the unit's widest.
///
/// Each operator is the one IEEE operation lane by lane (no contraction: fusedMulAdd is the only
/// fused operation), so a lane has the same bits as the scalar code and as the other width.
/// Shared by the integrator's weights (segment_weights.h), the integrator's kernels and the lanes
/// walk (tet_walk.cpp). Not part of the API. ISA-specific: in a kernel unit, included after
/// detail/isa_begin.h, and its code is in the unit's inline namespace TETCAST_ISA_NS.
#include <immintrin.h>

#include <tetcast/render/detail/isa_namespace.h>
#include <tetcast/render/detail/simd_mask.h>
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
    static constexpr int kWidth = 4;
    using Mask = Mask4;
    __m256d v;
    Lanes4() = default;
    Lanes4(double x) : v(_mm256_set1_pd(x)) {}  // NOLINT: a constant broadcasts
    explicit Lanes4(__m256d x) : v(x) {}
    static Lanes4 load(const double* p) { return Lanes4(_mm256_loadu_pd(p)); }
    void store(double* p) const { _mm256_storeu_pd(p, v); }
    /// Eight doubles as two registers of four (lo: lanes 0-3), stored as this width loads them.
    static void storePair(double* p, __m256d lo, __m256d hi) {
        _mm256_storeu_pd(p, lo);
        _mm256_storeu_pd(p + 4, hi);
    }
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
/// The ordered compares: false where a lane is NaN.
inline Mask4 operator<(Lanes4 x, Lanes4 y) {
    return Mask4(_mm256_cmp_pd(x.v, y.v, _CMP_LT_OQ));
}
inline Mask4 operator<=(Lanes4 x, Lanes4 y) {
    return Mask4(_mm256_cmp_pd(x.v, y.v, _CMP_LE_OQ));
}
inline Mask4 operator>(Lanes4 x, Lanes4 y) {
    return Mask4(_mm256_cmp_pd(x.v, y.v, _CMP_GT_OQ));
}
inline Mask4 operator>=(Lanes4 x, Lanes4 y) {
    return Mask4(_mm256_cmp_pd(x.v, y.v, _CMP_GE_OQ));
}
inline Mask4 operator==(Lanes4 x, Lanes4 y) {
    return Mask4(_mm256_cmp_pd(x.v, y.v, _CMP_EQ_OQ));
}
/// yes where m is set, else no.
inline Lanes4 select(Mask4 m, Lanes4 yes, Lanes4 no) {
    return Lanes4(_mm256_blendv_pd(no.v, yes.v, m.m));
}
/// x > y ? x : y and x < y ? x : y, lane by lane (vmaxpd, vminpd: y where either is NaN).
inline Lanes4 max(Lanes4 x, Lanes4 y) {
    return Lanes4(_mm256_max_pd(x.v, y.v));
}
inline Lanes4 min(Lanes4 x, Lanes4 y) {
    return Lanes4(_mm256_min_pd(x.v, y.v));
}
inline Lanes4 abs(Lanes4 x) {
    return Lanes4(_mm256_and_pd(x.v, _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffff))));
}
/// The lanes of m of x to p, given p's four doubles `old`: a blend and a store, not vmaskmovpd
/// (slow on AMD); p is the caller's own memory, its other lanes rewritten with their value.
inline void storeLanes(double* p, Mask4 m, Lanes4 x, Lanes4 old) {
    select(m, x, old).store(p);
}
/// As above, p's other lanes loaded first (all four set: a plain store).
inline void storeLanes(double* p, Mask4 m, Lanes4 x) {
    if (m.bits() == 15)
        x.store(p);
    else
        storeLanes(p, m, x, Lanes4::load(p));
}
/// The float register of eight lanes from parts x[0] (lanes 0-3) and x[1], and back.
inline __m256 toFloat8(const Lanes4* x) {
    return _mm256_set_m128(_mm256_cvtpd_ps(x[1].v), _mm256_cvtpd_ps(x[0].v));
}
inline void fromFloat8(__m256 f, Lanes4* x) {
    x[0] = Lanes4(_mm256_cvtps_pd(_mm256_castps256_ps128(f)));
    x[1] = Lanes4(_mm256_cvtps_pd(_mm256_extractf128_ps(f, 1)));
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
    static constexpr int kWidth = 8;
    using Mask = Mask8;
    __m512d v;
    Lanes8() = default;
    Lanes8(double x) : v(_mm512_set1_pd(x)) {}  // NOLINT: a constant broadcasts
    explicit Lanes8(__m512d x) : v(x) {}
    static Lanes8 load(const double* p) { return Lanes8(_mm512_loadu_pd(p)); }
    void store(double* p) const { _mm512_storeu_pd(p, v); }
    /// Eight doubles as two registers of four, in one store (which a load of the eight forwards
    /// from; two would not). _mm512_insertf64x4 through its masked form: see toFloat8.
    static void storePair(double* p, __m256d lo, __m256d hi) {
        const __m512d low = _mm512_castpd256_pd512(lo);
        _mm512_storeu_pd(p, _mm512_mask_insertf64x4(low, __mmask8(0xff), low, hi, 1));
    }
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
inline Mask8 operator<(Lanes8 x, Lanes8 y) {
    return Mask8(_mm512_cmp_pd_mask(x.v, y.v, _CMP_LT_OQ));
}
inline Mask8 operator<=(Lanes8 x, Lanes8 y) {
    return Mask8(_mm512_cmp_pd_mask(x.v, y.v, _CMP_LE_OQ));
}
inline Mask8 operator>(Lanes8 x, Lanes8 y) {
    return Mask8(_mm512_cmp_pd_mask(x.v, y.v, _CMP_GT_OQ));
}
inline Mask8 operator>=(Lanes8 x, Lanes8 y) {
    return Mask8(_mm512_cmp_pd_mask(x.v, y.v, _CMP_GE_OQ));
}
inline Mask8 operator==(Lanes8 x, Lanes8 y) {
    return Mask8(_mm512_cmp_pd_mask(x.v, y.v, _CMP_EQ_OQ));
}
inline Lanes8 select(Mask8 m, Lanes8 yes, Lanes8 no) {
    return Lanes8(_mm512_mask_blend_pd(m.k, no.v, yes.v));
}
/// max, min and the float conversions through their masked forms: GCC 12 warns on the unmasked
/// ones' undefined source (-Wmaybe-uninitialized, GCC bug 105593). The same instructions.
inline Lanes8 max(Lanes8 x, Lanes8 y) {
    return Lanes8(_mm512_mask_max_pd(x.v, __mmask8(0xff), x.v, y.v));
}
inline Lanes8 min(Lanes8 x, Lanes8 y) {
    return Lanes8(_mm512_mask_min_pd(x.v, __mmask8(0xff), x.v, y.v));
}
inline Lanes8 abs(Lanes8 x) {
    return Lanes8(_mm512_abs_pd(x.v));
}
/// The lanes of m of x to p (a masked store; `old`, p's content, is not needed).
inline void storeLanes(double* p, Mask8 m, Lanes8 x, Lanes8 /*old*/) {
    _mm512_mask_storeu_pd(p, m.k, x.v);
}
inline void storeLanes(double* p, Mask8 m, Lanes8 x) {
    _mm512_mask_storeu_pd(p, m.k, x.v);
}
inline __m256 toFloat8(const Lanes8* x) {
    return _mm512_mask_cvtpd_ps(_mm256_setzero_ps(), __mmask8(0xff), x->v);
}
inline void fromFloat8(__m256 f, Lanes8* x) {
    *x = Lanes8(_mm512_mask_cvtps_pd(_mm512_setzero_pd(), __mmask8(0xff), f));
}
inline Lanes8 mulAdd(Lanes8 x, Lanes8 y, Lanes8 z) {
    return x * y + z;
}
inline Lanes8 fusedMulAdd(Lanes8 x, Lanes8 y, Lanes8 z) {
    return Lanes8(_mm512_fmadd_pd(x.v, y.v, z.v));
}
#endif

#if TETCAST_AVX512
/// The unit's widest register of doubles: a group's eight lanes in one (AVX-512) or two parts.
using WideLanes = Lanes8;
#elif TETCAST_SIMD_AVX2
using WideLanes = Lanes4;
#endif

}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::detail
