#pragma once
/// @file simd_transpose.h
/// @brief Internal: the 4x4 transpose of doubles that turns per-ray rows into per-channel lanes.
///
/// Shared by the integrator (accumulators, cursor samples, intervals) and the lanes walk
/// (vertex records). Not part of the API.
#include <immintrin.h>

#include <tetcast/render/detail/isa_namespace.h>
#if defined(TETCAST_ISA_LEVEL) && !defined(TETCAST_ISA_REGION)
#error "simd_transpose.h: in a kernel unit, include it after detail/isa_begin.h"
#endif

#if TETCAST_SIMD_AVX2
namespace tetcast::simd {
inline namespace TETCAST_ISA_NS {

/// Rows a, b, c, d of four doubles become columns (and back: the transpose is its own inverse).
inline void transpose4(__m256d& a, __m256d& b, __m256d& c, __m256d& d) {
    const __m256d t0 = _mm256_unpacklo_pd(a, b), t1 = _mm256_unpackhi_pd(a, b);
    const __m256d t2 = _mm256_unpacklo_pd(c, d), t3 = _mm256_unpackhi_pd(c, d);
    a = _mm256_permute2f128_pd(t0, t2, 0x20);
    b = _mm256_permute2f128_pd(t1, t3, 0x20);
    c = _mm256_permute2f128_pd(t0, t2, 0x31);
    d = _mm256_permute2f128_pd(t1, t3, 0x31);
}

}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::simd
#endif
