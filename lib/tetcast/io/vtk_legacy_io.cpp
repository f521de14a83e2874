#include <tetcast/io/vtk_legacy_io.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <cstring>
#include <limits>
#include <optional>
#include <vector>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/detail/huge_pages.h>
#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/io/detail/ascii_numbers.h>
#include <tetcast/io/detail/vtk_cells.h>
#include <tetcast/io/vtk_types.h>

#include <tetcast/io/detail/array_convert.h>
#include <tetcast/io/detail/file_bytes.h>
#include <tetcast/io/detail/reader_messages.h>

namespace tetcast {

namespace {

/// Values of one array: a view into the file (binary) or parsed numbers (ascii).
struct LegacyArray {
    const char* view = nullptr;
    const char* data() const { return view ? view : storage.data(); }
    std::size_t count = 0;
    ScalarType type = ScalarType::Float64;
    bool swap = false;
    std::string storage;
};

std::string lower(std::string_view s) {
    std::string out(s);
    for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

// VTK 9 writes names with spaces and other special characters as %XX.
std::string decodeName(std::string_view s) {
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() &&
            std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
            out += char(std::stoi(std::string(s.substr(i + 1, 2)), nullptr, 16));
            i += 2;
        } else {
            out += s[i];
        }
    }
    return out;
}

std::string encodeName(const std::string& s) {
    static const char* hex = "0123456789ABCDEF";
    std::string out;
    for (unsigned char c : s) {
        if (c <= ' ' || c == '%' || c >= 127) {
            out += '%';
            out += hex[c >> 4];
            out += hex[c & 15];
        } else {
            out += char(c);
        }
    }
    return out.empty() ? std::string("field") : out;
}

class LegacyReader : detail::ReaderMessages {
  public:
    LegacyReader(std::string_view bytes, const std::string& name, MeshReadReport* report)
        : ReaderMessages(name, report), mText(bytes) {}

