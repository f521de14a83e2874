// Internal: opens a kernel translation unit's ISA region (no include guard: once per unit, after
// every header that is not ISA-specific and before those that are, closed by isa_end.h).
//
// The kernel units (tet_walk.cpp, integrator_kernels.cpp) are compiled once per level with
// TETCAST_ISA_LEVEL = 0 (sse4), 1 (avx2), 2 (avx512) or 3 (native, TETCAST_NATIVE=ON) and
// TETCAST_ISA_NS = isa_sse4, ... The level's instructions are enabled by `#pragma GCC target`
// here, after the standard and library headers: GCC gives a function the target options in
// force where it is defined, so the inline functions and templates of those headers (std::vector,
// std::sort, Vec3d, ...) stay baseline code in every unit, and the linker's choice among their
// copies never puts an AVX instruction on a baseline path. Everything defined after this point
// is in a per-level namespace (TETCAST_ISA_NS) or has internal linkage. The baseline may inline
// into the kernels (its instructions are a subset); tests/install/isa_symbols_test.sh checks the
// archives.
//
// In C++ the pragma does not define __AVX2__, __FMA__, __AVX512F__, ... (GCC lexes the unit ahead
// of its pragmas), so the kernels test TETCAST_SIMD_AVX2, TETCAST_SIMD_FMA and TETCAST_SIMD_AVX512,
// set here per level (isa_namespace.h: from the compiler's macros elsewhere and in a native
// build).
#if !defined(TETCAST_ISA_LEVEL)
#error "isa_begin.h: a kernel unit is compiled with TETCAST_ISA_LEVEL"
#endif
#include <algorithm>
#include <array>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

#include <immintrin.h>

#if TETCAST_ISA_LEVEL == 0
// The SSE level runs the AVX2 code on SSE4.2 registers: SIMDe's AVX2 intrinsics, each the same
// lane-by-lane operation (two 128-bit halves), so the lanes walk takes the same decisions; its
// fused multiply-adds are a multiply and an add (no FMA here), which the lanes integrator's
// rules tolerate (Isa.ForcedLevelsGiveTheSameOrBoundedImages). SIMDe's functions are static
// inline: internal linkage.
#define SIMDE_ENABLE_NATIVE_ALIASES
#include <simde/x86/avx2.h>
#include <simde/x86/fma.h>
#define TETCAST_SIMD_AVX2 1
#define TETCAST_SIMD_FMA 0
#define TETCAST_SIMD_AVX512 0
#elif TETCAST_ISA_LEVEL == 1
#pragma GCC push_options
#pragma GCC target("avx2,fma,bmi,bmi2,lzcnt,popcnt,f16c")
#define TETCAST_SIMD_AVX2 1
#define TETCAST_SIMD_FMA 1
#define TETCAST_SIMD_AVX512 0
#elif TETCAST_ISA_LEVEL == 2
#pragma GCC push_options
// clang-format off
#pragma GCC target("avx512f,avx512vl,avx512dq,avx512bw,avx512cd,avx2,fma,bmi,bmi2,lzcnt,popcnt,f16c")
// clang-format on
#define TETCAST_SIMD_AVX2 1
#define TETCAST_SIMD_FMA 1
#define TETCAST_SIMD_AVX512 1
#endif

#include <tetcast/render/detail/isa_namespace.h>

#define TETCAST_ISA_REGION 1
