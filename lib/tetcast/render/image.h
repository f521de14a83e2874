#pragma once
/// @file image.h
/// @brief A float RGBA image (premultiplied) with optional extra channels.
#include <map>
#include <string>
#include <vector>

namespace tetcast {

struct Image {
    int width = 0, height = 0;
    /// Interleaved R, G, B, A per pixel, row 0 at the top.
    std::vector<float> rgba;
    /// Extra single-float channels by name (e.g. "Z", "crossings"), width*height each.
    std::map<std::string, std::vector<float>> extra;

    Image() = default;
    Image(int w, int h) : width(w), height(h), rgba(std::size_t(w) * std::size_t(h) * 4, 0.f) {}
    float* pixel(int i, int j) {
        return &rgba[(std::size_t(j) * std::size_t(width) + std::size_t(i)) * 4];
    }
    const float* pixel(int i, int j) const {
        return &rgba[(std::size_t(j) * std::size_t(width) + std::size_t(i)) * 4];
    }
};

}  // namespace tetcast
