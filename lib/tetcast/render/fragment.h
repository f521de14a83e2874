#pragma once
/// @file fragment.h
/// @brief Fragment: one run of a ray inside a part of a grid, for sort-last compositing.
///
/// A renderer given only some pieces of a grid (Renderer::renderFragments) gives, per pixel,
/// one fragment for each run of the ray inside them: from where it enters them to where it
/// leaves, its own colour (premultiplied, composited front to back from transparent) and
/// transmittance. Runs of one ray in disjoint pieces are disjoint in depth, so compositing
/// every piece's fragments in depth order is the image of the whole grid, up to rounding:
/// C = C1 + T1 C2 + T1 T2 C3 + ..., T = T1 T2 T3 ...
#include <cstdint>
#include <vector>

namespace tetcast {

struct Fragment {
    std::uint32_t pixel;   ///< row-major index, row 0 at the top
    float r, g, b;         ///< premultiplied colour of the run alone
    double tIn, tOut;      ///< view-axis ray parameter where the run enters and leaves
    double transmittance;  ///< of the run alone
};
static_assert(sizeof(Fragment) == 40, "Fragment layout: 40 bytes on the wire");

/// Composites the fragments of pixels [firstPixel, firstPixel + numPixels) into `rgba`
/// (4 floats a pixel, premultiplied, alpha = 1 - transmittance; pixels without fragments are
/// transparent black). Sorts `fragments` by (pixel, tIn, tOut), stably, so equal keys keep
/// their order (the caller's: source rank, then the source's order): deterministic.
/// Returns the number of pixels whose result is not finite.
/// @throws ValueError if a fragment's pixel is outside the range.
std::uint64_t compositeFragments(std::vector<Fragment>& fragments, std::uint64_t firstPixel,
                                 std::uint64_t numPixels, float* rgba);

}  // namespace tetcast
