#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/io/tetgen_files_io.h>
#include <tetcast/io/vtk_legacy_io.h>
#include <tetcast/io/vtu_io.h>
#include <tetcast/tet/generators.h>

namespace tetcast {
namespace {

// A grid whose coordinates and fields need all 53 bits (1/3, sin), so a lossy path shows.
TetMesh testMesh() {
    TetMesh m =
        makeBoxGrid(3, 2, 2, {1.0 / 3.0, -2.0, 1e6}, {2.0, 1.0 / 7.0, 1e6 + 0.1}, CubeSplit::Six);
    addPointField(m, "temperature", [](const Vec3d& p) { return std::sin(p.x * 7.1) + p.y / 3.0; });
    addPointField(m, "with space", [](const Vec3d& p) { return -p.z * 1e-300; });
    addCellField(m, "density", [](const Vec3d& p) { return std::exp(p.x) * 1e10; });
    return m;
}

void expectSameMesh(const TetMesh& a, const TetMesh& b, bool float32Fields = false) {
    ASSERT_EQ(a.points.size(), b.points.size());
    ASSERT_EQ(a.tets.size(), b.tets.size());
    for (std::size_t i = 0; i < a.points.size(); ++i)
        ASSERT_EQ(a.points[i], b.points[i]) << "point " << i;
    for (std::size_t i = 0; i < a.tets.size(); ++i) ASSERT_EQ(a.tets[i], b.tets[i]) << "tet " << i;
    ASSERT_EQ(a.fieldNames(), b.fieldNames());
    for (const auto& f : a.fields) {
        const ScalarField* g = b.findField(f.name);
        ASSERT_NE(g, nullptr);
        EXPECT_EQ(f.association, g->association) << f.name;
        ASSERT_EQ(f.values.size(), g->values.size());
        for (std::size_t i = 0; i < f.values.size(); ++i) {
            const double want = float32Fields ? double(float(f.values[i])) : f.values[i];
            ASSERT_EQ(want, g->values[i]) << f.name << "[" << i << "]";
        }
    }
}

std::string tmpPath(const std::string& name) {
    return std::string(TETCAST_TEST_TMP) + "/" + name;
}

struct RoundTripCase {
    std::string name;
    std::string extension;
    MeshWriteOptions options;
};

class RoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(RoundTrip, IsBitExact) {
    const RoundTripCase& c = GetParam();
    const TetMesh mesh = testMesh();
    const std::string path = tmpPath("roundtrip_" + c.name + c.extension);
    writeMesh(mesh, path, c.options);
    expectSameMesh(mesh, readMesh(path), !c.options.float64Fields);
}

TEST_P(RoundTrip, SingleTetAndEmptyMesh) {
    const RoundTripCase& c = GetParam();
    const TetMesh single = makeSingleTet();
    const std::string path = tmpPath("single_" + c.name + c.extension);
    writeMesh(single, path, c.options);
    expectSameMesh(single, readMesh(path));
    const TetMesh empty;
    writeMesh(empty, path, c.options);
    expectSameMesh(empty, readMesh(path));
}

MeshWriteOptions opts(VtuEncoding e, bool compress, bool legacyBinary = true, bool f64 = true) {
    MeshWriteOptions o;
    o.vtuEncoding = e;
    o.compress = compress;
    o.legacyBinary = legacyBinary;
    o.float64Fields = f64;
    return o;
}

INSTANTIATE_TEST_SUITE_P(
    Formats, RoundTrip,
    ::testing::Values(
        RoundTripCase{"vtu_ascii", ".vtu", opts(VtuEncoding::Ascii, false)},
        RoundTripCase{"vtu_binary", ".vtu", opts(VtuEncoding::Binary, false)},
        RoundTripCase{"vtu_binary_zlib", ".vtu", opts(VtuEncoding::Binary, true)},
        RoundTripCase{"vtu_appended", ".vtu", opts(VtuEncoding::Appended, false)},
        RoundTripCase{"vtu_appended_zlib", ".vtu", opts(VtuEncoding::Appended, true)},
        RoundTripCase{"vtu_appended_f32", ".vtu", opts(VtuEncoding::Appended, true, true, false)},
        RoundTripCase{"vtu_ascii_f32", ".vtu", opts(VtuEncoding::Ascii, false, true, false)},
        RoundTripCase{"vtk_binary", ".vtk", opts(VtuEncoding::Appended, false, true)},
        RoundTripCase{"vtk_ascii", ".vtk", opts(VtuEncoding::Appended, false, false)},
        RoundTripCase{"vtk_binary_f32", ".vtk", opts(VtuEncoding::Appended, false, true, false)},
        RoundTripCase{"tetgen_node", ".node", {}}, RoundTripCase{"tetgen_ele", ".ele", {}}),
    [](const ::testing::TestParamInfo<RoundTripCase>& i) { return i.param.name; });

TEST(MeshIo, ZlibSpansManyBlocks) {
    // 40x40x10 cubes: the connectivity is ~3 MB, about 90 zlib blocks of 32 KiB.
    TetMesh mesh = makeBoxGrid(40, 40, 10, {0, 0, 0}, {1, 1, 0.25});
    addCellField(mesh, "c", [](const Vec3d& p) { return p.x * p.y; });
    for (VtuEncoding e : {VtuEncoding::Appended, VtuEncoding::Binary}) {
        const std::string bytes = vtuBytes(mesh, opts(e, true));
        EXPECT_LT(bytes.size(), mesh.tets.size() * 16);  // compressed well below the raw size
        expectSameMesh(mesh, readVtuBytes(bytes, "many_blocks.vtu"));
    }
}

TEST(MeshIo, ErrorsNameFileAndProblem) {
    EXPECT_THROW(readMesh(tmpPath("missing.vtu")), IoError);
    try {
        readMesh(tmpPath("x.obj"));
        FAIL();
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("x.obj"), std::string::npos);
    }
    EXPECT_THROW(writeMesh(makeSingleTet(), tmpPath("no_such_dir/a.vtu")), IoError);
}

std::string asciiVtu(const std::string& offsets, const std::string& connectivity,
                     const std::string& types, const std::string& extra = "") {
    return "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" " + extra +
           ">\n<UnstructuredGrid><Piece NumberOfPoints=\"5\" NumberOfCells=\"2\">\n"
           "<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">"
           "0 0 0 1 0 0 0 1 0 0 0 1 1 1 1</DataArray></Points>\n<Cells>"
           "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">" +
           connectivity +
           "</DataArray>"
           "<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">" +
           offsets +
           "</DataArray>"
           "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">" +
           types + "</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>\n";
}

std::string vtuError(const std::string& bytes) {
    try {
        readVtuBytes(bytes, "mesh.vtu");
    } catch (const IoError& e) {
        return e.what();
    }
    return "no error";
}

TEST(Vtu, HandWrittenAsciiAndItsErrors) {
    const TetMesh m = readVtuBytes(asciiVtu("4 8", "0 1 2 3 1 2 3 4", "10 10"), "mesh.vtu");
    ASSERT_EQ(m.tets.size(), 2u);
    EXPECT_EQ(m.tets[1], (Tet{1, 2, 3, 4}));
    EXPECT_EQ(m.points[4], Vec3d(1, 1, 1));
    // Longer cell arrays than the cells need are read as VTK reads them (FEniCS pads offsets).
    EXPECT_EQ(readVtuBytes(asciiVtu("4 8 12 0", "0 1 2 3 1 2 3 4 7 7", "10 10 10"), "mesh.vtu")
                  .tets.size(),
              2u);
    EXPECT_EQ(vtuError(asciiVtu("4", "0 1 2 3 1 2 3 4", "10 10")),
              "mesh.vtu: DataArray 'offsets': 1 values, expected 2");
    EXPECT_EQ(vtuError(asciiVtu("4 8", "0 1 2 3 1 2 3 5", "10 10")),
              "mesh.vtu: cell 1: vertex id 5 out of range [0, 5)");
    EXPECT_EQ(vtuError(asciiVtu("4 8", "0 1 2 3 1 2 3 4", "10 12")),
              "mesh.vtu: cell 1: VTK_HEXAHEDRON with 4 vertices (expected 8)");
    EXPECT_EQ(vtuError(asciiVtu("4 9", "0 1 2 3 1 2 3 4 0", "10 10")),
              "mesh.vtu: cell 1: VTK_TETRA with 5 vertices (expected 4)");
    EXPECT_EQ(vtuError(asciiVtu("4 8", "0 1 2 3 1 2 3 4", "10 42")),
              "mesh.vtu: cell 1 is VTK_POLYHEDRON (type 42), which tetcast cannot split into tets "
              "(supported: tetra, voxel, hexahedron, wedge, pyramid, pentagonal and hexagonal "
              "prisms, quadratic tetra, hexahedron, wedge and pyramid, triquadratic hexahedron)");
    EXPECT_EQ(vtuError(asciiVtu("4 3", "0 1 2 3 1 2 3 4", "10 10")),
              "mesh.vtu: cell 1: offsets go from 4 to 3 (they must not decrease)");
    EXPECT_EQ(vtuError(asciiVtu("4 8", "0 1 2 3 1 2 x 4", "10 10")),
              "mesh.vtu: DataArray 'connectivity': bad number 'x' (value 6)");
    EXPECT_NE(
        vtuError(asciiVtu("4 8", "0 1 2 3 1 2 3 4", "10 10", "compressor=\"vtkLZ4DataCompressor\""))
            .find("compressor 'vtkLZ4DataCompressor' is not supported"),
        std::string::npos);
    EXPECT_NE(vtuError(asciiVtu("4 8", "0 1 2 3 1 2 3 4", "10 10", "header_type=\"UInt16\""))
                  .find("header_type"),
              std::string::npos);
}

TEST(Vtu, AbsurdCountsFailBeforeAllocating) {
    std::string s = asciiVtu("4 8", "0 1 2 3 1 2 3 4", "10 10");
    const std::size_t at = s.find("NumberOfCells=\"2\"");
    s.replace(at, 17, "NumberOfCells=\"2000000000\"");
    EXPECT_NE(vtuError(s).find("impossible for a file of"), std::string::npos);
    // An appended array whose header claims 2^60 bytes.
    std::string bytes = vtuBytes(makeSingleTet(), opts(VtuEncoding::Appended, false));
    const std::size_t data = bytes.find('_', bytes.find("<AppendedData")) + 1;
    const std::uint64_t huge = std::uint64_t(1) << 60;
    std::memcpy(bytes.data() + data, &huge, 8);
    EXPECT_NE(vtuError(bytes).find("truncated: its header says 1152921504606846976 bytes"),
              std::string::npos);
}

TEST(VtkLegacy, HandWrittenClassicAsciiWithFieldsAndSkippedArrays) {
    const std::string text =
        "# vtk DataFile Version 3.0\nhand written\nASCII\nDATASET UNSTRUCTURED_GRID\n"
        "POINTS 5 float\n0 0 0 1 0 0 0 1 0 0 0 1 1 1 1\n"
        "CELLS 2 10\n4 0 1 2 3\n4 1 2 3 4\nCELL_TYPES 2\n10 10\n"
        "POINT_DATA 5\nSCALARS s int\n1 2 3 4 5\n"  // no LOOKUP_TABLE line
        "VECTORS v float\n0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "FIELD FieldData 2\nf%20x 1 5 double\n0.5 1.5 2.5 3.5 4.5\nw 2 5 float\n0 0 0 0 0 0 0 0 0 "
        "0\n"
        "CELL_DATA 2\nSCALARS c double 1\nLOOKUP_TABLE default\n-1 1e300\n";
    const TetMesh m = readVtkLegacyBytes(text, "hand.vtk");
    ASSERT_EQ(m.tets.size(), 2u);
    EXPECT_EQ(m.tets[1], (Tet{1, 2, 3, 4}));
    EXPECT_EQ(m.fieldNames(), (std::vector<std::string>{"s", "v", "f x", "w", "c"}));
    EXPECT_EQ(m.findField("v")->components, 3);
    EXPECT_EQ(m.findField("w")->components, 2);
    EXPECT_EQ(m.findField("s")->components, 1);
    EXPECT_EQ(m.findField("f x")->values[4], 4.5);
    EXPECT_EQ(m.findField("c")->values[1], 1e300);
    EXPECT_EQ(m.findField("c")->association, FieldAssociation::Cell);

    std::string bad = text;
    bad.replace(bad.find("4 1 2 3 4"), 9, "4 1 2 3 9");
    try {
        readVtkLegacyBytes(bad, "hand.vtk");
        FAIL();
    } catch (const IoError& e) {
        EXPECT_STREQ(e.what(), "hand.vtk: cell 1: vertex id 9 out of range [0, 5)");
    }
}

TEST(VtkLegacy, CountsThatOverflowWhenMultipliedAreErrors) {
    MeshWriteOptions o;
    for (bool binary : {false, true}) {
        o.legacyBinary = binary;
        const std::string text = vtkLegacyBytes(makeSingleTet(), o);
        // 6148914691236517206 * 3 wraps to 2 in 64 bits; 4611686018427387905 * 4 to 4.
        for (const auto& [from, to] :
             {std::pair<std::string, std::string>{"POINTS 4 ", "POINTS 6148914691236517206 "},
              {"CELLS 1 5", "CELLS 4611686018427387905 5"},
              {"CELL_TYPES 1", "CELL_TYPES 4611686018427387905"}}) {
            std::string bad = text;
            bad.replace(bad.find(from), from.size(), to);
            EXPECT_THROW(readVtkLegacyBytes(bad, "big.vtk"), IoError) << to;
        }
    }
}

TEST(TetGen, ZeroBasedWithCommentsAttributesMarkersAndQuadraticTets) {
    const std::string node =
        "# a comment line\n5 3 2 1  # header\n0 0 0 0 1.5 -1 7\n1 1 0 0 2.5 -2 0\n"
        "2 0 1 0 3.5 -3 0\n3 0 0 1 4.5 -4 1\n4 1 1 1 5.5 -5 1\n";
    const std::string ele = "2 10 1\n0 0 1 2 3 0 0 0 0 0 0 7\n1 1 2 3 4 0 0 0 0 0 0 8.25\n";
    const TetMesh m = readTetGenText(node, ele, "t.node", "t.ele");
    ASSERT_EQ(m.points.size(), 5u);
    EXPECT_EQ(m.tets[1], (Tet{1, 2, 3, 4}));
    EXPECT_EQ(m.fieldNames(), (std::vector<std::string>{"attr0", "attr1", "marker", "region"}));
    EXPECT_EQ(m.findField("attr1")->values[4], -5);
    EXPECT_EQ(m.findField("marker")->values[0], 7);
    EXPECT_EQ(m.findField("region")->values[1], 8.25);
    try {
        readTetGenText(node, "1 4 0\n0 0 1 2 5\n", "t.node", "t.ele");
        FAIL();
    } catch (const IoError& e) {
        EXPECT_STREQ(e.what(), "t.ele: line 2: tet 0: vertex id 5 out of range [0, 5)");
    }
}

TEST(TetGen, OneBasedAsTetGenWritesIt) {
    const TetMesh m = readTetGenText("4 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n",
                                     "1 4 0\n1 1 2 3 4\n", "a.node", "a.ele");
    EXPECT_EQ(m.tets[0], (Tet{0, 1, 2, 3}));
}

TEST(MeshIo, WriteLeavesNoTemporaryFiles) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::path(TETCAST_TEST_TMP) / "atomic";
    fs::remove_all(dir);
    fs::create_directories(dir);
    writeMesh(testMesh(), (dir / "a.vtu").string());
    writeMesh(testMesh(), (dir / "a.node").string());
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{"a.ele", "a.node", "a.vtu"}));
}

}  // namespace
}  // namespace tetcast
