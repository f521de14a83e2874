#pragma once
/// @file exr_io.h
/// @brief Float OpenEXR output (atomic) and input, and a tone-mapped PNG preview.
#include <map>
#include <string>

#include <tetcast/render/image.h>

namespace tetcast {

/// Writes R, G, B, A and the extra channels as FLOAT, ZIP compressed, with the given string
/// attributes in the header. The file appears complete or not at all.
/// @throws IoError naming the file.
void writeExr(const std::string& path, const Image& image,
              const std::map<std::string, std::string>& attributes = {});

/// Reads an EXR written by writeExr (or any float/half RGBA EXR).
/// @throws IoError naming the file.
Image readExr(const std::string& path, std::map<std::string, std::string>* attributes = nullptr);

/// True if `path` is a complete, readable EXR (used by --resume).
bool isCompleteExr(const std::string& path);
/// True if `path` is a complete, readable EXR of `width` x `height` pixels; the header's
/// data window is checked before any pixel buffer is allocated.
bool isCompleteExr(const std::string& path, int width, int height);

/// Writes an 8-bit sRGB PNG of the image composited over black, after scaling by `exposure`.
/// @throws IoError naming the file.
void writePngPreview(const std::string& path, const Image& image, double exposure = 1.0);

}  // namespace tetcast
