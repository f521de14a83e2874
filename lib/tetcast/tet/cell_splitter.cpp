#include <tetcast/tet/cell_splitter.h>

#include <algorithm>
#include <initializer_list>
#include <map>
#include <utility>

#include <tetcast/core/error.h>

namespace tetcast {

/// A polyhedron as faces of local node indices, all wound alike (all outward or all inward:
/// the split only compares the signs of its tets with each other).
struct CellSplitter::Shape {
    static constexpr int kMaxVerts = 32, kMaxFaces = 16, kMaxFaceVerts = 64;
    std::uint8_t numVerts = 0, numFaces = 0;
    std::uint8_t verts[kMaxVerts] = {};
    std::uint8_t faceStart[kMaxFaces + 1] = {};
    std::uint8_t faceVerts[kMaxFaceVerts] = {};
};

namespace {

using Shape = CellSplitter::Shape;
using Polygon = std::vector<int>;

Shape makeShape(const std::vector<Polygon>& faces) {
    Shape s;
    if (faces.size() > std::size_t(Shape::kMaxFaces)) throw std::logic_error("shape: faces");
    std::vector<int> verts;
    std::size_t fv = 0;
    for (const Polygon& f : faces) {
        s.faceStart[s.numFaces++] = std::uint8_t(fv);
        for (int v : f) {
            if (fv >= std::size_t(Shape::kMaxFaceVerts)) throw std::logic_error("shape: verts");
            s.faceVerts[fv++] = std::uint8_t(v);
            if (std::find(verts.begin(), verts.end(), v) == verts.end()) verts.push_back(v);
        }
    }
    s.faceStart[s.numFaces] = std::uint8_t(fv);
    if (verts.size() > std::size_t(Shape::kMaxVerts)) throw std::logic_error("shape: verts");
    for (int v : verts) s.verts[s.numVerts++] = std::uint8_t(v);
    return s;
}

// Linear cells, in VTK's node order. The wedge's faces are wound the other way from the
// hexahedron's (VTK's wedge is mirrored): only consistency within a cell matters.
const std::vector<Polygon> kTetFaces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
const std::vector<Polygon> kHexFaces = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                        {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
const std::vector<Polygon> kWedgeFaces = {
    {0, 1, 2}, {3, 5, 4}, {0, 3, 4, 1}, {1, 4, 5, 2}, {2, 5, 3, 0}};
const std::vector<Polygon> kPyramidFaces = {
    {0, 3, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};

// An n-gonal prism: bottom 0..n-1, top n..2n-1, as the hexahedron's faces.
std::vector<Polygon> prismFaces(int n) {
    std::vector<Polygon> f;
    Polygon bottom, top;
    for (int i = n - 1; i >= 0; --i) bottom.push_back(i);
    // The hexahedron's bottom is 0,3,2,1: start at 0.
    std::rotate(bottom.begin(), bottom.end() - 1, bottom.end());
    for (int i = 0; i < n; ++i) top.push_back(n + i);
    f.push_back(bottom);
    f.push_back(top);
    for (int i = 0; i < n; ++i) f.push_back({i, (i + 1) % n, (i + 1) % n + n, i + n});
    return f;
}

using MidMap = std::map<std::pair<int, int>, int>;
MidMap midMap(std::initializer_list<std::array<int, 3>> edges) {
    MidMap m;
    for (const auto& e : edges) {
        m[{e[0], e[1]}] = e[2];
        m[{e[1], e[0]}] = e[2];
    }
    return m;
}

// A quadratic cell cut on its mid-edge nodes: a corner cell at each corner (the corner and
// the mid-nodes of its edges) and the inner polyhedron of the mid-nodes. The corner's mid-
// nodes are ordered by walking the faces around it: face (.. p, c, n ..) links p to n.
std::vector<Shape> quadraticShapes(const std::vector<Polygon>& faces, int corners,
                                   const MidMap& mid) {
    std::vector<Shape> shapes;
    std::vector<Polygon> inner;
    for (const Polygon& f : faces) {
        Polygon p;
        for (std::size_t i = 0; i < f.size(); ++i)
            p.push_back(mid.at({f[i], f[(i + 1) % f.size()]}));
        inner.push_back(p);
    }
    for (int c = 0; c < corners; ++c) {
        std::map<int, int> link;
        std::vector<Polygon> cornerFaces;
        for (const Polygon& f : faces) {
            const auto it = std::find(f.begin(), f.end(), c);
            if (it == f.end()) continue;
            const std::size_t i = std::size_t(it - f.begin());
            const int p = f[(i + f.size() - 1) % f.size()], n = f[(i + 1) % f.size()];
            link[p] = n;
            cornerFaces.push_back({mid.at({c, p}), c, mid.at({c, n})});
        }
        Polygon ring;
        int v = link.begin()->first;
        for (std::size_t k = 0; k < link.size(); ++k) {
            ring.push_back(mid.at({c, v}));
            v = link.at(v);
        }
        cornerFaces.push_back(ring);
        shapes.push_back(makeShape(cornerFaces));
        std::reverse(ring.begin(), ring.end());
        inner.push_back(ring);
    }
    shapes.push_back(makeShape(inner));
    return shapes;
}

// The eight sub-hexes of a triquadratic hex, found by the nodes' parametric coordinates.
std::vector<Shape> triquadraticHexShapes() {
    static const int kPcoords2[27][3] = {
        {0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}, {0, 0, 2}, {2, 0, 2}, {2, 2, 2},
        {0, 2, 2}, {1, 0, 0}, {2, 1, 0}, {1, 2, 0}, {0, 1, 0}, {1, 0, 2}, {2, 1, 2},
        {1, 2, 2}, {0, 1, 2}, {0, 0, 1}, {2, 0, 1}, {2, 2, 1}, {0, 2, 1}, {0, 1, 1},
        {2, 1, 1}, {1, 0, 1}, {1, 2, 1}, {1, 1, 0}, {1, 1, 2}, {1, 1, 1}};
    auto nodeAt = [](int x, int y, int z) {
        for (int i = 0; i < 27; ++i)
            if (kPcoords2[i][0] == x && kPcoords2[i][1] == y && kPcoords2[i][2] == z) return i;
        throw std::logic_error("triquadratic hex: no node");
    };
    std::vector<Shape> shapes;
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) {
                int node[8];
                for (int c = 0; c < 8; ++c)
                    node[c] = nodeAt(i + kPcoords2[c][0] / 2, j + kPcoords2[c][1] / 2,
                                     k + kPcoords2[c][2] / 2);
                std::vector<Polygon> f = kHexFaces;
                for (Polygon& p : f)
                    for (int& v : p) v = node[v];
                shapes.push_back(makeShape(f));
            }
    return shapes;
}

struct CellKind {
    int nodes = -1;  // -1: unknown type; 0: variable (polygons and such)
    bool volume = false;
    std::vector<Shape> shapes;  // empty for a volume type that is not supported
    std::vector<int> remap;     // node order to the shapes' (voxel to hexahedron)
};

std::array<CellKind, CellSplitter::kMaxType + 1> makeKinds() {
    std::array<CellKind, CellSplitter::kMaxType + 1> k;
    auto flat = [&](int type, int nodes) { k[std::size_t(type)].nodes = nodes; };
    // Not volumes: vertex, poly-vertex, line, poly-line, triangle, strip, polygon, pixel, quad,
    // and the quadratic and higher-order curves and surfaces.
    flat(0, 0);
    flat(1, 1);
    flat(2, 0);
    flat(3, 2);
    flat(4, 0);
    flat(5, 3);
    flat(6, 0);
    flat(7, 0);
    flat(8, 4);
    flat(9, 4);
    flat(21, 3);
    flat(22, 6);
    flat(23, 8);
    flat(28, 9);
    flat(30, 6);
    flat(34, 7);
    flat(35, 4);
    flat(36, 0);
    for (int t : {68, 69, 70, 75, 76, 77}) flat(t, 0);
    auto vol = [&](int type, int nodes, std::vector<Shape> shapes) {
        CellKind& c = k[std::size_t(type)];
        c.nodes = nodes;
        c.volume = true;
        c.shapes = std::move(shapes);
    };
    vol(10, 4, {makeShape(kTetFaces)});
    vol(11, 8, {makeShape(kHexFaces)});
    k[11].remap = {0, 1, 3, 2, 4, 5, 7, 6};
    vol(12, 8, {makeShape(kHexFaces)});
    vol(13, 6, {makeShape(kWedgeFaces)});
    vol(14, 5, {makeShape(kPyramidFaces)});
    vol(15, 10, {makeShape(prismFaces(5))});
    vol(16, 12, {makeShape(prismFaces(6))});
    vol(24, 10,
        quadraticShapes(
            kTetFaces, 4,
            midMap({{0, 1, 4}, {1, 2, 5}, {2, 0, 6}, {0, 3, 7}, {1, 3, 8}, {2, 3, 9}})));
    vol(25, 20,
        quadraticShapes(kHexFaces, 8,
                        midMap({{0, 1, 8},
                                {1, 2, 9},
                                {2, 3, 10},
                                {3, 0, 11},
                                {4, 5, 12},
                                {5, 6, 13},
                                {6, 7, 14},
                                {7, 4, 15},
                                {0, 4, 16},
                                {1, 5, 17},
                                {2, 6, 18},
                                {3, 7, 19}})));
    vol(26, 15,
        quadraticShapes(kWedgeFaces, 6,
                        midMap({{0, 1, 6},
                                {1, 2, 7},
                                {2, 0, 8},
                                {3, 4, 9},
                                {4, 5, 10},
                                {5, 3, 11},
                                {0, 3, 12},
                                {1, 4, 13},
                                {2, 5, 14}})));
    vol(27, 13,
        quadraticShapes(kPyramidFaces, 5,
                        midMap({{0, 1, 5},
                                {1, 2, 6},
                                {2, 3, 7},
                                {3, 0, 8},
                                {0, 4, 9},
                                {1, 4, 10},
                                {2, 4, 11},
                                {3, 4, 12}})));
    vol(29, 27, triquadraticHexShapes());
    // Volumes not split: quadratic-linear and biquadratic wedges and hexes, the triquadratic
    // pyramid, convex point sets, polyhedra, Lagrange and Bezier volumes.
    for (int t : {31, 32, 33, 37, 41, 42, 71, 72, 73, 74, 78, 79, 80, 81}) {
        k[std::size_t(t)].nodes = 0;
        k[std::size_t(t)].volume = true;
    }
    return k;
}

const std::array<CellKind, CellSplitter::kMaxType + 1>& kinds() {
    static const auto k = makeKinds();
    return k;
}

const CellKind* kindOf(std::int64_t type) {
    if (type < 0 || type > CellSplitter::kMaxType) return nullptr;
    const CellKind& k = kinds()[std::size_t(type)];
    return k.nodes < 0 ? nullptr : &k;
}

// A cone tet and its orientation.
struct ConeTet {
    Tet t;
    double orient;
};

// The triangles of face f, from its vertex of smallest id (a fan), into tri[]; returns the
// count. Triangles of collapsed nodes (a repeated id) are left out.
int triangulateFace(const Shape& s, const std::int64_t* g, int f, Index (*tri)[3]) {
    const int b = s.faceStart[f], m = s.faceStart[f + 1] - b;
    int first = 0;
    for (int i = 1; i < m; ++i)
        if (g[s.faceVerts[b + i]] < g[s.faceVerts[b + first]]) first = i;
    const std::int64_t a = g[s.faceVerts[b + first]];
    int count = 0;
    for (int i = 1; i + 1 < m; ++i) {
        const std::int64_t p = g[s.faceVerts[b + (first + i) % m]];
        const std::int64_t q = g[s.faceVerts[b + (first + i + 1) % m]];
        if (a == p || p == q || a == q) continue;
        tri[count][0] = Index(a);
        tri[count][1] = Index(p);
        tri[count][2] = Index(q);
        ++count;
    }
    return count;
}

bool faceHas(const Shape& s, const std::int64_t* g, int f, std::int64_t v) {
    for (int i = s.faceStart[f]; i < s.faceStart[f + 1]; ++i)
        if (g[s.faceVerts[i]] == v) return true;
    return false;
}

}  // namespace

CellSplitter::CellSplitter(const std::vector<Vec3d>& points) : mPoints(points) {}

int CellSplitter::nodeCount(std::int64_t type) {
    const CellKind* k = kindOf(type);
    return k ? k->nodes : -1;
}

bool CellSplitter::isSupportedVolume(std::int64_t type) {
    const CellKind* k = kindOf(type);
    return k && k->volume && !k->shapes.empty();
}

void CellSplitter::reserve(std::size_t n) {
    tets.reserve(n);
    tetCell.reserve(n);
}

CellSplitResult CellSplitter::split(std::int64_t type, const std::int64_t* ids, std::size_t n,
                                    std::size_t cell) {
    ++cellsOfType[std::size_t(std::clamp<std::int64_t>(type, 0, kMaxType))];
    const CellKind* k = kindOf(type);
    if (!k) return CellSplitResult::Unsupported;
    if (!k->volume) return CellSplitResult::NotVolume;
    if (k->shapes.empty()) return CellSplitResult::Unsupported;
    if (n != std::size_t(k->nodes)) return CellSplitResult::WrongNodeCount;
    if (type == 10) {
        // As the file has it: validateMesh orients it (as for an all-tet file).
        tets.push_back({Index(ids[0]), Index(ids[1]), Index(ids[2]), Index(ids[3])});
        tetCell.push_back(Index(cell));
        return CellSplitResult::Split;
    }
    std::int64_t local[Shape::kMaxVerts];
    const std::int64_t* g = ids;
    if (!k->remap.empty()) {
        for (std::size_t i = 0; i < k->remap.size(); ++i) local[i] = ids[k->remap[i]];
        g = local;
    }
    for (const Shape& s : k->shapes) splitShape(s, g, cell);
    return CellSplitResult::Split;
}

void CellSplitter::splitShape(const Shape& s, const std::int64_t* g, std::size_t cell) {
    // Up to 2 * 64 face triangles.
    ConeTet cone[Shape::kMaxFaceVerts * 2];
    int numCone = 0, pos = 0, neg = 0;
    int apexLocal = s.verts[0];
    for (int i = 1; i < s.numVerts; ++i)
        if (g[s.verts[i]] < g[apexLocal]) apexLocal = s.verts[i];
    const std::int64_t apex = g[apexLocal];

    auto faceTriangles = [&](int f, Index(*tri)[3]) { return triangulateFace(s, g, f, tri); };

    Index tri[Shape::kMaxFaceVerts][3];
    for (int f = 0; f < s.numFaces; ++f) {
        if (faceHas(s, g, f, apex)) continue;
        const int nt = faceTriangles(f, tri);
        for (int i = 0; i < nt; ++i) {
            const Vec3d& a = mPoints[std::size_t(apex)];
            const double o =
                orient3dFast(a, mPoints[std::size_t(tri[i][0])], mPoints[std::size_t(tri[i][1])],
                             mPoints[std::size_t(tri[i][2])]);
            pos += o > 0;
            neg += o < 0;
            cone[numCone++] = {{Index(apex), tri[i][0], tri[i][1], tri[i][2]}, o};
        }
    }
    auto emit = [&](const ConeTet* c, int n) {
        for (int i = 0; i < n; ++i) {
            Tet t = c[i].t;
            if (c[i].orient < 0) std::swap(t[2], t[3]);
            tets.push_back(t);
            tetCell.push_back(Index(cell));
        }
    };
    if (pos == 0 || neg == 0) {
        emit(cone, numCone);
        return;
    }

    // Tets of both orientations: the cone from the centroid of the distinct vertices.
    Vec3d centroid{};
    std::int64_t distinct[Shape::kMaxVerts];
    int nd = 0;
    for (int i = 0; i < s.numVerts; ++i) {
        const std::int64_t v = g[s.verts[i]];
        if (std::find(distinct, distinct + nd, v) != distinct + nd) continue;
        distinct[nd++] = v;
        centroid += mPoints[std::size_t(v)];
    }
    centroid = centroid * (1.0 / nd);
    ConeTet star[Shape::kMaxFaceVerts * 2];
    int numStar = 0, spos = 0, sneg = 0;
    const Index steiner = Index(mPoints.size() + steinerPoints.size());
    for (int f = 0; f < s.numFaces; ++f) {
        const int nt = faceTriangles(f, tri);
        for (int i = 0; i < nt; ++i) {
            const double o =
                orient3dFast(centroid, mPoints[std::size_t(tri[i][0])],
                             mPoints[std::size_t(tri[i][1])], mPoints[std::size_t(tri[i][2])]);
            spos += o > 0;
            sneg += o < 0;
            star[numStar++] = {{steiner, tri[i][0], tri[i][1], tri[i][2]}, o};
        }
    }
    if (spos != 0 && sneg != 0) {
        // Neither fills the cell once: keep the cone (no new point) and say so.
        ++tangledCells;
        emit(cone, numCone);
        return;
    }
    steinerPoints.push_back(centroid);
    for (int i = 0; i < nd; ++i) steinerSources.push_back(Index(distinct[i]));
    steinerStart.push_back(steinerSources.size());
    emit(star, numStar);
}

void applyCellSplit(CellSplitter& split, TetMesh& mesh, std::vector<ScalarField> fields,
                    std::size_t numCells) {
    const std::size_t np = mesh.points.size(), ns = split.steinerPoints.size();
    if (split.tets.size() > std::size_t(kMaxElements) || np + ns > std::size_t(kMaxElements))
        fail<ValueError>("the cells make ", split.tets.size(), " tets and ", np + ns,
                         " vertices: more than a 32-bit index can address");
    for (ScalarField& f : fields) {
        const std::size_t c = std::size_t(f.components);
        const bool point = f.association == FieldAssociation::Point;
        const std::size_t want = (point ? np : numCells) * c;
        if (f.values.size() != want)
            fail<ValueError>("field '", f.name, "': ", f.values.size(), " values, expected ", want);
        if (point) {
            f.values.resize((np + ns) * c);
            for (std::size_t k = 0; k < ns; ++k) {
                const std::size_t b = split.steinerStart[k], e = split.steinerStart[k + 1];
                for (std::size_t j = 0; j < c; ++j) {
                    double sum = 0;
                    for (std::size_t i = b; i < e; ++i)
                        sum += f.values[std::size_t(split.steinerSources[i]) * c + j];
                    f.values[(np + k) * c + j] = sum / double(e - b);
                }
            }
        } else {
            std::vector<double> v(split.tets.size() * c);
            for (std::size_t t = 0; t < split.tets.size(); ++t)
                for (std::size_t j = 0; j < c; ++j)
                    v[t * c + j] = f.values[std::size_t(split.tetCell[t]) * c + j];
            f.values = std::move(v);
        }
    }
    mesh.points.insert(mesh.points.end(), split.steinerPoints.begin(), split.steinerPoints.end());
    mesh.tets = std::move(split.tets);
    mesh.fields = std::move(fields);
    split.tets.clear();
}

}  // namespace tetcast
