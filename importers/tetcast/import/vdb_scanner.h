#pragma once
/// @file vdb_scanner.h
/// @brief Bounded reads of a .vdb file for the pre-checks (vdb_header_check.cpp,
/// vdb_tree_check.cpp). Internal to tetcast::vdb; not installed.
///
/// Every read, skip and seek must fit before the scanner's limit: the file's end, or the end
/// of the section being walked (a grid's topology ends at its data offset). A violation is an
/// IoError naming the file, the field and the byte.
#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>

#include <tetcast/core/error.h>

namespace tetcast::detail {

class VdbScanner {
  public:
    VdbScanner(const std::string& path, std::uint64_t size)
        : mPath(path), mSize(size), mLimit(size), mIn(path, std::ios::binary) {
        if (!mIn) fail<IoError>(path, ": cannot open: ", std::strerror(errno));
    }
    [[noreturn]] void bad(const std::string& what) const {
        fail<IoError>(mPath, ": not a readable VDB file (", what, " at byte ", mPos, ")");
    }
    std::uint64_t size() const { return mSize; }
    std::uint64_t pos() const { return mPos; }
    /// Bytes before the limit.
    std::uint64_t left() const { return mLimit - mPos; }
    /// Reads and skips from here on stop at `limit` (<= the file size, >= the position).
    void setLimit(std::uint64_t limit) {
        if (limit > mSize || limit < mPos) bad("a section end outside the file");
        mLimit = limit;
    }
    void read(void* p, std::uint64_t n, const char* what) {
        if (n > left()) bad(std::string("truncated in ") + what);
        mIn.read(static_cast<char*>(p), std::streamsize(n));
        if (!mIn) bad(std::string("cannot read ") + what);
        mPos += n;
    }
    template <typename T>
    T value(const char* what) {
        T v{};
        read(&v, sizeof(T), what);  // VDB files are little-endian, as the machines it runs on
        return v;
    }
    void skip(std::uint64_t n, const std::string& what) {
        if (n > left())
            bad(what + ": " + std::to_string(n) + " bytes, " + std::to_string(left()) + " left");
        seek(mPos + n);
    }
    void seek(std::uint64_t pos) {
        if (pos > mLimit)
            bad(mLimit == mSize ? "an offset past the end of the file"
                                : "an offset past the end of its section (byte " +
                                      std::to_string(mLimit) + ")");
        mIn.seekg(std::streamoff(pos));
        mPos = pos;
    }
    /// A length-prefixed string (uint32 length): its length must fit in the bytes left.
    std::string string(const std::string& what, std::uint64_t maxKeep = 256) {
        const std::uint32_t n = value<std::uint32_t>(what.c_str());
        if (n > left())
            bad(what + " length " + std::to_string(n) + " exceeds the " + std::to_string(left()) +
                " bytes left");
        std::string s(std::size_t(std::min<std::uint64_t>(n, maxKeep)), '\0');
        if (!s.empty()) read(s.data(), s.size(), what.c_str());
        skip(n - s.size(), what);
        return s;
    }
    /// OpenVDB's MetaMap: a count, then name, type name and a sized value per entry.
    void metaMap(const std::string& what) {
        const std::uint32_t count = value<std::uint32_t>(what.c_str());
        // Each entry holds three 4-byte lengths at least.
        if (count > left() / 12)
            bad(what + ": " + std::to_string(count) + " entries, more than the file can hold");
        for (std::uint32_t i = 0; i < count; ++i) {
            string(what + " name");
            string(what + " type name");
            string(what + " value");
        }
    }

  private:
    std::string mPath;
    std::uint64_t mSize;
    std::uint64_t mLimit;
    std::ifstream mIn;
    std::uint64_t mPos = 0;
};

}  // namespace tetcast::detail
