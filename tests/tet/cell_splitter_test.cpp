// CellSplitter: every supported VTK volume cell into positive tets of the cell's volume, and
// conforming tets across the faces that cells share.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <tetcast/io/vtk_types.h>
#include <tetcast/tet/cell_splitter.h>
#include <tetcast/tet/topology.h>

using namespace tetcast;

namespace {

struct RefCell {
    int type;
    std::vector<Vec3d> nodes;
    double volume;
    std::size_t tets;  // expected for a convex cell
};

std::vector<Vec3d> withMids(std::vector<Vec3d> c, const std::vector<std::pair<int, int>>& e) {
    for (auto [a, b] : e) c.push_back((c[std::size_t(a)] + c[std::size_t(b)]) * 0.5);
    return c;
}

std::vector<Vec3d> prism(int n) {
    std::vector<Vec3d> p;
    for (int z = 0; z < 2; ++z)
        for (int i = 0; i < n; ++i) {
            const double a = 2 * M_PI * i / n;
            p.push_back({std::cos(a), std::sin(a), double(z)});
        }
    return p;
}

std::vector<RefCell> referenceCells() {
    const std::vector<Vec3d> tet = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const std::vector<Vec3d> hex = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                    {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    const std::vector<Vec3d> voxel = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                                      {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
    const std::vector<Vec3d> wedge = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0},
                                      {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
    const std::vector<Vec3d> pyramid = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.4, 0.3, 1}};
    // The hexahedron's edges, in VTK's order for the quadratic cells' mid-edge nodes.
    const std::vector<std::pair<int, int>> hexEdges = {{0, 1}, {1, 2}, {2, 3}, {3, 0},
                                                       {4, 5}, {5, 6}, {6, 7}, {7, 4},
                                                       {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    std::vector<Vec3d> tri27 = withMids(hex, hexEdges);
    for (const Vec3d c : {Vec3d{0, .5, .5}, Vec3d{1, .5, .5}, Vec3d{.5, 0, .5}, Vec3d{.5, 1, .5},
                          Vec3d{.5, .5, 0}, Vec3d{.5, .5, 1}, Vec3d{.5, .5, .5}})
        tri27.push_back(c);
    const double pentagon = 2.5 * std::sin(2 * M_PI / 5), hexagon = 3 * std::sin(2 * M_PI / 6);
    return {
        {10, tet, 1.0 / 6, 1},
        {11, voxel, 1, 6},
        {12, hex, 1, 6},
        {13, wedge, 0.5, 3},
        {14, pyramid, 1.0 / 3, 2},
        {15, prism(5), pentagon, 9},
        {16, prism(6), hexagon, 12},
        {24, withMids(tet, {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}}), 1.0 / 6, 8},
        {25, withMids(hex, hexEdges), 1, 0},
        {26,
         withMids(wedge, {{0, 1}, {1, 2}, {2, 0}, {3, 4}, {4, 5}, {5, 3}, {0, 3}, {1, 4}, {2, 5}}),
         0.5, 0},
        {27, withMids(pyramid, {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 4}, {1, 4}, {2, 4}, {3, 4}}),
         1.0 / 3, 0},
        {29, tri27, 1, 48},
    };
}

double tetVolume(const std::vector<Vec3d>& p, const Tet& t) {
    return orient3dFast(p[std::size_t(t[0])], p[std::size_t(t[1])], p[std::size_t(t[2])],
                        p[std::size_t(t[3])]) /
           6;
}

}  // namespace

