#pragma once
/// @file image_diff.h
/// @brief The largest difference of two images' RGBA values, for the tests that compare the
/// tool's EXR outputs (infinite when the sizes differ).
#include <algorithm>
#include <cmath>

#include <tetcast/render/image.h>

namespace tetcast::test {

inline double maxRgbaDifference(const Image& a, const Image& b) {
    if (a.rgba.size() != b.rgba.size()) return INFINITY;
    double worst = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i)
        worst = std::max(worst, std::fabs(double(a.rgba[i]) - double(b.rgba[i])));
    return worst;
}

}  // namespace tetcast::test
