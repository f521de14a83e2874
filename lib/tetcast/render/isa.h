#pragma once
/// @file isa.h
/// @brief The instruction-set level the render kernels run at, chosen once per process.
///
/// The library is compiled for baseline x86-64-v2; the hot kernels (the lanes walk, the batch
/// and lanes integrators) are compiled once per level and one set is chosen at run time: the
/// best the CPU has, or the one the environment variable TETCAST_ISA (sse4, avx2, avx512) or
/// forceIsa names. A build configured with TETCAST_NATIVE=ON has only the build machine's level.
#include <string>

namespace tetcast {

enum class IsaLevel {
    Sse4,    ///< SSE4.2 (x86-64-v2): the lanes walk takes group's step
    Avx2,    ///< AVX2 and FMA: four lanes a register
    Avx512,  ///< AVX-512F, CD, BW, DQ and VL (Skylake-SP and later): eight lanes a register
};

/// "sse4", "avx2", "avx512".
const char* isaName(IsaLevel level);
/// Parses isaName's names. @throws ValueError naming the text and the choices.
IsaLevel parseIsa(const std::string& text);
/// Whether this CPU can run `level` and this build has its kernels.
bool isaSupported(IsaLevel level);
/// The best supported level.
IsaLevel bestIsa();
/// The level the kernels run at. On the first call: TETCAST_ISA if set, else bestIsa().
/// @throws ValueError if TETCAST_ISA names no level or one isaSupported denies.
IsaLevel activeIsa();
/// Runs the kernels at `level` from now on (renders already started keep theirs).
/// @throws ValueError if !isaSupported(level), naming what the CPU or the build lacks.
void forceIsa(IsaLevel level);
/// Whether the library was built with TETCAST_NATIVE=ON (one level: the build machine's).
bool isaNativeBuild();

}  // namespace tetcast
