#include <tetcast/render/detail/exr_header_check.h>

#include <cstdint>
#include <fstream>

#include <tetcast/core/error.h>

namespace tetcast::detail {

namespace {

// Names and type names are at most 255 characters (31 without the long-names flag).
constexpr std::size_t kMaxExrName = 255;
constexpr std::uint32_t kExrMagic = 20000630;
constexpr std::uint32_t kMultipartFlag = 0x1000;

std::uint32_t readU32(std::istream& in) {
    unsigned char b[4] = {0, 0, 0, 0};
    in.read(reinterpret_cast<char*>(b), 4);
    return std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 |
           std::uint32_t(b[3]) << 24;
}

// A NUL-terminated string of at most kMaxExrName characters; false at end of file.
bool readName(std::istream& in, std::string& out) {
    out.clear();
    for (;;) {
        const int c = in.get();
        if (c == std::char_traits<char>::eof()) return false;
        if (c == 0) return true;
        if (out.size() == kMaxExrName) return false;
        out.push_back(char(c));
    }
}

}  // namespace

void checkExrHeaderLayout(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail<IoError>(path, ": cannot open");
    in.seekg(0, std::ios::end);
    const std::int64_t size = std::int64_t(in.tellg());
    in.seekg(0);
    if (size < 8 || readU32(in) != kExrMagic) fail<IoError>(path, ": not an OpenEXR file");
    const bool multipart = (readU32(in) & kMultipartFlag) != 0;
    std::string name, type;
    for (int part = 0;; ++part) {
        int attributes = 0;
        for (;;) {
            if (!readName(in, name))
                fail<IoError>(path, ": EXR header ", part,
                              ": truncated or overlong attribute name");
            if (name.empty()) break;  // the end of this header
            if (!readName(in, type))
                fail<IoError>(path, ": EXR attribute '", name,
                              "': truncated or overlong type name");
            const std::int64_t length = std::int32_t(readU32(in));
            const std::int64_t left = size - std::int64_t(in.tellg());
            if (!in || length < 0 || length > left)
                fail<IoError>(path, ": EXR attribute '", name, "' (", type, ") declares ", length,
                              " bytes, more than the ", left < 0 ? 0 : left, " left");
            in.seekg(length, std::ios::cur);
            ++attributes;
        }
        // A multi-part file's header list ends with an empty header.
        if (!multipart || attributes == 0) return;
    }
}

}  // namespace tetcast::detail
