#pragma once
/// @file memory.h
/// @brief Process memory figures for statistics and benchmarks.
#include <cstdint>

namespace tetcast {

/// Peak resident set size of this process so far, in bytes (0 if unknown).
std::uint64_t peakRssBytes();
/// Current resident set size of this process, in bytes (0 if unknown).
std::uint64_t currentRssBytes();
/// Gives the heap's free memory back to the system (glibc's malloc_trim; a no-op elsewhere).
/// For the end of a build that freed large temporaries: glibc keeps freed blocks below its
/// (adaptive, up to 32 MiB) mmap threshold, and a renderer's mesh preparation frees several.
void releaseFreedMemory();

}  // namespace tetcast
