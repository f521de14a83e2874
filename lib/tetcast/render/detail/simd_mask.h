#pragma once
/// @file simd_mask.h
/// @brief Internal: the lane masks of the SIMD wrapper (Mask4: four double lanes of an AVX2
/// register, Mask8: eight of an AVX-512 register), what its compares give and its selects and
/// masked stores take.
///
/// The kernels are written once over the register type (Lanes4 or Lanes8, simd_lanes.h) and its
/// Mask; a group's eight lanes are then 8 / kWidth parts, lane i of part p being the group's lane
/// kWidth p + i, so a mask's bits() shifted by kWidth p are the group's bits. Not part of the API.
/// ISA-specific: in a kernel unit, included after detail/isa_begin.h, and its code is in the
/// unit's inline namespace TETCAST_ISA_NS.
#include <immintrin.h>

#include <tetcast/render/detail/isa_namespace.h>
#if defined(TETCAST_ISA_LEVEL) && !defined(TETCAST_ISA_REGION)
#error "simd_mask.h: in a kernel unit, include it after detail/isa_begin.h"
#endif

namespace tetcast::detail {
inline namespace TETCAST_ISA_NS {

#if TETCAST_SIMD_AVX2
/// Four lanes, all ones where set (as the AVX2 compares give them and blendv takes them).
struct Mask4 {
    __m256d m;
    Mask4() = default;
    explicit Mask4(__m256d x) : m(x) {}
    /// The lanes of the low four bits.
    static Mask4 fromBits(int bits) {
        const __m256i bit = _mm256_setr_epi64x(1, 2, 4, 8);
        return Mask4(_mm256_castsi256_pd(
            _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_set1_epi64x(bits), bit), bit)));
    }
    /// Lanes 4 part .. 4 part + 3 of eight int32 masks (all ones or zero each).
    static Mask4 fromLanes32(__m256i lanes, int part) {
        return Mask4(_mm256_castsi256_pd(_mm256_cvtepi32_epi64(
            part ? _mm256_extracti128_si256(lanes, 1) : _mm256_castsi256_si128(lanes))));
    }
    int bits() const { return _mm256_movemask_pd(m); }
    bool any() const { return bits() != 0; }
};
inline Mask4 operator&(Mask4 x, Mask4 y) {
    return Mask4(_mm256_and_pd(x.m, y.m));
}
inline Mask4 operator|(Mask4 x, Mask4 y) {
    return Mask4(_mm256_or_pd(x.m, y.m));
}
/// x and not y.
inline Mask4 andNot(Mask4 x, Mask4 y) {
    return Mask4(_mm256_andnot_pd(y.m, x.m));
}
#endif

#if TETCAST_SIMD_AVX512
/// Eight lanes, a bit each (an AVX-512 mask register).
struct Mask8 {
    __mmask8 k;
    Mask8() = default;
    explicit Mask8(__mmask8 x) : k(x) {}
    static Mask8 fromBits(int bits) { return Mask8(__mmask8(bits)); }
    /// The eight int32 masks (all ones or zero each); part is 0.
    static Mask8 fromLanes32(__m256i lanes, int /*part*/) {
        return Mask8(__mmask8(_mm256_movemask_ps(_mm256_castsi256_ps(lanes))));
    }
    int bits() const { return int(k); }
    bool any() const { return k != 0; }
};
inline Mask8 operator&(Mask8 x, Mask8 y) {
    return Mask8(__mmask8(x.k & y.k));
}
inline Mask8 operator|(Mask8 x, Mask8 y) {
    return Mask8(__mmask8(x.k | y.k));
}
inline Mask8 andNot(Mask8 x, Mask8 y) {
    return Mask8(__mmask8(x.k & ~y.k));
}
#endif

}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::detail
