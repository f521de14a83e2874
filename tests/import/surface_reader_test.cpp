// readSurface: the formats, the real meshes, and clear errors for bad files.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include <tetcast/core/error.h>
#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_reader.h>
#include <tetcast/import/surface_shapes.h>

#include "surface_test_util.h"

using namespace tetcast;
using tetcast::test::realSurface;
using tetcast::test::tmpPath;

namespace {

void writeText(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

/// The error message of readSurface(path), or "" if it did not throw IoError.
std::string readError(const std::string& path) {
    try {
        readSurface(path);
    } catch (const IoError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(SurfaceReader, GeneratedOffRoundTrip) {
    const SurfaceMesh s = makeTorus(2, 0.5, 16, 8);
    const std::string path = tmpPath("torus.off");
    test::writeOff(s, path);
    const SurfaceMesh r = readSurface(path);
    ASSERT_EQ(r.points.size(), s.points.size());
    ASSERT_EQ(r.triangles.size(), s.triangles.size());
    EXPECT_EQ(r.triangles, s.triangles);
    // OpenMesh's OFF reader parses floats.
    for (std::size_t i = 0; i < s.points.size(); ++i)
        EXPECT_LT(length(r.points[i] - s.points[i]), 1e-6);
    EXPECT_TRUE(checkSurface(r).ok());
}

TEST(SurfaceReader, QuadsAreTriangulated) {
    const std::string path = tmpPath("quads.obj");
    writeText(path,
              "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
              "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n");
    const SurfaceMesh s = readSurface(path);
    EXPECT_EQ(s.points.size(), 8u);
    EXPECT_EQ(s.triangles.size(), 12u);
    const SurfaceCheck c = checkSurface(s);
    EXPECT_TRUE(c.ok()) << c.message();
    EXPECT_NEAR(c.enclosedVolume, 1.0, 1e-12);
}

TEST(SurfaceReader, StlCornersAreMerged) {
    // An ASCII STL repeats every corner per facet; the tet (0,0,0),(1,0,0),(0,1,0),(0,0,1).
    const char* facets[4][3] = {{"0 0 0", "0 1 0", "1 0 0"},
                                {"0 0 0", "1 0 0", "0 0 1"},
                                {"0 0 0", "0 0 1", "0 1 0"},
                                {"1 0 0", "0 1 0", "0 0 1"}};
    std::string text = "solid t\n";
    for (auto& f : facets) {
        text += "facet normal 0 0 0\nouter loop\n";
        for (auto* v : f) text += std::string("vertex ") + v + "\n";
        text += "endloop\nendfacet\n";
    }
    text += "endsolid t\n";
    const std::string path = tmpPath("tet.stl");
    writeText(path, text);
    const SurfaceMesh s = readSurface(path);
    EXPECT_EQ(s.points.size(), 4u);
    EXPECT_EQ(s.triangles.size(), 4u);
    const SurfaceCheck c = checkSurface(s);
    EXPECT_TRUE(c.ok()) << c.message();
    EXPECT_NEAR(c.enclosedVolume, 1.0 / 6.0, 1e-12);
}

TEST(SurfaceReader, RealMeshes) {
    TETCAST_REQUIRE_REAL_MESHES("knot1.off", "rotor.off", "sphere.ply", "elephant.off");
    struct Case {
        const char* name;
        std::size_t points, triangles;
    };
    for (const Case& c : {Case{"knot1.off", 3200, 6400}, Case{"rotor.off", 600, 1200},
                          Case{"sphere.ply", 162, 320}, Case{"elephant.off", 2775, 5558}}) {
        const SurfaceMesh& s = realSurface(c.name);
        EXPECT_EQ(s.points.size(), c.points) << c.name;
        EXPECT_EQ(s.triangles.size(), c.triangles) << c.name;
        const SurfaceCheck check = checkSurface(s);
        EXPECT_TRUE(check.ok()) << c.name << ": " << check.message();
        EXPECT_GT(check.enclosedVolume, 0) << c.name;
    }
}

TEST(SurfaceReader, OpenCubeSaysHowManyBoundaryEdges) {
    TETCAST_REQUIRE_REAL_MESHES("open_cube.off");
    const SurfaceMesh& s = realSurface("open_cube.off");
    EXPECT_EQ(s.triangles.size(), 10u);  // 5 quads
    const SurfaceCheck c = checkSurface(s);
    EXPECT_EQ(c.numBoundaryEdges, 4);
    EXPECT_NE(c.message().find("not closed: 4 boundary edges"), std::string::npos);
}

// pig.stl is listed as closed in CGAL's data, but the file itself has holes: its
// 16848 facets use 8642 distinct corner positions, and 1296 edges belong to one facet only
// (no near-duplicate corners, no T-junctions). The reader must keep that visible.
TEST(SurfaceReader, PigStlIsReadAndItsHolesReported) {
    TETCAST_REQUIRE_REAL_MESHES("pig.stl");
    const SurfaceMesh& s = realSurface("pig.stl");
    EXPECT_EQ(s.triangles.size(), 16848u);
    EXPECT_EQ(s.points.size(), 8642u);
    const SurfaceCheck c = checkSurface(s);
    EXPECT_EQ(c.numBoundaryEdges, 1296);
    EXPECT_FALSE(c.ok());
}

TEST(SurfaceReader, ClearErrors) {
    EXPECT_NE(readError(tmpPath("does_not_exist.off")).find("cannot open"), std::string::npos);
    EXPECT_NE(readError(tmpPath("mesh.xyz")).find("unknown surface format '.xyz'"),
              std::string::npos);
    writeText(tmpPath("empty.off"), "");
    EXPECT_NE(readError(tmpPath("empty.off")).find("empty.off: the file is empty"),
              std::string::npos);
    writeText(tmpPath("garbage.off"), "this is not an OFF file\n");
    EXPECT_NE(readError(tmpPath("garbage.off")).find("garbage.off: cannot parse"),
              std::string::npos);
    writeText(tmpPath("nofaces.off"), "OFF\n4 0 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
    EXPECT_NE(readError(tmpPath("nofaces.off")).find("no faces"), std::string::npos);
    // Absurd header counts are refused before OpenMesh reserves memory for them.
    writeText(tmpPath("huge.off"), "OFF\n2000000000 4000000000 0\n0 0 0\n");
    EXPECT_NE(readError(tmpPath("huge.off")).find("more than the"), std::string::npos);
    writeText(tmpPath("huge.ply"),
              "ply\nformat ascii 1.0\nelement vertex 900000000\nproperty float x\n"
              "property float y\nproperty float z\nelement face 1\n"
              "property list uchar int vertex_indices\nend_header\n0 0 0\n");
    EXPECT_NE(readError(tmpPath("huge.ply")).find("more than the"), std::string::npos);
}

// Found by the fuzz harnesses (fuzz/fuzz_off.cpp, fuzz_ply.cpp, fuzz_obj.cpp; the inputs are
// in tests/data/fuzz_regressions/ and replayed by the fuzz_* ctest entries).
namespace {

const char* const kCubeOffBody =
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
    "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";

}  // namespace

TEST(SurfaceReader, OffCommentsAnywhereAreIgnored) {
    // OpenMesh 9 read a comment after the keyword as the counts (gigabytes reserved), and one
    // after the counts or among the vertices shifted every later line.
    const std::string body = kCubeOffBody;
    const std::string cases[] = {
        "OFF\n# after the keyword\n8 6 0\n" + body, "OFF # on the keyword line\n8 6 0\n" + body,
        "OFF\n8 6 0 # after the counts\n" + body,
        "OFF\n8 6 0\n" + body.substr(0, 12) + "  # among the vertices\n" + body.substr(12),
        "# before\nOFF\n8 6 0\n" + body.substr(0, 48) + "4 0 3 2 1 # a face\n" + body.substr(58)};
    for (std::size_t k = 0; k < std::size(cases); ++k) {
        const std::string path = tmpPath("comments" + std::to_string(k) + ".off");
        writeText(path, cases[k]);
        const SurfaceMesh s = readSurface(path);
        EXPECT_EQ(s.points.size(), 8u) << cases[k];
        EXPECT_EQ(s.triangles.size(), 12u) << cases[k];
        EXPECT_TRUE(checkSurface(s).ok()) << cases[k];
    }
}

TEST(SurfaceReader, OffColoursAndExtraNumbersDoNotShiftTheReading) {
    // A vertex line with more numbers than its colour needs made OpenMesh read the faces out
    // of step (a 4 GiB corner list).
    const std::string path = tmpPath("long_lines.off");
    writeText(path,
              "COFF\n8 6 0\n0 0 0 1 0 0 1 9 9 9\n1 0 0 0 1 0 1\n1 1 0 0 0 1 1\n0 1 0 1 1 0 1\n"
              "0 0 1 1 0 1 1\n1 0 1 0 1 1 1\n1 1 1 1 1 1 1 -1 0 1\n0 1 1 0 0 0 1\n" +
                  std::string(kCubeOffBody).substr(48));
    const SurfaceMesh s = readSurface(path);
    EXPECT_EQ(s.points.size(), 8u);
    EXPECT_EQ(s.triangles.size(), 12u);
    EXPECT_EQ(s.points[6].x, 1.0);
}

TEST(SurfaceReader, PlyVersionAndControlCharactersAreRefused) {
    // A version OpenMesh cannot read as a float left it looping forever.
    const std::string head = "ply\nformat ascii ";
    const std::string rest =
        "\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    const std::string path = tmpPath("version.ply");
    writeText(path, head + "1e300" + rest);
    EXPECT_NE(readError(path).find("PLY format version '1e300', expected 1.0"), std::string::npos)
        << readError(path);
    writeText(path, head + "abc" + rest);
    EXPECT_NE(readError(path).find("version 'abc'"), std::string::npos) << readError(path);
    std::string nul = head + "1.0" + rest;
    nul[nul.find("vertex_indices") + 6] = '\0';
    writeText(path, nul);
    EXPECT_NE(readError(path).find("control character (byte 0)"), std::string::npos)
        << readError(path);
}

TEST(SurfaceReader, ObjFaceCornersAreChecked) {
    // OpenMesh 9 asserts (aborts the process) on "f /1 ...".
    const std::string verts = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
    const std::string path = tmpPath("corners.obj");
    writeText(path, verts + "f 1 2 3\nf /1 2 4\n");
    EXPECT_NE(readError(path).find("line 6: face corner '/1'"), std::string::npos)
        << readError(path);
    writeText(path, verts + "f 1 2\n");
    EXPECT_NE(readError(path).find("a face of 2 corners, need at least 3"), std::string::npos)
        << readError(path);
    writeText(path, verts + "f 1/1/1 2//1 3/2 -1\nf 1 2 4 # comment\n");
    EXPECT_EQ(readError(path), "");
}
