#pragma once
/// @file memory.h
/// @brief Process memory figures for statistics and benchmarks.
#include <cstdint>

namespace tetcast {

/// Peak resident set size of this process so far, in bytes (0 if unknown).
std::uint64_t peakRssBytes();
/// Current resident set size of this process, in bytes (0 if unknown).
std::uint64_t currentRssBytes();

}  // namespace tetcast
