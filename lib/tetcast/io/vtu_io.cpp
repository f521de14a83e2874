#include <tetcast/io/vtu_io.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cstring>
#include <functional>
#include <limits>
#include <vector>

#include <zlib.h>
#include <pugixml.hpp>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/detail/huge_pages.h>
#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/io/detail/ascii_numbers.h>
#include <tetcast/io/detail/base64.h>
#include <tetcast/io/detail/vtk_cells.h>
#include <tetcast/io/vtk_types.h>
#include <tetcast/tet/mesh_ops.h>

#include <tetcast/io/detail/array_convert.h>
#include <tetcast/io/detail/file_bytes.h>
#include <tetcast/io/detail/reader_messages.h>
#include <tetcast/io/detail/zlib_block.h>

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

class VtuReader : detail::ReaderMessages {
  public:
    VtuReader(detail::FileBytes bytes, std::string name, MeshReadReport* report)
        : ReaderMessages(std::move(name), report), mBytes(std::move(bytes)) {}

    TetMesh read() {
        parseXml();
        const pugi::xml_node root = mDoc.child("VTKFile");
        if (!root) error("not a VTK XML file (no <VTKFile> element)");
        const std::string type = root.attribute("type").value();
        mGridKind = gridKindOf(type);
        if (mGridKind == GridKind::Unknown)
            error("VTKFile type '", type,
                  "' is not supported (UnstructuredGrid, StructuredGrid, RectilinearGrid or "
                  "ImageData)");
        parseFileAttributes(root);
        const pugi::xml_node grid = root.child(type.c_str());
        if (!grid) error("no <", type, "> element");
        mGrid = grid;
        collectAppendedOffsets(grid);

        std::vector<pugi::xml_node> pieces;
        for (pugi::xml_node p : grid.children("Piece"))
            if (!isEmptyPiece(p)) pieces.push_back(p);
        if (pieces.empty()) {
            if (!grid.child("Piece")) error("no <Piece> in <", type, ">");
            return TetMesh{};
        }
        TetMesh mesh = readAnyPiece(pieces[0], pieces.size() > 1 ? "piece 0: " : "");
        for (std::size_t i = 1; i < pieces.size(); ++i) {
            const std::string label = "piece " + std::to_string(i) + ": ";
            TetMesh next = readAnyPiece(pieces[i], label);
            for (const auto& f : mesh.fields) {
                const ScalarField* g = next.findField(f.name);
                if (!g || g->association != f.association || g->components != f.components)
                    note(label, "field '", f.name,
                         "' dropped: this piece does not have it (or not alike)");
            }
            if (mesh.points.size() + next.points.size() > std::size_t(kMaxElements) ||
                mesh.tets.size() + next.tets.size() > std::size_t(kMaxElements))
                error(label, "more elements in total than a 32-bit index can address");
            appendMesh(mesh, next);
        }
        return mesh;
    }

  private:
    enum class GridKind { Unknown, Unstructured, Structured, Rectilinear, Image };
    static GridKind gridKindOf(const std::string& type) {
        if (type == "UnstructuredGrid") return GridKind::Unstructured;
        if (type == "StructuredGrid") return GridKind::Structured;
        if (type == "RectilinearGrid") return GridKind::Rectilinear;
        if (type == "ImageData") return GridKind::Image;
        return GridKind::Unknown;
    }

    // A piece with nothing in it (parallel writers leave some): skipped, so that it cannot
    // drop the other pieces' fields.
    bool isEmptyPiece(pugi::xml_node piece) const {
        if (mGridKind != GridKind::Unstructured) {
            std::int64_t dims[3];
            return extentDims(piece, "", dims, false) && dims[0] * dims[1] * dims[2] == 0;
        }
        const auto np = parseUnsigned(piece.attribute("NumberOfPoints").value());
        const auto nc = parseUnsigned(piece.attribute("NumberOfCells").value());
        return np && nc && *np == 0 && *nc == 0;
    }

