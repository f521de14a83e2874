#include <tetcast/io/base64.h>

#include <array>
#include <cstdint>

namespace tetcast {

namespace {
constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// 0..63 for alphabet characters, 64 for '=', 65 for whitespace, 255 for anything else.
constexpr std::array<std::uint8_t, 256> makeDecodeTable() {
    std::array<std::uint8_t, 256> t{};
    for (auto& v : t) v = 255;
    for (int i = 0; i < 64; ++i) t[std::uint8_t(kAlphabet[i])] = std::uint8_t(i);
    t[std::uint8_t('=')] = 64;
    for (char c : {' ', '\n', '\r', '\t', '\f', '\v'}) t[std::uint8_t(c)] = 65;
    return t;
}
constexpr auto kDecode = makeDecodeTable();
}  // namespace

void base64Append(const void* data, std::size_t size, std::string& out) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    const std::size_t start = out.size();
    out.resize(start + (size + 2) / 3 * 4);
    char* o = out.data() + start;
    std::size_t i = 0;
    for (; i + 3 <= size; i += 3) {
        const std::uint32_t v =
            (std::uint32_t(p[i]) << 16) | (std::uint32_t(p[i + 1]) << 8) | p[i + 2];
        *o++ = kAlphabet[(v >> 18) & 63];
        *o++ = kAlphabet[(v >> 12) & 63];
        *o++ = kAlphabet[(v >> 6) & 63];
        *o++ = kAlphabet[v & 63];
    }
    if (i < size) {
        const bool two = i + 1 < size;
        const std::uint32_t v =
            (std::uint32_t(p[i]) << 16) | (two ? std::uint32_t(p[i + 1]) << 8 : 0);
        *o++ = kAlphabet[(v >> 18) & 63];
        *o++ = kAlphabet[(v >> 12) & 63];
        *o++ = two ? kAlphabet[(v >> 6) & 63] : '=';
        *o++ = '=';
    }
}

std::optional<std::string> base64Decode(std::string_view text, std::size_t* badPos) {
    std::string out;
    out.reserve(text.size() / 4 * 3 + 3);
    std::uint8_t quad[4];
    std::size_t quadStart = 0;
    int n = 0;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const std::uint8_t v = kDecode[std::uint8_t(text[i])];
        if (v == 65) continue;
        if (v == 255 || (v == 64 && n < 2)) {
            if (badPos) *badPos = i;
            return std::nullopt;
        }
        if (n == 0) quadStart = i;
        quad[n++] = v;
        if (n < 4) continue;
        n = 0;
        // A group is "xx==", "xxx=" or "xxxx"; '=' may not be followed by data in its group.
        if (quad[2] == 64 && quad[3] != 64) {
            if (badPos) *badPos = quadStart;
            return std::nullopt;
        }
        const std::uint32_t w = (std::uint32_t(quad[0]) << 18) | (std::uint32_t(quad[1]) << 12) |
                                (std::uint32_t(quad[2] & 63) << 6) | std::uint32_t(quad[3] & 63);
        out.push_back(char((w >> 16) & 0xff));
        if (quad[2] != 64) out.push_back(char((w >> 8) & 0xff));
        if (quad[3] != 64) out.push_back(char(w & 0xff));
    }
    if (n != 0) {
        if (badPos) *badPos = quadStart;
        return std::nullopt;
    }
    return out;
}

}  // namespace tetcast
