#include <tetcast/io/vtu_io.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cstring>
#include <functional>
#include <vector>

#include <zlib.h>
#include <pugixml.hpp>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/io/ascii_numbers.h>
#include <tetcast/io/base64.h>
#include <tetcast/io/vtk_types.h>
#include <tetcast/tet/mesh_ops.h>

#include "array_convert.h"
#include "file_bytes.h"

namespace tetcast {

static_assert(sizeof(Vec3d) == 3 * sizeof(double), "points are read as a flat double array");
static_assert(sizeof(Tet) == 4 * sizeof(Index), "tets are read as a flat id array");

namespace {

// zlib cannot expand data by more than about 1032:1, which bounds what a compressed array of
// a given size can claim to hold.
constexpr std::uint64_t kZlibMaxRatio = 1032;
// VTK's default compression block (vtkDataCompressor, vtkXMLWriter::BlockSize).
constexpr std::size_t kZlibBlockSize = 32768;

enum class ArrayFormat { Ascii, Binary, Appended };

/// One <DataArray> element as declared.
struct ArrayInfo {
    pugi::xml_node node;
    std::string name;
    std::string typeName;
    std::optional<ScalarType> type;  // nullopt for String/Bit arrays
    std::uint64_t components = 1;
    ArrayFormat format = ArrayFormat::Ascii;
    std::uint64_t offset = 0;
};

/// The values of one array: `count` values of `type` at `data()`, byte-swapped if `swap`:
/// a view into the file, or bytes owned by `storage` (from `offset`; no pointer into a
/// string that may move).
struct ArrayBytes {
    const char* view = nullptr;
    std::size_t offset = 0;
    std::size_t count = 0;
    ScalarType type = ScalarType::Float64;
    bool swap = false;
    std::string storage;
    bool consumed = false;  ///< the values went to a sink instead
    const char* data() const { return view ? view : storage.data() + offset; }
};

std::optional<std::uint64_t> parseUnsigned(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\n'))
        s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\n'))
        s.remove_suffix(1);
    std::uint64_t v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) return std::nullopt;
    return v;
}

class VtuReader {
  public:
    VtuReader(detail::FileBytes bytes, std::string name)
        : mBytes(std::move(bytes)), mName(std::move(name)) {}

    TetMesh read() {
        parseXml();
        const pugi::xml_node root = mDoc.child("VTKFile");
        if (!root) error("not a VTK XML file (no <VTKFile> element)");
        const std::string type = root.attribute("type").value();
        if (type != "UnstructuredGrid")
            error("VTKFile type '", type, "' is not supported (only UnstructuredGrid)");
        parseFileAttributes(root);
        const pugi::xml_node grid = root.child("UnstructuredGrid");
        if (!grid) error("no <UnstructuredGrid> element");
        collectAppendedOffsets(grid);

        std::vector<pugi::xml_node> pieces;
        for (pugi::xml_node p : grid.children("Piece")) pieces.push_back(p);
        if (pieces.empty()) error("no <Piece> in <UnstructuredGrid>");
        TetMesh mesh = readPiece(pieces[0], pieces.size() > 1 ? "piece 0: " : "");
        for (std::size_t i = 1; i < pieces.size(); ++i) {
            const std::string label = "piece " + std::to_string(i) + ": ";
            TetMesh next = readPiece(pieces[i], label);
            if (mesh.points.size() + next.points.size() > std::size_t(kMaxElements) ||
                mesh.tets.size() + next.tets.size() > std::size_t(kMaxElements))
                error(label, "more elements in total than a 32-bit index can address");
            appendMesh(mesh, next);
        }
        return mesh;
    }

  private:
    template <typename... Args>
    [[noreturn]] void error(Args&&... args) const {
        fail<IoError>(mName, ": ", std::forward<Args>(args)...);
    }

