#pragma once
/// @file tetgen_separator.h
/// @brief The line that splits a TetGen harness input into its .node and .ele texts (shared
/// by the harness and the seed writer).
#include <string_view>

namespace tetcast::fuzz {

inline constexpr std::string_view kTetGenSeparator = "\n@@ele\n";

}  // namespace tetcast::fuzz