TEST(CellSplitter, EveryTypeFillsItsCellWithPositiveTets) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    for (const RefCell& ref : referenceCells()) {
        for (int trial = 0; trial < 20; ++trial) {
            SCOPED_TRACE(std::string(vtkCellTypeName(ref.type)) + " trial " +
                         std::to_string(trial));
            // A random affine map (mirrored on odd trials) and random global ids.
            double m[3][3];
            for (auto& r : m)
                for (double& x : r) x = u(rng);
            for (int i = 0; i < 3; ++i) m[i][i] += 2.5;
            if (trial % 2) std::swap(m[0], m[1]);
            const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                               m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
            const std::size_t n = ref.nodes.size();
            std::vector<std::int64_t> ids(n);
            std::vector<std::int64_t> perm(n + 5);
            std::iota(perm.begin(), perm.end(), 0);
            std::shuffle(perm.begin(), perm.end(), rng);
            std::vector<Vec3d> points(n + 5, Vec3d{9, 9, 9});
            for (std::size_t i = 0; i < n; ++i) {
                ids[i] = perm[i];
                const Vec3d& p = ref.nodes[i];
                points[std::size_t(perm[i])] = {m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z,
                                                m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z,
                                                m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z};
            }
            CellSplitter split(points);
            ASSERT_EQ(split.split(ref.type, ids.data(), n, 3), CellSplitResult::Split);
            EXPECT_TRUE(split.steinerPoints.empty());
            EXPECT_EQ(split.tangledCells, 0u);
            if (ref.tets) {
                EXPECT_EQ(split.tets.size(), ref.tets);
            }
            double volume = 0;
            for (const Tet& t : split.tets) {
                const double v = tetVolume(points, t);
                if (ref.type != 10) EXPECT_GT(v, 0);
                volume += std::fabs(v);
            }
            EXPECT_NEAR(volume, ref.volume * std::fabs(det), 1e-12 * std::fabs(det));
            for (Index c : split.tetCell) EXPECT_EQ(c, 3);
            EXPECT_EQ(split.cellsOfType[std::size_t(ref.type)], 1u);
        }
    }
}

TEST(CellSplitter, RejectsWhatItCannotSplit) {
    const std::vector<Vec3d> points(30);
    std::vector<std::int64_t> ids(30);
    std::iota(ids.begin(), ids.end(), 0);
    CellSplitter split(points);
    EXPECT_EQ(split.split(12, ids.data(), 7, 0), CellSplitResult::WrongNodeCount);
    EXPECT_EQ(split.split(5, ids.data(), 3, 0), CellSplitResult::NotVolume);
    EXPECT_EQ(split.split(42, ids.data(), 12, 0), CellSplitResult::Unsupported);
    EXPECT_EQ(split.split(1000, ids.data(), 4, 0), CellSplitResult::Unsupported);
    EXPECT_TRUE(split.tets.empty());
    EXPECT_EQ(CellSplitter::nodeCount(25), 20);
    EXPECT_TRUE(CellSplitter::isSupportedVolume(29));
    EXPECT_FALSE(CellSplitter::isSupportedVolume(42));
}

namespace {
// A grid of n^3 unit cells with point ids shuffled and points jittered: cells of `type` 12, or
// columns alternately of hexes and pairs of wedges.
struct Grid {
    std::vector<Vec3d> points;
    std::vector<int> types;
    std::vector<std::vector<std::int64_t>> cells;
};

Grid mixedGrid(int n, bool wedges, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.15, 0.15);
    const int np = (n + 1) * (n + 1) * (n + 1);
    std::vector<std::int64_t> id(static_cast<std::size_t>(np));
    std::iota(id.begin(), id.end(), 0);
    std::shuffle(id.begin(), id.end(), rng);
    Grid g;
    g.points.resize(std::size_t(np));
    auto at = [&](int i, int j, int k) { return id[std::size_t(i + (n + 1) * (j + (n + 1) * k))]; };
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i)
                g.points[std::size_t(at(i, j, k))] = {i + jitter(rng), j + jitter(rng),
                                                      k + jitter(rng)};
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const std::int64_t c[8] = {at(i, j, k),
                                           at(i + 1, j, k),
                                           at(i + 1, j + 1, k),
                                           at(i, j + 1, k),
                                           at(i, j, k + 1),
                                           at(i + 1, j, k + 1),
                                           at(i + 1, j + 1, k + 1),
                                           at(i, j + 1, k + 1)};
                if (wedges && (i + j) % 2 == 1) {
                    // Cut by the vertical plane through the diagonal 0-2.
                    g.types.push_back(13);
                    g.cells.push_back({c[0], c[1], c[2], c[4], c[5], c[6]});
                    g.types.push_back(13);
                    g.cells.push_back({c[0], c[2], c[3], c[4], c[6], c[7]});
                } else {
                    g.types.push_back(12);
                    g.cells.push_back(std::vector<std::int64_t>(c, c + 8));
                }
            }
    return g;
}
}  // namespace

