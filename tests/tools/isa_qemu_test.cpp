// The portable tool on other CPUs: qemu-user (Debian's qemu-user; skipped without it) runs the
// built `tetcast` as a Nehalem (SSE4.2) and a Haswell (AVX2, FMA) would: info, the default render,
// mesh2tet and vdb2tet on small generated data. The render must equal this machine's: bit for bit
// at AVX2 (the lanes rules are the same at four lanes a register as at eight), within 1e-9 at the
// SSE level (the lanes integrator's multiply-adds unfused). A level the CPU lacks is an error.
//
// Debian 12's qemu 7.2 mis-executes the AVX2 lanes walk (its TCG AVX2 support was new in 7.2):
// on the smoke scene 800640 crossings and 40 lost rays against 67266 and none natively, where the
// same binary forced to avx2 (IsaTool.ForcedLevelsRenderTheSameImageNatively) and under valgrind
// (another AVX2 emulator) gives the AVX-512 level's bits. Under qemu older than 8 the Haswell
// case therefore compares group's render (the AVX2 kernels' other paths) and only runs lanes.
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "support/image_diff.h"
#include "support/run_command.h"
#include "support/test_dirs.h"

#include <tetcast/io/mesh_io.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/render/isa.h>

namespace tetcast {
namespace {

namespace fs = std::filesystem;

using tetcast::test::RunResult;

// `prefix` (the emulator and its CPU, or nothing) runs the tool with `args`, in `dir`.
RunResult runTool(const std::string& prefix, const std::string& dir, const std::string& args) {
    return tetcast::test::runTool(args, "cd \"" + dir + "\" && " + prefix);
}

bool haveQemu() {
    return std::system("command -v qemu-x86_64 >/dev/null 2>&1") == 0;
}

// qemu-x86_64's major version (0 if unknown).
int qemuMajor() {
    const RunResult r = runTool("qemu-x86_64 --version; true", ".", "");
    const std::size_t at = r.out.find("version ");
    return at == std::string::npos ? 0 : std::atoi(r.out.c_str() + at + 8);
}

std::string freshDir() {
    return tetcast::test::freshTestDir(TETCAST_TEST_TMP, "isa");
}

void writeFile(const std::string& path, const std::string& text) {
    std::ofstream(path) << text;
}

// A smoke volume and its tet grid (made natively), a scene of it, and an octahedron surface.
void writeInputs(const std::string& dir) {
    ASSERT_EQ(0, runTool("", dir, "example-vdb smoke.vdb --kind smoke --voxel-size 0.1").exitCode);
    ASSERT_EQ(0, runTool("", dir,
                         "vdb2tet smoke.vdb smoke.vtu --grid density --tolerance 0.05 "
                         "--quiet")
                     .exitCode);
    writeFile(dir + "/smoke.json", R"({
  "mesh": "smoke.vtu", "field": "density",
  "camera": { "eye": [2.6, -3.4, 1.8], "target": [0, 0, 0], "up": [0, 0, 1], "fov_y": 32 },
  "image": { "width": 64, "height": 64 },
  "transfer_function": { "points": [ [0.00, 0.0, 0.0, 0.0, 0.0], [0.15, 0.9, 0.5, 0.2, 1.0],
                                     [0.60, 1.0, 0.9, 0.7, 4.0], [1.00, 1.0, 1.0, 1.0, 8.0] ] }
})");
    writeFile(dir + "/octahedron.off",
              "OFF\n6 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n3 0 2 4\n3 2 1 4\n"
              "3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n");
}

}  // namespace

