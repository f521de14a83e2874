#pragma once
/// @file simd_lanes32.h
/// @brief Internal: the SIMD wrapper's rows of eight int32 lanes (one __m256i at every level):
/// storing or incrementing the lanes that a group's bit mask selects.
///
/// Not part of the API. ISA-specific: in a kernel unit, included after detail/isa_begin.h, and
/// its code is in the unit's inline namespace TETCAST_ISA_NS.
#include <cstdint>

#include <immintrin.h>

#include <tetcast/render/detail/isa_namespace.h>
#if defined(TETCAST_ISA_LEVEL) && !defined(TETCAST_ISA_REGION)
#error "simd_lanes32.h: in a kernel unit, include it after detail/isa_begin.h"
#endif

namespace tetcast::detail {
inline namespace TETCAST_ISA_NS {

#if TETCAST_SIMD_AVX2
/// Lanes i of x with bit i of `bits` set to p[i] (p: the caller's own eight int32): a masked
/// store at AVX-512; below, p's row loaded, blended and stored (vpmaskmovd stores are slow on
/// AMD).
inline void storeLanes32(std::int32_t* p, int bits, __m256i x) {
#if TETCAST_SIMD_AVX512
    _mm256_mask_storeu_epi32(p, __mmask8(bits), x);
#else
    const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    const __m256i m = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(bits), bit), bit);
    __m256i* row = reinterpret_cast<__m256i*>(p);
    _mm256_storeu_si256(row, _mm256_blendv_epi8(_mm256_loadu_si256(row), x, m));
#endif
}

/// p[i] + 1 to p[i] for the lanes i of `bits` (the other lanes keep theirs).
inline void incrementLanes32(std::int32_t* p, int bits) {
    __m256i* row = reinterpret_cast<__m256i*>(p);
#if TETCAST_SIMD_AVX512
    _mm256_mask_storeu_epi32(p, __mmask8(bits),
                             _mm256_add_epi32(_mm256_loadu_si256(row), _mm256_set1_epi32(1)));
#else
    const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    const __m256i m = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(bits), bit), bit);
    _mm256_storeu_si256(row, _mm256_sub_epi32(_mm256_loadu_si256(row), m));  // m: -1 or 0
#endif
}
#endif

}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::detail
