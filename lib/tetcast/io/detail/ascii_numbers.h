#pragma once
/// @file ascii_numbers.h
/// @brief Fast parsing of whitespace-separated numbers (std::from_chars, no allocation per
/// value) for the ascii readers.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

#include <tetcast/core/error.h>

namespace tetcast {

namespace detail {
inline bool isSpace(char c) {
    return c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\f' || c == '\v';
}
}  // namespace detail

/// Parses one number of type T (double or int64) at p (no leading whitespace). Integers
/// written as "4.0" or "1e3" are accepted when integral; UInt64 values beyond INT64_MAX
/// clamp. Returns the end of the number, or nullptr if the token is not a number.
template <typename T>
const char* parseNumber(const char* p, const char* end, T& out) {
    if (p < end && *p == '+') ++p;
    const auto r = std::from_chars(p, end, out);
    const bool stopped = r.ptr == end || detail::isSpace(*r.ptr);
    if (r.ec == std::errc() && stopped) return r.ptr;
    if constexpr (std::is_integral_v<T>) {
        if (r.ec == std::errc::result_out_of_range && *p != '-') {
            std::uint64_t u = 0;
            const auto ru = std::from_chars(p, end, u);
            if (ru.ptr == end || detail::isSpace(*ru.ptr)) {
                out = INT64_MAX;
                return ru.ptr;
            }
        }
        double d = 0;
        const auto rd = std::from_chars(p, end, d);
        if (rd.ec == std::errc() && (rd.ptr == end || detail::isSpace(*rd.ptr)) &&
            d == std::floor(d) && std::fabs(d) < 9.0e18) {
            out = T(d);
            return rd.ptr;
        }
    }
    return nullptr;
}

/// Counts whitespace-separated tokens (for error messages).
inline std::size_t countTokens(std::string_view text) {
    std::size_t n = 0;
    bool in = false;
    for (char c : text) {
        const bool s = detail::isSpace(c);
        n += (!s && !in) ? 1 : 0;
        in = !s;
    }
    return n;
}

/// Parses exactly `expected` numbers from `text` into `storage` (as raw T values).
/// @throws IoError "<context>: K values, expected N" or "<context>: bad number 'x'".
template <typename T>
void parseAsciiNumbers(std::string_view text, std::uint64_t expected, const std::string& context,
                       std::string& storage) {
    // Each number takes at least one character and one separator: checked before allocating.
    if (expected > text.size() / 2 + 1)
        fail<IoError>(context, ": ", countTokens(text), " values, expected ", expected);
    storage.resize(std::size_t(expected) * sizeof(T));
    char* out = storage.data();
    const char* p = text.data();
    const char* end = p + text.size();
    for (std::uint64_t i = 0;; ++i) {
        while (p < end && detail::isSpace(*p)) ++p;
        if (p == end) {
            if (i != expected) fail<IoError>(context, ": ", i, " values, expected ", expected);
            return;
        }
        if (i == expected)
            fail<IoError>(context, ": ", countTokens(text), " values, expected ", expected);
        T v{};
        const char* next = parseNumber(p, end, v);
        if (!next) {
            const char* q = p;
            while (q < end && !detail::isSpace(*q) && q - p < 24) ++q;
            fail<IoError>(context, ": bad number '", std::string_view(p, std::size_t(q - p)),
                          "' (value ", i, ")");
        }
        std::memcpy(out + i * sizeof(T), &v, sizeof(T));
        p = next;
    }
}

}  // namespace tetcast
