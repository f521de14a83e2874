#pragma once
/// @file surface_header_check.h
/// @brief Checks an OFF or PLY file's header, and walks its body, before OpenMesh reads it.
///
/// OpenMesh reserves memory for the counts a header declares and loops on them without
/// looking at the bytes left: a count of `nan`, -1 or 10^12, a missing `end_header` or a
/// truncated body make it allocate gigabytes or never return. This check runs in time and
/// memory bounded by the file: it parses the header, then walks every element the header
/// declares (binary PLY by its property sizes and list counts; ASCII by tokens), so that a
/// file it accepts holds everything its header promises.
#include <string>

namespace tetcast {

/// Checks `bytes`, the whole content of `path`, as a surface of format `ext` ("off" or
/// "ply"; other formats are not checked). @throws IoError naming the file, the field or
/// element, and the problem.
void checkSurfaceHeader(const std::string& path, const std::string& ext, const std::string& bytes);

}  // namespace tetcast
