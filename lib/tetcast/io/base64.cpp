#include <tetcast/io/detail/base64.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include <tetcast/core/parallel.h>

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

namespace {

std::optional<std::string> decodeSerial(std::string_view text, std::size_t* badPos) {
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

// Text per chunk of the parallel decode.
constexpr std::size_t kChunk = std::size_t(1) << 20;

// A padded group: its index among all groups and the bytes it holds (1 or 2).
struct PaddedGroup {
    std::size_t group;
    int bytes;
};

// Decodes in parallel chunks: a first pass counts each chunk's characters and finds its '='
// and bad characters; a group belongs to the chunk it starts in, and its output position is
// 3 per group before it less what the padded groups before it lack. Anything unusual (a bad
// character, misplaced padding, a cut group) goes to the serial decoder, for its message.
std::optional<std::string> decodeParallel(std::string_view text, std::size_t* badPos) {
    const std::size_t nc = (text.size() + kChunk - 1) / kChunk;
    struct ChunkInfo {
        std::size_t chars = 0;                                  // alphabet and '=' characters
        bool bad = false;                                       // a character outside the alphabet
        std::vector<std::pair<std::size_t, std::size_t>> pads;  // (index in chunk, offset)
    };
    std::vector<ChunkInfo> info(nc);
    parallelFor(0, std::int64_t(nc), 1, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t c = b; c < e; ++c) {
            ChunkInfo& ci = info[std::size_t(c)];
            const std::size_t i0 = std::size_t(c) * kChunk, i1 = std::min(text.size(), i0 + kChunk);
            std::size_t chars = 0;
            for (std::size_t i = i0; i < i1; ++i) {
                const std::uint8_t v = kDecode[std::uint8_t(text[i])];
                if (v < 64) {
                    ++chars;
                } else if (v == 64) {
                    ci.pads.emplace_back(chars++, i);
                } else if (v == 255) {
                    ci.bad = true;
                    break;
                }
            }
            ci.chars = chars;
        }
    });
    std::vector<std::size_t> first(nc + 1, 0);  // global index of each chunk's first character
    std::vector<PaddedGroup> padded;
    for (std::size_t c = 0; c < nc; ++c) {
        if (info[c].bad) return decodeSerial(text, badPos);
        for (const auto& [k, pos] : info[c].pads) {
            const std::size_t g = first[c] + k;
            // '=' only in the last two places of a group, and "x=" then "=".
            if (g % 4 < 2) return decodeSerial(text, badPos);
            if (g % 4 == 2) {
                padded.push_back({g / 4, 1});
            } else if (padded.empty() || padded.back().group != g / 4) {
                padded.push_back({g / 4, 2});
            }
        }
        first[c + 1] = first[c] + info[c].chars;
    }
    const std::size_t total = first[nc];
    if (total % 4 != 0) return decodeSerial(text, badPos);
    // A group with '=' third must have '=' fourth: its byte count stays 1 only then.
    for (std::size_t c = 0; c < nc; ++c)
        for (const auto& [k, pos] : info[c].pads) {
            const std::size_t g = first[c] + k;
            if (g % 4 == 2) {
                bool fourth = false;
                for (std::size_t c2 = c; c2 < nc && !fourth; ++c2)
                    for (const auto& pk : info[c2].pads)
                        if (first[c2] + pk.first == g + 1) fourth = true;
                if (!fourth) return decodeSerial(text, badPos);
            }
        }
    std::vector<std::size_t> lostBefore(padded.size() + 1, 0);
    for (std::size_t i = 0; i < padded.size(); ++i)
        lostBefore[i + 1] = lostBefore[i] + std::size_t(3 - padded[i].bytes);
    const std::size_t groups = total / 4;
    std::string out(groups * 3 - lostBefore.back(), '\0');
    parallelFor(0, std::int64_t(nc), 1, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t c = b; c < e; ++c) {
            // The first group starting in this chunk, and the number that do.
            const std::size_t g0 = (first[std::size_t(c)] + 3) / 4;
            const std::size_t g1 = (first[std::size_t(c) + 1] + 3) / 4;
            if (g1 <= g0) continue;
            std::size_t skip = g0 * 4 - first[std::size_t(c)];
            std::size_t i = std::size_t(c) * kChunk;
            auto next = [&]() {
                for (;;) {
                    const std::uint8_t v = kDecode[std::uint8_t(text[i++])];
                    if (v != 65) return v;
                }
            };
            while (skip-- > 0) next();
            std::size_t p = std::size_t(
                std::lower_bound(padded.begin(), padded.end(), g0,
                                 [](const PaddedGroup& x, std::size_t g) { return x.group < g; }) -
                padded.begin());
            char* o = out.data() + g0 * 3 - lostBefore[p];
            for (std::size_t g = g0; g < g1; ++g) {
                const std::uint32_t q0 = next(), q1 = next(), q2 = next(), q3 = next();
                const std::uint32_t w = (q0 << 18) | (q1 << 12) | ((q2 & 63) << 6) | (q3 & 63);
                *o++ = char((w >> 16) & 0xff);
                if (q2 != 64) *o++ = char((w >> 8) & 0xff);
                if (q3 != 64) *o++ = char(w & 0xff);
            }
        }
    });
    return out;
}

}  // namespace

std::optional<std::string> base64Decode(std::string_view text, std::size_t* badPos) {
    if (text.size() < 2 * kChunk) return decodeSerial(text, badPos);
    return decodeParallel(text, badPos);
}

}  // namespace tetcast
