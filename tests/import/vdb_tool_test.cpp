// `tetcast example-vdb` and `tetcast vdb2tet` end to end: the demo path, JSON output, a clean
// stdout, and no output file left behind on any error.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <tetcast/io/mesh_io.h>

#include "support/run_command.h"

namespace {

namespace fs = std::filesystem;

using RunResult = tetcast::test::SplitRunResult;

std::string tmpPath(const std::string& name) {
    // Per process: ctest runs the tests of a suite as parallel processes.
    return (fs::path(TETCAST_TEST_TMP) / ("vdb_tool_" + std::to_string(getpid()) + "_" + name))
        .string();
}

/// Runs the tool with stdout and stderr captured separately (stdin closed).
RunResult runTool(const std::string& args) {
    return tetcast::test::runToolSplit(args);
}

TEST(VdbTool, ExampleThenConvertWithJson) {
    const std::string vdb = tmpPath("smoke.vdb"), vtu = tmpPath("smoke.vtu");
    fs::remove(vtu);
    RunResult r = runTool("example-vdb " + vdb + " --kind smoke --voxel-size 0.08");
    ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("density (float, fog volume)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("temperature"), std::string::npos) << r.out;

    r = runTool("vdb2tet " + vdb + " " + vtu + " --sample density,temperature --json");
    ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
    // stdout is exactly the JSON: TetGen's chatter stays out of it.
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["grid"], "density");
    EXPECT_EQ(j["region"], "fog");
    EXPECT_GT(j["tets"].get<std::size_t>(), 1000u);
    EXPECT_LE(j["max_error"].get<double>(), 0.01);
    EXPECT_GT(j["peak_rss_bytes"].get<double>(), 0.0);
    const tetcast::TetMesh m = tetcast::readMesh(vtu);
    EXPECT_EQ(m.tets.size(), j["tets"].get<std::size_t>());
    EXPECT_EQ(m.points.size(), j["vertices"].get<std::size_t>());
    ASSERT_NE(m.findField("density"), nullptr);
    ASSERT_NE(m.findField("temperature"), nullptr);
    EXPECT_EQ(r.err, "");  // not a terminal: no progress
    EXPECT_EQ(j["boundary"], "cells");
    EXPECT_EQ(j["scheme"], "bisection");  // the default for the cells boundary

    EXPECT_EQ(j["measure"], "samples");
    EXPECT_EQ(j["tolerance_text"], "1%");
    EXPECT_EQ(j["samples_over_tolerance"], 0);
    EXPECT_LE(j["tets"].get<std::size_t>(), j["voxel_split_tets"].get<std::size_t>());

    // An absolute tolerance, and a cap that cannot be met: a warning on stderr with the
    // achieved max error and the count, even with --quiet, and the same in the JSON.
    r = runTool("vdb2tet " + vdb + " " + vtu + " --tolerance 1e-6 --max-tets 2000 --json");
    ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
    const auto c = nlohmann::json::parse(r.out);
    EXPECT_EQ(c["capped"], true);
    EXPECT_GT(c["samples_over_tolerance"].get<std::size_t>(), 0u);
    EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("max error"), std::string::npos) << r.err;
    r = runTool("vdb2tet " + vdb + " " + vtu + " --tolerance 1e-6 --max-tets 2000 --quiet");
    EXPECT_EQ(r.out, "");
    EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;

    // After a scene's transfer function (transparent below 0.5): fewer tets, its measure.
    const std::string scene = tmpPath("scene.json");
    std::ofstream(scene) << R"({"mesh": "x.vtu", "field": "density",
        "camera": {"eye": [4, 0, 0], "target": [0, 0, 0], "up": [0, 0, 1], "fov_y": 40},
        "image": {"width": 16, "height": 16},
        "transfer_function": {"points": [[0.5, 0, 0, 0, 0], [1, 1, 1, 1, 5]]}})";
    r = runTool("vdb2tet " + vdb + " " + vtu + " --transfer-function " + scene + " --json");
    ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
    const auto t = nlohmann::json::parse(r.out);
    EXPECT_EQ(t["measure"], "samples after the transfer function");
    EXPECT_LT(t["tets"].get<std::size_t>(), j["tets"].get<std::size_t>());
}

TEST(VdbTool, SummaryVoxelModeAndLevelSet) {
    const std::string vdb = tmpPath("torus.vdb"), vtu = tmpPath("torus.vtu");
    ASSERT_EQ(runTool("example-vdb " + vdb + " --kind torus --voxel-size 0.08").exitCode, 0);
    RunResult r = runTool("vdb2tet " + vdb + " " + vtu + " --grid density --mode voxels");
    ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("tets"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("max"), std::string::npos) << r.out;
    EXPECT_EQ(tetcast::readMesh(vtu).tets.size() % 5, 0u);
    r = runTool("vdb2tet " + vdb + " " + vtu + " --grid sdf --iso 0.05 --quiet");
#ifdef TETCAST_TEST_HAVE_TETGEN
    ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
    EXPECT_EQ(r.out, "");
#else
    // The surface boundary needs TetGen: a clear one-line error, no output.
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.err.find("needs TetGen"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--boundary cells"), std::string::npos) << r.err;
#endif
}

TEST(VdbTool, ErrorsLeaveNoOutput) {
    const std::string vdb = tmpPath("sphere.vdb");
    ASSERT_EQ(runTool("example-vdb " + vdb + " --kind sphere --voxel-size 0.1").exitCode, 0);
    {
        std::ifstream in(vdb, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), {});
        std::ofstream(tmpPath("cut.vdb"), std::ios::binary)
            .write(bytes.data(), std::streamsize(bytes.size() / 2));
    }
    const std::string out = tmpPath("never.vtu");
    struct Case {
        std::string args, expect;
    };
    const Case cases[] = {
        {"vdb2tet " + tmpPath("missing.vdb") + " " + out, "missing.vdb"},
        {"vdb2tet " + tmpPath("cut.vdb") + " " + out, "cut.vdb"},
        {"vdb2tet " + vdb + " " + out + " --grid nope", "sdf (float, level set)"},
        {"vdb2tet " + vdb + " " + out + " --grid density --cutoff 5", "selects nothing"},
        {"vdb2tet " + vdb + " " + out + " --grid sdf --iso -3", "selects nothing"},
        {"vdb2tet " + vdb + " " + out + " --mode voxels --max-tets 100", "cap"},
        {"vdb2tet " + vdb + " " + out + " --tolerance 1%%", "tolerance"},
        {"vdb2tet " + vdb + " " + out + " --tolerance -2", "tolerance"},
        {"vdb2tet " + vdb + " " + out + " --transfer-function " + tmpPath("none.json"),
         "none.json"},
        {"vdb2tet " + vdb + " " + tmpPath("never.xyz"), "unknown output format"},
        {"example-vdb " + out + " --voxel-size 0", "positive"},
    };
    for (const auto& c : cases) {
        fs::remove(out);
        const RunResult r = runTool(c.args);
        EXPECT_NE(r.exitCode, 0) << c.args;
        EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << "\n" << r.err;
        EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
        EXPECT_FALSE(fs::exists(out)) << c.args;
    }
    // Nothing half-written beside the output either (temporary files).
    for (const auto& e : fs::directory_iterator(TETCAST_TEST_TMP))
        EXPECT_EQ(e.path().filename().string().find("never"), std::string::npos) << e.path();
}

}  // namespace
