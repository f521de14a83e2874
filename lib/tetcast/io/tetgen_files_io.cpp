#include <tetcast/io/tetgen_files_io.h>

#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/io/detail/ascii_numbers.h>

namespace tetcast {

namespace {

constexpr std::string_view kNamesComment = "tetcast fields:";

/// Tokens of a TetGen text file: whitespace-separated, '#' to the end of the line ignored.
class TetGenCursor {
  public:
    TetGenCursor(std::string_view text, const std::string& name) : mText(text), mName(name) {}

    template <typename... Args>
    [[noreturn]] void error(Args&&... args) const {
        fail<IoError>(mName, ": line ", mLine, ": ", std::forward<Args>(args)...);
    }

    /// The next token; empty at the end of the file.
    std::string_view token() {
        for (;;) {
            while (mPos < mText.size() && detail::isSpace(mText[mPos])) {
                if (mText[mPos] == '\n') ++mLine;
                ++mPos;
            }
            if (mPos < mText.size() && mText[mPos] == '#') {
                const std::size_t e = mText.find('\n', mPos);
                const std::size_t end = e == std::string_view::npos ? mText.size() : e;
                readNames(mText.substr(mPos + 1, end - mPos - 1));
                mPos = end;
                continue;
            }
            break;
        }
        const std::size_t b = mPos;
        while (mPos < mText.size() && !detail::isSpace(mText[mPos]) && mText[mPos] != '#') ++mPos;
        return mText.substr(b, mPos - b);
    }

    std::int64_t integer(const char* what) {
        const std::string_view t = token();
        if (t.empty()) error("truncated: expected ", what);
        std::int64_t v = 0;
        const char* end = t.data() + t.size();
        if (parseNumber(t.data(), end, v) != end)
            error("expected ", what, ", found '", std::string(t.substr(0, 40)), "'");
        return v;
    }

    double real(const char* what) {
        const std::string_view t = token();
        if (t.empty()) error("truncated: expected ", what);
        double v = 0;
        const char* end = t.data() + t.size();
        if (parseNumber(t.data(), end, v) != end)
            error("expected ", what, ", found '", std::string(t.substr(0, 40)), "'");
        return v;
    }

    std::size_t bytesLeft() const { return mText.size() - mPos; }
    const std::vector<std::string>& names() const { return mNames; }

  private:
    void readNames(std::string_view comment) {
        while (!comment.empty() && comment.front() == ' ') comment.remove_prefix(1);
        if (comment.substr(0, kNamesComment.size()) != kNamesComment) return;
        comment.remove_prefix(kNamesComment.size());
        mNames.clear();
        std::string cur;
        auto flush = [&] {
            if (!cur.empty()) mNames.push_back(cur);
            cur.clear();
        };
        for (std::size_t i = 0; i < comment.size(); ++i) {
            const char c = comment[i];
            if (detail::isSpace(c)) {
                flush();
            } else if (c == '%' && i + 2 < comment.size()) {
                int v = 0;
                std::from_chars(comment.data() + i + 1, comment.data() + i + 3, v, 16);
                cur += char(v);
                i += 2;
            } else {
                cur += c;
            }
        }
        flush();
    }

    std::string_view mText;
    std::string mName;
    std::size_t mPos = 0;
    std::size_t mLine = 1;
    std::vector<std::string> mNames;
};

std::string encodeName(const std::string& s) {
    static const char* hex = "0123456789ABCDEF";
    std::string out;
    for (unsigned char c : s) {
        if (c <= ' ' || c == '%' || c == '#' || c >= 127) {
            out += '%';
            out += hex[c >> 4];
            out += hex[c & 15];
        } else {
            out += char(c);
        }
    }
    return out;
}

void appendNumber(std::string& out, double v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof(buf), v);
    out.append(buf, r.ptr);
}

void appendNumber(std::string& out, std::int64_t v) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof(buf), v);
    out.append(buf, r.ptr);
}

}  // namespace

