// ZlibInflater (libdeflate or zlib underneath): VTK's zlib blocks and the verdicts on bad ones,
// which the .vtu reader turns into its messages.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include <zlib.h>

#include <tetcast/io/detail/zlib_block.h>

namespace {

using tetcast::detail::InflateStatus;
using tetcast::detail::ZlibInflater;

std::string block(std::size_t n, std::uint32_t seed) {
    std::string raw(n, '\0');
    for (std::size_t i = 0; i < n; ++i) {
        seed = seed * 1664525u + 1013904223u;
        raw[i] = char((seed >> 24) % 7);  // compressible, not trivially
    }
    return raw;
}

std::string compressed(const std::string& raw) {
    uLongf size = compressBound(uLong(raw.size()));
    std::string out(size, '\0');
    EXPECT_EQ(compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                        reinterpret_cast<const Bytef*>(raw.data()), uLong(raw.size()), 5),
              Z_OK);
    out.resize(size);
    return out;
}

TEST(ZlibBlock, InflatesExactly) {
    ZlibInflater z;
    for (std::size_t n : {std::size_t(1), std::size_t(1000), std::size_t(32768)}) {
        const std::string raw = block(n, std::uint32_t(n));
        const std::string c = compressed(raw);
        std::string out(n, 'x');
        EXPECT_EQ(z.inflate(c.data(), c.size(), out.data(), n), InflateStatus::Ok);
        EXPECT_EQ(out, raw);
        // Bytes after the stream's end are ignored, as zlib's uncompress does.
        const std::string padded = c + std::string(16, '\x7f');
        EXPECT_EQ(z.inflate(padded.data(), padded.size(), out.data(), n), InflateStatus::Ok);
        EXPECT_EQ(out, raw);
    }
}

TEST(ZlibBlock, Verdicts) {
    ZlibInflater z;
    const std::string raw = block(32768, 7);
    const std::string c = compressed(raw);
    std::vector<char> out(raw.size() + 100);
    // More data than the header says.
    EXPECT_EQ(z.inflate(c.data(), c.size(), out.data(), raw.size() - 100), InflateStatus::Overflow);
    // Less data than the header says.
    EXPECT_EQ(z.inflate(c.data(), c.size(), out.data(), raw.size() + 100), InflateStatus::Bad);
    // Truncated halfway, a bad checksum, not zlib at all.
    EXPECT_EQ(z.inflate(c.data(), c.size() / 2, out.data(), raw.size()), InflateStatus::Bad);
    std::string bad = c;
    bad[bad.size() - 1] = char(bad[bad.size() - 1] ^ 1);
    EXPECT_EQ(z.inflate(bad.data(), bad.size(), out.data(), raw.size()), InflateStatus::Bad);
    const std::string junk(200, '\x55');
    EXPECT_EQ(z.inflate(junk.data(), junk.size(), out.data(), raw.size()), InflateStatus::Bad);
    EXPECT_EQ(z.inflate(c.data(), 0, out.data(), raw.size()), InflateStatus::Bad);
    // Still good after the failures (the tables are reused).
    std::string again(raw.size(), '\0');
    EXPECT_EQ(z.inflate(c.data(), c.size(), again.data(), raw.size()), InflateStatus::Ok);
    EXPECT_EQ(again, raw);
}

}  // namespace
