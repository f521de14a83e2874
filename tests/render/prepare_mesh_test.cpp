// prepareMesh (the tool's, the benchmarks' and the Python module's one way to make a mesh
// ready to render) and exrAttributes (the header they all write).
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <tetcast/core/error.h>
#include <tetcast/core/version.h>
#include <tetcast/render/exr_attributes.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/render/isa.h>
#include <tetcast/render/prepare_mesh.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_reorder.h>
#include <tetcast/tet/validation.h>

#include "support/test_dirs.h"

namespace tetcast {
namespace {

TetMesh fieldBox() {
    TetMesh m = makeBoxGrid(5, 4, 3, {-1, -1, -1}, {1, 1, 1}, CubeSplit::Six);
    addPointField(m, "f", [](const Vec3d& p) { return 0.5 + 0.3 * p.x * p.y + 0.2 * p.z; });
    addCellField(m, "c", [](const Vec3d& p) { return p.x - p.y; });
    // Two tets given inverted, as files do: validation fixes them, before the reorder.
    std::swap(m.tets[3][0], m.tets[3][1]);
    std::swap(m.tets[17][2], m.tets[17][3]);
    return m;
}

RenderSettings settingsFor(const std::string& field) {
    RenderSettings s;
    s.camera.eye = {2.2, -2.9, 1.7};
    s.camera.target = {0.05, 0, 0};
    s.camera.up = {0, 0, 1};
    s.camera.fovY = 33;
    s.width = 48;
    s.height = 40;
    s.field = field;
    s.transferFunction = TransferFunction(
        {-1.0, 0.0, 1.0},
        {TfSample{0.1, 0.3, 1.0, 1.0}, TfSample{0.9, 0.8, 0.2, 2.0}, TfSample{1.0, 0.2, 0.1, 3.0}});
    s.options.threads = 2;
    return s;
}

bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

void expectSameMesh(const TetMesh& a, const TetMesh& b) {
    ASSERT_EQ(a.points.size(), b.points.size());
    ASSERT_EQ(a.tets, b.tets);
    for (std::size_t i = 0; i < a.points.size(); ++i) {
        EXPECT_EQ(a.points[i].x, b.points[i].x);
        EXPECT_EQ(a.points[i].y, b.points[i].y);
        EXPECT_EQ(a.points[i].z, b.points[i].z);
    }
    ASSERT_EQ(a.fields.size(), b.fields.size());
    for (std::size_t k = 0; k < a.fields.size(); ++k) {
        EXPECT_EQ(a.fields[k].name, b.fields[k].name);
        EXPECT_EQ(a.fields[k].values, b.fields[k].values);
    }
}

// The sequence the tool, the benchmarks and the Python module each ran before prepareMesh.
TEST(PrepareMesh, GivesTheMeshAndImagesOfTheSequenceItReplaces) {
    TetMesh manual = fieldBox();
    ValidationOptions vo;
    vo.name = "box";
    vo.threads = 2;
    TetAdjacency adjacency;
    const ValidationReport want = validateMesh(manual, vo, nullptr, &adjacency);
    mortonOrder(manual, &adjacency, 2);
    Renderer byHand(manual, std::move(adjacency));

    TetMesh mesh = fieldBox();
    PrepareOptions po;
    po.name = "box";
    po.threads = 2;
    const PreparedMesh p = prepareMesh(mesh, po);
    ASSERT_TRUE(p.renderer);
    EXPECT_TRUE(p.adjacency.across.empty());  // the renderer took it
    EXPECT_EQ(p.validation.invertedFixed, 2u);
    EXPECT_EQ(p.validation.invertedFixed, want.invertedFixed);
    EXPECT_EQ(p.validation.zeroVolume, want.zeroVolume);
    expectSameMesh(mesh, manual);
    EXPECT_NE(mesh.tets, makeBoxGrid(5, 4, 3, {-1, -1, -1}, {1, 1, 1}).tets);  // reordered
    EXPECT_GE(p.validateSeconds, 0.0);
    EXPECT_GE(p.topologySeconds, 0.0);
    EXPECT_GE(p.reorderSeconds, 0.0);
    EXPECT_GE(p.buildSeconds, 0.0);

    for (const char* field : {"f", "c"})
        for (TraversalMethod m :
             {TraversalMethod::Lanes, TraversalMethod::Group, TraversalMethod::Bunyk}) {
            RenderSettings s = settingsFor(field);
            s.options.method = m;
            RenderStats a, b;
            const Image ia = byHand.render(s, &a);
            const Image ib = p.renderer->render(s, &b);
            EXPECT_TRUE(sameBits(ia.rgba, ib.rgba)) << field << " " << methodName(m);
            EXPECT_EQ(a.crossings, b.crossings);
            EXPECT_EQ(b.lostRays, 0u);
            EXPECT_GT(b.crossings, 0u);
        }
}

TEST(PrepareMesh, WithoutReorderOrRendererKeepsTheOrderAndGivesTheAdjacency) {
    TetMesh manual = fieldBox();
    TetAdjacency want;
    validateMesh(manual, {}, nullptr, &want);

    TetMesh mesh = fieldBox();
    PrepareOptions po;
    po.reorder = false;
    po.buildRenderer = false;
    const PreparedMesh p = prepareMesh(mesh, po);
    EXPECT_FALSE(p.renderer);
    EXPECT_EQ(p.reorderSeconds, 0.0);
    EXPECT_EQ(p.buildSeconds, 0.0);
    expectSameMesh(mesh, manual);  // validated (orientation fixed) but in the file's order
    EXPECT_EQ(p.adjacency.across, want.across);
    EXPECT_EQ(p.adjacency.numFaces, want.numFaces);
    EXPECT_EQ(p.adjacency.numBoundaryFaces, want.numBoundaryFaces);

    // The adjacency it gives makes the same renderer as the one prepareMesh builds.
    TetMesh other = fieldBox();
    PrepareOptions noReorder;
    noReorder.reorder = false;
    const PreparedMesh q = prepareMesh(other, noReorder);
    Renderer r(mesh, p.adjacency);
    const RenderSettings s = settingsFor("f");
    EXPECT_TRUE(sameBits(r.render(s).rgba, q.renderer->render(s).rgba));
}

std::string messageOf(TetMesh mesh, const PrepareOptions& po) {
    try {
        prepareMesh(mesh, po);
    } catch (const ValueError& e) {
        return e.what();
    }
    return "(no error)";
}

TEST(PrepareMesh, ErrorsNameTheMeshAndTheElement) {
    PrepareOptions po;
    po.name = "grid.vtu";
    TetMesh outOfRange = fieldBox();
    outOfRange.tets[7][2] = Index(outOfRange.points.size() + 3);
    const std::string e1 = messageOf(outOfRange, po);
    EXPECT_NE(e1.find("grid.vtu"), std::string::npos) << e1;
    EXPECT_NE(e1.find("tet 7"), std::string::npos) << e1;

    TetMesh repeated = fieldBox();
    repeated.tets[5][1] = repeated.tets[5][0];
    const std::string e2 = messageOf(repeated, po);
    EXPECT_NE(e2.find("grid.vtu"), std::string::npos) << e2;
    EXPECT_NE(e2.find("tet 5"), std::string::npos) << e2;

    TetMesh duplicate = fieldBox();
    duplicate.tets.push_back(duplicate.tets[9]);
    duplicate.fields[1].values.push_back(0.0);  // the cell field keeps its count
    const std::string e3 = messageOf(duplicate, po);
    EXPECT_NE(e3.find("grid.vtu"), std::string::npos) << e3;

    TetMesh badField = fieldBox();
    badField.fields[0].values.pop_back();
    const std::string e4 = messageOf(badField, po);
    EXPECT_NE(e4.find("grid.vtu"), std::string::npos) << e4;
    EXPECT_NE(e4.find("'f'"), std::string::npos) << e4;

    // Valid but empty: the renderer's error, with the mesh's name in front.
    EXPECT_EQ(messageOf(TetMesh{}, po), "grid.vtu: renderer: the mesh has no tets");
    EXPECT_EQ(messageOf(TetMesh{}, PrepareOptions{}), "renderer: the mesh has no tets");
}

TEST(PrepareMesh, AFailedValidationLeavesTheMeshUnchanged) {
    TetMesh mesh = fieldBox();
    mesh.tets[11][3] = -2;
    const TetMesh before = mesh;
    EXPECT_THROW(prepareMesh(mesh), ValueError);
    expectSameMesh(mesh, before);
}

TEST(ExrAttributes, NameWhatRanAndWhatWasRendered) {
    RenderSettings s = settingsFor("f");
    RenderStats st;
    st.method = "group";
    st.integrator = "sampled:4";
    st.isa = "sse4";
    st.setupSeconds = 0.25;
    st.castSeconds = 0.5;
    const auto a = exrAttributes(s, st);
    const std::map<std::string, std::string> want = {
        {"tetcast:camera", cameraText(s.camera)},
        {"tetcast:method", "group"},
        {"tetcast:integrator", "sampled:4"},
        {"tetcast:isa", "sse4"},
        {"tetcast:field", "f"},
        {"tetcast:renderSeconds", "0.75"},
        {"tetcast:version", kVersion},
        {"software", std::string("tetcast ") + kVersion}};
    EXPECT_EQ(a, want);
}

TEST(ExrAttributes, TheCameraReadsBackExactly) {
    Camera c;
    c.eye = {0.1, -1.0 / 3.0, 2e-7};
    c.target = {1e12, 0, -0.0};
    c.up = {0, 0, 1};
    c.fovY = 29.999999999999996;
    std::istringstream in(cameraText(c));
    std::string word;
    Vec3d eye, target, up;
    double fov = 0;
    in >> word >> eye.x >> eye.y >> eye.z;
    EXPECT_EQ(word, "eye");
    in.ignore(1) >> word >> target.x >> target.y >> target.z;
    EXPECT_EQ(word, "target");
    in.ignore(1) >> word >> up.x >> up.y >> up.z;
    EXPECT_EQ(word, "up");
    in.ignore(1) >> word >> fov;
    EXPECT_EQ(word, "fov_y");
    EXPECT_EQ(eye.x, c.eye.x);
    EXPECT_EQ(eye.y, c.eye.y);
    EXPECT_EQ(eye.z, c.eye.z);
    EXPECT_EQ(target.x, c.target.x);
    EXPECT_EQ(fov, c.fovY);
    c.orthographic = true;
    c.orthoHeight = 2.5;
    const std::string ortho = cameraText(c);
    EXPECT_NE(ortho.find("; ortho_height 2.5"), std::string::npos) << ortho;
    EXPECT_EQ(ortho.find("fov_y"), std::string::npos) << ortho;
}

// A render's attributes name the method, integrator and level that ran, and survive the file.
TEST(ExrAttributes, OfARenderGoThroughTheFile) {
    TetMesh mesh = fieldBox();
    const PreparedMesh p = prepareMesh(mesh);
    RenderSettings s = settingsFor("c");
    s.options.integrator = IntegratorSpec::parse("constant");
    RenderStats st;
    const Image img = p.renderer->render(s, &st);
    const auto a = exrAttributes(s, st);
    EXPECT_EQ(a.at("tetcast:method"), "lanes");
    EXPECT_EQ(a.at("tetcast:integrator"), "constant");
    EXPECT_EQ(a.at("tetcast:isa"), isaName(activeIsa()));
    EXPECT_EQ(a.at("tetcast:field"), "c");
    const std::string dir = test::freshTestDir(TETCAST_TEST_TMP, "exr_attributes");
    const std::string path = dir + "/frame.exr";
    writeExr(path, img, a);
    std::map<std::string, std::string> back;
    const Image read = readExr(path, &back);
    EXPECT_TRUE(sameBits(read.rgba, img.rgba));
    for (const auto& [key, value] : a) EXPECT_EQ(back[key], value) << key;
}

}  // namespace
}  // namespace tetcast
