#pragma once
/// @file isa_namespace.h
/// @brief Internal: TETCAST_ISA_NS, the inline namespace that keeps a kernel translation unit's
/// inline functions and templates apart from every other unit's.
///
/// A header whose inline code depends on the instruction set (simd_lanes.h, segment_weights.h)
/// puts it in `inline namespace TETCAST_ISA_NS`: a kernel unit compiled for AVX2 (isa_begin.h)
/// then defines detail::isa_avx2::glWeights, a baseline unit detail::isa_base::glWeights, and
/// the linker cannot merge the two (an AVX2 body on the baseline path would be SIGILL).
#ifndef TETCAST_ISA_NS
#define TETCAST_ISA_NS isa_base
#endif

/// Which SIMD code paths are compiled: in a kernel unit, its level's (isa_begin.h: the SSE level
/// emulates AVX2, without FMA); elsewhere and in a native build, what the compiler targets.
/// TETCAST_SIMD_AVX512: AVX-512F and VL (the masked 256-bit stores need VL).
#if !defined(TETCAST_SIMD_AVX2)
#if defined(__AVX2__)
#define TETCAST_SIMD_AVX2 1
#else
#define TETCAST_SIMD_AVX2 0
#endif
#endif
#if !defined(TETCAST_SIMD_FMA)
#if defined(__FMA__)
#define TETCAST_SIMD_FMA 1
#else
#define TETCAST_SIMD_FMA 0
#endif
#endif
#if !defined(TETCAST_SIMD_AVX512)
#if defined(__AVX512F__) && defined(__AVX512VL__)
#define TETCAST_SIMD_AVX512 1
#else
#define TETCAST_SIMD_AVX512 0
#endif
#endif
