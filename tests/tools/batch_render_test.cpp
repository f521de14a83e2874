// `tetcast render` on scenes with several frames (docs/render-model.md section 7): camera lists,
// orbits, mesh patterns, --frames, --resume, failing frames, atomic outputs. Every image the
// tool writes is compared bit for bit with the library rendering the same frame.
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "support/run_command.h"
#include "support/test_dirs.h"

#include <tetcast/io/mesh_io.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/render/renderer.h>
#include <tetcast/render/scene.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/validation.h>

namespace tetcast {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using tetcast::test::RunResult;

using tetcast::test::runTool;

/// A fresh scratch folder per test.
std::string freshDir() {
    return tetcast::test::freshTestDir(TETCAST_TEST_TMP, "batch");
}

using tetcast::test::listDir;

/// [-1,1]^3 with a field that is not symmetric (so every view differs), scaled by `scale`.
void writeBox(const std::string& path, double scale = 1.0) {
    TetMesh m = makeBoxGrid(3, 3, 3, {-1, -1, -1}, {1, 1, 1});
    addPointField(m, "density", [scale](const Vec3d& p) {
        return scale * (0.4 + 0.2 * p.x + 0.1 * p.y * p.y + 0.15 * p.z);
    });
    writeMesh(m, path);
}

json camera(double x, double y, double z) {
    return {{"eye", {x, y, z}}, {"target", {0, 0, 0}}, {"up", {0, 0, 1}}, {"fov_y", 35.0}};
}

json baseScene(const std::string& mesh) {
    return {{"mesh", mesh},
            {"field", "density"},
            {"image", {{"width", 24}, {"height", 20}}},
            {"transfer_function", {{"points", {{0.0, 0, 0, 0, 0.0}, {1.0, 1.0, 0.5, 0.25, 3.0}}}}},
            {"render", {{"threads", 2}}}};
}

std::string writeScene(const std::string& dir, const json& scene) {
    const std::string path = dir + "/scene.json";
    std::ofstream(path) << scene.dump(2);
    return path;
}

/// What the library renders for frame number `frame` of the scene file.
Image expectedFrame(const std::string& scenePath, int frame) {
    const Scene scene = loadScene(scenePath);
    TetMesh mesh = readMesh(scene.meshPath(frame));
    Topology topo;
    validateMesh(mesh, {}, &topo);
    Renderer r(mesh, topo);
    return r.render(RenderSettings::fromScene(scene, frame - scene.firstFrame));
}

void expectSameImage(const std::string& exrPath, const Image& expected) {
    ASSERT_TRUE(isCompleteExr(exrPath)) << exrPath;
    const Image got = readExr(exrPath);
    ASSERT_EQ(got.width, expected.width);
    ASSERT_EQ(got.height, expected.height);
    EXPECT_TRUE(got.rgba == expected.rgba) << exrPath << " differs from the library's render";
}

double maxAlpha(const Image& img) {
    double a = 0;
    for (std::size_t i = 3; i < img.rgba.size(); i += 4) a = std::max(a, double(img.rgba[i]));
    return a;
}

TEST(BatchRender, CameraListRendersEachCamera) {
    const std::string dir = freshDir();
    writeBox(dir + "/box.vtu");
    json scene = baseScene("box.vtu");
    scene["frames"] = {camera(5, 0, 0), camera(0, 5, 1), camera(-3, -3, 2)};
    const std::string sp = writeScene(dir, scene);
    const RunResult r = runTool("render " + sp + " -o " + dir + "/out.####.exr --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(listDir(dir), (std::set<std::string>{"box.vtu", "scene.json", "out.0001.exr",
                                                   "out.0002.exr", "out.0003.exr"}));
    for (int f = 1; f <= 3; ++f) {
        const Image expected = expectedFrame(sp, f);
        EXPECT_GT(maxAlpha(expected), 0.3);
        expectSameImage(dir + "/out.000" + std::to_string(f) + ".exr", expected);
    }
    EXPECT_FALSE(readExr(dir + "/out.0001.exr").rgba == readExr(dir + "/out.0002.exr").rgba);
}