    // The XML parser cannot read raw binary, so the appended section is split off first:
    // the XML head is everything before <AppendedData>, closed by </VTKFile>.
    void parseXml() {
        const std::size_t tag = mBytes.find("<AppendedData");
        pugi::xml_parse_result result;
        if (tag == std::string::npos) {
            result = mDoc.load_buffer_inplace(mBytes.data(), mBytes.size());
        } else {
            const std::size_t close = mBytes.find('>', tag);
            if (close == std::string::npos) error("truncated <AppendedData> tag");
            const std::string_view tagText(mBytes.data() + tag, close - tag);
            mAppendedBase64 = tagText.find("encoding=\"base64\"") != std::string_view::npos;
            if (!mAppendedBase64 && tagText.find("encoding=\"raw\"") == std::string_view::npos)
                error("<AppendedData> has an unknown encoding (expected raw or base64)");
            std::size_t underscore = close + 1;
            while (underscore < mBytes.size() && std::strchr(" \t\r\n", mBytes[underscore]) &&
                   mBytes[underscore] != '\0')
                ++underscore;
            if (underscore >= mBytes.size() || mBytes[underscore] != '_')
                error("<AppendedData> does not start with the '_' marker");
            const std::size_t end = mBytes.rfind("</AppendedData>");
            if (end == std::string::npos || end <= underscore)
                error("truncated: no </AppendedData> end tag");
            mAppended = mBytes.data() + underscore + 1;
            mAppendedSize = end - underscore - 1;
            mHead.assign(mBytes.data(), tag);
            mHead += "</VTKFile>";
            result = mDoc.load_buffer_inplace(mHead.data(), mHead.size());
        }
        if (!result) error("XML error: ", result.description(), " at byte ", result.offset);
    }

    void parseFileAttributes(pugi::xml_node root) {
        const std::string order = root.attribute("byte_order").value();
        bool big = false;
        if (order == "BigEndian")
            big = true;
        else if (!order.empty() && order != "LittleEndian")
            error("unknown byte_order '", order, "'");
        mSwap = big != hostIsBigEndian();
        const std::string header = root.attribute("header_type").value();
        if (header.empty() || header == "UInt32")
            mHeaderSize = 4;
        else if (header == "UInt64")
            mHeaderSize = 8;
        else
            error("unknown header_type '", header, "' (expected UInt32 or UInt64)");
        const std::string compressor = root.attribute("compressor").value();
        if (compressor.empty())
            mZlib = false;
        else if (compressor == "vtkZLibDataCompressor")
            mZlib = true;
        else
            error("compressor '", compressor,
                  "' is not supported (only vtkZLibDataCompressor); re-save the file with zlib "
                  "or no compression");
    }

    // The end of an appended base64 array is the start of the next one.
    void collectAppendedOffsets(pugi::xml_node grid) {
        if (!mAppendedBase64) return;
        for (pugi::xpath_node x : grid.select_nodes(".//DataArray[@format='appended']"))
            if (auto v = parseUnsigned(x.node().attribute("offset").value()))
                mAppendedOffsets.push_back(*v);
        std::sort(mAppendedOffsets.begin(), mAppendedOffsets.end());
    }

    ArrayInfo arrayInfo(pugi::xml_node node, const std::string& label) const {
        ArrayInfo a;
        a.node = node;
        a.name = node.attribute("Name").value();
        a.typeName = node.attribute("type").value();
        a.type = scalarTypeFromVtuName(a.typeName);
        if (!a.type && a.typeName != "String" && a.typeName != "Bit")
            error(label, "DataArray '", a.name, "': unknown type '", a.typeName, "'");
        if (pugi::xml_attribute c = node.attribute("NumberOfComponents")) {
            auto v = parseUnsigned(c.value());
            if (!v || *v == 0)
                error(label, "DataArray '", a.name, "': bad NumberOfComponents '", c.value(), "'");
            a.components = *v;
        }
        const std::string format = node.attribute("format").value();
        if (format == "ascii" || format.empty())
            a.format = ArrayFormat::Ascii;
        else if (format == "binary")
            a.format = ArrayFormat::Binary;
        else if (format == "appended")
            a.format = ArrayFormat::Appended;
        else
            error(label, "DataArray '", a.name, "': unknown format '", format, "'");
        if (a.format == ArrayFormat::Appended) {
            if (!mAppended)
                error(label, "DataArray '", a.name,
                      "' is appended but the file has no <AppendedData>");
            auto v = parseUnsigned(node.attribute("offset").value());
            if (!v)
                error(label, "DataArray '", a.name, "': bad offset '",
                      node.attribute("offset").value(), "'");
            if (*v > mAppendedSize)
                error(label, "DataArray '", a.name, "': offset ", *v,
                      " is past the end of the appended data (", mAppendedSize, " bytes)");
            a.offset = *v;
        }
        return a;
    }

