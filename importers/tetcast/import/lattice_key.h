#pragma once
/// @file lattice_key.h
/// @brief Internal: integer lattice coordinates packed into one 64-bit key (21 bits an axis),
/// shared by the lattice octree and the bisection mesh.
#include <array>
#include <cstdint>

namespace tetcast::lattice {

constexpr int kAxisBits = 21;
constexpr std::int64_t kAxisLimit = std::int64_t(1) << kAxisBits;
/// Added to coordinates so that keys are non-negative; a multiple of every block and cube size
/// either mesh uses, so parities of the biased coordinates are those of the unbiased ones.
constexpr std::int64_t kBias = std::int64_t(1) << 20;

using Key = std::uint64_t;
using Coord = std::array<std::int64_t, 3>;

/// Coordinates in [0, kAxisLimit) each.
inline Key pack(const Coord& p) {
    return (std::uint64_t(p[0]) << (2 * kAxisBits)) | (std::uint64_t(p[1]) << kAxisBits) |
           std::uint64_t(p[2]);
}

inline Coord unpack(Key k) {
    const std::uint64_t m = std::uint64_t(kAxisLimit - 1);
    return {std::int64_t(k >> (2 * kAxisBits)), std::int64_t((k >> kAxisBits) & m),
            std::int64_t(k & m)};
}

}  // namespace tetcast::lattice