    TetMesh read() {
        // Header: version line, title line, ASCII|BINARY, DATASET UNSTRUCTURED_GRID.
        const std::string_view version = line();
        if (version.substr(0, 22) != "# vtk DataFile Version")
            error("not a legacy VTK file (first line is not '# vtk DataFile Version x.y')");
        line();  // title
        const std::string format = lower(token());
        if (format == "binary")
            mBinary = true;
        else if (format != "ascii")
            error("expected ASCII or BINARY on line 3, found '", format, "'");
        expectKeyword("dataset");
        const std::string dataset = lower(token());
        if (dataset != "unstructured_grid")
            error("DATASET ", dataset, " is not supported (only UNSTRUCTURED_GRID)");

        TetMesh mesh;
        bool havePoints = false, haveCells = false, haveTypes = false;
        LegacyArray cells, offsets, types;
        bool newCells = false;
        std::uint64_t ncells = 0, np = 0;
        // Section: 0 = dataset, 1 = point data, 2 = cell data.
        int section = 0;
        std::uint64_t sectionCount = 0;
        for (;;) {
            const std::string_view tok = token();
            if (tok.empty()) break;
            const std::string key = lower(tok);
            if (key == "points") {
                np = count("POINTS");
                const ScalarType type = typeToken("POINTS");
                const LegacyArray a = readArray(type, np * 3, "POINTS");
                detail::allocateHuge(mesh.points, std::size_t(np));
                detail::convertToDoubleParallel(a.data(), a.type, a.swap, a.count,
                                                reinterpret_cast<double*>(mesh.points.data()));
                havePoints = true;
            } else if (key == "cells") {
                const std::uint64_t n = count("CELLS", std::uint64_t(kMaxElements) + 1);
                const std::uint64_t size = count("CELLS", std::uint64_t(kMaxElements) * 9);
                if (lower(peekToken()) == "offsets") {
                    // VTK 5.1: CELLS nOffsets nConnectivity, then the two arrays.
                    newCells = true;
                    if (n == 0) error("CELLS: 0 offsets (expected the number of cells + 1)");
                    ncells = n - 1;
                    token();
                    offsets = readArray(integerType("OFFSETS"), n, "OFFSETS");
                    expectKeyword("connectivity");
                    cells = readArray(integerType("CONNECTIVITY"), size, "CONNECTIVITY");
                } else {
                    ncells = n;
                    cells = readArray(ScalarType::Int32, size, "CELLS");
                }
                if (ncells > std::uint64_t(kMaxElements))
                    error("CELLS: ", ncells, " cells is too many");
                haveCells = true;
            } else if (key == "cell_types") {
                const std::uint64_t n = count("CELL_TYPES");
                types = readArray(ScalarType::Int32, n, "CELL_TYPES");
                haveTypes = true;
            } else if (key == "point_data" || key == "cell_data") {
                section = key == "point_data" ? 1 : 2;
                sectionCount = count(key == "point_data" ? "POINT_DATA" : "CELL_DATA");
                const std::uint64_t want = section == 1 ? np : ncells;
                if (sectionCount != want)
                    error(section == 1 ? "POINT_DATA " : "CELL_DATA ", sectionCount, ", expected ",
                          want,
                          section == 1 ? " (the number of points)" : " (the number of cells)");
            } else if (key == "scalars") {
                requireSection(section, "SCALARS");
                const std::string name = decodeName(token());
                const ScalarType type = typeToken("SCALARS");
                std::uint64_t comps = 1;
                if (isNumber(peekTokenOnLine())) comps = count("SCALARS");
                if (lower(peekToken()) == "lookup_table") {
                    token();
                    token();
                }
                if (comps == 0 || comps > 4)
                    error("SCALARS '", name, "': ", comps, " components (1 to 4 allowed)");
                const LegacyArray a = readArray(type, sectionCount * comps, "SCALARS");
                addField(mesh, name, section, a, int(comps));
            } else if (key == "field") {
                token();  // field data name
                const std::uint64_t narrays = count("FIELD");
                for (std::uint64_t k = 0; k < narrays; ++k) {
                    const std::string name = decodeName(token());
                    if (name.empty())
                        error("FIELD: truncated after ", k, " of ", narrays, " arrays");
                    if (lower(name) == "null_array") continue;
                    const std::uint64_t comps = count("FIELD array", 1u << 20);
                    const std::uint64_t tuples = count("FIELD array");
                    const ScalarType type = typeToken("FIELD array");
                    const LegacyArray a = readArray(type, comps * tuples, "FIELD array");
                    skipMetadata();
                    if (section == 0)
                        note("FIELD array '", name, "' outside POINT_DATA/CELL_DATA skipped");
                    else if (tuples != sectionCount)
                        note("FIELD array '", name, "' skipped: ", tuples, " tuples, expected ",
                             sectionCount);
                    else if (comps > std::uint64_t(kMaxFieldComponents))
                        note("FIELD array '", name, "' skipped: ", comps, " components");
                    else
                        addField(mesh, name, section, a, int(comps));
                }
            } else if (key == "vectors" || key == "normals" || key == "tensors" ||
                       key == "tensors6" || key == "global_ids" || key == "pedigree_ids") {
                requireSection(section, tok);
                const std::string name = decodeName(token());
                const ScalarType type = typeToken(tok);
                const std::uint64_t per = key == "tensors"                       ? 9
                                          : key == "tensors6"                    ? 6
                                          : key == "vectors" || key == "normals" ? 3
                                                                                 : 1;
                const LegacyArray a = readArray(type, sectionCount * per, tok);
                skipMetadata();
                addField(mesh, name, section, a, int(per));
            } else if (key == "texture_coordinates") {
                requireSection(section, tok);
                token();
                const std::uint64_t dim = count(tok);
                const ScalarType type = typeToken(tok);
                if (dim > 3) error("TEXTURE_COORDINATES: dimension ", dim);
                readArray(type, sectionCount * dim, tok);
                note("TEXTURE_COORDINATES skipped");
            } else if (key == "color_scalars") {
                requireSection(section, tok);
                token();
                const std::uint64_t nv = count(tok);
                if (nv > 4) error("COLOR_SCALARS: ", nv, " values per element");
                readArray(mBinary ? ScalarType::UInt8 : ScalarType::Float32, sectionCount * nv,
                          tok);
                note("COLOR_SCALARS skipped");
            } else if (key == "lookup_table") {
                token();
                const std::uint64_t n = count(tok);
                readArray(mBinary ? ScalarType::UInt8 : ScalarType::Float32, n * 4, tok);
            } else if (key == "metadata") {
                skipMetadataBody();
            } else {
                error("unknown keyword '", std::string(tok.substr(0, 40)), "' at byte ",
                      mPos - tok.size());
            }
        }
        if (!havePoints) error("no POINTS section");
        if (!haveCells && np > 0 && ncells > 0) error("no CELLS section");
        if (haveCells && !haveTypes) error("no CELL_TYPES section");
        if (haveTypes && types.count != ncells)
            error("CELL_TYPES: ", types.count, " values, expected ", ncells,
                  " (the number of cells)");
        if (haveCells) buildTets(mesh, np, ncells, newCells, cells, offsets, types);
        flushPending(mesh);
        return mesh;
    }

