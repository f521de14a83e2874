// The surface importer end to end, the OpenMesh reader and TetGen together: damaged surfaces
// read from PLY and STL files are repaired and tetrahedralized; real surfaces keep their volume.
#include <gtest/gtest.h>

#include <string>

#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_reader.h>
#include <tetcast/import/surface_shapes.h>
#include <tetcast/import/surface_to_tet.h>

#include "surface_test_util.h"
#include "tetgen_test_util.h"

using namespace tetcast;
using namespace tetcast::test;

TEST(SurfaceRepair, DamagedSphereAsPlyAndStlTetrahedralizes) {
    const SurfaceMesh s = damagedSphere();
    const double expected = enclosedVolume(makeIcosphere({0, 0, 0}, 1, 2));
    for (const std::string name : {"damaged_sphere.ply", "damaged_sphere.stl"}) {
        const std::string path = tmpPath(name);
        if (name.back() == 'y')
            writePly(soup(s), path);  // every point duplicated, as some writers do
        else
            writeStl(s, path);
        const SurfaceMesh read = readSurface(path);
        SurfaceToTetReport report;
        const TetMesh m = surfaceToTet(read, path, {}, &report);
        EXPECT_GT(m.numTets(), 0u) << name;
        // OpenMesh reads PLY coordinates as floats, so there the sliver is a needle, not
        // collinear; and its STL reader merges points and skips collapsed facets itself.
        if (name.back() == 'y') {
            EXPECT_EQ(report.repair.mergedPoints,
                      std::int64_t(3 * s.triangles.size() - s.points.size() + 1));
            EXPECT_EQ(report.repair.collapsedTriangles, 2);
        }
        // The collapse changed the volume a little; the sliver not at all.
        EXPECT_NEAR(test::totalVolume(m), expected, 0.02 * expected) << name;
        EXPECT_LT(report.volumeError, 1e-9) << name;
    }
}

TEST(TetgenBridge, RealMeshesKeepTheirVolume) {
    TETCAST_REQUIRE_REAL_MESHES("knot1.off", "rotor.off", "sphere.ply");
    TetgenOptions options;
    options.preserveSurface = true;
    options.radiusEdgeRatio = 2.0;
    for (const char* name : {"knot1.off", "rotor.off", "sphere.ply"})
        expectFaithful(test::realSurface(name), options, name);
}