TEST(BatchRender, OrbitFrameCountNamesAndFirstFrame) {
    const std::string dir = freshDir();
    writeBox(dir + "/box.vtu");
    json scene = baseScene("box.vtu");
    scene["frames"] = {{"orbit",
                        {{"center", {0, 0, 0}},
                         {"radius", 6.0},
                         {"count", 5},
                         {"up", {0, 0, 1}},
                         {"elevation_deg", 20.0},
                         {"fov_y", 30.0}}}};
    const std::string sp = writeScene(dir, scene);
    RunResult r = runTool("render " + sp + " -o " + dir + "/out.####.exr --quiet --stats " + dir +
                          "/stats.json");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    std::set<std::string> expectedNames{"box.vtu", "scene.json", "stats.json"};
    for (int f = 1; f <= 5; ++f) expectedNames.insert("out.000" + std::to_string(f) + ".exr");
    EXPECT_EQ(listDir(dir), expectedNames);
    for (int f = 1; f <= 5; ++f)
        expectSameImage(dir + "/out.000" + std::to_string(f) + ".exr", expectedFrame(sp, f));
    std::map<std::string, std::string> a1, a2;
    readExr(dir + "/out.0001.exr", &a1);
    readExr(dir + "/out.0002.exr", &a2);
    EXPECT_NE(a1.at("tetcast:camera"), a2.at("tetcast:camera"));
    std::ifstream sf(dir + "/stats.json");
    const json stats = json::parse(sf);
    ASSERT_EQ(stats.at("frames").size(), 5u);
    EXPECT_EQ(stats.at("failed"), 0);
    EXPECT_EQ(stats.at("frames")[4].at("frame"), 5);
    EXPECT_EQ(stats.at("frames")[0].at("lost_rays"), 0);

    // first_frame shifts the numbers; a wider pattern pads further.
    scene["first_frame"] = 98;
    writeScene(dir, scene);
    r = runTool("render " + sp + " -o " + dir + "/b.#####.exr --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    for (const char* name :
         {"b.00098.exr", "b.00099.exr", "b.00100.exr", "b.00101.exr", "b.00102.exr"})
        EXPECT_TRUE(fs::exists(dir + "/" + name)) << name;
    EXPECT_FALSE(fs::exists(dir + "/b.00103.exr"));
    expectSameImage(dir + "/b.00100.exr", expectedFrame(sp, 100));
}