  private:
    std::string_view line() {
        const std::size_t e = mText.find('\n', mPos);
        const std::size_t end = e == std::string_view::npos ? mText.size() : e;
        std::string_view l = mText.substr(mPos, end - mPos);
        mPos = e == std::string_view::npos ? mText.size() : e + 1;
        if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
        return l;
    }

    void skipSpace() {
        while (mPos < mText.size() && detail::isSpace(mText[mPos])) ++mPos;
    }

    std::string_view token() {
        skipSpace();
        const std::size_t b = mPos;
        while (mPos < mText.size() && !detail::isSpace(mText[mPos])) ++mPos;
        return mText.substr(b, mPos - b);
    }

    std::string_view peekToken() {
        const std::size_t save = mPos;
        const std::string_view t = token();
        mPos = save;
        return t;
    }

    // The next token if it is on the current line, else empty.
    std::string_view peekTokenOnLine() {
        std::size_t p = mPos;
        while (p < mText.size() && detail::isSpace(mText[p]) && mText[p] != '\n') ++p;
        if (p >= mText.size() || mText[p] == '\n') return {};
        return peekToken();
    }

    static bool isNumber(std::string_view t) {
        return !t.empty() &&
               std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
    }

    void expectKeyword(const char* key) {
        const std::string t = lower(token());
        if (t != key) error("expected ", lower(key), " keyword, found '", t.substr(0, 40), "'");
    }

    /// A count, at most `limit` (so products of counts cannot overflow).
    std::uint64_t count(std::string_view what, std::uint64_t limit = std::uint64_t(kMaxElements)) {
        const std::string_view t = token();
        std::uint64_t v = 0;
        const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
        if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size())
            error(what, ": expected a count, found '", std::string(t.substr(0, 40)), "'");
        if (v > limit) error(what, ": count ", v, " is too large (at most ", limit, ")");
        return v;
    }

    ScalarType typeToken(std::string_view what) {
        const std::string_view t = token();
        const auto type = scalarTypeFromLegacyName(t);
        if (!type) error(what, ": unknown data type '", std::string(t.substr(0, 40)), "'");
        return *type;
    }

    ScalarType integerType(std::string_view what) {
        const ScalarType t = typeToken(what);
        if (isFloatType(t)) error(what, ": type ", vtuTypeName(t), ", expected an integer type");
        return t;
    }

    void requireSection(int section, std::string_view what) const {
        if (section == 0) error(what, " outside POINT_DATA/CELL_DATA");
    }

