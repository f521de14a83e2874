#pragma once
/// @file exr_seed_size.h
/// @brief The image size of the EXR seeds, which the EXR harness asks isCompleteExr for.

namespace tetcast::fuzz {

inline constexpr int kExrSeedWidth = 7;
inline constexpr int kExrSeedHeight = 5;

}  // namespace tetcast::fuzz
