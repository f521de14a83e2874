#include <tetcast/io/pvtu_io.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <unordered_map>

#include <zlib.h>
#include <pugixml.hpp>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/io/detail/base64.h>
#include <tetcast/io/vtk_types.h>
#include <tetcast/io/vtu_io.h>

namespace tetcast {

namespace fs = std::filesystem;

namespace {

// VTK's compression block (vtkXMLWriter::BlockSize), as vtu_io writes.
constexpr std::size_t kBlock = 32768;

void appendU64(std::string& out, std::uint64_t v) {
    out.append(reinterpret_cast<const char*>(&v), 8);
}

// A one-component Int64 <DataArray> in the encoding `options` asks for: ascii, or inline
// base64 (also in appended files: VTK reads inline and appended arrays side by side), zlib
// compressed in VTK's blocks when the file declares the compressor.
std::string int64Array(const char* name, const std::vector<std::int64_t>& values,
                       const MeshWriteOptions& options) {
    std::string xml = std::string("        <DataArray type=\"Int64\" Name=\"") + name + "\"";
    if (options.vtuEncoding == VtuEncoding::Ascii) {
        xml += " format=\"ascii\">";
        for (std::size_t i = 0; i < values.size(); ++i) {
            xml += i % 8 == 0 ? "\n          " : " ";
            xml += std::to_string(values[i]);
        }
        return xml + "\n        </DataArray>\n";
    }
    xml += " format=\"binary\">\n          ";
    const char* raw = reinterpret_cast<const char*>(values.data());
    const std::size_t size = values.size() * 8;
    if (!options.compress) {
        std::string payload;
        appendU64(payload, size);
        payload.append(raw, size);
        base64Append(payload.data(), payload.size(), xml);
    } else {
        const std::size_t nblocks = (size + kBlock - 1) / kBlock;
        std::string header, data;
        appendU64(header, nblocks);
        appendU64(header, kBlock);
        appendU64(header, nblocks == 0 ? 0 : size - (nblocks - 1) * kBlock);
        for (std::size_t b = 0; b < nblocks; ++b) {
            const std::size_t len = std::min(kBlock, size - b * kBlock);
            uLongf out = compressBound(uLong(len));
            std::string block(out, '\0');
            if (compress2(reinterpret_cast<Bytef*>(block.data()), &out,
                          reinterpret_cast<const Bytef*>(raw + b * kBlock), uLong(len),
                          Z_DEFAULT_COMPRESSION) != Z_OK)
                fail<IoError>("zlib failed to compress array ", name);
            block.resize(out);
            appendU64(header, out);
            data += block;
        }
        base64Append(header.data(), header.size(), xml);
        base64Append(data.data(), data.size(), xml);
    }
    return xml + "\n        </DataArray>\n";
}

// Inserts `array` as the first child of the first <tag> of a .vtu text (vtuBytes' layout:
// the tag on its own line), adding `attribute` to the tag.
void insertArray(std::string& xml, const std::string& tag, const std::string& attribute,
                 const std::string& array) {
    const std::string open = "<" + tag + ">";
    const std::size_t at = xml.find(open);
    const std::size_t eol = at == std::string::npos ? at : xml.find('\n', at);
    if (eol == std::string::npos) fail<IoError>("pvtu: the .vtu writer gave no ", open);
    xml.insert(eol + 1, array);
    if (!attribute.empty()) xml.insert(at + open.size() - 1, " " + attribute);
}

// One piece as read: its mesh without the id arrays, and the ids (empty when absent).
struct ReadPiece {
    std::string file;
    TetMesh mesh;
    std::vector<std::int64_t> pointIds, cellIds;
};

std::vector<std::int64_t> takeIds(TetMesh& mesh, const char* name, FieldAssociation assoc,
                                  const std::string& file) {
    std::vector<std::int64_t> ids;
    auto it = std::find_if(mesh.fields.begin(), mesh.fields.end(),
                           [&](const ScalarField& f) { return f.name == name; });
    if (it == mesh.fields.end()) return ids;
    if (it->components != 1)
        fail<IoError>(file, ": array ", name, " has ", it->components, " components (expected 1)");
    if (it->association != assoc)
        fail<IoError>(file, ": array ", name, " is ",
                      assoc == FieldAssociation::Point ? "cell" : "point", " data (expected ",
                      assoc == FieldAssociation::Point ? "point" : "cell", " data)");
    ids.resize(it->values.size());
    for (std::size_t i = 0; i < ids.size(); ++i) {
        const double v = it->values[i];
        if (!(v >= 0 && v < double(kMaxElements)) || v != std::floor(v))
            fail<IoError>(file, ": ", name, "[", i, "] = ", v, " is not an id (an integer in 0..",
                          kMaxElements - 1, ")");
        ids[i] = std::int64_t(v);
    }
    mesh.fields.erase(it);
    return ids;
}

ReadPiece readPiece(const std::string& file) {
    ReadPiece p;
    p.file = file;
    p.mesh = readVtu(file);
    p.pointIds = takeIds(p.mesh, kGlobalPointIds, FieldAssociation::Point, file);
    p.cellIds = takeIds(p.mesh, kGlobalCellIds, FieldAssociation::Cell, file);
    return p;
}

std::string fieldKey(const ScalarField& f) {
    return (f.association == FieldAssociation::Point ? "point " : "cell ") + f.name +
           (f.components == 1 ? "" : " (" + std::to_string(f.components) + " components)");
}

// Compacts the used ids of `used` (one flag per id) to 0..n-1, ascending.
std::vector<Index> compactIds(const std::vector<std::uint8_t>& used, std::size_t& n) {
    std::vector<Index> map(used.size(), kNoIndex);
    n = 0;
    for (std::size_t i = 0; i < used.size(); ++i)
        if (used[i]) map[i] = Index(n++);
    return map;
}

TetMesh join(std::vector<ReadPiece>& pieces, const std::string& pvtu) {
    if (pieces.empty()) fail<IoError>(pvtu, ": no pieces to read");
    // Every piece must have the fields of the first, with the same association.
    std::vector<std::string> keys;
    for (const ScalarField& f : pieces[0].mesh.fields) keys.push_back(fieldKey(f));
    for (const ReadPiece& p : pieces) {
        std::vector<std::string> mine;
        for (const ScalarField& f : p.mesh.fields) mine.push_back(fieldKey(f));
        for (const std::string& k : keys)
            if (std::find(mine.begin(), mine.end(), k) == mine.end())
                fail<IoError>(p.file, ": ", k, " data is missing (", pieces[0].file, " has it)");
        for (const std::string& k : mine)
            if (std::find(keys.begin(), keys.end(), k) == keys.end())
                fail<IoError>(p.file, ": ", k, " data is not in ", pieces[0].file);
    }
    const bool withIds = !pieces[0].pointIds.empty() || pieces[0].mesh.points.empty();
    for (const ReadPiece& p : pieces)
        if (p.pointIds.empty() != !withIds && !p.mesh.points.empty())
            fail<IoError>(p.file, ": ", withIds ? "has no " : "has ", kGlobalPointIds, " (",
                          pieces[0].file, withIds ? " has)" : " has none)");

    std::size_t totalPoints = 0, totalTets = 0;
    for (const ReadPiece& p : pieces) {
        totalPoints += p.mesh.points.size();
        totalTets += p.mesh.tets.size();
    }
    if (totalTets > std::size_t(kMaxElements) || totalPoints > std::size_t(kMaxElements))
        fail<IoError>(pvtu, ": more elements than a 32-bit index can address");

    TetMesh out;
    // The joined index of each piece's vertices.
    std::vector<std::vector<Index>> local(pieces.size());
    if (withIds) {
        std::int64_t maxId = -1;
        for (const ReadPiece& p : pieces)
            for (std::int64_t id : p.pointIds) maxId = std::max(maxId, id);
        std::vector<std::uint8_t> used(std::size_t(maxId + 1), 0);
        std::vector<Vec3d> pos(std::size_t(maxId + 1));
        for (const ReadPiece& p : pieces)
            for (std::size_t i = 0; i < p.pointIds.size(); ++i) {
                const std::size_t id = std::size_t(p.pointIds[i]);
                const Vec3d& x = p.mesh.points[i];
                if (used[id] && (pos[id].x != x.x || pos[id].y != x.y || pos[id].z != x.z))
                    fail<IoError>(p.file, ": point ", i, " (", kGlobalPointIds, " ", id,
                                  ") is at (", x.x, ", ", x.y, ", ", x.z,
                                  "), another piece has it at (", pos[id].x, ", ", pos[id].y, ", ",
                                  pos[id].z, ")");
                used[id] = 1;
                pos[id] = x;
            }
        std::size_t n = 0;
        const std::vector<Index> map = compactIds(used, n);
        out.points.resize(n);
        for (std::size_t id = 0; id < used.size(); ++id)
            if (used[id]) out.points[std::size_t(map[id])] = pos[id];
        for (std::size_t k = 0; k < pieces.size(); ++k) {
            local[k].resize(pieces[k].pointIds.size());
            for (std::size_t i = 0; i < local[k].size(); ++i)
                local[k][i] = map[std::size_t(pieces[k].pointIds[i])];
        }
    } else {
        // Weld by exact coordinates, in order of first appearance.
        struct Key {
            double x, y, z;
            bool operator==(const Key& o) const { return std::memcmp(this, &o, sizeof(Key)) == 0; }
        };
        struct Hash {
            std::size_t operator()(const Key& k) const {
                std::uint64_t h[3];
                std::memcpy(h, &k, 24);
                return std::size_t((h[0] * 0x9E3779B97F4A7C15ull) ^ (h[1] * 0xC2B2AE3D27D4EB4Full) ^
                                   (h[2] * 0x165667B19E3779F9ull));
            }
        };
        std::unordered_map<Key, Index, Hash> seen;
        seen.reserve(totalPoints);
        for (std::size_t k = 0; k < pieces.size(); ++k) {
            const auto& pts = pieces[k].mesh.points;
            local[k].resize(pts.size());
            for (std::size_t i = 0; i < pts.size(); ++i) {
                // +0.0: -0.0 and 0.0 are one position.
                const Key key{pts[i].x + 0.0, pts[i].y + 0.0, pts[i].z + 0.0};
                auto [it, fresh] = seen.emplace(key, Index(out.points.size()));
                if (fresh) out.points.push_back(pts[i]);
                local[k][i] = it->second;
            }
        }
    }

    // Tets: in GlobalCellIds order when every piece has them, else piece by piece.
    bool cellOrder = true;
    for (const ReadPiece& p : pieces) cellOrder &= p.cellIds.size() == p.mesh.tets.size();
    std::vector<std::vector<Index>> tetAt(pieces.size());
    if (cellOrder) {
        std::int64_t maxId = -1;
        for (const ReadPiece& p : pieces)
            for (std::int64_t id : p.cellIds) maxId = std::max(maxId, id);
        std::vector<std::uint8_t> used(std::size_t(maxId + 1), 0);
        for (const ReadPiece& p : pieces)
            for (std::size_t i = 0; i < p.cellIds.size(); ++i) {
                const std::size_t id = std::size_t(p.cellIds[i]);
                if (used[id])
                    fail<IoError>(p.file, ": cell ", i, " has ", kGlobalCellIds, " ", id,
                                  ", which another cell has too");
                used[id] = 1;
            }
        std::size_t n = 0;
        const std::vector<Index> map = compactIds(used, n);
        for (std::size_t k = 0; k < pieces.size(); ++k) {
            tetAt[k].resize(pieces[k].cellIds.size());
            for (std::size_t i = 0; i < tetAt[k].size(); ++i)
                tetAt[k][i] = map[std::size_t(pieces[k].cellIds[i])];
        }
    } else {
        Index next = 0;
        for (std::size_t k = 0; k < pieces.size(); ++k) {
            tetAt[k].resize(pieces[k].mesh.tets.size());
            for (Index& t : tetAt[k]) t = next++;
        }
    }
    out.tets.resize(totalTets);
    for (std::size_t k = 0; k < pieces.size(); ++k)
        for (std::size_t i = 0; i < tetAt[k].size(); ++i) {
            const Tet& tv = pieces[k].mesh.tets[i];
            Tet& o = out.tets[std::size_t(tetAt[k][i])];
            for (int c = 0; c < 4; ++c) o[c] = local[k][std::size_t(tv[c])];
        }
    for (const ScalarField& f0 : pieces[0].mesh.fields) {
        const bool point = f0.association == FieldAssociation::Point;
        const std::size_t nc = std::size_t(f0.components);
        std::vector<double> values((point ? out.points.size() : out.tets.size()) * nc, 0.0);
        for (std::size_t k = 0; k < pieces.size(); ++k) {
            const ScalarField* f = pieces[k].mesh.findField(f0.name);
            const std::vector<Index>& at = point ? local[k] : tetAt[k];
            for (std::size_t i = 0; i < at.size(); ++i)
                for (std::size_t c = 0; c < nc; ++c)
                    values[std::size_t(at[i]) * nc + c] = f->values[i * nc + c];
        }
        ScalarField joined;
        joined.name = f0.name;
        joined.association = f0.association;
        joined.values = std::move(values);
        joined.components = f0.components;
        out.fields.push_back(std::move(joined));
    }
    return out;
}

}  // namespace

std::vector<std::string> pvtuPieceFiles(const std::string& path) {
    const std::string bytes = readFileBytes(path);
    pugi::xml_document doc;
    const pugi::xml_parse_result r = doc.load_buffer(bytes.data(), bytes.size());
    if (!r) fail<IoError>(path, ": not XML (", r.description(), " at byte ", r.offset, ")");
    const pugi::xml_node root = doc.child("VTKFile");
    if (!root) fail<IoError>(path, ": no <VTKFile> element");
    if (std::string(root.attribute("type").value()) != "PUnstructuredGrid")
        fail<IoError>(path, ": VTKFile type '", root.attribute("type").value(),
                      "' is not supported (only PUnstructuredGrid)");
    const pugi::xml_node grid = root.child("PUnstructuredGrid");
    if (!grid) fail<IoError>(path, ": no <PUnstructuredGrid> element");
    const fs::path dir = fs::path(path).parent_path();
    std::vector<std::string> files;
    int k = 0;
    for (pugi::xml_node p : grid.children("Piece")) {
        const std::string src = p.attribute("Source").value();
        if (src.empty()) fail<IoError>(path, ": <Piece> ", k, " has no Source");
        const fs::path s(src);
        files.push_back(s.is_absolute() ? s.string() : (dir / s).string());
        ++k;
    }
    if (files.empty()) fail<IoError>(path, ": no <Piece> in <PUnstructuredGrid>");
    return files;
}

TetMesh readPvtuPieces(const std::string& path, const std::vector<int>& which) {
    const std::vector<std::string> files = pvtuPieceFiles(path);
    std::vector<ReadPiece> pieces;
    for (int k : which) {
        if (k < 0 || std::size_t(k) >= files.size())
            fail<IoError>(path, ": piece ", k, " does not exist (it has ", files.size(), ")");
        pieces.push_back(readPiece(files[std::size_t(k)]));
    }
    return join(pieces, path);
}

TetMesh readPvtu(const std::string& path) {
    std::vector<int> all(pvtuPieceFiles(path).size());
    for (std::size_t k = 0; k < all.size(); ++k) all[k] = int(k);
    return readPvtuPieces(path, all);
}

void writePvtu(const TetMesh& mesh, const std::vector<int>& owner, int pieces,
               const std::string& path, const MeshWriteOptions& options) {
    if (owner.size() != mesh.numTets())
        fail<ValueError>("pvtu: ", owner.size(), " owners for ", mesh.numTets(), " tets");
    if (pieces < 1) fail<ValueError>("pvtu: pieces must be at least 1, got ", pieces);
    for (int o : owner)
        if (o < 0 || o >= pieces) fail<ValueError>("pvtu: owner ", o, " is not in 0..", pieces - 1);
    const fs::path pvtu(path);
    const std::string stem = pvtu.stem().string();
    const fs::path dir = pvtu.parent_path() / stem;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) fail<IoError>(dir.string(), ": cannot make the pieces' folder (", ec.message(), ")");