TetMesh readTetGenText(const std::string& nodeText, const std::string& eleText,
                       const std::string& nodeName, const std::string& eleName) {
    TetMesh mesh;
    // .node
    TetGenCursor node(nodeText, nodeName);
    const std::int64_t np = node.integer("the number of points");
    const std::int64_t dim = node.integer("the dimension");
    const std::int64_t nattr = node.integer("the number of attributes");
    const std::int64_t nmark = node.integer("the number of boundary markers");
    if (np < 0 || np > kMaxElements) node.error("bad number of points ", np);
    if (dim != 3) node.error("dimension ", dim, ", expected 3");
    if (nattr < 0 || nattr > 1000) node.error("bad number of attributes ", nattr);
    if (nmark != 0 && nmark != 1) node.error("bad number of boundary markers ", nmark, " (0 or 1)");
    const std::int64_t perPoint = 4 + nattr + nmark;
    // Every number takes at least two bytes: bound the counts by the file size first.
    if (np * perPoint > std::int64_t(node.bytesLeft() / 2 + 1))
        node.error(np, " points cannot fit in the ", node.bytesLeft(), " bytes left");
    mesh.points.resize(std::size_t(np));
    std::vector<std::vector<double>> pointAttr(std::size_t(nattr + nmark),
                                               std::vector<double>(std::size_t(np), 0.0));
    std::int64_t first = 0;
    for (std::int64_t i = 0; i < np; ++i) {
        const std::int64_t id = node.integer("a point id");
        if (i == 0) {
            if (id != 0 && id != 1) node.error("first point id ", id, ", expected 0 or 1");
            first = id;
        }
        if (id != i + first)
            node.error("point id ", id, ", expected ", i + first, " (ids must be consecutive)");
        Vec3d& p = mesh.points[std::size_t(i)];
        p.x = node.real("an x coordinate");
        p.y = node.real("a y coordinate");
        p.z = node.real("a z coordinate");
        for (std::int64_t k = 0; k < nattr + nmark; ++k)
            pointAttr[std::size_t(k)][std::size_t(i)] =
                k < nattr ? node.real("an attribute") : double(node.integer("a boundary marker"));
    }
    const std::vector<std::string> pointNames = node.names();

    // .ele
    TetGenCursor ele(eleText, eleName);
    const std::int64_t nt = ele.integer("the number of tets");
    const std::int64_t corners = ele.integer("the number of nodes per tet");
    const std::int64_t tattr = ele.integer("the number of attributes");
    if (nt < 0 || nt > kMaxElements) ele.error("bad number of tets ", nt);
    if (corners != 4 && corners != 10) ele.error(corners, " nodes per tet, expected 4 or 10");
    if (tattr < 0 || tattr > 1000) ele.error("bad number of attributes ", tattr);
    if (nt * (1 + corners + tattr) > std::int64_t(ele.bytesLeft() / 2 + 1))
        ele.error(nt, " tets cannot fit in the ", ele.bytesLeft(), " bytes left");
    mesh.tets.resize(std::size_t(nt));
    std::vector<std::vector<double>> tetAttr(std::size_t(tattr),
                                             std::vector<double>(std::size_t(nt), 0.0));
    std::int64_t firstTet = 0;
    for (std::int64_t i = 0; i < nt; ++i) {
        const std::int64_t id = ele.integer("a tet id");
        if (i == 0) {
            // Bounded, so that i + firstTet cannot overflow.
            if (id < -kMaxElements || id > kMaxElements)
                ele.error("first tet id ", id, " is outside +-", kMaxElements);
            firstTet = id;
        }
        if (id != i + firstTet)
            ele.error("tet id ", id, ", expected ", i + firstTet, " (ids must be consecutive)");
        for (std::int64_t k = 0; k < corners; ++k) {
            const std::int64_t raw = ele.integer("a vertex id");
            if (k >= 4) continue;
            // Compared before subtracting: raw - first overflows for raw = INT64_MIN.
            if (raw < first || raw - first >= np)
                ele.error("tet ", id, ": vertex id ", raw, " out of range [", first, ", ",
                          np + first, ")");
            const std::int64_t v = raw - first;
            mesh.tets[std::size_t(i)][std::size_t(k)] = Index(v);
        }
        for (std::int64_t k = 0; k < tattr; ++k)
            tetAttr[std::size_t(k)][std::size_t(i)] = ele.real("an attribute");
    }
    const std::vector<std::string> tetNames = ele.names();

    for (std::size_t k = 0; k < pointAttr.size(); ++k) {
        std::string name =
            std::int64_t(k) < nattr ? "attr" + std::to_string(k) : std::string("marker");
        if (std::int64_t(k) < nattr && k < pointNames.size()) name = pointNames[k];
        mesh.addField(name, FieldAssociation::Point, std::move(pointAttr[k]));
    }
    for (std::size_t k = 0; k < tetAttr.size(); ++k) {
        std::string name = k == 0 ? std::string("region") : "region" + std::to_string(k);
        if (k < tetNames.size()) name = tetNames[k];
        mesh.addField(name, FieldAssociation::Cell, std::move(tetAttr[k]));
    }
    return mesh;
}