    /// Reads `n` values of `type`: raw big-endian bytes after the end of the current line,
    /// or ascii numbers. Sizes are checked against the bytes left before anything is kept.
    LegacyArray readArray(ScalarType type, std::uint64_t n, std::string_view what) {
        LegacyArray a;
        a.count = std::size_t(n);
        const std::size_t left = mText.size() - mPos;
        if (mBinary) {
            // The data start after the newline ending the header line (VTK's getline).
            const std::size_t nl = mText.find('\n', mPos);
            if (nl == std::string_view::npos)
                error(what, ": truncated (no data after the header line)");
            mPos = nl + 1;
            const std::size_t size = scalarTypeSize(type);
            if (n > (mText.size() - mPos) / size)
                error(what, ": truncated: ", n, " values of ", size, " bytes need ", n * size,
                      " bytes, only ", mText.size() - mPos, " left");
            a.type = type;
            a.swap = !hostIsBigEndian();
            a.view = mText.data() + mPos;
            mPos += std::size_t(n) * size;
            return a;
        }
        if (n > left / 2 + 1)
            error(what, ": ", n, " values cannot fit in the ", left, " bytes left");
        const std::string context = mName + ": " + std::string(what);
        // Float32 text is parsed as float, as VTK's reader does.
        a.type = isFloatType(type) ? type : ScalarType::Int64;
        a.storage.resize(std::size_t(n) * 8);
        char* out = a.storage.data();
        const char* end = mText.data() + mText.size();
        for (std::uint64_t i = 0; i < n; ++i) {
            skipSpace();
            const char* p = mText.data() + mPos;
            if (p == end) fail<IoError>(context, ": truncated after ", i, " of ", n, " values");
            const char* next = nullptr;
            if (a.type == ScalarType::Float64) {
                double v = 0;
                next = parseNumber(p, end, v);
                std::memcpy(out + i * 8, &v, 8);
            } else if (a.type == ScalarType::Float32) {
                float v = 0;
                next = parseNumber(p, end, v);
                std::memcpy(out + i * 4, &v, 4);
            } else {
                std::int64_t v = 0;
                next = parseNumber(p, end, v);
                std::memcpy(out + i * 8, &v, 8);
            }
            if (!next) {
                const char* q = p;
                while (q < end && !detail::isSpace(*q) && q - p < 24) ++q;
                fail<IoError>(context, ": bad number '", std::string_view(p, std::size_t(q - p)),
                              "' (value ", i, " of ", n, ")");
            }
            mPos = std::size_t(next - mText.data());
        }
        return a;
    }

    // VTK 9 may follow an array by a METADATA block ending at an empty line.
    void skipMetadata() {
        const std::size_t save = mPos;
        if (lower(token()) == "metadata")
            skipMetadataBody();
        else
            mPos = save;
    }

    void skipMetadataBody() {
        line();  // rest of the METADATA line
        while (mPos < mText.size()) {
            const std::string_view l = line();
            if (std::all_of(l.begin(), l.end(), [](char c) { return detail::isSpace(c); })) break;
        }
    }

    // Fields are kept aside until the tets are built (CELL_DATA may precede nothing else,
    // but POINT_DATA can come before CELLS in hand-written files).
    void addField(TetMesh&, const std::string& name, int section, const LegacyArray& a,
                  int components) {
        std::vector<double> values;
        detail::allocateHuge(values, a.count);
        detail::convertToDoubleParallel(a.data(), a.type, a.swap, a.count, values.data());
        const FieldAssociation assoc =
            section == 1 ? FieldAssociation::Point : FieldAssociation::Cell;
        for (auto& f : mPending)
            if (f.name == name) {
                f = {name, assoc, std::move(values), components};
                return;
            }
        mPending.push_back({name, assoc, std::move(values), components});
    }

