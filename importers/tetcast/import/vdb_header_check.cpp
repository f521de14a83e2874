#include <tetcast/import/vdb_header_check.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>

namespace tetcast {
namespace {

// The file format versions of OpenVDB's version.h that change the header's layout.
constexpr std::uint32_t kLibraryVersionStored = 211, kGridOffsetsFlag = 212, kGridInstancing = 216,
                        kAsciiUuid = 218, kSelectiveCompression = 220, kPerGridCompression = 222;
// The newest format OpenVDB 10 writes is 224; leave room for a few more.
constexpr std::uint32_t kNewestKnownVersion = 300;

class VdbScanner {
  public:
    VdbScanner(const std::string& path, std::uint64_t size)
        : mPath(path), mSize(size), mIn(path, std::ios::binary) {
        if (!mIn) fail<IoError>(path, ": cannot open: ", std::strerror(errno));
    }
    [[noreturn]] void bad(const std::string& what) const {
        fail<IoError>(mPath, ": not a readable VDB file (", what, " at byte ", mPos, ")");
    }
    std::uint64_t left() const { return mSize - mPos; }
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
        if (pos > mSize) bad("an offset past the end of the file");
        mIn.seekg(std::streamoff(pos));
        mPos = pos;
    }
    std::uint64_t pos() const { return mPos; }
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
    std::ifstream mIn;
    std::uint64_t mPos = 0;
};

}  // namespace

void checkVdbFileLayout(const std::string& path) {
    checkRegularInputFile(path);
    std::uint64_t size = 0;
    {
        std::ifstream in(path, std::ios::binary | std::ios::ate);
        if (!in) fail<IoError>(path, ": cannot open: ", std::strerror(errno));
        size = std::uint64_t(in.tellg());
    }
    VdbScanner s(path, size);
    if (s.value<std::int64_t>("the magic number") != 0x56444220) s.bad("no VDB magic number");
    const std::uint32_t version = s.value<std::uint32_t>("the format version");
    if (version < kLibraryVersionStored || version > kNewestKnownVersion)
        s.bad("format version " + std::to_string(version) + " is not supported");
    s.skip(8, "the library version");
    bool offsets = true;
    if (version >= kGridOffsetsFlag) offsets = s.value<char>("the grid offsets flag") != 0;
    if (version >= kSelectiveCompression && version < kPerGridCompression)
        s.skip(1, "the compression flag");
    s.skip(version >= kAsciiUuid ? 36 : 16, "the UUID");
    s.metaMap("file metadata");
    // A stream without offsets is read front to back by OpenVDB; nothing more to bound here.
    if (!offsets) return;
    const std::int32_t grids = s.value<std::int32_t>("the grid count");
    if (grids < 0 || std::uint64_t(grids) > s.left() / 36)
        s.bad("grid count " + std::to_string(grids) + " does not fit in the file");
    for (std::int32_t g = 0; g < grids; ++g) {
        const std::string grid = "grid " + std::to_string(g);
        s.string(grid + " name");
        s.string(grid + " type");
        if (version >= kGridInstancing) s.string(grid + " instance parent");
        const auto gridPos = s.value<std::int64_t>("a grid offset");
        const auto blockPos = s.value<std::int64_t>("a grid offset");
        const auto endPos = s.value<std::int64_t>("a grid offset");
        const auto here = std::int64_t(s.pos());
        if (!(here <= gridPos && gridPos <= blockPos && blockPos <= endPos &&
              std::uint64_t(endPos) <= size))
            s.bad(grid + ": offsets " + std::to_string(gridPos) + ", " + std::to_string(blockPos) +
                  ", " + std::to_string(endPos) + " are out of order or past the end (" +
                  std::to_string(size) + " bytes)");
        // The grid's own header: compression flags, metadata, the transform's type name.
        s.seek(std::uint64_t(gridPos));
        if (version >= kPerGridCompression) s.skip(4, grid + " compression");
        s.metaMap(grid + " metadata");
        s.string(grid + " transform type");
        if (s.pos() > std::uint64_t(blockPos))
            s.bad(grid + ": its metadata runs past its data offset");
        s.seek(std::uint64_t(endPos));
    }
}

}  // namespace tetcast