    // The text of an element, all of its text children joined (VTK puts <InformationKey>
    // children after the numbers).
    static std::string_view elementText(pugi::xml_node node, std::string& joined) {
        std::string_view first;
        int parts = 0;
        for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
            if (c.type() != pugi::node_pcdata && c.type() != pugi::node_cdata) continue;
            if (parts == 0) first = c.value();
            if (parts == 1) joined.assign(first);
            if (parts >= 1) (joined += ' ') += c.value();
            ++parts;
        }
        return parts > 1 ? std::string_view(joined) : first;
    }

    std::uint64_t headerValue(const char* p) const {
        return mHeaderSize == 4 ? detail::loadScalar<std::uint32_t>(p, mSwap)
                                : detail::loadScalar<std::uint64_t>(p, mSwap);
    }

    /// Receives an array's values piece by piece, possibly concurrently: `count` values of
    /// `type` at `data`, the first of them value number `first` of the array.
    using ValueSink = std::function<void(const char* data, ScalarType type, bool swap,
                                         std::size_t first, std::size_t count)>;

    /// Decodes a binary block at [p, p + avail): VTK's byte-count header then the data, or
    /// the zlib block header then the compressed blocks. The result views `p` when
    /// uncompressed, else owns the decompressed bytes. With a `sink`, compressed blocks of
    /// whole values go to it as they are inflated, each in a small buffer (no copy of the
    /// array is made), and the result is empty with `consumed` set.
    ArrayBytes decodeBlock(const ArrayInfo& a, const char* p, std::size_t avail,
                           std::uint64_t expected, const std::string& label,
                           const ValueSink* sink = nullptr) const {
        const std::size_t typeSize = scalarTypeSize(*a.type);
        const std::uint64_t expectedBytes = expected * typeSize;
        ArrayBytes out;
        out.type = *a.type;
        out.swap = mSwap;
        out.count = std::size_t(expected);
        auto mismatch = [&](std::uint64_t bytes) {
            if (bytes % typeSize != 0)
                error(label, "DataArray '", a.name, "': ", bytes, " bytes, not a whole number of ",
                      a.typeName, " values (expected ", expected, " values)");
            error(label, "DataArray '", a.name, "': ", bytes / typeSize, " values, expected ",
                  expected);
        };
        if (!mZlib) {
            if (avail < mHeaderSize)
                error(label, "DataArray '", a.name, "': truncated (no size header)");
            const std::uint64_t bytes = headerValue(p);
            if (bytes > avail - mHeaderSize)
                error(label, "DataArray '", a.name, "': truncated: its header says ", bytes,
                      " bytes, only ", avail - mHeaderSize, " follow");
            if (bytes != expectedBytes) mismatch(bytes);
            out.view = p + mHeaderSize;
            return out;
        }
        // vtkZLibDataCompressor: [nblocks, blocksize, lastblocksize, csize_0 .. csize_n-1].
        if (avail < 3 * mHeaderSize)
            error(label, "DataArray '", a.name, "': truncated compression header");
        const std::uint64_t nblocks = headerValue(p);
        const std::uint64_t blockSize = headerValue(p + mHeaderSize);
        std::uint64_t lastSize = headerValue(p + 2 * mHeaderSize);
        if (nblocks > (avail - 3 * mHeaderSize) / mHeaderSize)
            error(label, "DataArray '", a.name, "': compression header claims ", nblocks,
                  " blocks, more than the file holds");
        const std::size_t headerBytes = std::size_t(3 + nblocks) * mHeaderSize;
        if (lastSize == 0) lastSize = blockSize;
        if (nblocks > 0 && (blockSize == 0 || lastSize > blockSize))
            error(label, "DataArray '", a.name, "': bad compression header (block size ", blockSize,
                  ", last block ", lastSize, ")");
        // total = (nblocks-1)*blockSize + lastSize, computed without overflow.
        std::uint64_t total = 0;
        if (nblocks > 1 && blockSize > expectedBytes / (nblocks - 1))
            error(label, "DataArray '", a.name, "': compression header says ", nblocks,
                  " blocks of ", blockSize, " bytes, expected ", expected, " values (",
                  expectedBytes, " bytes)");
        if (nblocks > 0) total = (nblocks - 1) * blockSize + lastSize;
        if (total != expectedBytes) mismatch(total);
        std::vector<std::uint64_t> start(std::size_t(nblocks) + 1, headerBytes);
        for (std::size_t i = 0; i < nblocks; ++i) {
            const std::uint64_t c = headerValue(p + (3 + i) * mHeaderSize);
            if (c > avail - start[i])
                error(label, "DataArray '", a.name, "': truncated: compressed block ", i, " of ",
                      nblocks, " needs ", c, " bytes, only ", avail - start[i], " follow");
            start[i + 1] = start[i] + c;
        }
        const std::uint64_t compressed = start[std::size_t(nblocks)] - headerBytes;
        if (expectedBytes > compressed * kZlibMaxRatio + 64 * nblocks)
            error(label, "DataArray '", a.name, "': ", compressed, " compressed bytes cannot hold ",
                  expected, " values");
        const bool streamed = sink && blockSize % typeSize == 0;
        if (!streamed) out.storage.resize(std::size_t(total));
        // Blocks are independent: inflate them in parallel; report the first failure.
        std::vector<int> status(std::size_t(nblocks), Z_OK);
        char* dst = out.storage.data();
        parallelFor(0, std::int64_t(nblocks), 4, [&](std::int64_t b, std::int64_t e) {
            // No block holds more than the array (the header's block size may say more).
            std::vector<char> buffer(streamed ? std::size_t(std::min(blockSize, total)) : 0);
            for (std::int64_t i = b; i < e; ++i) {
                const std::uint64_t want = std::uint64_t(i) + 1 == nblocks ? lastSize : blockSize;
                char* to = streamed ? buffer.data() : dst + std::uint64_t(i) * blockSize;
                uLongf got = uLongf(want);
                const int rc = uncompress(reinterpret_cast<Bytef*>(to), &got,
                                          reinterpret_cast<const Bytef*>(p + start[std::size_t(i)]),
                                          uLong(start[std::size_t(i) + 1] - start[std::size_t(i)]));
                status[std::size_t(i)] = rc == Z_OK && got != want ? Z_DATA_ERROR : rc;
                if (streamed && status[std::size_t(i)] == Z_OK)
                    (*sink)(to, *a.type, mSwap,
                            std::size_t(std::uint64_t(i) * blockSize / typeSize),
                            std::size_t(want / typeSize));
            }
        });
        out.consumed = streamed;
        for (std::size_t i = 0; i < status.size(); ++i)
            if (status[i] != Z_OK)
                error(label, "DataArray '", a.name, "': zlib block ", i, " of ", nblocks,
                      " is corrupt (",
                      status[i] == Z_BUF_ERROR ? "more data than the header says"
                                               : "bad compressed data",
                      ")");
        return out;
    }