TEST(CellSplitter, SharedFacesConform) {
    for (const bool wedges : {false, true}) {
        for (unsigned seed = 1; seed <= 5; ++seed) {
            const int n = 4;
            Grid g = mixedGrid(n, wedges, seed);
            CellSplitter split(g.points);
            for (std::size_t c = 0; c < g.cells.size(); ++c)
                ASSERT_EQ(split.split(g.types[c], g.cells[c].data(), g.cells[c].size(), c),
                          CellSplitResult::Split);
            TetMesh mesh;
            mesh.points = g.points;
            applyCellSplit(split, mesh, {}, g.cells.size());
            const Topology topo = buildTopology(mesh);
            // Every face of the box is two triangles per grid square; no face inside is unpaired.
            EXPECT_EQ(topo.boundaryFaces.size(), std::size_t(6 * n * n * 2));
            double volume = 0;
            for (const Tet& t : mesh.tets) {
                const double v = tetVolume(mesh.points, t);
                EXPECT_GT(v, 0);
                volume += v;
            }
            EXPECT_GT(volume, 0);
        }
    }
}

TEST(CellSplitter, TwistedHexTakesASteinerPointAndFieldsFollow) {
    // The top face turned by 70 degrees about the hex's axis: the cone from a corner folds.
    std::vector<Vec3d> points;
    for (int z = 0; z < 2; ++z)
        for (int i = 0; i < 4; ++i) {
            const double a = M_PI / 4 + M_PI / 2 * i + (z ? 70.0 * M_PI / 180 : 0.0);
            points.push_back({std::cos(a), std::sin(a), double(z)});
        }
    const std::int64_t ids[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    CellSplitter split(points);
    ASSERT_EQ(split.split(12, ids, 8, 0), CellSplitResult::Split);
    ASSERT_EQ(split.steinerPoints.size(), 1u);
    EXPECT_EQ(split.tets.size(), 12u);
    EXPECT_EQ(split.tangledCells, 0u);
    for (const Tet& t : split.tets) {
        std::vector<Vec3d> all = points;
        all.push_back(split.steinerPoints[0]);
        EXPECT_GT(tetVolume(all, t), 0);
    }
    TetMesh mesh;
    mesh.points = points;
    std::vector<double> pv(8), vec(8 * 3);
    for (int i = 0; i < 8; ++i) {
        pv[std::size_t(i)] = i;
        for (int k = 0; k < 3; ++k) vec[std::size_t(i * 3 + k)] = i * 10 + k;
    }
    applyCellSplit(split, mesh,
                   {{"p", FieldAssociation::Point, pv, 1},
                    {"v", FieldAssociation::Point, vec, 3},
                    {"c", FieldAssociation::Cell, {5.0, 6.0}, 2}},
                   1);
    ASSERT_EQ(mesh.points.size(), 9u);
    EXPECT_DOUBLE_EQ(mesh.findField("p")->values[8], 3.5);
    EXPECT_DOUBLE_EQ(mesh.findField("v")->values[8 * 3 + 2], 37.0);
    const ScalarField& c = *mesh.findField("c");
    ASSERT_EQ(c.values.size(), 12u * 2);
    EXPECT_EQ(c.values[22], 5.0);
    EXPECT_EQ(c.values[23], 6.0);
}