TEST(BatchRender, MeshPatternLoadsOneMeshPerFrame) {
    const std::string dir = freshDir();
    for (int f = 1; f <= 3; ++f) writeBox(dir + "/smoke.000" + std::to_string(f) + ".vtu", 0.5 * f);
    json scene = baseScene("smoke.####.vtu");
    scene["frames"] = {camera(5, 1, 1), camera(5, 1, 1), camera(5, 1, 1)};
    const std::string sp = writeScene(dir, scene);
    const RunResult r = runTool("render " + sp + " -o " + dir + "/out.####.exr --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    double prev = 0;
    for (int f = 1; f <= 3; ++f) {
        const std::string out = dir + "/out.000" + std::to_string(f) + ".exr";
        const Image expected = expectedFrame(sp, f);
        expectSameImage(out, expected);
        // Same camera, denser mesh each frame: more opaque.
        EXPECT_GT(maxAlpha(expected), prev + 0.01);
        prev = maxAlpha(expected);
    }
}

TEST(BatchRender, FramesOptionRendersASubset) {
    const std::string dir = freshDir();
    writeBox(dir + "/box.vtu");
    json scene = baseScene("box.vtu");
    scene["frames"] = {{"orbit", {{"center", {0, 0, 0}}, {"radius", 6.0}, {"count", 6}}}};
    const std::string sp = writeScene(dir, scene);
    RunResult r = runTool("render " + sp + " -o " + dir + "/out.####.exr --quiet --frames 2-4");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(listDir(dir), (std::set<std::string>{"box.vtu", "scene.json", "out.0002.exr",
                                                   "out.0003.exr", "out.0004.exr"}));
    expectSameImage(dir + "/out.0003.exr", expectedFrame(sp, 3));
    r = runTool("render " + sp + " -o " + dir + "/out.####.exr --quiet --frames 6");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_TRUE(fs::exists(dir + "/out.0006.exr"));
    EXPECT_FALSE(fs::exists(dir + "/out.0005.exr"));

    for (const char* bad : {"5-7", "0-2", "4-2", "x"}) {
        r = runTool("render " + sp + " -o " + dir + "/bad.####.exr --quiet --frames " + bad);
        EXPECT_NE(r.exitCode, 0) << bad;
        EXPECT_NE(r.out.find("--frames"), std::string::npos) << r.out;
    }
    for (const auto& name : listDir(dir))
        EXPECT_EQ(name.rfind("bad.", 0), std::string::npos) << name;
}

/// Renders the four-camera scene of the resume tests into `dir`; returns the scene path.
std::string renderFourFrames(const std::string& dir) {
    writeBox(dir + "/box.vtu");
    json scene = baseScene("box.vtu");
    scene["frames"] = {camera(5, 0, 0), camera(0, 5, 1), camera(-3, -3, 2), camera(4, 4, -2)};
    const std::string sp = writeScene(dir, scene);
    const RunResult r = runTool("render " + sp + " -o " + dir + "/out.####.exr --quiet");
    EXPECT_EQ(r.exitCode, 0) << r.out;
    return sp;
}

TEST(BatchRender, ResumeSkipsCompleteFramesOnly) {
    const std::string dir = freshDir();
    const std::string sp = renderFourFrames(dir);
    const std::string pattern = dir + "/out.####.exr";
    // Frame 1: complete, of the scene's size, but different (a marker a re-render would
    // overwrite; one of another size counts as incomplete). Frame 2: not an EXR at all.
    // Frame 3: missing. Frame 4: untouched.
    Image marker(24, 20);
    marker.rgba.assign(marker.rgba.size(), 0.25f);
    writeExr(dir + "/out.0001.exr", marker);
    std::ofstream(dir + "/out.0002.exr") << "not an exr";
    fs::remove(dir + "/out.0003.exr");
    const auto time4 = fs::last_write_time(dir + "/out.0004.exr");

    RunResult r =
        runTool("render " + sp + " -o " + pattern + " --quiet --resume --stats " + dir + "/s.json");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(readExr(dir + "/out.0001.exr").rgba, marker.rgba);  // skipped
    expectSameImage(dir + "/out.0002.exr", expectedFrame(sp, 2));
    expectSameImage(dir + "/out.0003.exr", expectedFrame(sp, 3));
    EXPECT_EQ(fs::last_write_time(dir + "/out.0004.exr"), time4);
    std::ifstream sf(dir + "/s.json");
    const json stats = json::parse(sf);
    EXPECT_EQ(stats.at("skipped"), 2);
    EXPECT_EQ(stats.at("frames").size(), 2u);

    // Without --resume every frame is rendered again.
    r = runTool("render " + sp + " -o " + pattern + " --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    expectSameImage(dir + "/out.0001.exr", expectedFrame(sp, 1));
}

// isCompleteExr reads the pixels: OpenEXR's isComplete() alone looks only at the chunk offset
// table, so a file cut inside its pixel data would count as complete and be skipped.
TEST(BatchRender, ResumeRerendersATruncatedFrame) {
    const std::string dir = freshDir();
    const std::string sp = renderFourFrames(dir);
    const std::string out2 = dir + "/out.0002.exr";
    fs::resize_file(out2, fs::file_size(out2) - 10);
    EXPECT_FALSE(isCompleteExr(out2));
    const RunResult r = runTool("render " + sp + " -o " + dir + "/out.####.exr --quiet --resume");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    expectSameImage(out2, expectedFrame(sp, 2));
}

TEST(BatchRender, FailingFrameIsReportedAndTheJobGoesOn) {
    const std::string dir = freshDir();
    writeBox(dir + "/smoke.0001.vtu", 1.0);
    writeBox(dir + "/smoke.0003.vtu", 1.5);
    std::ofstream(dir + "/smoke.0004.vtu") << "<VTKFile type=\"UnstructuredGrid\">";  // corrupt
    writeBox(dir + "/smoke.0005.vtu", 2.0);
    json scene = baseScene("smoke.####.vtu");
    scene["frames"] = {camera(5, 1, 1), camera(5, 1, 1), camera(5, 1, 1), camera(5, 1, 1),
                       camera(5, 1, 1)};
    const std::string sp = writeScene(dir, scene);
    const RunResult r =
        runTool("render " + sp + " -o " + dir + "/out.####.exr --quiet --stats " + dir + "/s.json");
    EXPECT_NE(r.exitCode, 0) << r.out;
    // Each failure names its frame and file; the last line lists the failed frames.
    EXPECT_NE(r.out.find("frame 2"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("smoke.0002.vtu"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("frame 4"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("smoke.0004.vtu"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("2 of 5 frames failed: 2, 4"), std::string::npos) << r.out;
    // The good frames are there and right; nothing partial or temporary is left.
    std::set<std::string> expectedNames{"scene.json",     "s.json",         "smoke.0001.vtu",
                                        "smoke.0003.vtu", "smoke.0004.vtu", "smoke.0005.vtu",
                                        "out.0001.exr",   "out.0003.exr",   "out.0005.exr"};
    EXPECT_EQ(listDir(dir), expectedNames);
    for (int f : {1, 3, 5})
        expectSameImage(dir + "/out.000" + std::to_string(f) + ".exr", expectedFrame(sp, f));
    std::ifstream sf(dir + "/s.json");
    const json stats = json::parse(sf);
    EXPECT_EQ(stats.at("failed"), 2);
    EXPECT_EQ(stats.at("frames").size(), 3u);
}

TEST(BatchRender, ErrorsLeaveNoOutput) {
    const std::string dir = freshDir();
    writeBox(dir + "/box.vtu");
    json scene = baseScene("box.vtu");
    scene["frames"] = {camera(5, 0, 0), camera(0, 5, 1)};
    const std::string sp = writeScene(dir, scene);
    // A sequence needs a frame pattern in -o.
    RunResult r = runTool("render " + sp + " -o " + dir + "/out.exr --quiet");
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.out.find("frame pattern"), std::string::npos) << r.out;
    // A still with a missing field fails as a whole, without output.
    json still = baseScene("box.vtu");
    still["camera"] = camera(5, 0, 0);
    still["field"] = "nope";
    writeScene(dir, still);
    r = runTool("render " + sp + " -o " + dir + "/still.exr --quiet");
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.out.find("nope"), std::string::npos) << r.out;
    // Every frame of a sequence failing: non-zero, all listed, the summary naming the scene,
    // nothing written (no statistics either: they would describe no frame).
    scene["field"] = "nope";
    writeScene(dir, scene);
    r = runTool("render " + sp + " -o " + dir + "/seq.####.exr --quiet --stats " + dir +
                "/stats.json --preview " + dir + "/seq.####.png");
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.out.find("scene.json: 2 of 2 frames failed: 1, 2"), std::string::npos) << r.out;
    EXPECT_EQ(listDir(dir), (std::set<std::string>{"box.vtu", "scene.json"}));
}

}  // namespace
}  // namespace tetcast