    // Cells other than tets: CellSplitter, over the cells as 64-bit arrays.
    void splitCells(TetMesh& mesh, std::uint64_t nc, bool newCells, const LegacyArray& cells,
                    const LegacyArray& offsets, const LegacyArray& types) {
        VtkCellArrays arrays;
        arrays.types.resize(std::size_t(nc));
        visitScalars(types.data(), types.type, types.swap, types.count,
                     [&](std::size_t i, auto v) { arrays.types[i] = toInt64(v); });
        std::vector<std::int64_t> raw(cells.count);
        visitScalars(cells.data(), cells.type, cells.swap, cells.count,
                     [&](std::size_t i, auto v) { raw[i] = toInt64(v); });
        if (newCells) {
            arrays.offsets.resize(offsets.count);
            visitScalars(offsets.data(), offsets.type, offsets.swap, offsets.count,
                         [&](std::size_t i, auto v) { arrays.offsets[i] = toInt64(v); });
            if (arrays.offsets[0] != 0)
                error("OFFSETS: first value ", arrays.offsets[0], ", expected 0");
            arrays.connectivity = std::move(raw);
        } else {
            // Records "n id_1 .. id_n".
            arrays.offsets.assign(std::size_t(nc) + 1, 0);
            arrays.connectivity.reserve(raw.size());
            std::size_t pos = 0;
            for (std::size_t i = 0; i < nc; ++i) {
                if (pos >= raw.size())
                    error("CELLS: ", raw.size(), " values end before cell ", i, " of ", nc);
                const std::int64_t n = raw[pos++];
                if (n < 0 || std::uint64_t(n) > raw.size() - pos)
                    error("cell ", i, ": ", n, " vertices, more than the CELLS values left");
                arrays.connectivity.insert(arrays.connectivity.end(),
                                           raw.begin() + std::ptrdiff_t(pos),
                                           raw.begin() + std::ptrdiff_t(pos + std::size_t(n)));
                pos += std::size_t(n);
                arrays.offsets[i + 1] = std::int64_t(arrays.connectivity.size());
            }
            if (pos != raw.size())
                error("CELLS: ", raw.size(), " values, the ", nc, " cells use ", pos);
        }
        mSplit.emplace(splitVtkCells(mesh.points, arrays, mName + ": ", mReport));
        mNumCells = std::size_t(nc);
    }

    // Whether ok(i, value) holds for every value i of `a` with i % stride == 0, in parallel.
    template <typename Ok>
    static bool allValues(const LegacyArray& a, std::size_t stride, const Ok& ok) {
        const std::size_t size = scalarTypeSize(a.type);
        const std::int64_t n = std::int64_t((a.count + stride - 1) / stride);
        std::atomic<bool> all{true};
        parallelFor(0, n, 1 << 18, [&](std::int64_t b, std::int64_t e) {
            if (!all.load(std::memory_order_relaxed)) return;
            bool good = true;
            for (std::int64_t j = b; j < e; ++j)
                visitScalars(
                    a.data() + std::size_t(j) * stride * size, a.type, a.swap, 1,
                    [&](std::size_t, auto v) { good &= ok(std::size_t(j) * stride, toInt64(v)); });
            if (!good) all.store(false, std::memory_order_relaxed);
        });
        return all.load();
    }

    // Tets only (all types VTK_TETRA, every cell 4 ids): checked in parallel, no copy.
    static bool isTetCells(std::uint64_t nc, bool newCells, const LegacyArray& cells,
                           const LegacyArray& offsets, const LegacyArray& types) {
        if (!allValues(types, 1, [](std::size_t, std::int64_t v) { return v == kVtkTetra; }))
            return false;
        if (newCells)
            return cells.count == 4 * nc &&
                   allValues(offsets, 1, [](std::size_t i, std::int64_t v) {
                       return v == std::int64_t(4 * i);
                   });
        return cells.count == 5 * nc &&
               allValues(cells, 5, [](std::size_t, std::int64_t v) { return v == 4; });
    }