TetMesh readTetGenFiles(const std::string& nodePath, const std::string& elePath) {
    return readTetGenText(readFileBytes(nodePath), readFileBytes(elePath), nodePath, elePath);
}

std::pair<std::string, std::string> tetGenTexts(const TetMesh& mesh) {
    // One attribute per component: a vector field "v" becomes attributes "v:0", "v:1", ...
    // (which a scene's "field" names as it would the vector's components).
    struct Column {
        const ScalarField* field;
        int component;
    };
    std::vector<Column> pf, cf;
    for (const auto& f : mesh.fields)
        for (int k = 0; k < f.components; ++k)
            (f.association == FieldAssociation::Point ? pf : cf).push_back({&f, k});
    auto namesLine = [](const std::vector<Column>& fs) {
        std::string s = "# " + std::string(kNamesComment);
        for (const auto& c : fs)
            s += " " + encodeName(c.field->components == 1
                                      ? c.field->name
                                      : c.field->name + ":" + std::to_string(c.component));
        return s + "\n";
    };
    auto value = [](const Column& c, std::size_t i) {
        return c.field->values[i * std::size_t(c.field->components) + std::size_t(c.component)];
    };
    std::string node = "# TetGen .node file written by tetcast\n" + namesLine(pf);
    node += std::to_string(mesh.points.size()) + " 3 " + std::to_string(pf.size()) + " 0\n";
    for (std::size_t i = 0; i < mesh.points.size(); ++i) {
        appendNumber(node, std::int64_t(i + 1));
        for (int k = 0; k < 3; ++k) {
            node += ' ';
            appendNumber(node, mesh.points[i][std::size_t(k)]);
        }
        for (const auto& c : pf) {
            node += ' ';
            appendNumber(node, value(c, i));
        }
        node += '\n';
    }
    std::string ele = "# TetGen .ele file written by tetcast\n" + namesLine(cf);
    ele += std::to_string(mesh.tets.size()) + " 4 " + std::to_string(cf.size()) + "\n";
    for (std::size_t i = 0; i < mesh.tets.size(); ++i) {
        appendNumber(ele, std::int64_t(i + 1));
        for (int k = 0; k < 4; ++k) {
            ele += ' ';
            appendNumber(ele, std::int64_t(mesh.tets[i][std::size_t(k)]) + 1);
        }
        for (const auto& c : cf) {
            ele += ' ';
            appendNumber(ele, value(c, i));
        }
        ele += '\n';
    }
    return {std::move(node), std::move(ele)};
}

void writeTetGenFiles(const TetMesh& mesh, const std::string& nodePath,
                      const std::string& elePath) {
    // Not a structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
    const std::pair<std::string, std::string> texts = tetGenTexts(mesh);
    const std::string& node = texts.first;
    const std::string& ele = texts.second;
    // Both or neither: the .node goes to its temp name, the .ele is written, then the .node
    // is renamed; if anything fails after the .ele landed, it is removed again.
    bool eleWritten = false;
    try {
        writeFileAtomically(nodePath, [&](const std::string& tmp) {
            std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
            out.write(node.data(), std::streamsize(node.size()));
            out.flush();
            if (!out) fail<IoError>(nodePath, ": write failed (disk full or not writable?)");
            writeBytesAtomically(elePath, ele);
            eleWritten = true;
        });
    } catch (...) {
        if (eleWritten) std::remove(elePath.c_str());
        throw;
    }
}

}  // namespace tetcast
