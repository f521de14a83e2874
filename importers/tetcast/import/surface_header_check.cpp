#include <tetcast/import/surface_header_check.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <vector>

#include <tetcast/core/error.h>

namespace tetcast {
namespace {

bool isSpace(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

/// A cursor over the bytes, by whitespace-separated tokens and by lines.
class Cursor {
  public:
    explicit Cursor(std::string_view s) : mS(s) {}
    bool atEnd() const { return mPos >= mS.size(); }
    std::size_t pos() const { return mPos; }
    std::size_t left() const { return mS.size() - mPos; }
    /// Next token on the current line ("" at the end of the line, not consuming the newline).
    std::string_view tokenOnLine() {
        while (mPos < mS.size() && isSpace(mS[mPos]) && mS[mPos] != '\n') ++mPos;
        const std::size_t b = mPos;
        while (mPos < mS.size() && !isSpace(mS[mPos])) ++mPos;
        return mS.substr(b, mPos - b);
    }
    /// Next token anywhere ("" at the end of the file).
    std::string_view token() {
        while (mPos < mS.size() && isSpace(mS[mPos])) ++mPos;
        return tokenOnLine();
    }
    /// The rest of the current line, newline consumed.
    std::string_view line() {
        const std::size_t b = mPos;
        while (mPos < mS.size() && mS[mPos] != '\n') ++mPos;
        std::string_view l = mS.substr(b, mPos - b);
        if (mPos < mS.size()) ++mPos;
        if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
        return l;
    }
    void skip(std::size_t n) { mPos += n; }
    const char* data() const { return mS.data() + mPos; }

  private:
    std::string_view mS;
    std::size_t mPos = 0;
};

std::string shown(std::string_view t) {
    if (t.empty()) return "nothing (end of file)";
    std::string s(t.substr(0, 40));
    for (char& c : s)
        if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
    return "'" + s + (t.size() > 40 ? "...'" : "'");
}

/// A decimal count: digits only (no sign, no exponent), at most 2^53.
bool parseCount(std::string_view t, std::uint64_t& out) {
    if (t.empty() || t.size() > 16) return false;
    std::uint64_t v = 0;
    for (char c : t) {
        if (c < '0' || c > '9') return false;
        v = v * 10 + std::uint64_t(c - '0');
    }
    out = v;
    return true;
}

/// A signed decimal integer of at most 18 digits.
bool parseInteger(std::string_view t, std::int64_t& out) {
    bool neg = false;
    if (!t.empty() && (t[0] == '-' || t[0] == '+')) {
        neg = t[0] == '-';
        t.remove_prefix(1);
    }
    if (t.empty() || t.size() > 18) return false;
    std::int64_t v = 0;
    for (char c : t) {
        if (c < '0' || c > '9') return false;
        v = v * 10 + (c - '0');
    }
    out = neg ? -v : v;
    return true;
}

bool parseNumber(std::string_view t) {
    if (t.empty() || t.size() > 64) return false;
    char buf[65];
    std::memcpy(buf, t.data(), t.size());
    buf[t.size()] = '\0';
    char* end = nullptr;
    errno = 0;
    const double d = std::strtod(buf, &end);
    return end == buf + t.size() && std::isfinite(d);
}

// ---- OFF -----------------------------------------------------------------------------------

void checkOff(const std::string& path, std::string_view bytes, std::string* canonical) {
    Cursor c(bytes);
    auto bad = [&](const std::string& what) { fail<IoError>(path, ": ", what); };
    // Comments may precede the keyword.
    std::string_view key = c.token();
    while (!key.empty() && key[0] == '#') {
        c.line();
        key = c.token();
    }
    // [ST][C][N][4][n]OFF, perhaps followed by BINARY on the same line.
    if (key.size() < 3 || key.substr(key.size() - 3) != "OFF")
        bad("cannot parse: not an OFF file (the first word is " + shown(key) + ", expected OFF)");
    const std::string_view prefix = key.substr(0, key.size() - 3);
    for (char ch : prefix)
        if (std::strchr("STCN4n", ch) == nullptr) bad("unknown OFF header keyword " + shown(key));
    std::vector<std::string_view> words;
    for (std::string_view t = c.tokenOnLine(); !t.empty(); t = c.tokenOnLine()) words.push_back(t);
    // "OFF # comment": the comment holds no counts (found by fuzz/fuzz_off.cpp).
    words.erase(
        std::find_if(words.begin(), words.end(), [](std::string_view w) { return w[0] == '#'; }),
        words.end());
    if (!words.empty() && words[0] == "BINARY")
        bad("binary OFF is not supported (OpenMesh reads it without bounds): convert it to ASCII "
            "OFF or PLY");
    if (prefix.find('n') != std::string_view::npos) {
        // nOFF: the dimension comes first.
        std::uint64_t dim = 0;
        std::string_view t = words.empty() ? c.token() : words.front();
        if (!words.empty()) words.erase(words.begin());
        if (!parseCount(t, dim) || dim != 3)
            bad("nOFF dimension is " + shown(t) + "; only 3 is supported");
    }
    // The counts: on the keyword's line or the next non-comment line.
    while (words.empty() && !c.atEnd()) {
        std::string_view t = c.tokenOnLine();
        if (t.empty()) {
            c.line();
            continue;
        }
        if (t[0] == '#') {
            c.line();
            continue;
        }
        for (; !t.empty(); t = c.tokenOnLine()) words.push_back(t);
    }
    std::uint64_t nv = 0, nf = 0, ne = 0;
    const char* names[] = {"vertex count", "face count", "edge count"};
    std::uint64_t* counts[] = {&nv, &nf, &ne};
    if (words.size() < 2) bad("the OFF header has no vertex and face counts");
    for (std::size_t k = 0; k < 3 && k < words.size(); ++k) {
        if (words[k][0] == '#') break;
        if (!parseCount(words[k], *counts[k]))
            bad(std::string("the OFF header's ") + names[k] + " is " + shown(words[k]) +
                ", expected a non-negative integer");
    }
    c.line();
    if (canonical) *canonical = "OFF\n" + std::to_string(nv) + " " + std::to_string(nf) + " 0\n";
    auto emit = [&](std::string_view t, char end) {
        if (!canonical) return;
        canonical->append(t.data(), t.size());
        canonical->push_back(end);
    };
    // A vertex needs at least "0 0 0" and a face "1 0": bound the counts by the bytes left.
    const std::uint64_t left = c.left();
    if (nv > left / 5 || nf > left / 3 || nv * 5 + nf * 3 > left + 2)
        bad("the header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
            " faces, more than the " + std::to_string(bytes.size()) +
            "-byte file can hold (truncated?)");
    // Vertices: one a line, at least three numbers.
    for (std::uint64_t v = 0; v < nv; ++v) {
        std::string_view t;
        while (!c.atEnd()) {
            t = c.tokenOnLine();
            if (!t.empty() && t[0] != '#') break;
            c.line();
            t = {};
        }
        if (t.empty())
            bad("truncated: the header declares " + std::to_string(nv) +
                " vertices, the file holds " + std::to_string(v));
        for (int k = 0; k < 3; ++k) {
            if (k > 0) t = c.tokenOnLine();
            if (!parseNumber(t))
                bad("vertex " + std::to_string(v) + ": coordinate " + std::to_string(k) + " is " +
                    shown(t) + ", expected a finite number");
            emit(t, k < 2 ? ' ' : '\n');
        }
        c.line();
    }
    // Faces: a corner count, that many vertex ids (OpenMesh reads them across lines), then
    // anything (a colour) to the end of the line.
    for (std::uint64_t f = 0; f < nf; ++f) {
        std::string_view t = c.token();
        while (!t.empty() && t[0] == '#') {
            c.line();
            t = c.token();
        }
        std::int64_t n = 0;
        if (t.empty())
            bad("truncated: the header declares " + std::to_string(nf) + " faces, the file holds " +
                std::to_string(f));
        if (!parseInteger(t, n) || n < 1)
            bad("face " + std::to_string(f) + ": corner count " + shown(t) +
                ", expected a positive integer");
        if (std::uint64_t(n) > c.left() / 2 + 1)
            bad("face " + std::to_string(f) + ": " + std::to_string(n) +
                " corners, more than the rest of the file can hold");
        emit(t, ' ');
        for (std::int64_t k = 0; k < n; ++k) {
            const std::string_view id = c.token();
            std::int64_t i = 0;
            if (!parseInteger(id, i) || i < 0 || std::uint64_t(i) >= nv)
                bad("face " + std::to_string(f) + ": vertex id " + shown(id) + " is not in 0.." +
                    std::to_string(nv == 0 ? 0 : nv - 1));
            emit(id, k + 1 < n ? ' ' : '\n');
        }
        c.line();
    }
}

// ---- PLY -----------------------------------------------------------------------------------

int plyTypeSize(std::string_view t) {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" ||
        t == "float32")
        return 4;
    if (t == "double" || t == "float64") return 8;
    return 0;
}
bool plyTypeSigned(std::string_view t) {
    return t == "char" || t == "int8" || t == "short" || t == "int16" || t == "int" || t == "int32";
}

struct PlyProperty {
    std::string name;
    int size = 0;       ///< scalar, or the list's item
    int countSize = 0;  ///< 0: a scalar
    bool countSigned = false;
    bool itemSigned = false, itemFloat = false;
};
struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> props;
};

std::int64_t readBinaryCount(const unsigned char* p, int size, bool isSigned, bool big) {
    std::uint64_t u = 0;
    for (int i = 0; i < size; ++i)
        u |= std::uint64_t(p[big ? i : size - 1 - i]) << (8 * (size - 1 - i));
    if (isSigned && size < 8 && (u >> (8 * size - 1)) != 0)
        return std::int64_t(u) - (std::int64_t(1) << (8 * size));
    return std::int64_t(u);
}

void checkPly(const std::string& path, std::string_view bytes) {
    Cursor c(bytes);
    auto bad = [&](const std::string& what) { fail<IoError>(path, ": ", what); };
    if (c.line() != "ply") bad("cannot parse: not a PLY file (the first line is not 'ply')");
    enum { Ascii, Little, Big } format = Ascii;
    bool haveFormat = false, ended = false;
    std::vector<PlyElement> elements;
    // The header is text; a megabyte of it is far more than any real file has.
    const std::size_t headerLimit = std::size_t(1) << 20;
    while (!c.atEnd() && c.pos() < headerLimit) {
        const std::string_view text = c.line();
        // Header lines are text; OpenMesh compares names as C strings (a NUL cuts them).
        for (char ch : text)
            if ((static_cast<unsigned char>(ch) < 32 && ch != '\t') || ch == 127)
                bad("the PLY header holds a control character (byte " +
                    std::to_string(int(static_cast<unsigned char>(ch))) + ") in line " +
                    shown(text));
        Cursor l(text);
        const std::string_view word = l.token();
        if (word == "end_header") {
            ended = true;
            break;
        }
        if (word.empty() || word == "comment" || word == "obj_info") continue;
        if (word == "format") {
            const std::string_view f = l.token();
            if (f == "ascii")
                format = Ascii;
            else if (f == "binary_little_endian")
                format = Little;
            else if (f == "binary_big_endian")
                format = Big;
            else
                bad("unknown PLY format " + shown(f));
            // OpenMesh reads the version as a float: one that does not parse (1e300, abc) left
            // its stream failed and its header loop spinning (found by fuzz/fuzz_ply.cpp).
            const std::string_view v = l.token();
            if (!parseNumber(v) || std::strtod(std::string(v).c_str(), nullptr) != 1.0)
                bad("PLY format version " + shown(v) + ", expected 1.0");
            haveFormat = true;
        } else if (word == "element") {
            PlyElement e;
            e.name = std::string(l.token());
            const std::string_view n = l.token();
            if (e.name.empty() || !parseCount(n, e.count))
                bad("element " + shown(e.name) + ": count " + shown(n) +
                    ", expected a non-negative integer");
            elements.push_back(std::move(e));
        } else if (word == "property") {
            if (elements.empty()) bad("a property before any element in the PLY header");
            PlyProperty p;
            std::string_view t = l.token();
            if (t == "list") {
                const std::string_view ct = l.token(), it = l.token();
                p.countSize = plyTypeSize(ct);
                p.countSigned = plyTypeSigned(ct);
                p.size = plyTypeSize(it);
                p.itemSigned = plyTypeSigned(it);
                p.itemFloat = it == "float" || it == "float32" || it == "double" || it == "float64";
                if (p.countSize == 0 || p.countSize == 8 || ct == "float" || ct == "float32")
                    bad("element " + elements.back().name + ": list count type " + shown(ct) +
                        " is not an integer type");
                if (p.size == 0)
                    bad("element " + elements.back().name + ": unknown list item type " +
                        shown(it));
            } else {
                p.size = plyTypeSize(t);
                if (p.size == 0)
                    bad("element " + elements.back().name + ": unknown property type " + shown(t));
            }
            p.name = std::string(l.token());
            elements.back().props.push_back(std::move(p));
        } else {
            bad("unknown PLY header line starting with " + shown(word) +
                " (no end_header before the data?)");
        }
    }
    if (!ended) bad("the PLY header has no end_header line (truncated, or not a PLY file)");
    if (!haveFormat) bad("the PLY header has no format line");
    for (const PlyElement& e : elements)
        if (e.count > 0 && e.props.empty())
            bad("element " + e.name + ": " + std::to_string(e.count) +
                " instances but no properties");
    // Every instance takes at least a byte (binary) or a token of two bytes (ASCII, the
    // last perhaps one): bound the counts before walking them.
    std::uint64_t total = 0;
    for (const PlyElement& e : elements) {
        std::uint64_t least = 0;
        for (const PlyProperty& p : e.props) least += p.countSize ? p.countSize : p.size;
        if (format == Ascii) least = e.props.size();
        if (e.count > c.left() / least || (total += e.count * least) > c.left() + 1)
            bad("element " + e.name + ": the header declares " + std::to_string(e.count) +
                ", more than the " + std::to_string(bytes.size()) +
                "-byte file can hold (truncated?)");
    }
    std::uint64_t vertexCount = 0;
    for (const PlyElement& e : elements)
        if (e.name == "vertex") vertexCount = e.count;
    for (const PlyElement& e : elements) {
        // OpenMesh reads a face's corners as ints and indexes with them: each must name a vertex.
        const bool faces = e.name == "face";
        auto badCorner = [&](std::uint64_t i, const std::string& id) {
            bad("face " + std::to_string(i) + ": vertex id " + id + " is not in 0.." +
                std::to_string(vertexCount == 0 ? 0 : vertexCount - 1));
        };
        bool hasList = false;
        std::uint64_t scalarBytes = 0;
        for (const PlyProperty& p : e.props) {
            hasList |= p.countSize != 0;
            scalarBytes += p.size;
        }
        auto truncated = [&](std::uint64_t i) {
            bad("truncated: element " + e.name + " " + std::to_string(i) + " of " +
                std::to_string(e.count) + " ends past the end of the file");
        };
        if (format != Ascii && !hasList) {
            if (c.left() / scalarBytes < e.count) truncated(c.left() / scalarBytes);
            c.skip(e.count * scalarBytes);
            continue;
        }
        for (std::uint64_t i = 0; i < e.count; ++i) {
            for (const PlyProperty& p : e.props) {
                if (format != Ascii) {
                    std::uint64_t items = 1;
                    if (p.countSize) {
                        if (c.left() < std::uint64_t(p.countSize)) truncated(i);
                        const std::int64_t n =
                            readBinaryCount(reinterpret_cast<const unsigned char*>(c.data()),
                                            p.countSize, p.countSigned, format == Big);
                        c.skip(std::size_t(p.countSize));
                        if (n < 0)
                            bad("element " + e.name + " " + std::to_string(i) + ": list " + p.name +
                                " has a negative length (" + std::to_string(n) + ")");
                        items = std::uint64_t(n);
                    }
                    if (c.left() / std::uint64_t(p.size) < items) truncated(i);
                    if (faces && p.countSize && !p.itemFloat && p.size < 8) {
                        for (std::uint64_t k = 0; k < items; ++k) {
                            const std::int64_t id = readBinaryCount(
                                reinterpret_cast<const unsigned char*>(c.data()) + k * p.size,
                                p.size, p.itemSigned, format == Big);
                            if (id < 0 || std::uint64_t(id) >= vertexCount)
                                badCorner(i, std::to_string(id));
                        }
                    }
                    c.skip(items * std::uint64_t(p.size));
                    continue;
                }
                std::uint64_t items = 1;
                if (p.countSize) {
                    const std::string_view t = c.token();
                    if (t.empty()) truncated(i);
                    std::int64_t n = 0;
                    if (!parseInteger(t, n) || n < 0)
                        bad("element " + e.name + " " + std::to_string(i) + ": list " + p.name +
                            " length is " + shown(t) + ", expected a non-negative integer");
                    if (std::uint64_t(n) > c.left() / 2 + 1) truncated(i);
                    items = std::uint64_t(n);
                }
                for (std::uint64_t k = 0; k < items; ++k) {
                    const std::string_view t = c.token();
                    if (t.empty()) truncated(i);
                    if (!parseNumber(t))
                        bad("element " + e.name + " " + std::to_string(i) + ": property " + p.name +
                            " is " + shown(t) + ", expected a number");
                    std::int64_t id = 0;
                    if (faces && p.countSize &&
                        (!parseInteger(t, id) || id < 0 || std::uint64_t(id) >= vertexCount))
                        badCorner(i, shown(t));
                }
            }
        }
    }
}

// ---- OBJ -----------------------------------------------------------------------------------

/// Every face line ("f" or "fo") has at least three corners, each v, v/vt, v//vn or v/vt/vn
/// with integer (perhaps negative) indices: OpenMesh 9 asserts (aborts the process) on a
/// face whose corners it cannot parse, such as "f /1 2 3" (found by fuzz/fuzz_obj.cpp).
void checkObj(const std::string& path, std::string_view bytes) {
    Cursor c(bytes);
    auto isIndex = [](std::string_view t, bool optional) {
        if (t.empty()) return optional;
        std::int64_t v = 0;
        return parseInteger(t, v) && v != 0;
    };
    for (std::uint64_t lineNo = 1; !c.atEnd(); ++lineNo) {
        Cursor l(c.line());
        const std::string_view word = l.token();
        if (word != "f" && word != "fo") continue;
        int corners = 0;
        for (std::string_view t = l.token(); !t.empty() && t[0] != '#'; t = l.token()) {
            const std::size_t s1 = t.find('/');
            const std::size_t s2 = s1 == std::string_view::npos ? s1 : t.find('/', s1 + 1);
            const bool ok =
                isIndex(t.substr(0, s1), false) &&
                (s1 == std::string_view::npos ||
                 (isIndex(t.substr(s1 + 1, s2 == std::string_view::npos ? s2 : s2 - s1 - 1),
                          s2 != std::string_view::npos) &&
                  (s2 == std::string_view::npos || isIndex(t.substr(s2 + 1), false))));
            if (!ok)
                fail<IoError>(path, ": line ", lineNo, ": face corner ", shown(t),
                              ", expected v, v/vt, v//vn or v/vt/vn with non-zero integers");
            ++corners;
        }
        if (corners < 3)
            fail<IoError>(path, ": line ", lineNo, ": a face of ", corners,
                          " corners, need at least 3");
    }
}

}  // namespace

std::string checkedOffText(const std::string& path, const std::string& bytes) {
    std::string text;
    checkOff(path, bytes, &text);
    return text;
}

void checkSurfaceHeader(const std::string& path, const std::string& ext, const std::string& bytes) {
    if (ext == "off") checkOff(path, bytes, nullptr);
    if (ext == "ply") checkPly(path, bytes);
    if (ext == "obj") checkObj(path, bytes);
}

}  // namespace tetcast
