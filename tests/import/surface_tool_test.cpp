// `tetcast mesh2tet`: exit codes, the one-line error, no output file on error, the summary.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>

#include <tetcast/import/surface_shapes.h>

#include "support/run_command.h"
#include "surface_test_util.h"

#ifdef TETCAST_TOOL

using namespace tetcast;
using tetcast::test::tmpPath;

namespace {

bool exists(const std::string& path) {
    return std::ifstream(path).good();
}

using ToolRun = test::SplitRunResult;

ToolRun mesh2tet(const std::string& args) {
    return test::runToolSplit("mesh2tet " + args);
}

int countLines(const std::string& s) {
    int n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

}  // namespace

TEST(Mesh2TetTool, ConvertsAGeneratedTorusWithJsonSummary) {
    const std::string in = tmpPath("tool_torus.off"), out = tmpPath("tool_torus.vtu");
    std::remove(out.c_str());
    test::writeOff(makeTorus(2, 0.5, 24, 12), in);
    const ToolRun r =
        mesh2tet("'" + in + "' '" + out + "' -q 1.5 --analytic radial --field f=noise --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_TRUE(exists(out));
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_GT(j["tets"].get<long>(), 0);
    EXPECT_LT(j["volume_rel_error"].get<double>(), 0.01);
    EXPECT_EQ(j["surface_triangles"].get<long>(), 24 * 12 * 2);
    EXPECT_EQ(j["fields"], nlohmann::json::array({"radial", "f"}));
}

TEST(Mesh2TetTool, TargetTetsLandsWithin20Percent) {
    const std::string in = tmpPath("tool_sphere.off"), out = tmpPath("tool_sphere.vtk");
    test::writeOff(makeIcosphere({0, 0, 0}, 1, 2), in);
    const ToolRun r = mesh2tet("'" + in + "' '" + out + "' --target-tets 20000 -q 2 --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    const double tets = j["tets"].get<double>();
    EXPECT_GT(tets, 0.8 * 20000);
    EXPECT_LT(tets, 1.2 * 20000);
}

TEST(Mesh2TetTool, UnreachableTargetWarns) {
    // 320 boundary triangles need far more than 10 tets: the mesh is written, with a warning.
    const std::string in = tmpPath("tool_sphere_small.off"), out = tmpPath("tool_small.vtu");
    std::remove(out.c_str());
    test::writeOff(makeIcosphere({0, 0, 0}, 1, 2), in);
    const ToolRun r = mesh2tet("'" + in + "' '" + out + "' --target-tets 10 --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_TRUE(exists(out));
    EXPECT_NE(r.err.find("warning: --target-tets: target of 10 tets not reached"),
              std::string::npos)
        << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_TRUE(j["target_missed"].get<bool>());
    EXPECT_GT(j["tets"].get<long>(), 12);
    // A reachable target gives no warning.
    const ToolRun ok = mesh2tet("'" + in + "' '" + out + "' --target-tets 20000");
    ASSERT_EQ(ok.exitCode, 0) << ok.err;
    EXPECT_EQ(ok.err.find("warning"), std::string::npos) << ok.err;
}

TEST(Mesh2TetTool, OpenCubeFailsWithOneLineAndNoFile) {
    TETCAST_REQUIRE_REAL_MESHES("open_cube.off");
    const std::string out = tmpPath("open_cube.vtu");
    std::remove(out.c_str());
    const ToolRun r = mesh2tet("'" + test::realMeshPath("open_cube.off") + "' '" + out + "'");
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_EQ(countLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("open_cube.off: not closed: 4 boundary edges"), std::string::npos)
        << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_FALSE(exists(out));
}

TEST(Mesh2TetTool, SelfIntersectionNamesFacesAndLeavesNoFile) {
    const std::string in = tmpPath("tool_two_cubes.off"), out = tmpPath("tool_two_cubes.vtu");
    std::remove(out.c_str());
    test::writeOff(test::merged(makeCubeSurface({0, 0, 0}, {1, 1, 1}),
                                makeCubeSurface({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5})),
                   in);
    const ToolRun r = mesh2tet("'" + in + "' '" + out + "'");
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_EQ(countLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("self-intersecting: triangles "), std::string::npos) << r.err;
    EXPECT_FALSE(exists(out));
}

TEST(Mesh2TetTool, RepairsWindingWithANoteAndRefusesWithoutRepairs) {
    const std::string in = tmpPath("tool_flipped.off"), out = tmpPath("tool_flipped.vtu");
    SurfaceMesh s = makeIcosphere({0, 0, 0}, 1, 2);
    for (std::size_t t = 0; t < s.triangles.size(); t += 3)
        std::swap(s.triangles[t][1], s.triangles[t][2]);
    test::writeOff(s, in);
    ToolRun r = mesh2tet("'" + in + "' '" + out + "' --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(countLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("mesh2tet: note: " + in + ": re-wound "), std::string::npos) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_GT(j["repairs"]["flipped_triangles"].get<int>(), 0);
    EXPECT_EQ(j["repairs"]["notes"].size(), 1u);
    EXPECT_GT(j["enclosed_volume"].get<double>(), 4.0);
    std::remove(out.c_str());
    r = mesh2tet("'" + in + "' '" + out + "' --no-repair");
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.err.find("inconsistent orientation"), std::string::npos) << r.err;
    EXPECT_FALSE(exists(out));
}

TEST(Mesh2TetTool, MissingFileAndBadOptions) {
    const std::string out = tmpPath("missing.vtu"), cube = tmpPath("options_cube.off");
    test::writeOff(makeCubeSurface({0, 0, 0}, {1, 1, 1}), cube);
    ToolRun r = mesh2tet("'" + tmpPath("nope.off") + "' '" + out + "'");
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.err.find("nope.off: cannot open"), std::string::npos) << r.err;
    EXPECT_FALSE(exists(out));
    r = mesh2tet("'" + cube + "' '" + tmpPath("x.png") + "'");
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.err.find("unknown output format"), std::string::npos) << r.err;
    r = mesh2tet("'" + cube + "' '" + out + "' -q 0.5");
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.err.find("quality must be >= 1"), std::string::npos) << r.err;
    r = mesh2tet("'" + cube + "' '" + out + "' --analytic nonsense");
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.err.find("unknown analytic field 'nonsense'"), std::string::npos) << r.err;
    EXPECT_FALSE(exists(out));
}

