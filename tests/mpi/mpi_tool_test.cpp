// The tool with partitioned grids and under mpirun: `tetcast partition`, .pvtu in `render` and
// `info`, `mpirun -np 1/2/4 tetcast render` on pieces (the single-process image within 1e-6)
// and frame farming (--resume, the failed-frame report), and one clear error for a bad piece.
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "support/run_command.h"

#include <tetcast/io/mesh_io.h>
#include <tetcast/io/pvtu_io.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/tet/generators.h>

#include "support/image_diff.h"
#include "support/piece_grids.h"

namespace tetcast {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using tetcast::test::RunResult;

RunResult run(const std::string& cmd) {
    return tetcast::test::runCommand(cmd);
}

std::string tool() {
    return std::string("\"") + TETCAST_TOOL + "\"";
}

// mpirun as this machine allows it (root, more ranks than cores, shared memory only), with a
// time limit: a hang is a failure, not a stuck suite.
std::string mpirun(int np) {
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    setenv("OMPI_MCA_btl", "self,vader", 1);
    setenv("OMPI_MCA_btl_vader_single_copy_mechanism", "none", 1);
#if defined(__SANITIZE_ADDRESS__)
    // Whole malloc stacks in the ranks, so that the LSan suppressions match Open MPI's
    // exit-time allocations (tests/mpi/CMakeLists.txt says why).
    const std::string env = "LSAN_OPTIONS=\"${LSAN_OPTIONS}:fast_unwind_on_malloc=0\" ";
#else
    const std::string env;
#endif
    return env + "timeout 120 \"" TETCAST_MPIRUN "\" --oversubscribe -np " + std::to_string(np) +
           " " + tool();
}

std::string freshDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const fs::path dir = fs::path(TETCAST_TEST_TMP) / "mpi_tool" / info->name();
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir.string();
}

json scene(const std::string& mesh, const std::string& field) {
    return {
        {"mesh", mesh},
        {"field", field},
        {"camera",
         {{"eye", {3.1, -2.2, 1.7}}, {"target", {0, 0, 0}}, {"up", {0, 0, 1}}, {"fov_y", 40.0}}},
        {"image", {{"width", 48}, {"height", 40}}},
        {"transfer_function",
         {{"points",
           {{0.0, 0.1, 0.2, 0.9, 2.0}, {0.5, 0.9, 0.6, 0.2, 5.0}, {1.0, 1.0, 1.0, 0.3, 3.0}}}}},
        {"render", {{"threads", 1}}}};
}

std::string writeScene(const std::string& path, const json& s) {
    std::ofstream(path) << s.dump(2);
    return path;
}

// The knot with its field "f", written to dir/knot.vtu and partitioned into dir/knotN.pvtu.
TetMesh writeKnot(const std::string& dir, int pieces) {
    const TetMesh knot = testdata::fieldKnot(22);
    writeMesh(knot, dir + "/knot.vtu");
    const std::string n = std::to_string(pieces);
    const RunResult r = run(tool() + " partition " + dir + "/knot.vtu " + dir + "/knot" + n +
                            ".pvtu --pieces " + n);
    EXPECT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find("in " + n + " pieces"), std::string::npos) << r.out;
    return knot;
}