    /// The values of an array, which must hold exactly `expected` values.
    ArrayBytes decode(const ArrayInfo& a, std::uint64_t expected, const std::string& label) const {
        if (a.format == ArrayFormat::Ascii) {
            std::string joined;
            const std::string_view text = elementText(a.node, joined);
            ArrayBytes out;
            out.count = std::size_t(expected);
            // Float32 text is parsed as float, so the shortest float digits give the same value.
            out.type = isFloatType(*a.type) ? *a.type : ScalarType::Int64;
            const std::string context = mName + ": " + label + "DataArray '" + a.name + "'";
            if (out.type == ScalarType::Float64)
                parseAsciiNumbers<double>(text, expected, context, out.storage);
            else if (out.type == ScalarType::Float32)
                parseAsciiNumbers<float>(text, expected, context, out.storage);
            else
                parseAsciiNumbers<std::int64_t>(text, expected, context, out.storage);
            return out;
        }
        std::string_view encoded;
        if (a.format == ArrayFormat::Appended) {
            const char* p = mAppended + a.offset;
            const std::size_t avail = mAppendedSize - std::size_t(a.offset);
            if (!mAppendedBase64) return decodeBlock(a, p, avail, expected, label);
            const auto next =
                std::upper_bound(mAppendedOffsets.begin(), mAppendedOffsets.end(), a.offset);
            const std::size_t end = next == mAppendedOffsets.end()
                                        ? mAppendedSize
                                        : std::min<std::size_t>(*next, mAppendedSize);
            encoded = std::string_view(p, end - std::size_t(a.offset));
        } else {
            std::string joined;
            encoded = elementText(a.node, joined);
            if (!joined.empty())
                error(label, "DataArray '", a.name, "': binary data split by other elements");
        }
        std::size_t bad = 0;
        std::optional<std::string> raw = base64Decode(encoded, &bad);
        if (!raw) error(label, "DataArray '", a.name, "': invalid base64 at character ", bad);
        ArrayBytes out = decodeBlock(a, raw->data(), raw->size(), expected, label);
        if (out.view) {
            out.offset = std::size_t(out.view - raw->data());
            out.view = nullptr;
            out.storage = std::move(*raw);
        }
        return out;
    }