    void buildTets(TetMesh& mesh, std::uint64_t np, std::uint64_t nc, bool newCells,
                   const LegacyArray& cells, const LegacyArray& offsets, const LegacyArray& types) {
        if (!isTetCells(nc, newCells, cells, offsets, types))
            return splitCells(mesh, nc, newCells, cells, offsets, types);
        if (mReport) {
            mReport->cellsOfType[kVtkTetra] += nc;
            mReport->tetsMade += nc;
        }
        detail::allocateHuge(mesh.tets, std::size_t(nc));
        Index* out = reinterpret_cast<Index*>(mesh.tets.data());
        const std::int64_t n = std::int64_t(np);
        // In parallel chunks of whole records; on any problem the serial pass below finds the
        // first one for the message.
        if (newCells) {
            if (detail::convertIdsParallel(cells.data(), cells.type, cells.swap, cells.count, out,
                                           n) == cells.count)
                return;
        } else if (convertRecords(cells, nc, out, n)) {
            return;
        }
        visitScalars(cells.data(), cells.type, cells.swap, cells.count, [&](std::size_t i, auto v) {
            const std::int64_t x = toInt64(v);
            if (!newCells && i % 5 == 0) {
                if (x != 4) error("cell ", i / 5, ": VTK_TETRA with ", x, " vertices");
                return;
            }
            const std::size_t cell = newCells ? i / 4 : i / 5;
            if (x < 0 || x >= n)
                error("cell ", cell, ": vertex id ", x, " out of range [0, ", np, ")");
            out[newCells ? i : cell * 4 + (i % 5) - 1] = Index(x);
        });
    }

    // "4 a b c d" records into tets; false if a record is not that or an id is out of range.
    static bool convertRecords(const LegacyArray& cells, std::uint64_t nc, Index* out,
                               std::int64_t n) {
        const std::size_t size = scalarTypeSize(cells.type);
        std::atomic<bool> ok{true};
        parallelFor(0, std::int64_t(nc), 1 << 16, [&](std::int64_t b, std::int64_t e) {
            bool good = true;
            visitScalars(cells.data() + std::size_t(b) * 5 * size, cells.type, cells.swap,
                         std::size_t(e - b) * 5, [&](std::size_t i, auto v) {
                             const std::int64_t x = toInt64(v);
                             if (i % 5 == 0) {
                                 good &= x == 4;
                                 return;
                             }
                             good &= x >= 0 && x < n;
                             out[std::size_t(b) * 4 + (i / 5) * 4 + (i % 5) - 1] = Index(x);
                         });
            if (!good) ok.store(false, std::memory_order_relaxed);
        });
        return ok.load();
    }

    void flushPending(TetMesh& mesh) {
        if (mSplit) {
            finishSplit(*mSplit, mesh, std::move(mPending), mNumCells, mName + ": ", mReport);
            mPending.clear();
            return;
        }
        for (auto& f : mPending) {
            const std::size_t want =
                f.association == FieldAssociation::Point ? mesh.points.size() : mesh.tets.size();
            if (f.values.size() != want * std::size_t(f.components))
                error("array '", f.name, "': ", f.values.size(), " values, expected ",
                      want * std::size_t(f.components));
            mesh.addField(f.name, f.association, std::move(f.values), f.components);
        }
        mPending.clear();
    }

  private:
    std::string_view mText;
    std::size_t mPos = 0;
    bool mBinary = false;
    std::vector<ScalarField> mPending;
    std::optional<CellSplitter> mSplit;
    std::size_t mNumCells = 0;
};

void appendBigEndian(std::string& out, const void* src, std::size_t size, std::size_t count) {
    const std::size_t start = out.size();
    out.resize(start + size * count);
    char* o = out.data() + start;
    const char* s = static_cast<const char*>(src);
    if (hostIsBigEndian()) {
        if (count > 0) std::memcpy(o, s, size * count);
        return;
    }
    for (std::size_t i = 0; i < count; ++i)
        for (std::size_t k = 0; k < size; ++k) o[i * size + k] = s[i * size + size - 1 - k];
}

template <typename T>
void appendAscii(std::string& out, const T* v, std::size_t count, std::size_t perLine) {
    char buf[32];
    for (std::size_t i = 0; i < count; ++i) {
        const auto r = std::to_chars(buf, buf + sizeof(buf), v[i]);
        out.append(buf, r.ptr);
        out += (i + 1) % perLine == 0 || i + 1 == count ? '\n' : ' ';
    }
}

}  // namespace

