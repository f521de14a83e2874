#pragma once
/// @file strict_json.h
/// @brief JSON parsing for input files that refuses what nlohmann::json accepts silently:
/// duplicate keys (the last would win), numbers outside double's range, and integers
/// that do not fit the int they are read into.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace tetcast {

/// Parses `text`; every error is a ValueError whose message starts with `source`.
/// @throws ValueError on malformed JSON or a duplicate key (named with its object path).
nlohmann::json parseStrictJson(const std::string& text, const std::string& source);

/// The value of an integer JSON number if it lies in [lo, hi]; @throws ValueError naming
/// `source` and `what` otherwise (also for non-integers, and for integers beyond 64 bits,
/// which nlohmann stores as doubles).
std::int64_t strictJsonInteger(const nlohmann::json& v, std::int64_t lo, std::int64_t hi,
                               const std::string& source, const std::string& what);

}  // namespace tetcast