    /// The values of an array (exactly `expected` of them), given to `sink` in pieces, in
    /// parallel: appended zlib blocks as they are inflated, anything else decoded first.
    void visitArray(const ArrayInfo& a, std::uint64_t expected, const std::string& label,
                    const ValueSink& sink) const {
        ArrayBytes v;
        if (a.format == ArrayFormat::Appended && !mAppendedBase64 && mZlib) {
            v = decodeBlock(a, mAppended + a.offset, mAppendedSize - std::size_t(a.offset),
                            expected, label, &sink);
            if (v.consumed) return;
        } else {
            v = decode(a, expected, label);
        }
        const std::size_t size = scalarTypeSize(v.type);
        parallelFor(0, std::int64_t(v.count), 1 << 18, [&](std::int64_t b, std::int64_t e) {
            sink(v.data() + std::size_t(b) * size, v.type, v.swap, std::size_t(b),
                 std::size_t(e - b));
        });
    }

    pugi::xml_node findArray(pugi::xml_node parent, const char* name) const {
        for (pugi::xml_node d : parent.children("DataArray"))
            if (std::strcmp(d.attribute("Name").value(), name) == 0) return d;
        return {};
    }

    std::uint64_t countAttribute(pugi::xml_node piece, const char* attr,
                                 const std::string& label) const {
        auto v = parseUnsigned(piece.attribute(attr).value());
        if (!v)
            error(label, "<Piece> has no valid ", attr, " ('", piece.attribute(attr).value(), "')");
        if (*v > std::uint64_t(kMaxElements))
            error(label, attr, " ", *v, " is more than a 32-bit index can address");
        // Every value takes at least one byte even when compressed at the maximum ratio.
        if (*v > std::uint64_t(mBytes.size()) * kZlibMaxRatio + 1024)
            error(label, attr, " ", *v, " is impossible for a file of ", mBytes.size(), " bytes");
        return *v;
    }

    void requireIntegerType(const ArrayInfo& a, const std::string& label) const {
        if (!a.type || isFloatType(*a.type))
            error(label, "DataArray '", a.name, "' has type ", a.typeName,
                  ", expected an integer type");
    }

