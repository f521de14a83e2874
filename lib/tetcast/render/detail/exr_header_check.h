#pragma once
/// @file exr_header_check.h
/// @brief The layout of an OpenEXR file's headers, checked before OpenEXR reads them:
/// OpenEXR sizes each attribute's buffer by the length the file declares (a 1 KB file can
/// ask for a 2 GB string), so every length must fit in the bytes the file has left.
#include <string>

namespace tetcast::detail {

/// Walks the magic number, the version field and every attribute (name, type, length) of
/// each header (several for a multi-part file), seeking past the values.
/// @throws IoError naming `path` and the attribute if the file is not an EXR, a name or type
/// is unterminated, or a length is negative or runs past the end of the file.
void checkExrHeaderLayout(const std::string& path);

}  // namespace tetcast::detail