    std::vector<Index> localOf(mesh.numPoints(), kNoIndex);
    std::vector<std::string> sources;
    for (int k = 0; k < pieces; ++k) {
        TetMesh piece;
        std::vector<std::int64_t> pointIds, cellIds;
        for (std::size_t t = 0; t < owner.size(); ++t)
            if (owner[t] == k) {
                cellIds.push_back(std::int64_t(t));
                for (Index v : mesh.tets[t]) localOf[std::size_t(v)] = 0;
            }
        // Vertices in ascending global order: the piece's canonical edge orientations (by id)
        // are the whole grid's.
        for (std::size_t v = 0; v < localOf.size(); ++v)
            if (localOf[v] != kNoIndex) {
                localOf[v] = Index(pointIds.size());
                pointIds.push_back(std::int64_t(v));
                piece.points.push_back(mesh.points[v]);
            }
        piece.tets.reserve(cellIds.size());
        for (std::int64_t t : cellIds) {
            Tet tv = mesh.tets[std::size_t(t)];
            for (Index& v : tv) v = localOf[std::size_t(v)];
            piece.tets.push_back(tv);
        }
        for (const ScalarField& f : mesh.fields) {
            if (f.name == kGlobalPointIds || f.name == kGlobalCellIds) continue;
            const std::size_t nc = std::size_t(f.components);
            const std::vector<std::int64_t>& ids =
                f.association == FieldAssociation::Point ? pointIds : cellIds;
            ScalarField pf;
            pf.name = f.name;
            pf.association = f.association;
            pf.components = f.components;
            pf.values.reserve(ids.size() * nc);
            for (std::int64_t v : ids)
                for (std::size_t c = 0; c < nc; ++c)
                    pf.values.push_back(f.values[std::size_t(v) * nc + c]);
            piece.fields.push_back(std::move(pf));
        }
        for (std::int64_t v : pointIds) localOf[std::size_t(v)] = kNoIndex;
        std::string xml = vtuBytes(piece, options);
        insertArray(xml, "PointData", "GlobalIds=\"GlobalIds\"",
                    int64Array(kGlobalPointIds, pointIds, options));
        insertArray(xml, "CellData", "", int64Array(kGlobalCellIds, cellIds, options));
        const std::string name = stem + "_" + std::to_string(k) + ".vtu";
        writeBytesAtomically((dir / name).string(), xml);
        sources.push_back(stem + "/" + name);
    }