    TetMesh readPiece(pugi::xml_node piece, const std::string& label) const {
        const std::uint64_t np = countAttribute(piece, "NumberOfPoints", label);
        const std::uint64_t nc = countAttribute(piece, "NumberOfCells", label);
        TetMesh mesh;

        // Points
        const pugi::xml_node pointsArray = piece.child("Points").child("DataArray");
        if (!pointsArray) {
            if (np > 0) error(label, "no <Points> DataArray");
        } else {
            const ArrayInfo a = arrayInfo(pointsArray, label);
            if (!a.type)
                error(label, "Points DataArray has type ", a.typeName, ", expected a number type");
            if (a.components != 3)
                error(label, "Points DataArray has ", a.components, " components, expected 3");
            mesh.points.resize(std::size_t(np));
            double* xyz = reinterpret_cast<double*>(mesh.points.data());
            visitArray(a, np * 3, label,
                       [&](const char* d, ScalarType t, bool swap, std::size_t first,
                           std::size_t n) { convertToDouble(d, t, swap, n, xyz + first); });
        }

        // Cells: every one a VTK_TETRA, so offsets are 4, 8, 12, ...
        const pugi::xml_node cells = piece.child("Cells");
        if (nc > 0) {
            if (!cells) error(label, "no <Cells> element");
            const char* names[3] = {"types", "offsets", "connectivity"};
            ArrayInfo info[3];
            for (int k = 0; k < 3; ++k) {
                const pugi::xml_node node = findArray(cells, names[k]);
                if (!node) error(label, "no '", names[k], "' DataArray in <Cells>");
                info[k] = arrayInfo(node, label);
                requireIntegerType(info[k], label);
            }
            readCellTypes(info[0], nc, label);
            readOffsets(info[1], nc, label);
            mesh.tets.resize(std::size_t(nc));
            Index* ids = reinterpret_cast<Index*>(mesh.tets.data());
            std::atomic<std::size_t> bad{std::size_t(nc * 4)};
            visitArray(
                info[2], nc * 4, label,
                [&](const char* d, ScalarType t, bool swap, std::size_t first, std::size_t n) {
                    const std::size_t i =
                        detail::convertIds(d, t, swap, n, ids + first, std::int64_t(np));
                    if (i < n) detail::atomicMinSize(bad, first + i);
                });
            if (bad.load() < nc * 4) {
                const ArrayBytes conn = decode(info[2], nc * 4, label);
                error(label, "cell ", bad.load() / 4, ": vertex id ", valueAt(conn, bad.load()),
                      " out of range [0, ", np, ")");
            }
        }

        // Fields
        readFields(piece.child("PointData"), FieldAssociation::Point, np, label, mesh);
        readFields(piece.child("CellData"), FieldAssociation::Cell, nc, label, mesh);
        return mesh;
    }

    // The integer value at position i of an array.
    static std::int64_t valueAt(const ArrayBytes& a, std::size_t i) {
        std::int64_t x = 0;
        visitScalars(a.data() + i * scalarTypeSize(a.type), a.type, a.swap, 1,
                     [&](std::size_t, auto v) { x = toInt64(v); });
        return x;
    }

    void readCellTypes(const ArrayInfo& a, std::uint64_t nc, const std::string& label) const {
        const ArrayBytes t = decode(a, nc, label);
        bool bad = false;
        visitScalars(t.data(), t.type, t.swap, t.count,
                     [&](std::size_t, auto v) { bad |= toInt64(v) != kVtkTetra; });
        if (!bad) return;
        visitScalars(t.data(), t.type, t.swap, t.count, [&](std::size_t i, auto v) {
            const std::int64_t type = toInt64(v);
            if (type != kVtkTetra)
                error(label, "cell ", i, " is ", vtkCellTypeName(type), " (type ", type,
                      "): only VTK_TETRA (10) cells are supported");
        });
    }

    void readOffsets(const ArrayInfo& a, std::uint64_t nc, const std::string& label) const {
        const ArrayBytes o = decode(a, nc, label);
        bool bad = false;
        visitScalars(o.data(), o.type, o.swap, o.count, [&](std::size_t i, auto v) {
            bad |= toInt64(v) != std::int64_t(4 * (i + 1));
        });
        if (!bad) return;
        std::int64_t prev = 0;
        visitScalars(o.data(), o.type, o.swap, o.count, [&](std::size_t i, auto v) {
            const std::int64_t x = toInt64(v);
            if (x != std::int64_t(4 * (i + 1)))
                error(label, "cell ", i, ": VTK_TETRA with ", differenceText(x, prev),
                      " vertices (DataArray 'offsets' value ", x, ", expected ", 4 * (i + 1), ")");
            prev = x;
        });
    }

    void readFields(pugi::xml_node data, FieldAssociation association, std::uint64_t count,
                    const std::string& label, TetMesh& mesh) const {
        if (!data) return;
        int k = 0;
        for (pugi::xml_node node : data.children("DataArray")) {
            const ArrayInfo a = arrayInfo(node, label);
            const int index = k++;
            if (!a.type || a.components != 1) continue;
            std::vector<double> values(static_cast<std::size_t>(count));
            visitArray(
                a, count, label,
                [&](const char* d, ScalarType t, bool swap, std::size_t first, std::size_t n) {
                    convertToDouble(d, t, swap, n, values.data() + first);
                });
            mesh.addField(a.name.empty() ? "array" + std::to_string(index) : a.name, association,
                          std::move(values));
        }
    }

