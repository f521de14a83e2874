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
/// Makes the heap keep large freed blocks for the next allocations (glibc: no mmap for large
/// blocks). For a process that builds a mesh in steps, each allocating and freeing arrays of
/// hundreds of megabytes: fresh pages cost a fault and a kernel clear each (on this VM, 30% of
/// a 40M-tet `tetcast render`), reused ones neither. releaseFreedMemory still gives free pages
/// back. Call once, first thing in main.
void reuseFreedMemory();

}  // namespace tetcast