    const char* fieldType = options.float64Fields ? "Float64" : "Float32";
    std::string x =
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" "
        "byte_order=\"";
    x += hostIsBigEndian() ? "BigEndian" : "LittleEndian";
    x += "\" header_type=\"UInt64\">\n  <PUnstructuredGrid GhostLevel=\"0\">\n";
    auto declare = [&](FieldAssociation a) {
        for (const ScalarField& f : mesh.fields) {
            if (f.association != a || f.name == kGlobalPointIds || f.name == kGlobalCellIds)
                continue;
            std::string name;
            for (char c : f.name) {
                if (c == '&')
                    name += "&amp;";
                else if (c == '<')
                    name += "&lt;";
                else if (c == '>')
                    name += "&gt;";
                else if (c == '"')
                    name += "&quot;";
                else
                    name += c;
            }
            x += std::string("      <PDataArray type=\"") + fieldType + "\" Name=\"" + name + "\"" +
                 (f.components == 1
                      ? std::string()
                      : " NumberOfComponents=\"" + std::to_string(f.components) + "\"") +
                 "/>\n";
        }
    };
    x += "    <PPointData GlobalIds=\"GlobalIds\">\n";
    x += std::string("      <PDataArray type=\"Int64\" Name=\"") + kGlobalPointIds + "\"/>\n";
    declare(FieldAssociation::Point);
    x += "    </PPointData>\n    <PCellData>\n";
    x += std::string("      <PDataArray type=\"Int64\" Name=\"") + kGlobalCellIds + "\"/>\n";
    declare(FieldAssociation::Cell);
    x += "    </PCellData>\n    <PPoints>\n"
         "      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n"
         "    </PPoints>\n";
    for (const std::string& s : sources) x += "    <Piece Source=\"" + s + "\"/>\n";
    x += "  </PUnstructuredGrid>\n</VTKFile>\n";
    writeBytesAtomically(path, x);
}

}  // namespace tetcast