    detail::FileBytes mBytes;
    std::string mName;
    std::string mHead;
    pugi::xml_document mDoc;
    bool mSwap = false;
    std::size_t mHeaderSize = 4;
    bool mZlib = false;
    const char* mAppended = nullptr;
    std::size_t mAppendedSize = 0;
    bool mAppendedBase64 = false;
    std::vector<std::uint64_t> mAppendedOffsets;
};

// ---- Writer ----

/// One array to write, as raw host-order bytes.
struct OutArray {
    std::string name;
    ScalarType type;
    int components;
    std::string raw;
};

void appendUInt64(std::string& out, std::uint64_t v) {
    char b[8];
    std::memcpy(b, &v, 8);
    out.append(b, 8);
}

// The binary payload of an array: UInt64 byte count + data, or the zlib block header
// followed by the compressed blocks. `headerEnd` receives where the header stops (inline
// base64 encodes the header and the blocks separately, as VTK does).
std::string binaryPayload(const std::string& raw, bool compress, std::size_t& headerEnd) {
    std::string out;
    if (!compress) {
        appendUInt64(out, raw.size());
        headerEnd = out.size();
        out += raw;
        return out;
    }
    const std::size_t nblocks = (raw.size() + kZlibBlockSize - 1) / kZlibBlockSize;
    std::vector<std::string> blocks(nblocks);
    parallelFor(0, std::int64_t(nblocks), 4, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) {
            const std::size_t off = std::size_t(i) * kZlibBlockSize;
            const std::size_t len = std::min(kZlibBlockSize, raw.size() - off);
            uLongf size = compressBound(uLong(len));
            std::string& blk = blocks[std::size_t(i)];
            blk.resize(size);
            compress2(reinterpret_cast<Bytef*>(blk.data()), &size,
                      reinterpret_cast<const Bytef*>(raw.data() + off), uLong(len), 5);
            blk.resize(size);
        }
    });
    appendUInt64(out, nblocks);
    appendUInt64(out, kZlibBlockSize);
    appendUInt64(out, nblocks == 0 ? 0 : raw.size() - (nblocks - 1) * kZlibBlockSize);
    for (const auto& b : blocks) appendUInt64(out, b.size());
    headerEnd = out.size();
    for (const auto& b : blocks) out += b;
    return out;
}

void appendAsciiValues(const OutArray& a, std::string& out) {
    const std::size_t size = scalarTypeSize(a.type);
    const std::size_t n = a.raw.size() / size;
    char buf[32];
    for (std::size_t i = 0; i < n; ++i) {
        if (i % 6 == 0)
            out += "\n          ";
        else
            out += ' ';
        const char* p = a.raw.data() + i * size;
        std::to_chars_result r{};
        switch (a.type) {
            case ScalarType::Float64:
                r = std::to_chars(buf, buf + 32, detail::loadScalar<double>(p, false));
                break;
            case ScalarType::Float32:
                r = std::to_chars(buf, buf + 32, detail::loadScalar<float>(p, false));
                break;
            case ScalarType::Int64:
                r = std::to_chars(buf, buf + 32, detail::loadScalar<std::int64_t>(p, false));
                break;
            default:
                r = std::to_chars(buf, buf + 32, int(detail::loadScalar<std::uint8_t>(p, false)));
                break;
        }
        out.append(buf, r.ptr);
    }
    out += "\n        ";
}

std::string xmlEscape(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            default:
                out += c;
        }
    }
    return out;
}

}  // namespace

TetMesh readVtuBytes(std::string bytes, const std::string& name) {
    return VtuReader(detail::FileBytes(std::move(bytes)), name).read();
}

TetMesh readVtu(const std::string& path) {
    return VtuReader(detail::FileBytes::open(path), path).read();
}

