#pragma once
/// @file base64.h
/// @brief Base64 as VTK's XML files use it.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace tetcast {

/// Encodes `size` bytes as base64 with '=' padding, appended to `out`.
void base64Append(const void* data, std::size_t size, std::string& out);

/// Decodes base64 text, skipping whitespace. Padding may end any 4-character group, so a
/// concatenation of separately encoded parts (VTK's header, then its data) decodes to the
/// concatenation of the parts. Returns nullopt on a character outside the alphabet or a
/// group cut short; `badPos` then receives the offset of the problem in `text`.
std::optional<std::string> base64Decode(std::string_view text, std::size_t* badPos = nullptr);

}  // namespace tetcast
