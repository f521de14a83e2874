// Hostile input: each malformed case of docs/robustness.md, run through the built `tetcast`
// as a user would. Every failure is one line naming the file, exit 1, and no output left;
// the thread-count cases succeed with a note.
#include <sys/wait.h>

#include <array>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "support/run_command.h"
#include "support/test_dirs.h"

#include <tetcast/core/error.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/render/scene.h>
#include <tetcast/render/scene_limits.h>
#include <tetcast/tet/generators.h>

namespace tetcast {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using tetcast::test::RunResult;

// Under a 2 GB address-space limit and a 60 s timeout, so a regression fails, not hangs.
// An AddressSanitizer build reserves terabytes of shadow memory at start: no limit there
// (its allocator reports any allocation that fails).
#if defined(__SANITIZE_ADDRESS__)
constexpr const char* kMemoryLimit = "";
#else
constexpr const char* kMemoryLimit = "ulimit -v 2000000; ";
#endif
RunResult runTool(const std::string& args) {
    return tetcast::test::runTool(args, std::string(kMemoryLimit) + "timeout 60");
}

/// A fresh scratch folder per test.
std::string freshDir() {
    return tetcast::test::freshTestDir(TETCAST_TEST_TMP, "hostile");
}

using tetcast::test::listDir;

void writeText(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

std::string readBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

/// The bytes of dir/s.vdb, the sphere `tetcast example-vdb` writes with `options`; empty where
/// tetcast has no VDB importer.
std::string exampleSphereVdb(const std::string& dir, const std::string& options = "") {
    const RunResult r = runTool("example-vdb " + dir + "/s.vdb --kind sphere" + options);
    return r.exitCode == 0 ? readBytes(dir + "/s.vdb") : std::string();
}

/// A failure as the contract says: exit 1, one line, naming `file`, containing `needle`.
void expectCleanFailure(const RunResult& r, const std::string& file, const std::string& needle) {
    EXPECT_EQ(r.exitCode, 1) << r.out;
    EXPECT_NE(r.out.find(file), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(needle), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "more than one line: " << r.out;
}

json baseScene() {
    return {
        {"mesh", "box.vtu"},
        {"field", "density"},
        {"camera", {{"eye", {4, 3, 2}}, {"target", {0, 0, 0}}, {"up", {0, 0, 1}}, {"fov_y", 35}}},
        {"image", {{"width", 16}, {"height", 12}}},
        {"transfer_function", {{"points", {{0.0, 0, 0, 0, 0.0}, {1.0, 1.0, 0.5, 0.25, 3.0}}}}}};
}

struct SceneDir {
    std::string dir;
    SceneDir() : dir(freshDir()) {
        TetMesh m = makeBoxGrid(2, 2, 2, {-1, -1, -1}, {1, 1, 1});
        addPointField(m, "density", [](const Vec3d& p) { return 0.5 + 0.2 * p.x; });
        writeMesh(m, dir + "/box.vtu");
    }
    std::string scene(const std::string& text) const {
        writeText(dir + "/scene.json", text);
        return dir + "/scene.json";
    }
    std::string scene(const json& j) const { return scene(j.dump()); }
    /// Renders `text`; expects a clean failure naming the scene and nothing written.
    void expectRefused(const std::string& text, const std::string& needle,
                       const std::string& output = "out.exr") const {
        const RunResult r = runTool("render " + scene(text) + " -o " + dir + "/" + output);
        expectCleanFailure(r, "scene.json", needle);
        EXPECT_EQ(listDir(dir), (std::set<std::string>{"box.vtu", "scene.json"}));
    }
    void expectRefused(const json& j, const std::string& needle,
                       const std::string& output = "out.exr") const {
        expectRefused(j.dump(), needle, output);
    }
};

TEST(HostileInput, ThreadCountsBeyondTheHardwareAreCappedWithANote) {
    const SceneDir d;
    for (const char* threads : {"100000", "2147483647"}) {
        RunResult r = runTool("render " + d.scene(baseScene()) + " -o " + d.dir +
                              "/out.exr --quiet --threads " + threads);
        EXPECT_EQ(r.exitCode, 0) << r.out;
        EXPECT_NE(r.out.find("capped to the"), std::string::npos) << r.out;
        json s = baseScene();
        s["render"] = {{"threads", std::stoll(threads)}};
        r = runTool("render " + d.scene(s) + " -o " + d.dir + "/out.exr --quiet");
        EXPECT_EQ(r.exitCode, 0) << r.out;
        EXPECT_NE(r.out.find("capped to the"), std::string::npos) << r.out;
    }
    const RunResult r = runTool("example-vdb " + d.dir + "/s.vdb --kind sphere");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const RunResult v = runTool("vdb2tet " + d.dir + "/s.vdb " + d.dir +
                                "/s.vtu --mode voxels --quiet --threads 100000");
    EXPECT_EQ(v.exitCode, 0) << v.out;
    EXPECT_NE(v.out.find("capped to the"), std::string::npos) << v.out;
}

TEST(HostileInput, SceneIntegersThatDoNotFitAreRefused) {
    const SceneDir d;
    json s = baseScene();
    s["image"]["width"] = 4294967297LL;
    d.expectRefused(s, "image.width");
    s = baseScene();
    s["frames"] = {{"orbit", {{"center", {0, 0, 0}}, {"radius", 4}, {"count", 4294967299LL}}}};
    d.expectRefused(s, "frames.orbit.count", "out.####.exr");
    s["frames"]["orbit"]["count"] = INT_MAX;
    d.expectRefused(s, "frames.orbit.count", "out.####.exr");
    for (long long first : {(long long)INT_MAX, (long long)INT_MIN, (long long)INT_MAX - 2}) {
        s = baseScene();
        s["first_frame"] = first;
        d.expectRefused(s, "first_frame", "out.####.exr");
    }
}

TEST(HostileInput, SceneJsonDuplicateKeysAndHugeNumbersAreRefused) {
    const SceneDir d;
    std::string text = baseScene().dump();
    d.expectRefused(text.substr(0, text.size() - 1) + ",\"field\":\"density\"}",
                    "duplicate key 'field'");
    d.expectRefused(text.substr(0, text.size() - 1) + ",\"termination\":1e400}", "1e400");
    d.expectRefused(text.substr(0, text.size() - 1) + ",\"termination\":NaN}", "not valid JSON");
}

TEST(HostileInput, DegenerateCamerasAreRefusedNamingTheFile) {
    const SceneDir d;
    json s = baseScene();
    s["camera"].erase("fov_y");
    s["camera"]["ortho_height"] = 1e300;
    d.expectRefused(s, "camera: ortho_height");
    s = baseScene();
    s["camera"]["fov_y"] = 0;
    d.expectRefused(s, "camera: fov_y");
    s["camera"]["fov_y"] = 1e-300;
    d.expectRefused(s, "camera: fov_y");
    s = baseScene();
    s["camera"]["eye"] = {1e300, 0, 0};
    d.expectRefused(s, "camera: eye");
    s = baseScene();
    s["camera"]["target"] = s["camera"]["eye"];
    d.expectRefused(s, "camera: eye and target coincide");
    s = baseScene();
    s["frames"] = {{"orbit", {{"center", {0, 0, 0}}, {"radius", 1e300}, {"count", 3}}}};
    d.expectRefused(s, "radius", "out.####.exr");
}

TEST(HostileInput, AMissingFieldNamesTheSceneAndTheMesh) {
    const SceneDir d;
    json s = baseScene();
    s["field"] = "nope";
    d.expectRefused(s, "box.vtu: field 'nope' is not in the mesh");
}

TEST(HostileInput, AStillsMissingOrUnreadableMeshNamesTheSceneAndTheMesh) {
    const SceneDir d;
    json s = baseScene();
    s["mesh"] = "missing.vtu";
    d.expectRefused(s, "scene.json: " + d.dir + "/missing.vtu: cannot open");
    s["mesh"] = ".";
    d.expectRefused(s, "unknown mesh file extension");
    s["mesh"] = "box.####.vtu";
    d.expectRefused(s, "box.0001.vtu: cannot open");
}

TEST(HostileInput, ImagesBeyondTheMemoryLimitFailAtOnceWithAnEstimate) {
    Scene scene = parseScene(baseScene().dump(), "mem.json", "");
    scene.width = scene.height = 1024;
    EXPECT_EQ(estimateFrameBytes(scene), 1024u * 1024u * 4u * 4u * 2u);
    EXPECT_NO_THROW(checkFrameMemory(scene, std::uint64_t(1) << 30));
    EXPECT_THROW(checkFrameMemory(scene, std::uint64_t(1) << 20), ValueError);
#if defined(__SANITIZE_ADDRESS__)
    // The tool's limit is its address-space limit or the machine's memory. ASan cannot start
    // under ulimit -v (runTool sets none there), and the largest image a scene may ask for
    // (2^28 pixels) needs at most 12 GiB, so on a larger machine it is accepted and rendered
    // (16384^2 ran into the 60 s timeout). The release build runs the tool's refusal.
    GTEST_SKIP() << "an AddressSanitizer build runs the tool without a memory limit";
#else
    const SceneDir d;
    json s = baseScene();
    s["image"] = {{"width", 16384}, {"height", 16384}};
    // Under the 2 GB limit of runTool: 16384^2 needs about 8 GiB.
    d.expectRefused(s, "MiB");
#endif
}

TEST(HostileInput, FramePatternOfExtremeFrames) {
    EXPECT_EQ(applyFramePattern("f.####.exr", INT_MIN), "f.-2147483648.exr");
    EXPECT_EQ(applyFramePattern("f.####.exr", INT_MAX), "f.2147483647.exr");
    EXPECT_EQ(applyFramePattern("f.####.exr", -7), "f.-0007.exr");
}

// ---- surfaces ------------------------------------------------------------------------------

const char* kPlyHeader =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n";
const char* kPlyBody = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

std::string replaced(std::string s, const std::string& from, const std::string& to) {
    s.replace(s.find(from), from.size(), to);
    return s;
}

void expectMesh2TetRefused(const std::string& dir, const std::string& name,
                           const std::string& bytes, const std::string& needle) {
    writeText(dir + "/" + name, bytes);
    const RunResult r = runTool("mesh2tet " + dir + "/" + name + " " + dir + "/out.vtu --quiet");
    expectCleanFailure(r, name, needle);
    EXPECT_FALSE(fs::exists(dir + "/out.vtu"));
}

TEST(HostileInput, PlyHeadersAreCheckedBeforeOpenMesh) {
    const std::string dir = freshDir();
    const std::string good = std::string(kPlyHeader) + kPlyBody;
    writeText(dir + "/good.ply", good);
    const RunResult ok = runTool("mesh2tet " + dir + "/good.ply " + dir + "/good.vtu --quiet");
    EXPECT_EQ(ok.exitCode, 0) << ok.out;
    for (const char* count : {"nan", "abc", "-1", "1e12", "99999999999"})
        expectMesh2TetRefused(
            dir, "count.ply",
            replaced(good, "element vertex 4", std::string("element vertex ") + count), "vertex");
    expectMesh2TetRefused(dir, "noend.ply", replaced(good, "end_header\n", ""), "end_header");
    expectMesh2TetRefused(
        dir, "edges.ply",
        replaced(good, "end_header", "element edge 1000000000000\nproperty int a\nend_header"),
        "edge");
    expectMesh2TetRefused(dir, "truncated.ply", good.substr(0, good.size() - 9), "truncated");
    expectMesh2TetRefused(dir, "negative.ply", replaced(good, "3 1 2 3", "-1 1 2 3"), "list");
    // A corner id that wraps to a valid int inside OpenMesh (it hung before).
    expectMesh2TetRefused(dir, "wrap.ply", replaced(good, "3 0 2 1", "3 4294967297 2 1"),
                          "vertex id");
    // Binary: a face list that runs past the end of the file.
    std::string bin =
        "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n";
    bin += std::string(48, '\0');
    bin += char(200);
    bin += std::string(12, '\0');
    expectMesh2TetRefused(dir, "bin.ply", bin, "truncated");
}

TEST(HostileInput, OffHeadersAndFacesAreCheckedBeforeOpenMesh) {
    const std::string dir = freshDir();
    const std::string good =
        "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    writeText(dir + "/good.off", good);
    const RunResult ok = runTool("mesh2tet " + dir + "/good.off " + dir + "/good.vtu --quiet");
    EXPECT_EQ(ok.exitCode, 0) << ok.out;
    expectMesh2TetRefused(dir, "minus.off", replaced(good, "3 1 2 3", "-1 1 2 3"), "corner count");
    expectMesh2TetRefused(dir, "many.off", replaced(good, "3 1 2 3", "2000000000 1 2 3"),
                          "corners");
    expectMesh2TetRefused(dir, "binary.off", "OFF BINARY\n" + std::string(40, '\xff'),
                          "binary OFF");
    expectMesh2TetRefused(dir, "nan.off", replaced(good, "4 4 0", "nan 4 0"), "vertex count");
    expectMesh2TetRefused(dir, "huge.off", replaced(good, "4 4 0", "4 4000000000 0"), "can hold");
    expectMesh2TetRefused(dir, "coord.off", replaced(good, "0 1 0\n", "0 x 0\n"), "vertex 2");
    expectMesh2TetRefused(dir, "id.off", replaced(good, "3 1 2 3", "3 1 2 9"), "vertex id");
    expectMesh2TetRefused(dir, "short.off", good.substr(0, good.size() - 16), "truncated");
    fs::create_directories(dir + "/adir.off");
    const RunResult r = runTool("mesh2tet " + dir + "/adir.off " + dir + "/out.vtu --quiet");
    expectCleanFailure(r, "adir.off", "directory");
}

// ---- VDB, TetGen files, VTK ----------------------------------------------------------------

TEST(HostileInput, VdbLengthFieldsThatLieAreRefusedBeforeOpenVdbAllocates) {
    const std::string dir = freshDir();
    const std::string bytes = exampleSphereVdb(dir);
    if (bytes.empty()) GTEST_SKIP() << "tetcast built without the VDB importer";
    // The first length-prefixed grid name is the first grid descriptor's.
    const std::size_t at = bytes.find(std::string("\x03\0\0\0sdf", 7));
    ASSERT_NE(at, std::string::npos);
    for (const std::string& len :
         {std::string("\xff\xff\xff\xff"), std::string("\xff\xff\xff\x7f")}) {
        std::string bad = bytes;
        bad.replace(at, 4, len);
        writeText(dir + "/bad.vdb", bad);
        expectCleanFailure(runTool("vdb2tet " + dir + "/bad.vdb " + dir + "/out.vtu --quiet"),
                           "bad.vdb", "length");
        EXPECT_FALSE(fs::exists(dir + "/out.vtu"));
    }
    writeText(dir + "/cut.vdb", bytes.substr(0, 200));
    expectCleanFailure(runTool("vdb2tet " + dir + "/cut.vdb " + dir + "/out.vtu --quiet"),
                       "cut.vdb", "not a readable VDB file");
}

// The counts inside a grid's tree (files whose tree data made OpenVDB allocate gigabytes): the
// root's child count and a node's chunk sizes, which OpenVDB allocates before reading; the
// pre-check's tree walk refuses each before OpenVDB reads the tree.
TEST(HostileInput, VdbTreeCountsThatLieAreRefusedBeforeOpenVdbAllocates) {
    const std::string dir = freshDir();
    const std::string bytes = exampleSphereVdb(dir, " --voxel-size 0.25");
    if (bytes.empty()) GTEST_SKIP() << "tetcast built without the VDB importer";
    RunResult r = runTool("vdb2tet " + dir + "/s.vdb " + dir + "/out.vtu --mode voxels --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    fs::remove(dir + "/out.vtu");
    // The first grid's tree follows its transform: the type name, then 5 Vec3d.
    const std::string map("\x0f\0\0\0UniformScaleMap", 19);
    const std::size_t at = bytes.find(map);
    ASSERT_NE(at, std::string::npos);
    const std::size_t topo = at + map.size() + 5 * 24;
    auto u32 = [&](std::size_t pos) {
        std::uint32_t v = 0;
        std::memcpy(&v, &bytes[pos], 4);
        return v;
    };
    // Buffer count, background, then the root's tile and child counts.
    ASSERT_EQ(u32(topo), 1u);
    ASSERT_EQ(u32(topo + 8), 0u) << "the example sphere has no root tiles";
    ASSERT_GE(u32(topo + 12), 1u);
    // The first child: origin, child and value masks of 32^3 bits, the chunk flag, then
    // (after any inactive values and selection mask) the chunk size.
    const std::size_t flagAt = topo + 16 + 12 + 2 * 4096;
    const int flag = bytes[flagAt];
    std::size_t chunkAt = flagAt + 1;
    if (flag == 2 || flag == 4 || flag == 5) chunkAt += 4;
    if (flag == 5) chunkAt += 4;
    if (flag == 3 || flag == 4 || flag == 5) chunkAt += 4096;
    struct Lie {
        std::size_t at;
        std::string value, needle;
    };
    const std::int64_t huge = std::int64_t(1) << 40;
    const std::int64_t minusHuge = -huge;
    const std::vector<Lie> lies = {
        {topo + 12, std::string("\xff\xff\xff\x7f"), "children, more than"},
        {chunkAt, std::string(reinterpret_cast<const char*>(&huge), 8), "compressed chunk of"},
        {chunkAt, std::string(reinterpret_cast<const char*>(&minusHuge), 8),
         "uncompressed chunk of 1099511627776 bytes"},
    };
    for (const Lie& lie : lies) {
        std::string bad = bytes;
        bad.replace(lie.at, lie.value.size(), lie.value);
        writeText(dir + "/bad.vdb", bad);
        r = runTool("vdb2tet " + dir + "/bad.vdb " + dir + "/out.vtu --mode voxels --quiet");
        expectCleanFailure(r, "bad.vdb", lie.needle);
        EXPECT_NE(r.out.find("grid 0 ('sdf')"), std::string::npos) << r.out;
        EXPECT_FALSE(fs::exists(dir + "/out.vtu"));
    }
}

TEST(HostileInput, TetGenIdsNearTheIntegerLimits) {
    const std::string dir = freshDir();
    writeText(dir + "/m.node", "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n");
    writeText(dir + "/m.ele", "1 4 0\n9223372036854775807 0 1 2 3\n");
    RunResult r = runTool("info " + dir + "/m.node");
    expectCleanFailure(r, "m.ele", "first tet id");
    writeText(dir + "/m.ele", "1 4 0\n0 -9223372036854775808 1 2 3\n");
    r = runTool("info " + dir + "/m.node");
    expectCleanFailure(r, "m.ele", "out of range");
}

TEST(HostileInput, VtkOffsetsNearTheIntegerLimits) {
    const std::string dir = freshDir();
    const std::string head =
        "# vtk DataFile Version 5.1\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n"
        "0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 2 4\nOFFSETS vtktypeint64\n";
    writeText(dir + "/o.vtk", head +
                                  "0 -9223372036854775808\nCONNECTIVITY vtktypeint64\n0 1 2 3\n"
                                  "CELL_TYPES 1\n10\n");
    const RunResult r = runTool("info " + dir + "/o.vtk");
    expectCleanFailure(r, "o.vtk", "offsets go from 0 to -9223372036854775808");
}

// ---- contract slips -----------------------------------------------------------------------

// Long legitimate renders: a still shows its progress on a terminal (here a pty from
// util-linux's script), and SIGINT stops it cleanly: one line, exit 130, nothing left.
TEST(HostileInput, AStillShowsProgressOnATerminal) {
    if (std::system("command -v script >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "script (util-linux) not installed";
    const SceneDir d;
    json j = baseScene();
    j["image"] = {{"width", 256}, {"height", 192}};
    const std::string sp = d.scene(j);
    const RunResult r =
        tetcast::test::runCommand("script -qfec '\"" + std::string(TETCAST_TOOL) + "\" render " +
                                  sp + " -o " + d.dir + "/out.exr' /dev/null");
    EXPECT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find("out.exr:   0%"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(d.dir + "/out.exr"));
}

TEST(HostileInput, SigintStopsARenderCleanly) {
    const std::string dir = freshDir();
    TetMesh m = makeBoxGrid(30, 30, 30, {-1, -1, -1}, {1, 1, 1});
    addPointField(m, "density", [](const Vec3d& p) { return 0.5 + 0.2 * p.x; });
    writeMesh(m, dir + "/box.vtu");
    json j = baseScene();
    j["image"] = {{"width", 3000}, {"height", 3000}};
    writeText(dir + "/scene.json", j.dump());
    // The tool loads the mesh and renders for seconds; the signal comes once its handler is
    // installed (SigCgt has SIGINT's bit), not after a fixed delay: a background job starts
    // with SIGINT ignored, so a signal before the handler would be lost on a loaded machine.
    const RunResult r = tetcast::test::runCommand(
        "cd " + dir + " && (\"" + std::string(TETCAST_TOOL) +
        "\" render scene.json -o out.exr --preview out.png --stats s.json & p=$!; "
        "while kill -0 $p 2>/dev/null; do "
        "c=$(sed -n 's/^SigCgt:[[:space:]]*//p' /proc/$p/status 2>/dev/null); "
        "[ -n \"$c\" ] && [ $(( 0x$c & 2 )) -ne 0 ] && break; sleep 0.05; done; "
        "kill -INT $p; wait $p; echo rc=$?)");
    EXPECT_NE(r.out.find("tetcast: scene.json: interrupted; nothing written\nrc=130"),
              std::string::npos)
        << r.out;
    EXPECT_EQ(listDir(dir), (std::set<std::string>{"box.vtu", "scene.json"}));
}

TEST(HostileInput, AFailedStatsOrPreviewWriteLeavesNoExr) {
    const SceneDir d;
    const std::string sp = d.scene(baseScene());
    for (const std::string& opt : {"--stats " + d.dir + "/no/such/dir/s.json",
                                   "--preview " + d.dir + "/no/such/dir/p.png"}) {
        const RunResult r = runTool("render " + sp + " -o " + d.dir + "/out.exr --quiet " + opt);
        EXPECT_EQ(r.exitCode, 1) << r.out;
        EXPECT_NE(r.out.find("no/such/dir"), std::string::npos) << r.out;
        EXPECT_EQ(listDir(d.dir), (std::set<std::string>{"box.vtu", "scene.json"})) << opt;
    }
}

TEST(HostileInput, OutputOntoASymlinkOrFifoIsRefusedAndLeftAlone) {
    const SceneDir d;
    const std::string sp = d.scene(baseScene());
    fs::create_symlink(d.dir + "/target.exr", d.dir + "/link.exr");
    RunResult r = runTool("render " + sp + " -o " + d.dir + "/link.exr --quiet");
    expectCleanFailure(r, "link.exr", "symbolic link");
    EXPECT_TRUE(fs::is_symlink(d.dir + "/link.exr"));
    ASSERT_EQ(std::system(("mkfifo " + d.dir + "/fifo.exr").c_str()), 0);
    r = runTool("render " + sp + " -o " + d.dir + "/fifo.exr --quiet");
    expectCleanFailure(r, "fifo.exr", "FIFO");
    EXPECT_TRUE(fs::is_fifo(d.dir + "/fifo.exr"));
    EXPECT_FALSE(fs::exists(d.dir + "/target.exr"));
}

TEST(HostileInput, AFailedNodeWriteLeavesNoEle) {
    const std::string dir = freshDir();
    writeText(dir + "/t.off",
              "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
    fs::create_directories(dir + "/out.node");  // the .node cannot be written
    const RunResult r = runTool("mesh2tet " + dir + "/t.off " + dir + "/out.node --quiet");
    expectCleanFailure(r, "out.node", "directory");
    EXPECT_FALSE(fs::exists(dir + "/out.ele"));
}

TEST(HostileInput, Mesh2TetAndVdb2TetBoundsNameTheOption) {
    const std::string dir = freshDir();
    writeText(dir + "/t.off",
              "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
    const auto mesh2tet = [&](const std::string& opts) {
        return runTool("mesh2tet " + dir + "/t.off " + dir + "/out.node --quiet " + opts);
    };
    expectCleanFailure(mesh2tet("--max-volume nan"), "--max-volume", "must be > 0");
    expectCleanFailure(mesh2tet("--max-volume inf"), "--max-volume", "must be > 0");
    expectCleanFailure(mesh2tet("--max-volume -1"), "--max-volume", "must be > 0");
    expectCleanFailure(mesh2tet("--quality nan"), "--quality", ">= 1");
    expectCleanFailure(mesh2tet("--quality 0.5"), "--quality", ">= 1");
    expectCleanFailure(mesh2tet("--target-tets -1"), "--target-tets", "must be in 1..");
    expectCleanFailure(mesh2tet("--target-tets 2147483647"), "--target-tets", "must be in 1..");
    EXPECT_EQ(listDir(dir), (std::set<std::string>{"t.off"}));
    RunResult r = runTool("example-vdb " + dir + "/s.vdb --kind sphere");
    if (r.exitCode != 0) GTEST_SKIP() << "tetcast built without the VDB importer";
    // A size_t option would otherwise read "-1" as 2^64 - 1 (no cap at all).
    for (const char* v : {"-1", "-2147483648", "0"}) {
        r = runTool("vdb2tet " + dir + "/s.vdb " + dir + "/s.vtu --quiet --max-tets " + v);
        expectCleanFailure(r, "--max-tets", "must be >= 1");
        EXPECT_FALSE(fs::exists(dir + "/s.vtu"));
    }
    for (const char* v : {"0", "-1", "nan", "abc"}) {
        r = runTool("vdb2tet " + dir + "/s.vdb " + dir + "/s.vtu --quiet --tolerance " + v);
        expectCleanFailure(r, std::string("--tolerance '") + v + "'", "expected a positive number");
        EXPECT_FALSE(fs::exists(dir + "/s.vtu"));
    }
}

TEST(HostileInput, ExrAttributeLengthsThatLieAreRefusedBeforeOpenExrAllocates) {
    const std::string dir = freshDir();
    Image img(7, 5);
    writeExr(dir + "/f.exr", img, {{"tetcast:note", "abc"}});
    ASSERT_TRUE(isCompleteExr(dir + "/f.exr", 7, 5));
    std::string bytes;
    {
        std::ifstream in(dir + "/f.exr", std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    const std::string attr("tetcast:note\0string\0", 20);
    const std::size_t at = bytes.find(attr);
    ASSERT_NE(at, std::string::npos);
    // OpenEXR resizes a string attribute to its declared length before reading it: 1.6 GiB
    // and 2 GiB from a file of a few hundred bytes, unless the layout check refuses first.
    for (const std::string& len :
         {std::string("\x00\x00\x00\x68", 4), std::string("\xff\xff\xff\x7f"),
          std::string("\xff\xff\xff\xff"), std::string("\x00\x10\x00\x00", 4)}) {
        std::string bad = bytes;
        bad.replace(at + attr.size(), 4, len);
        writeText(dir + "/bad.exr", bad);
        EXPECT_FALSE(isCompleteExr(dir + "/bad.exr", 7, 5));
        try {
            (void)readExr(dir + "/bad.exr");
            ADD_FAILURE() << "read a lying attribute length";
        } catch (const IoError& e) {
            EXPECT_NE(std::string(e.what()).find(
                          "bad.exr: EXR attribute 'tetcast:note' (string) declares"),
                      std::string::npos)
                << e.what();
        }
    }
    writeText(dir + "/cut.exr", bytes.substr(0, at + 5));
    EXPECT_FALSE(isCompleteExr(dir + "/cut.exr", 7, 5));
    EXPECT_THROW((void)readExr(dir + "/cut.exr"), IoError);
}

int deadPid() {
    std::ifstream in("/proc/sys/kernel/pid_max");
    long max = 4194304;
    in >> max;
    return int(max + 1);  // kill() says ESRCH for it
}

TEST(HostileInput, ResumeRemovesStaleTempsAndRejectsWrongSizesAndLyingWindows) {
    const SceneDir d;
    json s = baseScene();
    s["frames"] = {s["camera"], s["camera"]};
    s.erase("camera");
    const std::string sp = d.scene(s);
    const std::string out = d.dir + "/out.####.exr";
    RunResult r = runTool("render " + sp + " -o " + out + " --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    // A killed run's temp file, an EXR of another size, an EXR whose data window lies.
    const std::string stale = d.dir + "/out.0001.exr.tmp." + std::to_string(deadPid()) + ".1a2b";
    writeText(stale, "partial");
    json small = s;
    small["image"] = {{"width", 8}, {"height", 8}};
    ASSERT_EQ(runTool("render " + d.scene(small) + " -o " + out + " --frames 2-2 --quiet").exitCode,
              0);
    d.scene(s);
    r = runTool("render " + sp + " -o " + out + " --resume --json");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_FALSE(fs::exists(stale));
    const json stats = json::parse(r.out.substr(0, r.out.rfind('}') + 1));
    EXPECT_EQ(stats["skipped"], 1) << r.out;  // frame 1 kept, frame 2 (8x8) rendered again
    // The data window of frame 1 set to 2^30 x 2^30: refused before any allocation, and
    // rendered again (under runTool's 2 GB limit).
    std::string bytes = readBytes(d.dir + "/out.0001.exr");
    const std::string key("dataWindow\0box2i\0", 17);
    const std::size_t at = bytes.find(key);
    ASSERT_NE(at, std::string::npos);
    const std::int32_t huge = 1 << 30;
    std::memcpy(&bytes[at + key.size() + 4 + 8], &huge, 4);
    std::memcpy(&bytes[at + key.size() + 4 + 12], &huge, 4);
    writeText(d.dir + "/out.0001.exr", bytes);
    r = runTool("render " + sp + " -o " + out + " --resume --json");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_EQ(json::parse(r.out.substr(0, r.out.rfind('}') + 1))["skipped"], 1) << r.out;
    EXPECT_EQ(listDir(d.dir),
              (std::set<std::string>{"box.vtu", "scene.json", "out.0001.exr", "out.0002.exr"}));
}

}  // namespace
}  // namespace tetcast
