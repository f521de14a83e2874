#pragma once
/// @file surface_header_check.h
/// @brief Checks an OFF or PLY file's header, and walks its body, before OpenMesh reads it.
///
/// OpenMesh reserves memory for the counts a header declares and loops on them without
/// looking at the bytes left: a count of `nan`, -1 or 10^12, a missing `end_header` or a
/// truncated body make it allocate gigabytes or never return. This check runs in time and
/// memory bounded by the file: it parses the header, then walks every element the header
/// declares (binary PLY by its property sizes and list counts; ASCII by tokens), so that a
/// file it accepts holds everything its header promises. OBJ has no header: its face lines
/// are checked (OpenMesh aborts on a corner it cannot parse).
#include <string>

namespace tetcast {

/// Checks `bytes`, the whole content of `path`, as a surface of format `ext` ("off", "ply"
/// or "obj"; other formats are not checked). @throws IoError naming the file, the field or
/// element, and the problem.
void checkSurfaceHeader(const std::string& path, const std::string& ext, const std::string& bytes);

/// Checks `bytes` as an OFF file (as checkSurfaceHeader) and returns what OpenMesh is given
/// to read: "OFF", the counts, each vertex's three coordinates and each face's corners, one a
/// line, exactly as the check read them. OpenMesh 9's own OFF parsing differs from the format
/// (comments, colours and normals shift its reading: uninitialised counts, gigabyte reserves,
/// found by fuzz/fuzz_off.cpp); colours and normals are not used by mesh2tet.
std::string checkedOffText(const std::string& path, const std::string& bytes);

}  // namespace tetcast