    TetMesh readAnyPiece(pugi::xml_node piece, const std::string& label) const {
        return mGridKind == GridKind::Unstructured ? readPiece(piece, label)
                                                   : readStructuredPiece(piece, label);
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
            detail::ZlibInflater inflater;
            for (std::int64_t i = b; i < e; ++i) {
                const std::uint64_t want = std::uint64_t(i) + 1 == nblocks ? lastSize : blockSize;
                char* to = streamed ? buffer.data() : dst + std::uint64_t(i) * blockSize;
                const detail::InflateStatus rc =
                    inflater.inflate(p + start[std::size_t(i)],
                                     std::size_t(start[std::size_t(i) + 1] - start[std::size_t(i)]),
                                     to, std::size_t(want));
                status[std::size_t(i)] = rc == detail::InflateStatus::Ok         ? Z_OK
                                         : rc == detail::InflateStatus::Overflow ? Z_BUF_ERROR
                                                                                 : Z_DATA_ERROR;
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

    // Values an array holds, from its size header (binary) or its tokens (ascii). VTK reads
    // the values it needs from the start of a longer array (the FEniCS writer pads 'offsets'),
    // so the cell arrays may hold more. 0 when it cannot tell (decode then says why).
    std::uint64_t storedCount(const ArrayInfo& a) const {
        if (!a.type) return 0;
        const std::uint64_t typeSize = scalarTypeSize(*a.type);
        std::string joined;
        if (a.format == ArrayFormat::Ascii) return countTokens(elementText(a.node, joined));
        const std::size_t need = mHeaderSize * (mZlib ? 3 : 1);
        std::string header;
        const char* p = nullptr;
        std::size_t avail = 0;
        if (a.format == ArrayFormat::Appended && !mAppendedBase64) {
            p = mAppended + a.offset;
            avail = mAppendedSize - std::size_t(a.offset);
        } else {
            const std::string_view text =
                a.format == ArrayFormat::Appended
                    ? std::string_view(mAppended + a.offset, mAppendedSize - std::size_t(a.offset))
                    : elementText(a.node, joined);
            std::string chars;
            const std::size_t want = 4 * ((need + 2) / 3);
            for (char c : text) {
                if (chars.size() == want) break;
                if (!detail::isSpace(c)) chars += c;
            }
            std::optional<std::string> raw = base64Decode(chars);
            if (!raw) return 0;
            header = std::move(*raw);
            p = header.data();
            avail = header.size();
        }
        if (avail < need) return 0;
        if (!mZlib) return headerValue(p) / typeSize;
        const std::uint64_t nblocks = headerValue(p), blockSize = headerValue(p + mHeaderSize);
        std::uint64_t last = headerValue(p + 2 * mHeaderSize);
        if (last == 0) last = blockSize;
        if (nblocks == 0 || nblocks > (1u << 30) || blockSize > (std::uint64_t(1) << 32)) return 0;
        return ((nblocks - 1) * blockSize + last) / typeSize;
    }

    // Decodes a cell array that must hold at least `needed` values (more are ignored).
    ArrayBytes decodeAtLeast(const ArrayInfo& a, std::uint64_t needed,
                             const std::string& label) const {
        const std::uint64_t stored = storedCount(a);
        ArrayBytes v = decode(a, stored > needed ? stored : needed, label);
        v.count = std::size_t(needed);
        return v;
    }

    // Whether ok(i, value) holds for the first `needed` values of a cell array (which may hold
    // more, see storedCount), visited in parallel pieces as they are decoded.
    template <typename Ok>
    bool allValues(const ArrayInfo& a, std::uint64_t needed, const std::string& label,
                   const Ok& ok) const {
        std::atomic<bool> all{true};
        auto check = [&](const char* d, ScalarType t, bool swap, std::size_t first, std::size_t n) {
            if (!all.load(std::memory_order_relaxed)) return;
            bool good = true;
            visitScalars(d, t, swap, n,
                         [&](std::size_t i, auto v) { good &= ok(first + i, toInt64(v)); });
            if (!good) all.store(false, std::memory_order_relaxed);
        };
        if (storedCount(a) <= needed) {
            visitArray(a, needed, label, check);
        } else {
            const ArrayBytes v = decodeAtLeast(a, needed, label);
            const std::size_t size = scalarTypeSize(v.type);
            parallelFor(0, std::int64_t(v.count), 1 << 18, [&](std::int64_t b, std::int64_t e) {
                check(v.data() + std::size_t(b) * size, v.type, v.swap, std::size_t(b),
                      std::size_t(e - b));
            });
        }
        return all.load();
    }

    TetMesh readPiece(pugi::xml_node piece, const std::string& label) const {
        const std::uint64_t np = countAttribute(piece, "NumberOfPoints", label);
        const std::uint64_t nc = countAttribute(piece, "NumberOfCells", label);
        TetMesh mesh;
        readPoints(piece, np, label, mesh);

        // Cells: tets as they are (offsets 4, 8, 12, ...); other cells through CellSplitter.
        const pugi::xml_node cells = piece.child("Cells");
        std::optional<CellSplitter> split;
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
            // All tets (types all VTK_TETRA, offsets 4, 8, 12, ...): checked as the values stream
            // by, in parallel, with no copy of either array; anything else is CellSplitter's.
            const bool tetsOnly =
                allValues(info[0], nc, label,
                          [](std::size_t, std::int64_t v) { return v == kVtkTetra; }) &&
                allValues(info[1], nc, label, [](std::size_t i, std::int64_t v) {
                    return v == std::int64_t(4 * (i + 1));
                });
            if (tetsOnly) {
                readTetConnectivity(info[2], np, nc, label, mesh);
                if (mReport) {
                    mReport->cellsOfType[kVtkTetra] += nc;
                    mReport->tetsMade += nc;
                }
            } else {
                const ArrayBytes types = decodeAtLeast(info[0], nc, label);
                const ArrayBytes offsets = decodeAtLeast(info[1], nc, label);
                VtkCellArrays arrays;
                arrays.types.resize(std::size_t(nc));
                arrays.offsets.resize(std::size_t(nc) + 1);
                toInt64Parallel(types, arrays.types.data());
                toInt64Parallel(offsets, arrays.offsets.data() + 1);
                const std::int64_t total =
                    *std::max_element(arrays.offsets.begin(), arrays.offsets.end());
                const ArrayBytes conn = decodeAtLeast(info[2], std::uint64_t(total), label);
                arrays.connectivity.resize(conn.count);
                toInt64Parallel(conn, arrays.connectivity.data());
                split.emplace(splitVtkCells(mesh.points, arrays, mName + ": " + label, mReport));
            }
        }

        std::vector<ScalarField> fields =
            readFields(piece.child("PointData"), FieldAssociation::Point, np, label);
        std::vector<ScalarField> cellFields =
            readFields(piece.child("CellData"), FieldAssociation::Cell, nc, label);
        for (auto& f : cellFields) fields.push_back(std::move(f));
        if (split)
            finishSplit(*split, mesh, std::move(fields), std::size_t(nc), mName + ": " + label,
                        mReport);
        else
            mesh.fields = std::move(fields);
        return mesh;
    }

    // An integer array's values as int64, in parallel pieces.
    static void toInt64Parallel(const ArrayBytes& a, std::int64_t* dst) {
        const std::size_t size = scalarTypeSize(a.type);
        parallelFor(0, std::int64_t(a.count), 1 << 18, [&](std::int64_t b, std::int64_t e) {
            visitScalars(a.data() + std::size_t(b) * size, a.type, a.swap, std::size_t(e - b),
                         [&](std::size_t i, auto v) { dst[std::size_t(b) + i] = toInt64(v); });
        });
    }

    // The integer value at position i of an array.
    static std::int64_t valueAt(const ArrayBytes& a, std::size_t i) {
        std::int64_t x = 0;
        visitScalars(a.data() + i * scalarTypeSize(a.type), a.type, a.swap, 1,
                     [&](std::size_t, auto v) { x = toInt64(v); });
        return x;
    }

    void readPoints(pugi::xml_node piece, std::uint64_t np, const std::string& label,
                    TetMesh& mesh) const {
        const pugi::xml_node pointsArray = piece.child("Points").child("DataArray");
        if (!pointsArray) {
            if (np > 0) error(label, "no <Points> DataArray");
            return;
        }
        const ArrayInfo a = arrayInfo(pointsArray, label);
        if (!a.type)
            error(label, "Points DataArray has type ", a.typeName, ", expected a number type");
        if (a.components != 3)
            error(label, "Points DataArray has ", a.components, " components, expected 3");
        detail::allocateHuge(mesh.points, std::size_t(np));
        double* xyz = reinterpret_cast<double*>(mesh.points.data());
        visitArray(a, np * 3, label,
                   [&](const char* d, ScalarType t, bool swap, std::size_t first, std::size_t n) {
                       convertToDouble(d, t, swap, n, xyz + first);
                   });
    }

    void readTetConnectivity(const ArrayInfo& info, std::uint64_t np, std::uint64_t nc,
                             const std::string& label, TetMesh& mesh) const {
        detail::allocateHuge(mesh.tets, std::size_t(nc));
        Index* ids = reinterpret_cast<Index*>(mesh.tets.data());
        const std::uint64_t stored = storedCount(info);
        std::atomic<std::size_t> bad{std::size_t(nc * 4)};
        if (stored <= nc * 4) {
            // The array as the cells need it: converted in parallel pieces.
            visitArray(
                info, nc * 4, label,
                [&](const char* d, ScalarType t, bool swap, std::size_t first, std::size_t n) {
                    const std::size_t i =
                        detail::convertIds(d, t, swap, n, ids + first, std::int64_t(np));
                    if (i < n) detail::atomicMinSize(bad, first + i);
                });
        } else {
            // A longer array (padded): its first values.
            const ArrayBytes conn = decodeAtLeast(info, nc * 4, label);
            const std::size_t i = detail::convertIdsParallel(
                conn.data(), conn.type, conn.swap, std::size_t(nc * 4), ids, std::int64_t(np));
            if (i < nc * 4) bad = i;
        }
        if (bad.load() < nc * 4) {
            const ArrayBytes conn = decodeAtLeast(info, nc * 4, label);
            error(label, "cell ", bad.load() / 4, ": vertex id ", valueAt(conn, bad.load()),
                  " out of range [0, ", np, ")");
        }
    }

    // The point counts along x, y, z of a piece's Extent ("x0 x1 y0 y1 z0 z1"); false (or an
    // error if `strict`) when it is not six integers in order.
    bool extentDims(pugi::xml_node piece, const std::string& label, std::int64_t dims[3],
                    bool strict) const {
        const char* text = piece.attribute("Extent").value();
        std::int64_t e[6];
        const char* p = text;
        const char* end = text + std::strlen(text);
        for (int k = 0; k < 6; ++k) {
            while (p < end && detail::isSpace(*p)) ++p;
            const auto r = std::from_chars(p, end, e[k]);
            if (r.ec != std::errc()) {
                if (strict) error(label, "<Piece> has no valid Extent ('", text, "')");
                return false;
            }
            p = r.ptr;
        }
        for (int k = 0; k < 3; ++k) {
            // VTK's extents are ints; within them the difference cannot overflow (an Extent of
            // "-9223372036854775808 2" did: found by fuzz/fuzz_vtu.cpp).
            const auto outside = [](std::int64_t v) {
                return v < std::numeric_limits<std::int32_t>::min() ||
                       v > std::numeric_limits<std::int32_t>::max();
            };
            if (outside(e[2 * k]) || outside(e[2 * k + 1]) || e[2 * k + 1] < e[2 * k] ||
                e[2 * k + 1] - e[2 * k] >= kMaxElements) {
                if (strict) error(label, "<Piece> has a bad Extent ('", text, "')");
                return false;
            }
            dims[k] = e[2 * k + 1] - e[2 * k] + 1;
        }
        return true;
    }

    // StructuredGrid, RectilinearGrid and ImageData pieces: a lattice of hexahedra.
    TetMesh readStructuredPiece(pugi::xml_node piece, const std::string& label) const {
        std::int64_t dims[3];
        extentDims(piece, label, dims, true);
        const double npd = double(dims[0]) * double(dims[1]) * double(dims[2]);
        if (npd > double(kMaxElements) || npd > double(mBytes.size()) * kZlibMaxRatio + 1024)
            error(label, "Extent '", piece.attribute("Extent").value(), "' has ", npd,
                  " points, impossible for a file of ", mBytes.size(), " bytes");
        const std::uint64_t np = std::uint64_t(dims[0] * dims[1] * dims[2]);
        const std::uint64_t nc = std::uint64_t(std::max<std::int64_t>(dims[0] - 1, 0) *
                                               std::max<std::int64_t>(dims[1] - 1, 0) *
                                               std::max<std::int64_t>(dims[2] - 1, 0));
        TetMesh mesh;
        if (mGridKind == GridKind::Structured) {
            readPoints(piece, np, label, mesh);
        } else {
            std::vector<double> axis[3];
            if (mGridKind == GridKind::Rectilinear) {
                const pugi::xml_node coords = piece.child("Coordinates");
                if (!coords) error(label, "no <Coordinates> element");
                int k = 0;
                for (pugi::xml_node node : coords.children("DataArray")) {
                    if (k == 3) break;
                    const ArrayInfo a = arrayInfo(node, label);
                    if (!a.type)
                        error(label, "Coordinates DataArray '", a.name, "' has type ", a.typeName);
                    const ArrayBytes v = decode(a, std::uint64_t(dims[k]), label);
                    axis[k].resize(v.count);
                    convertToDouble(v.data(), v.type, v.swap, v.count, axis[k].data());
                    ++k;
                }
                if (k != 3) error(label, "<Coordinates> has ", k, " DataArrays, expected 3");
            } else {
                const Vec3d origin = vec3Attribute(mGrid, "Origin", {0, 0, 0}, label);
                const Vec3d spacing = vec3Attribute(mGrid, "Spacing", {1, 1, 1}, label);
                std::int64_t e0[3];
                extentStart(piece, e0);
                const double o[3] = {origin.x, origin.y, origin.z};
                const double h[3] = {spacing.x, spacing.y, spacing.z};
                for (int k = 0; k < 3; ++k) {
                    axis[k].resize(std::size_t(dims[k]));
                    for (std::int64_t i = 0; i < dims[k]; ++i)
                        axis[k][std::size_t(i)] = o[k] + h[k] * double(e0[k] + i);
                }
                if (pugi::xml_attribute d = mGrid.attribute("Direction")) {
                    const std::string t = d.value();
                    if (t.find_first_not_of(" \t\n") != std::string::npos &&
                        t != "1 0 0 0 1 0 0 0 1")
                        note(label, "ImageData Direction '", t, "' ignored (axis-aligned grid)");
                }
            }
            mesh.points.resize(std::size_t(np));
            std::size_t i = 0;
            for (std::int64_t z = 0; z < dims[2]; ++z)
                for (std::int64_t y = 0; y < dims[1]; ++y)
                    for (std::int64_t x = 0; x < dims[0]; ++x)
                        mesh.points[i++] = {axis[0][std::size_t(x)], axis[1][std::size_t(y)],
                                            axis[2][std::size_t(z)]};
        }
        if (nc == 0)
            note(label, "Extent '", piece.attribute("Extent").value(), "' has no volume cells");
        CellSplitter split = splitStructuredCells(mesh.points, dims, mReport);
        std::vector<ScalarField> fields =
            readFields(piece.child("PointData"), FieldAssociation::Point, np, label);
        std::vector<ScalarField> cellFields =
            readFields(piece.child("CellData"), FieldAssociation::Cell, nc, label);
        for (auto& f : cellFields) fields.push_back(std::move(f));
        finishSplit(split, mesh, std::move(fields), std::size_t(nc), mName + ": " + label, mReport);
        return mesh;
    }

    void extentStart(pugi::xml_node piece, std::int64_t e0[3]) const {
        const char* text = piece.attribute("Extent").value();
        const char* end = text + std::strlen(text);
        std::int64_t e[6] = {};
        for (int k = 0; k < 6; ++k) {
            while (text < end && detail::isSpace(*text)) ++text;
            text = std::from_chars(text, end, e[k]).ptr;
        }
        for (int k = 0; k < 3; ++k) e0[k] = e[2 * k];
    }

    Vec3d vec3Attribute(pugi::xml_node node, const char* name, Vec3d fallback,
                        const std::string& label) const {
        pugi::xml_attribute a = node.attribute(name);
        if (!a) return fallback;
        std::string bytes;
        parseAsciiNumbers<double>(a.value(), 3, mName + ": " + label + "ImageData " + name, bytes);
        double v[3];
        std::memcpy(v, bytes.data(), sizeof v);
        return {v[0], v[1], v[2]};
    }

    std::vector<ScalarField> readFields(pugi::xml_node data, FieldAssociation association,
                                        std::uint64_t count, const std::string& label) const {
        std::vector<ScalarField> fields;
        if (!data) return fields;
        int k = 0;
        for (pugi::xml_node node : data.children("DataArray")) {
            const ArrayInfo a = arrayInfo(node, label);
            const int index = k++;
            const std::string name = a.name.empty() ? "array" + std::to_string(index) : a.name;
            if (!a.type) {
                note(label, a.typeName, " array '", name, "' skipped (not numbers)");
                continue;
            }
            if (a.components > std::uint64_t(kMaxFieldComponents)) {
                note(label, "array '", name, "' skipped: ", a.components, " components (at most ",
                     kMaxFieldComponents, ")");
                continue;
            }
            ScalarField f{name, association, {}, int(a.components)};
            detail::allocateHuge(f.values, std::size_t(count * a.components));
            visitArray(
                a, count * a.components, label,
                [&](const char* d, ScalarType t, bool swap, std::size_t first, std::size_t n) {
                    convertToDouble(d, t, swap, n, f.values.data() + first);
                });
            bool replaced = false;
            for (auto& g : fields)
                if (g.name == f.name) {
                    g = std::move(f);
                    replaced = true;
                    break;
                }
            if (!replaced) fields.push_back(std::move(f));
        }
        return fields;
    }

    detail::FileBytes mBytes;
    std::string mHead;
    pugi::xml_document mDoc;
    bool mSwap = false;
    std::size_t mHeaderSize = 4;
    bool mZlib = false;
    const char* mAppended = nullptr;
    std::size_t mAppendedSize = 0;
    bool mAppendedBase64 = false;
    std::vector<std::uint64_t> mAppendedOffsets;
    GridKind mGridKind = GridKind::Unstructured;
    pugi::xml_node mGrid;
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

TetMesh readVtuBytes(std::string bytes, const std::string& name, MeshReadReport* report) {
    return VtuReader(detail::FileBytes(std::move(bytes)), name, report).read();
}

TetMesh readVtu(const std::string& path, MeshReadReport* report) {
    return VtuReader(detail::FileBytes::open(path), path, report).read();
}

std::string vtuBytes(const TetMesh& mesh, const MeshWriteOptions& options) {
    const ScalarType fieldType = options.float64Fields ? ScalarType::Float64 : ScalarType::Float32;
    const std::size_t np = mesh.points.size(), nc = mesh.tets.size();
    std::vector<OutArray> pointData, cellData;
    for (const auto& f : mesh.fields) {
        OutArray a{f.name, fieldType, f.components, {}};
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