TEST(IsaQemu, NehalemAndHaswellRunTheToolAndMatchTheNativeRender) {
    if (!haveQemu()) GTEST_SKIP() << "qemu-x86_64 not installed (Debian package qemu-user)";
    if (isaNativeBuild()) GTEST_SKIP() << "a TETCAST_NATIVE build runs on its build machine only";
#if defined(TETCAST_TOOL_ASAN)
    // ASan reserves terabytes of shadow address space at fixed addresses; qemu-user backs the
    // guest's reservation with its own memory: `tetcast --version` under qemu 7.2 grew to
    // 20 GB in 2.5 minutes without printing anything and was killed by the OOM killer. The forced
    // levels still run natively (IsaTool.ForcedLevelsRenderTheSameImageNatively).
    GTEST_SKIP() << "an AddressSanitizer build: qemu-user cannot run ASan's shadow memory";
#endif
    const std::string dir = freshDir();
    writeInputs(dir);
    const RunResult native = runTool("", dir, "render smoke.json -o native.exr --quiet");
    ASSERT_EQ(0, native.exitCode) << native.out;
    std::map<std::string, std::string> nativeAttrs;
    const Image want = readExr(dir + "/native.exr", &nativeAttrs);
    const TetMesh grid = readMesh(dir + "/smoke.vtu");
    ASSERT_EQ(
        0,
        runTool(
            "", dir,
            "mesh2tet octahedron.off mesh2tet.vtu -q 1.5 --max-volume 0.001 --no-preserve-surface "
            "--analytic radial --quiet")
            .exitCode);
    ASSERT_GT(readMesh(dir + "/mesh2tet.vtu").numTets(), 100u);

    const struct {
        const char* cpu;
        const char* level;
        double tolerance;  ///< largest |difference| of a channel from the native render
    } cases[] = {{"Nehalem", "sse4", 1e-9}, {"Haswell", "avx2", 0.0}};
    for (const auto& c : cases) {
        SCOPED_TRACE(c.cpu);
        const std::string q = std::string("qemu-x86_64 -cpu ") + c.cpu;
        const RunResult version = runTool(q, dir, "--version");
        ASSERT_EQ(0, version.exitCode) << version.out;
        EXPECT_NE(version.out.find(std::string("kernels: ") + c.level), std::string::npos)
            << version.out;

        const RunResult info = runTool(q, dir, "info smoke.vtu");
        ASSERT_EQ(0, info.exitCode) << info.out;
        EXPECT_NE(info.out.find("tets"), std::string::npos) << info.out;

        const std::string vtu = std::string("vdb2tet_") + c.cpu + ".vtu";
        const RunResult v2t = runTool(
            q, dir, "vdb2tet smoke.vdb " + vtu + " --grid density --tolerance 0.05 --quiet");
        ASSERT_EQ(0, v2t.exitCode) << v2t.out;
        EXPECT_EQ(readMesh(dir + "/" + vtu).numTets(), grid.numTets());

        const std::string tets = std::string("mesh2tet_") + c.cpu + ".vtu";
        const RunResult m2t =
            runTool(q, dir,
                    "mesh2tet octahedron.off " + tets +
                        " -q 1.5 --max-volume 0.001 --no-preserve-surface --analytic "
                        "radial --quiet");
        ASSERT_EQ(0, m2t.exitCode) << m2t.out;
        EXPECT_EQ(readMesh(dir + "/" + tets).numTets(), readMesh(dir + "/mesh2tet.vtu").numTets());

        if (c.level == std::string("avx2") && qemuMajor() < 8) {
            // qemu 7's AVX2 lanes defect (file comment): its lanes walk goes wrong (lost rays,
            // then a crash) where the hardware and valgrind agree, so group's render instead.
            const std::string g = std::string("group_") + c.cpu + ".exr";
            ASSERT_EQ(
                0,
                runTool("", dir, "render smoke.json --method group -o group.exr --quiet").exitCode);
            ASSERT_EQ(
                0,
                runTool(q, dir, "render smoke.json --method group -o " + g + " --quiet").exitCode);
            std::map<std::string, std::string> attrs;
            const Image got = readExr(dir + "/" + g, &attrs);
            EXPECT_EQ(attrs["tetcast:isa"], c.level);
            EXPECT_EQ(tetcast::test::maxRgbaDifference(got, readExr(dir + "/group.exr")), 0.0);
        } else {
            const std::string exr = std::string("render_") + c.cpu + ".exr";
            const RunResult render = runTool(q, dir, "render smoke.json -o " + exr + " --quiet");
            ASSERT_EQ(0, render.exitCode) << render.out;
            std::map<std::string, std::string> attrs;
            const Image got = readExr(dir + "/" + exr, &attrs);
            EXPECT_EQ(attrs["tetcast:isa"], c.level);
            EXPECT_EQ(attrs["tetcast:method"], nativeAttrs["tetcast:method"]);
            ASSERT_EQ(got.rgba.size(), want.rgba.size());
            const double worst = tetcast::test::maxRgbaDifference(got, want);
            RecordProperty(std::string("max_difference_") + c.cpu, std::to_string(worst));
            EXPECT_LE(worst, c.tolerance);
        }

        // A level this CPU lacks: a one-line error, no output.
        const char* beyond = c.level == std::string("sse4") ? "avx2" : "avx512";
        const RunResult forced =
            runTool(q, dir, std::string("--isa ") + beyond + " render smoke.json -o beyond.exr");
        EXPECT_EQ(1, forced.exitCode) << forced.out;
        EXPECT_NE(forced.out.find("this CPU lacks"), std::string::npos) << forced.out;
        EXPECT_FALSE(fs::exists(dir + "/beyond.exr"));
        const RunResult env =
            runTool(std::string("TETCAST_ISA=") + beyond + " " + q, dir, "info smoke.vtu");
        // info renders nothing: the level is checked where the kernels are first chosen.
        EXPECT_EQ(0, env.exitCode) << env.out;
        const RunResult envRender = runTool(std::string("TETCAST_ISA=") + beyond + " " + q, dir,
                                            "render smoke.json -o beyond.exr");
        EXPECT_EQ(1, envRender.exitCode) << envRender.out;
        EXPECT_NE(envRender.out.find("TETCAST_ISA="), std::string::npos) << envRender.out;
    }
}

TEST(IsaTool, ForcedLevelsRenderTheSameImageNatively) {
    // The tool on this CPU at each level it has: the default render is the same image.
    const std::string dir = freshDir();
    writeInputs(dir);
    const RunResult best = runTool("", dir, "render smoke.json -o best.exr --quiet");
    ASSERT_EQ(0, best.exitCode) << best.out;
    const Image want = readExr(dir + "/best.exr");
    for (IsaLevel l : {IsaLevel::Sse4, IsaLevel::Avx2, IsaLevel::Avx512}) {
        if (!isaSupported(l)) continue;
        const std::string exr = std::string(isaName(l)) + ".exr";
        const RunResult r = runTool(
            "", dir,
            std::string("--isa ") + isaName(l) + " render smoke.json -o " + exr + " --quiet");
        ASSERT_EQ(0, r.exitCode) << r.out;
        std::map<std::string, std::string> attrs;
        const Image got = readExr(dir + "/" + exr, &attrs);
        EXPECT_EQ(attrs["tetcast:isa"], isaName(l));
        EXPECT_LE(tetcast::test::maxRgbaDifference(got, want), l == IsaLevel::Sse4 ? 1e-9 : 0.0)
            << isaName(l);
    }
}

}  // namespace tetcast