TEST(MpiTool, PartitionedGridRendersAsTheWholeInOneAndInManyProcesses) {
    const std::string dir = freshDir();
    const TetMesh knot = writeKnot(dir, 4);
    EXPECT_EQ(pvtuPieceFiles(dir + "/knot4.pvtu").size(), 4u);
    RunResult r = run(tool() + " info " + dir + "/knot4.pvtu --json");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(json::parse(r.out)["tets"].get<std::size_t>(), knot.numTets());

    const std::string whole = writeScene(dir + "/whole.json", scene("knot.vtu", "f"));
    const std::string parts = writeScene(dir + "/parts.json", scene("knot4.pvtu", "f"));
    r = run(tool() + " render " + whole + " -o " + dir + "/whole.exr --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    r = run(tool() + " render " + parts + " -o " + dir + "/joined.exr --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const Image ref = readExr(dir + "/whole.exr");
    // One process joins the pieces into the grid they came from: the same bits.
    EXPECT_TRUE(readExr(dir + "/joined.exr").rgba == ref.rgba);
    for (int np : {1, 2, 4}) {
        const std::string out = dir + "/mpi" + std::to_string(np) + ".exr";
        const std::string stats = dir + "/mpi" + std::to_string(np) + ".json";
        r = run(mpirun(np) + " render " + parts + " -o " + out + " --stats " + stats +
                " --quiet --mpi-mode pieces");
        ASSERT_EQ(r.exitCode, 0) << r.out;
        EXPECT_LE(test::maxRgbaDifference(readExr(out), ref), 1e-6) << np;
        std::ifstream in(stats);
        const json st = json::parse(in);
        EXPECT_EQ(st["lost_rays"].get<int>(), 0);
        EXPECT_EQ(st["ranks"].get<int>(), np);
        EXPECT_EQ(st["per_rank"].size(), std::size_t(np));
        EXPECT_EQ(st["mpi"]["mode"], "pieces");
        if (np > 1) {
            EXPECT_GT(st["fragment_bytes_exchanged"].get<std::uint64_t>(), 0u);
        }
    }
    // A missing piece: the job fails, once, naming the file; nothing is written.
    fs::remove(dir + "/knot4/knot4_3.vtu");
    r = run(mpirun(2) + " render " + parts + " -o " + dir + "/bad.exr --quiet --mpi-mode pieces");
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.exitCode, 124) << "the job hung";
    const std::string needle = "rank 1: " + dir + "/knot4/knot4_3.vtu";
    const std::size_t at = r.out.find(needle);
    EXPECT_NE(at, std::string::npos) << r.out;
    EXPECT_EQ(r.out.find(needle, at + 1), std::string::npos) << "reported twice: " << r.out;
    EXPECT_FALSE(fs::exists(dir + "/bad.exr"));
}

