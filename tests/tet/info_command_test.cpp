// `tetcast info --json` on files written with writeMesh, parsed and checked.
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run_command.h"
#include <nlohmann/json.hpp>

#include <tetcast/io/mesh_io.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_ops.h>
#include <tetcast/tet/mesh_stats.h>
#include <tetcast/tet/validation.h>

#include "tet/tet_test_util.h"

namespace tetcast {
namespace {

using tetcast::test::RunResult;

using tetcast::test::runTool;

std::string tmpPath(const std::string& name) {
    return std::string(TETCAST_TEST_TMP) + "/" + name;
}

// A folded grid (an interior vertex pushed through the plane above it): the folds are counted
// and named apart from the orientation flips, in the JSON and in the text.
TEST(InfoCommand, FoldsAreNamedApartFromFlips) {
    TetMesh m = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    m.points[(2 * 5 + 2) * 5 + 2] = {0.55, 0.47, 0.83};
    const std::string path = tmpPath("info_folded.vtu");
    writeMesh(m, path);
    TetMesh fixed = m;
    Topology topo;
    ValidationOptions folding;
    folding.checkFolds = true;
    const ValidationReport rep = validateMesh(fixed, folding, &topo);
    ASSERT_GT(rep.folds.foldedTets, 0u);
    const RunResult r = runTool("info --json " + path);
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["inverted_fixed"], rep.invertedFixed);
    EXPECT_EQ(j["folded_tets"], rep.folds.foldedTets);
    EXPECT_EQ(j["folded_faces"], rep.folds.foldedFaces);
    EXPECT_EQ(j["folded_tet_ids"].get<std::vector<Index>>(), rep.folds.foldedTetIds);
    const RunResult text = runTool("info " + path);
    ASSERT_EQ(text.exitCode, 0) << text.out;
    EXPECT_NE(text.out.find("FOLDED"), std::string::npos) << text.out;
    EXPECT_NE(text.out.find(std::to_string(rep.folds.foldedTetIds[0])), std::string::npos);
    // An unfolded grid says nothing of folds in its text.
    const std::string plain = tmpPath("info_unfolded.vtu");
    writeMesh(makeBoxGrid(2, 2, 2, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five), plain);
    const RunResult p = runTool("info " + plain);
    EXPECT_EQ(p.out.find("FOLDED"), std::string::npos) << p.out;
}

TEST(InfoCommand, JsonOfAGrid) {
    TetMesh m = makeBoxGrid(4, 3, 2, {0, 0, 0}, {2, 3, 4}, CubeSplit::Five);
    addPointField(m, "height", [](const Vec3d& p) { return p.z - 1; });
    addCellField(m, "rho", [](const Vec3d& p) { return 2 * p.x; });
    std::swap(m.tets[3][0], m.tets[3][1]);  // one inverted tet: fixed and counted
    const std::string path = tmpPath("info_grid.vtu");
    writeMesh(m, path);
    TetMesh fixed = m;
    Topology topo;
    validateMesh(fixed, {}, &topo);
    const MeshStats expected = computeMeshStats(fixed, topo);
    ASSERT_LT(expected.minDihedralDeg, 45.0);  // anisotropic cells
    for (const char* threads : {"1", "2"}) {
        const RunResult r = runTool("info --json --threads " + std::string(threads) + " " + path);
        ASSERT_EQ(r.exitCode, 0) << r.out;
        const auto j = nlohmann::json::parse(r.out);
        EXPECT_EQ(j["vertices"], 5 * 4 * 3);
        EXPECT_EQ(j["tets"], 4 * 3 * 2 * 5);
        EXPECT_EQ(j["faces"], test::boxFaces(4, 3, 2, 5));
        EXPECT_EQ(j["boundary_faces"], 4 * (12 + 6 + 8));
        EXPECT_EQ(j["components"], 1);
        EXPECT_EQ(j["bounds"]["min"], nlohmann::json::array({0.0, 0.0, 0.0}));
        EXPECT_EQ(j["bounds"]["max"], nlohmann::json::array({2.0, 3.0, 4.0}));
        EXPECT_NEAR(j["volume"].get<double>(), 24.0, 1e-9);
        EXPECT_EQ(j["inverted_fixed"], 1);
        EXPECT_EQ(j["zero_volume_tets"], 0);
        // Quality figures as the library computes them on the (fixed) mesh.
        EXPECT_NEAR(j["min_dihedral_deg"].get<double>(), expected.minDihedralDeg, 1e-9);
        EXPECT_NEAR(j["max_dihedral_deg"].get<double>(), expected.maxDihedralDeg, 1e-9);
        EXPECT_NEAR(j["volume_min"].get<double>(), expected.minVolume, 1e-12);
        EXPECT_GT(j["memory_bytes"].get<double>(), 0.0);
        ASSERT_EQ(j["fields"].size(), 2u);
        for (const auto& f : j["fields"]) {
            if (f["name"] == "height") {
                EXPECT_EQ(f["association"], "point");
                EXPECT_DOUBLE_EQ(f["min"].get<double>(), -1.0);
                EXPECT_DOUBLE_EQ(f["max"].get<double>(), 3.0);
            } else {
                EXPECT_EQ(f["name"], "rho");
                EXPECT_EQ(f["association"], "cell");
                EXPECT_GT(f["min"].get<double>(), 0.0);
                EXPECT_LT(f["max"].get<double>(), 4.0);
            }
        }
    }
}

TEST(InfoCommand, TextOutputAndHelp) {
    TetMesh a = makeBoxGrid(2, 2, 2, {0, 0, 0}, {1, 1, 1});
    appendMesh(a, makeSingleTet());
    const std::string path = tmpPath("info_two.vtu");
    writeMesh(a, path);
    const RunResult r = runTool("info " + path);
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find("components       2"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("tets             49"), std::string::npos) << r.out;
    const RunResult h = runTool("info --help");
    EXPECT_EQ(h.exitCode, 0);
    EXPECT_NE(h.out.find("--json"), std::string::npos);
}

TEST(InfoCommand, ErrorsAreOneLine) {
    const RunResult missing = runTool("info " + tmpPath("no_such_file.vtu"));
    EXPECT_EQ(missing.exitCode, 1);
    EXPECT_NE(missing.out.find("no_such_file.vtu"), std::string::npos) << missing.out;
    EXPECT_EQ(missing.out.find('\n'), missing.out.size() - 1) << missing.out;

    TetMesh m = makeBoxGrid(2, 2, 2, {0, 0, 0}, {1, 1, 1});
    addPointField(m, "v", [](const Vec3d& p) { return p.x; });
    m.findField("v")->values[5] = std::nan("");
    const std::string path = tmpPath("info_nan.vtu");
    writeMesh(m, path);
    const RunResult bad = runTool("info --json " + path);
    EXPECT_EQ(bad.exitCode, 1);
    EXPECT_NE(bad.out.find("field 'v' has a non-finite value"), std::string::npos) << bad.out;
    const RunResult allowed = runTool("info --json --allow-nonfinite " + path);
    ASSERT_EQ(allowed.exitCode, 0) << allowed.out;
    EXPECT_EQ(nlohmann::json::parse(allowed.out)["non_finite_values"], 1);
}

}  // namespace
}  // namespace tetcast
