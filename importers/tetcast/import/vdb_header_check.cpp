#include <tetcast/import/vdb_header_check.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/import/vdb_scanner.h>
#include <tetcast/import/vdb_tree_check.h>

namespace tetcast {
namespace {

using detail::VdbScanner;

// The oldest format read: 222 (OpenVDB 3.0, 2014) has per-grid compression and the node
// layout the tree walk knows; the older layouts are refused rather than read unbounded.
constexpr std::uint32_t kOldestVersion = 222;
// The newest format OpenVDB 10 writes is 224; leave room for a few more.
constexpr std::uint32_t kNewestKnownVersion = 300;

/// The bytes of a transform's map after its type name (math/Maps.h, each read()); frustum
/// maps hold a second map. Unknown types are refused (OpenVDB would throw KeyError too).
void skipMap(VdbScanner& s, const std::string& type, const std::string& grid, int depth = 0) {
    constexpr std::uint64_t kVec3d = 24, kMat4d = 128;
    if (type == "AffineMap" || type == "UnitaryMap") {
        s.skip(kMat4d, grid + " transform");
    } else if (type == "ScaleMap" || type == "UniformScaleMap") {
        s.skip(5 * kVec3d, grid + " transform");
    } else if (type == "ScaleTranslateMap" || type == "UniformScaleTranslateMap") {
        s.skip(6 * kVec3d, grid + " transform");
    } else if (type == "TranslationMap") {
        s.skip(kVec3d, grid + " transform");
    } else if (type == "NonlinearFrustumMap" && depth == 0) {
        s.skip(2 * kVec3d + 16, grid + " transform");  // a BBoxd, the taper and the depth
        skipMap(s, s.string(grid + " transform's second map type"), grid, 1);
    } else {
        s.bad(grid + ": unknown transform type '" + type + "'");
    }
}

/// The value size of the grids whose trees tetcast reads (0 for the others).
std::uint32_t scalarValueBytes(const std::string& type) {
    if (type == "Tree_float_5_4_3") return 4;
    if (type == "Tree_double_5_4_3") return 8;
    return 0;
}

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
    if (version < kOldestVersion || version > kNewestKnownVersion)
        s.bad("format version " + std::to_string(version) + " is not supported (" +
              std::to_string(kOldestVersion) + ".." + std::to_string(kNewestKnownVersion) +
              "; re-save older files with a current OpenVDB)");
    s.skip(8, "the library version");
    // Without grid offsets (a file written as a stream) OpenVDB reads every grid front to
    // back; tetcast reads only files written by openvdb::io::File.
    if (s.value<char>("the grid offsets flag") == 0)
        s.bad("no grid offsets (written as a stream); re-save it with openvdb::io::File");
    s.skip(36, "the UUID");
    s.metaMap("file metadata");
    const std::int32_t grids = s.value<std::int32_t>("the grid count");
    if (grids < 0 || std::uint64_t(grids) > s.left() / 36)
        s.bad("grid count " + std::to_string(grids) + " does not fit in the file");
    for (std::int32_t g = 0; g < grids; ++g) {
        std::string grid = "grid " + std::to_string(g);
        const std::string name = s.string(grid + " name");
        grid += " ('" + name.substr(0, 64) + "')";
        std::string type = s.string(grid + " type");
        const bool instance = !s.string(grid + " instance parent").empty();
        const auto gridPos = s.value<std::int64_t>("a grid offset");
        const auto blockPos = s.value<std::int64_t>("a grid offset");
        const auto endPos = s.value<std::int64_t>("a grid offset");
        const auto here = std::int64_t(s.pos());
        if (!(here <= gridPos && gridPos <= blockPos && blockPos <= endPos &&
              std::uint64_t(endPos) <= size))
            s.bad(grid + ": offsets " + std::to_string(gridPos) + ", " + std::to_string(blockPos) +
                  ", " + std::to_string(endPos) + " are out of order or past the end (" +
                  std::to_string(size) + " bytes)");
        // The grid's own header: compression flags, metadata, the transform.
        s.seek(std::uint64_t(gridPos));
        detail::VdbTreeSection tree;
        tree.grid = grid;
        tree.compression = s.value<std::uint32_t>("a grid's compression flags");
        s.metaMap(grid + " metadata");
        skipMap(s, s.string(grid + " transform type"), grid);
        if (s.pos() > std::uint64_t(blockPos))
            s.bad(grid + ": its metadata runs past its data offset");
        // The float and double trees are read by OpenVDB when the grid is: walk them first.
        const std::string half = "_HalfFloat";
        tree.half = type.size() > half.size() &&
                    type.compare(type.size() - half.size(), half.size(), half) == 0;
        if (tree.half) type.resize(type.size() - half.size());
        tree.valueBytes = scalarValueBytes(type);
        tree.dataPos = std::uint64_t(blockPos);
        tree.endPos = std::uint64_t(endPos);
        if (tree.valueBytes != 0 && !instance) detail::checkVdbTree(s, tree);
        s.setLimit(size);
        s.seek(std::uint64_t(endPos));
    }
}

}  // namespace tetcast
