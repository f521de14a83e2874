#pragma once
/// @file hash01.h
/// @brief Deterministic pseudo-random numbers for generated test inputs.
#include <cstdint>

namespace tetcast::test {

/// A number in [0, 1) from `k` (splitmix64): no global state, the same on every platform.
inline double hash01(std::uint64_t k) {
    k += 0x9E3779B97F4A7C15ull;
    k = (k ^ (k >> 30)) * 0xBF58476D1CE4E5B9ull;
    k = (k ^ (k >> 27)) * 0x94D049BB133111EBull;
    k ^= k >> 31;
    return double(k >> 11) * 0x1.0p-53;
}

}  // namespace tetcast::test