std::string vtuBytes(const TetMesh& mesh, const MeshWriteOptions& options) {
    const ScalarType fieldType = options.float64Fields ? ScalarType::Float64 : ScalarType::Float32;
    const std::size_t np = mesh.points.size(), nc = mesh.tets.size();
    std::vector<OutArray> pointData, cellData;
    for (const auto& f : mesh.fields) {
        OutArray a{f.name, fieldType, 1, {}};
        appendConverted(f.values.data(), f.values.size(), fieldType, a.raw);
        (f.association == FieldAssociation::Point ? pointData : cellData).push_back(std::move(a));
    }
    OutArray points{"Points", ScalarType::Float64, 3, {}};
    if (np > 0)
        points.raw.assign(reinterpret_cast<const char*>(mesh.points.data()), np * sizeof(Vec3d));
    OutArray conn{"connectivity", ScalarType::Int64, 1, std::string(nc * 4 * 8, '\0')};
    OutArray offsets{"offsets", ScalarType::Int64, 1, std::string(nc * 8, '\0')};
    const Index* ids = reinterpret_cast<const Index*>(mesh.tets.data());
    for (std::size_t i = 0; i < nc * 4; ++i) {
        const std::int64_t v = ids[i];
        std::memcpy(conn.raw.data() + i * 8, &v, 8);
    }
    for (std::size_t i = 0; i < nc; ++i) {
        const std::int64_t v = std::int64_t(4 * (i + 1));
        std::memcpy(offsets.raw.data() + i * 8, &v, 8);
    }
    OutArray types{"types", ScalarType::UInt8, 1, std::string(nc, char(kVtkTetra))};

    const bool binary = options.vtuEncoding != VtuEncoding::Ascii;
    const bool compress = binary && options.compress;
    std::string xml =
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"";
    xml += hostIsBigEndian() ? "BigEndian" : "LittleEndian";
    xml += "\" header_type=\"UInt64\"";
    if (compress) xml += " compressor=\"vtkZLibDataCompressor\"";
    xml += ">\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"" + std::to_string(np) +
           "\" NumberOfCells=\"" + std::to_string(nc) + "\">\n";
    std::string appended;
    auto writeArray = [&](const OutArray& a) {
        xml += "        <DataArray type=\"";
        xml += vtuTypeName(a.type);
        xml += "\" Name=\"" + xmlEscape(a.name) + "\"";
        if (a.components != 1)
            xml += " NumberOfComponents=\"" + std::to_string(a.components) + "\"";
        switch (options.vtuEncoding) {
            case VtuEncoding::Ascii:
                xml += " format=\"ascii\">";
                appendAsciiValues(a, xml);
                xml += "</DataArray>\n";
                break;
            case VtuEncoding::Binary: {
                xml += " format=\"binary\">\n          ";
                std::size_t headerEnd = 0;
                const std::string payload = binaryPayload(a.raw, compress, headerEnd);
                if (compress) {
                    base64Append(payload.data(), headerEnd, xml);
                    base64Append(payload.data() + headerEnd, payload.size() - headerEnd, xml);
                } else {
                    base64Append(payload.data(), payload.size(), xml);
                }
                xml += "\n        </DataArray>\n";
                break;
            }
            case VtuEncoding::Appended: {
                xml +=
                    " format=\"appended\" offset=\"" + std::to_string(appended.size()) + "\"/>\n";
                std::size_t headerEnd = 0;
                appended += binaryPayload(a.raw, compress, headerEnd);
                break;
            }
        }
    };
    xml += "      <PointData>\n";
    for (const auto& a : pointData) writeArray(a);
    xml += "      </PointData>\n      <CellData>\n";
    for (const auto& a : cellData) writeArray(a);
    xml += "      </CellData>\n      <Points>\n";
    writeArray(points);
    xml += "      </Points>\n      <Cells>\n";
    writeArray(conn);
    writeArray(offsets);
    writeArray(types);
    xml += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n";
    if (options.vtuEncoding == VtuEncoding::Appended) {
        xml += "  <AppendedData encoding=\"raw\">\n   _";
        xml += appended;
        xml += "\n  </AppendedData>\n";
    }
    xml += "</VTKFile>\n";
    return xml;
}

void writeVtu(const TetMesh& mesh, const std::string& path, const MeshWriteOptions& options) {
    writeBytesAtomically(path, vtuBytes(mesh, options));
}

}  // namespace tetcast