TEST(Mesh2TetTool, SamplesVdbGridsOntoTheVertices) {
    TETCAST_REQUIRE_REAL_MESHES("knot1.off");
    const std::string vdb = tmpPath("tool_smoke.vdb"), out = tmpPath("tool_knot.vtu");
    if (test::runTool("example-vdb '" + vdb + "'").exitCode != 0)
        GTEST_SKIP() << "tetcast built without the VDB importer";
    ToolRun r = mesh2tet("'" + test::realMeshPath("knot1.off") + "' '" + out + "' --sample '" +
                         vdb + "' --grids density,temperature --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["fields"],
              nlohmann::json::array({"density", "temperature"}));
    std::remove(out.c_str());
    r = mesh2tet("'" + test::realMeshPath("knot1.off") + "' '" + out + "' --sample '" + vdb +
                 "' --grids nonexistent");
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.err.find("nonexistent"), std::string::npos) << r.err;
    EXPECT_FALSE(exists(out));
}

TEST(Mesh2TetTool, QuietPrintsNothing) {
    TETCAST_REQUIRE_REAL_MESHES("rotor.off");
    const std::string out = tmpPath("rotor.vtu");
    const ToolRun r = mesh2tet("'" + test::realMeshPath("rotor.off") + "' '" + out + "' --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(r.err, "");
    EXPECT_TRUE(exists(out));
}

#endif
