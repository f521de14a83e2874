#pragma once
/// @file scene_limits.h
/// @brief The ranges a scene's numbers must lie in, so that no value from a file can
/// overflow the frame arithmetic, make the camera degenerate, or ask for more memory than
/// the machine has.
#include <cstdint>
#include <string>

#include <tetcast/render/camera.h>

namespace tetcast {

struct Scene;

/// Frames of one scene (an orbit's count, the length of a camera list).
constexpr int kMaxSceneFrames = 1'000'000;
/// |first_frame|: with kMaxSceneFrames, first + count - 1 stays far from INT_MAX.
constexpr int kMaxFirstFrame = 1'000'000'000;
/// Image width or height in pixels.
constexpr int kMaxImageEdge = 65'536;
/// Largest |coordinate| of a camera's eye and target, and largest ortho_height and orbit
/// radius: beyond it a pixel's footprint swamps double's 53 bits for any mesh of sane size.
constexpr double kMaxSceneCoordinate = 1e12;

/// Checks that a camera can be rendered (finite, eye apart from target, up not along the
/// view, fov in (0, 180), ortho_height in (0, kMaxSceneCoordinate], coordinates within
/// kMaxSceneCoordinate). @throws ValueError "SOURCE: WHERE: problem".
void checkCamera(const Camera& c, const std::string& source, const std::string& where);

/// Bytes one frame of `s` needs for its image and output buffers (the estimate checked
/// against the machine's memory).
std::uint64_t estimateFrameBytes(const Scene& s);

/// Physical memory of the machine in bytes, or the process's address-space limit if lower
/// (0 if unknown).
std::uint64_t physicalMemoryBytes();

/// @throws ValueError naming the scene and the estimate if one frame would need more than
/// `limitBytes` (0: the machine's physical memory).
void checkFrameMemory(const Scene& s, std::uint64_t limitBytes = 0);

}  // namespace tetcast
