// Partitioned grids: tetcast's .pvtu writer and reader, the join by global ids and by
// coordinates, and their errors.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/io/pvtu_io.h>
#include <tetcast/io/vtu_io.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/partition.h>

namespace tetcast {
namespace {

namespace fs = std::filesystem;

TetMesh testMesh() {
    TetMesh m = makeBoxGrid(5, 4, 3, {1.0 / 3.0, -2.0, 1e6}, {2.0, 1.0 / 7.0, 1e6 + 0.1});
    addPointField(m, "temperature", [](const Vec3d& p) { return std::sin(p.x * 7.1) + p.y / 3.0; });
    addCellField(m, "density", [](const Vec3d& p) { return std::exp(p.x) * 1e10; });
    return m;
}

std::string tmpDir(const std::string& name) {
    const fs::path d = fs::path(TETCAST_TEST_TMP) / ("pvtu_" + name);
    fs::remove_all(d);
    fs::create_directories(d);
    return d.string();
}

void expectSameMesh(const TetMesh& a, const TetMesh& b) {
    ASSERT_EQ(a.points.size(), b.points.size());
    ASSERT_EQ(a.tets.size(), b.tets.size());
    for (std::size_t i = 0; i < a.points.size(); ++i) ASSERT_EQ(a.points[i], b.points[i]) << i;
    for (std::size_t i = 0; i < a.tets.size(); ++i) ASSERT_EQ(a.tets[i], b.tets[i]) << i;
    ASSERT_EQ(a.fieldNames(), b.fieldNames());
    for (const auto& f : a.fields) {
        const ScalarField* g = b.findField(f.name);
        ASSERT_TRUE(g);
        EXPECT_EQ(f.association, g->association);
        EXPECT_EQ(f.values, g->values) << f.name;
    }
}

TEST(Partition, BalancedAndCompact) {
    const TetMesh m = testMesh();
    for (int n : {1, 2, 3, 4, 7}) {
        const std::vector<int> owner = partitionTets(m, n);
        std::vector<std::size_t> count(std::size_t(n), 0);
        for (std::size_t t = 0; t < owner.size(); ++t) {
            ASSERT_GE(owner[t], 0);
            ASSERT_LT(owner[t], n);
            ++count[std::size_t(owner[t])];
        }
        const auto [lo, hi] = std::minmax_element(count.begin(), count.end());
        EXPECT_LE(*hi - *lo, std::size_t(n));      // within a tet per cut
        EXPECT_EQ(owner, partitionTets(m, n, 1));  // deterministic, any threads
    }
    // Two pieces of a box long in x are cut across x: their centroids' x ranges do not overlap.
    const TetMesh longBox = makeBoxGrid(12, 2, 2, {0, 0, 0}, {6, 1, 1});
    const std::vector<int> two = partitionTets(longBox, 2);
    double max0 = -1e300, min1 = 1e300;
    for (std::size_t t = 0; t < two.size(); ++t) {
        double cx = 0;
        for (Index v : longBox.tets[t]) cx += longBox.points[std::size_t(v)].x / 4;
        if (two[t] == 0)
            max0 = std::max(max0, cx);
        else
            min1 = std::min(min1, cx);
    }
    EXPECT_LE(max0, min1);
    EXPECT_THROW(partitionTets(m, 0), ValueError);
    EXPECT_THROW(partitionTets(makeSingleTet(), 2), ValueError);
}

TEST(Pvtu, RoundTripIsTheGridInEveryEncoding) {
    const TetMesh m = testMesh();
    const std::vector<int> owner = partitionTets(m, 3);
    int i = 0;
    for (VtuEncoding enc : {VtuEncoding::Ascii, VtuEncoding::Binary, VtuEncoding::Appended})
        for (bool compress : {false, true}) {
            const std::string dir = tmpDir("roundtrip" + std::to_string(i++));
            MeshWriteOptions wo;
            wo.vtuEncoding = enc;
            wo.compress = compress;
            const std::string path = dir + "/grid.pvtu";
            writePvtu(m, owner, 3, path, wo);
            const std::vector<std::string> files = pvtuPieceFiles(path);
            ASSERT_EQ(files.size(), 3u);
            EXPECT_EQ(files[1], dir + "/grid/grid_1.vtu");
            expectSameMesh(m, readMesh(path));
            // A piece alone is a .vtu with the ids as Int64 arrays.
            const TetMesh piece = readVtu(files[2]);
            EXPECT_TRUE(piece.findField(kGlobalPointIds));
            EXPECT_TRUE(piece.findField(kGlobalCellIds));
            const std::string text = readFileBytes(files[2]);
            EXPECT_NE(text.find("<PointData GlobalIds=\"GlobalIds\">"), std::string::npos);
            EXPECT_NE(text.find("type=\"Int64\" Name=\"GlobalIds\""), std::string::npos);
            // Some pieces: only their tets, vertices in global order.
            const TetMesh two = readPvtuPieces(path, {2, 0});
            std::size_t expect = 0;
            for (int o : owner) expect += o != 1;
            EXPECT_EQ(two.numTets(), expect);
            for (std::size_t v = 1; v < two.points.size(); ++v)
                ASSERT_TRUE(two.points[v] != two.points[v - 1]);
        }
}

TEST(Pvtu, PiecesWithoutIdsAreWeldedByCoordinates) {
    const TetMesh m = testMesh();
    const std::string dir = tmpDir("noids");
    writePvtu(m, partitionTets(m, 4), 4, dir + "/g.pvtu");
    // Strip the ids from every piece, as a tool that writes none would.
    for (const std::string& f : pvtuPieceFiles(dir + "/g.pvtu")) {
        TetMesh p = readVtu(f);
        p.fields.erase(std::remove_if(p.fields.begin(), p.fields.end(),
                                      [](const ScalarField& s) {
                                          return s.name == kGlobalPointIds ||
                                                 s.name == kGlobalCellIds;
                                      }),
                       p.fields.end());
        writeVtu(p, f);
    }
    const TetMesh j = readMesh(dir + "/g.pvtu");
    EXPECT_EQ(j.numPoints(), m.numPoints());
    ASSERT_EQ(j.numTets(), m.numTets());
    // Every tet of the join is a tet of the grid, with its field values.
    std::map<std::array<double, 12>, double> cells;
    auto key = [](const TetMesh& g, const Tet& t) {
        std::array<Vec3d, 4> c;
        for (int k = 0; k < 4; ++k) c[std::size_t(k)] = g.points[std::size_t(t[k])];
        std::array<double, 12> out;
        for (int k = 0; k < 4; ++k) {
            out[std::size_t(3 * k)] = c[std::size_t(k)].x;
            out[std::size_t(3 * k + 1)] = c[std::size_t(k)].y;
            out[std::size_t(3 * k + 2)] = c[std::size_t(k)].z;
        }
        return out;
    };
    for (std::size_t t = 0; t < m.numTets(); ++t)
        cells[key(m, m.tets[t])] = m.findField("density")->values[t];
    for (std::size_t t = 0; t < j.numTets(); ++t) {
        auto it = cells.find(key(j, j.tets[t]));
        ASSERT_NE(it, cells.end()) << t;
        EXPECT_EQ(it->second, j.findField("density")->values[t]);
    }
}

TEST(Pvtu, ErrorsNameTheFileAndTheProblem) {
    const TetMesh m = testMesh();
    const std::string dir = tmpDir("errors");
    const std::string path = dir + "/e.pvtu";
    writePvtu(m, partitionTets(m, 3), 3, path);
    auto expectError = [&](const std::string& p, const std::string& part) {
        try {
            readMesh(p);
            ADD_FAILURE() << "no error for " << part;
        } catch (const IoError& e) {
            EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
        }
    };
    // A field missing from one piece.
    const std::vector<std::string> files = pvtuPieceFiles(path);
    TetMesh p1 = readVtu(files[1]);
    p1.fields.erase(std::remove_if(p1.fields.begin(), p1.fields.end(),
                                   [](const ScalarField& s) { return s.name == "temperature"; }),
                    p1.fields.end());
    writeVtu(p1, files[1]);
    expectError(path, "e_1.vtu: point temperature data is missing");
    // A global id at two positions.
    TetMesh p2 = readVtu(files[2]);
    p1 = readVtu(files[0]);
    p2.points[0].x += 1;
    writeVtu(p2, files[2]);
    writeVtu(readVtu(files[0]), files[1]);  // piece 1 is now piece 0 again: fields agree
    expectError(path, "another piece has it at");
    // A missing piece file.
    fs::remove(files[2]);
    expectError(path, "e_2.vtu");
    // Not a partitioned grid; no pieces.
    writeBytesAtomically(dir + "/x.pvtu",
                         "<?xml version=\"1.0\"?><VTKFile type=\"UnstructuredGrid\"/>");
    expectError(dir + "/x.pvtu", "only PUnstructuredGrid");
    writeBytesAtomically(dir + "/y.pvtu",
                         "<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid/></VTKFile>");
    expectError(dir + "/y.pvtu", "no <Piece>");
    EXPECT_THROW(readPvtuPieces(path, {5}), IoError);
}

}  // namespace
}  // namespace tetcast