TetMesh readVtkLegacyBytes(const std::string& bytes, const std::string& name,
                           MeshReadReport* report) {
    return LegacyReader(bytes, name, report).read();
}

TetMesh readVtkLegacy(const std::string& path, MeshReadReport* report) {
    const detail::FileBytes bytes = detail::FileBytes::open(path);
    return LegacyReader(bytes.view(), path, report).read();
}

std::string vtkLegacyBytes(const TetMesh& mesh, const MeshWriteOptions& options) {
    const bool binary = options.legacyBinary;
    const std::size_t np = mesh.points.size(), nc = mesh.tets.size();
    std::string out = "# vtk DataFile Version 4.2\ntetcast tet grid\n";
    out += binary ? "BINARY\n" : "ASCII\n";
    out += "DATASET UNSTRUCTURED_GRID\nPOINTS " + std::to_string(np) + " double\n";
    const double* coords = reinterpret_cast<const double*>(mesh.points.data());
    if (binary)
        appendBigEndian(out, coords, 8, np * 3);
    else
        appendAscii(out, coords, np * 3, 3);
    std::vector<std::int32_t> cells(nc * 5);
    for (std::size_t i = 0; i < nc; ++i) {
        cells[i * 5] = 4;
        for (int k = 0; k < 4; ++k)
            cells[i * 5 + 1 + std::size_t(k)] = mesh.tets[i][std::size_t(k)];
    }
    out += (binary ? "\n" : "") + std::string("CELLS ") + std::to_string(nc) + " " +
           std::to_string(nc * 5) + "\n";
    if (binary)
        appendBigEndian(out, cells.data(), 4, cells.size());
    else
        appendAscii(out, cells.data(), cells.size(), 5);
    const std::vector<std::int32_t> types(nc, kVtkTetra);
    out += (binary ? "\n" : "") + std::string("CELL_TYPES ") + std::to_string(nc) + "\n";
    if (binary)
        appendBigEndian(out, types.data(), 4, nc);
    else
        appendAscii(out, types.data(), nc, 10);
    for (const FieldAssociation assoc : {FieldAssociation::Point, FieldAssociation::Cell}) {
        bool first = true;
        for (const auto& f : mesh.fields) {
            if (f.association != assoc) continue;
            if (first) {
                out +=
                    (binary ? "\n" : "") +
                    std::string(assoc == FieldAssociation::Point ? "POINT_DATA " : "CELL_DATA ") +
                    std::to_string(assoc == FieldAssociation::Point ? np : nc) + "\n";
                first = false;
            } else if (binary) {
                out += "\n";
            }
            if (f.components == 1) {
                out += "SCALARS " + encodeName(f.name) +
                       (options.float64Fields ? " double 1\n" : " float 1\n");
                out += "LOOKUP_TABLE default\n";
            } else {
                // A vector or tensor: a FIELD array keeps any number of components.
                out += "FIELD FieldData 1\n" + encodeName(f.name) + " " +
                       std::to_string(f.components) + " " + std::to_string(f.tuples()) +
                       (options.float64Fields ? " double\n" : " float\n");
            }
            if (options.float64Fields) {
                if (binary)
                    appendBigEndian(out, f.values.data(), 8, f.values.size());
                else
                    appendAscii(out, f.values.data(), f.values.size(), 6);
            } else {
                std::vector<float> v(f.values.begin(), f.values.end());
                if (binary)
                    appendBigEndian(out, v.data(), 4, v.size());
                else
                    appendAscii(out, v.data(), v.size(), 6);
            }
        }
    }
    if (binary) out += "\n";
    return out;
}

void writeVtkLegacy(const TetMesh& mesh, const std::string& path, const MeshWriteOptions& options) {
    writeBytesAtomically(path, vtkLegacyBytes(mesh, options));
}

}  // namespace tetcast