TEST(MpiTool, FramesAreDealtToRanksWithResumeAndTheFailedFrameReport) {
    const std::string dir = freshDir();
    TetMesh box = makeBoxGrid(5, 5, 5, {-1, -1, -1}, {1, 1, 1});
    addPointField(box, "f", [](const Vec3d& q) { return 0.5 + 0.3 * q.x + 0.1 * q.y * q.z; });
    writeMesh(box, dir + "/box.vtu");
    json s = scene("box.vtu", "f");
    s.erase("camera");
    s["frames"] = {
        {"orbit", {{"center", {0, 0, 0}}, {"radius", 5.0}, {"count", 5}, {"up", {0, 0, 1}}}}};
    const std::string sp = writeScene(dir + "/orbit.json", s);
    RunResult r = run(tool() + " render " + sp + " -o " + dir + "/ref.####.exr --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    r = run(mpirun(2) + " render " + sp + " -o " + dir + "/mpi.####.exr --quiet --stats " + dir +
            "/st.json");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    std::ifstream in(dir + "/st.json");
    const json st = json::parse(in);
    ASSERT_EQ(st["frames"].size(), 5u);
    for (int f = 1; f <= 5; ++f) {
        const std::string n = "000" + std::to_string(f);
        EXPECT_TRUE(readExr(dir + "/mpi." + n + ".exr").rgba ==
                    readExr(dir + "/ref." + n + ".exr").rgba)
            << f;
        EXPECT_EQ(st["frames"][std::size_t(f - 1)]["frame"].get<int>(), f);
        EXPECT_EQ(st["frames"][std::size_t(f - 1)]["rank"].get<int>(), (f - 1) % 2);
    }
    // --resume renders only what is missing.
    fs::remove(dir + "/mpi.0004.exr");
    r = run(mpirun(4) + " render " + sp + " -o " + dir + "/mpi.####.exr --quiet --resume --stats " +
            dir + "/st2.json");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    std::ifstream in2(dir + "/st2.json");
    const json st2 = json::parse(in2);
    EXPECT_EQ(st2["skipped"].get<int>(), 4);
    ASSERT_EQ(st2["frames"].size(), 1u);
    EXPECT_EQ(st2["frames"][0]["frame"].get<int>(), 4);
    EXPECT_TRUE(readExr(dir + "/mpi.0004.exr").rgba == readExr(dir + "/ref.0004.exr").rgba);
    // Frames whose grid is missing fail; the others are written; rank 0 reports the list.
    json pattern = s;
    pattern["mesh"] = "box#.vtu";
    writeMesh(box, dir + "/box1.vtu");
    writeMesh(box, dir + "/box2.vtu");
    writeMesh(box, dir + "/box4.vtu");
    const std::string pp = writeScene(dir + "/pattern.json", pattern);
    r = run(mpirun(2) + " render " + pp + " -o " + dir + "/p.####.exr --quiet");
    EXPECT_EQ(r.exitCode, 1) << r.out;
    EXPECT_NE(r.out.find("2 of 5 frames failed: 3, 5"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(dir + "/p.0004.exr"));
    EXPECT_FALSE(fs::exists(dir + "/p.0003.exr"));
}

TEST(MpiTool, ImageSpaceIsTheSingleProcessImageBitForBit) {
    const std::string dir = freshDir();
    writeKnot(dir, 3);
    json whole = scene("knot.vtu", "f");
    whole["termination"] = 0.01;  // on in image space, as in one process
    json parts = whole;
    parts["mesh"] = "knot3.pvtu";
    const std::string ws = writeScene(dir + "/whole.json", whole);
    const std::string ps = writeScene(dir + "/parts.json", parts);
    RunResult r =
        run(tool() + " render " + ws + " -o " + dir + "/whole.exr --quiet --aov depth,crossings");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const Image ref = readExr(dir + "/whole.exr");
    ASSERT_EQ(ref.extra.size(), 2u);
    // A small .pvtu (auto: every rank holds it) and a still of a .vtu: image space.
    for (const std::string& sp : {ps, ws})
        for (int np : {1, 2, 4}) {
            const std::string out = dir + "/img" + std::to_string(np) + ".exr";
            const std::string stats = dir + "/img" + std::to_string(np) + ".json";
            r = run(mpirun(np) + " render " + sp + " -o " + out + " --stats " + stats +
                    " --quiet --aov depth,crossings --threads " + (np == 2 ? "2" : "1"));
            ASSERT_EQ(r.exitCode, 0) << r.out;
            const Image img = readExr(out);
            EXPECT_TRUE(img.rgba == ref.rgba) << sp << " " << np;
            EXPECT_TRUE(img.extra == ref.extra) << sp << " " << np;
            std::ifstream in(stats);
            const json st = json::parse(in);
            EXPECT_EQ(st["mpi"]["mode"], "image");
            EXPECT_EQ(st["lost_rays"].get<int>(), 0);
            EXPECT_EQ(st["per_rank"].size(), std::size_t(np));
        }
    // --mpi-mode pieces on an unpartitioned grid: one clear error.
    r = run(mpirun(2) + " render " + ws + " -o " + dir + "/bad.exr --quiet --mpi-mode pieces");
    EXPECT_EQ(r.exitCode, 1) << r.out;
    const std::string needle = "--mpi-mode pieces: ";
    const std::size_t at = r.out.find(needle);
    EXPECT_NE(at, std::string::npos) << r.out;
    EXPECT_EQ(r.out.find(needle, at + 1), std::string::npos) << "reported twice: " << r.out;
    // A missing piece: every rank loads every piece; one message, no hang, nothing written.
    fs::remove(dir + "/knot3/knot3_2.vtu");
    r = run(mpirun(2) + " render " + ps + " -o " + dir + "/bad.exr --quiet --mpi-mode image");
    EXPECT_EQ(r.exitCode, 1) << r.out;
    const std::string missing = "rank 0: " + dir + "/knot3/knot3_2.vtu";
    const std::size_t m = r.out.find(missing);
    EXPECT_NE(m, std::string::npos) << r.out;
    EXPECT_EQ(r.out.find(missing, m + 1), std::string::npos) << "reported twice: " << r.out;
    EXPECT_FALSE(fs::exists(dir + "/bad.exr"));
}

}  // namespace
}  // namespace tetcast
