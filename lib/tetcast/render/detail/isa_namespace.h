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

/// Whether the AVX2 code paths are compiled: in a kernel unit, at every level but a native SSE
/// one (isa_begin.h: the SSE level emulates them); elsewhere, where the compiler targets AVX2.
#if !defined(TETCAST_SIMD_AVX2)
#if defined(__AVX2__)
#define TETCAST_SIMD_AVX2 1
#else
#define TETCAST_SIMD_AVX2 0
#endif
#endif
