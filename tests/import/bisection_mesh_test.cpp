// The bisection scheme of vdb2tet's cells boundary (bisection_mesh.h): conformity, the voxel
// split's region, vertex values, the tolerance, determinism, the cap and the error paths. The
// input volumes come from the library's example writer, so no OpenVDB header is needed here.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <set>

#include <tetcast/core/error.h>
#include <tetcast/import/bisection_mesh.h>
#include <tetcast/import/vdb_example.h>
#include <tetcast/import/vdb_import.h>
#include <tetcast/import/vdb_volume.h>
#include <tetcast/tet/topology.h>

#include "volume_test_util.h"

namespace {

namespace fs = std::filesystem;
using tetcast::TetMesh;
using tetcast::VdbToTetOptions;
using tetcast::VdbToTetReport;
using tetcast::Vec3d;

using tetcast::test::meshVolume;
using tetcast::test::tetVolume;

std::string tmpPath(const std::string& name) {
    return tetcast::test::processTmpPath("bisection", name);
}

/// Area of the faces with one tet; faces with more than two make buildTopology throw.
double boundaryArea(const TetMesh& m) {
    const tetcast::Topology topo = tetcast::buildTopology(m, 1);
    double a = 0.0;
    for (tetcast::Index f : topo.boundaryFaces) {
        const auto& v = topo.faceVertices[std::size_t(f)];
        const Vec3d p = m.points[std::size_t(v[0])], q = m.points[std::size_t(v[1])],
                    r = m.points[std::size_t(v[2])];
        a += 0.5 * tetcast::length(tetcast::cross(q - p, r - p));
    }
    return a;
}

class Bisection : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        fs::create_directories(TETCAST_TEST_TMP);
        tetcast::ExampleVdbOptions ex;
        ex.voxelSize = 0.05;
        ex.kind = tetcast::ExampleVdbKind::Cloud;
        ex.edge = 0.2;
        tetcast::writeExampleVdb(tmpPath("cloud.vdb"), ex);
        ex.kind = tetcast::ExampleVdbKind::Blobs;
        tetcast::writeExampleVdb(tmpPath("blobs.vdb"), ex);
        ex.kind = tetcast::ExampleVdbKind::Sphere;
        tetcast::writeExampleVdb(tmpPath("sphere.vdb"), ex);
    }

    static VdbToTetOptions bisection(double tolerance) {
        VdbToTetOptions o;
        o.grid = "density";
        o.tolerance = tolerance;
        o.scheme = VdbToTetOptions::Scheme::Bisection;
        return o;
    }

    static TetMesh voxelSplit(const std::string& file, VdbToTetReport* rep) {
        VdbToTetOptions o;
        o.grid = "density";
        o.mode = VdbToTetOptions::Mode::Voxels;
        return tetcast::vdbToTet(file, o, rep);
    }
};

TEST_F(Bisection, ConformingOnTheVoxelSplitsCellsWithinTheTolerance) {
    for (const char* name : {"cloud.vdb", "blobs.vdb"}) {
        SCOPED_TRACE(name);
        const std::string file = tmpPath(name);
        VdbToTetReport vox;
        const TetMesh voxels = voxelSplit(file, &vox);
        // The voxel split's own max error as the tolerance ("the same max error").
        const VdbToTetOptions o = bisection(vox.maxError * (1 + 1e-9));
        VdbToTetReport rep;
        const TetMesh m = tetcast::vdbToTet(file, o, &rep);
        EXPECT_EQ(rep.boundary, "cells");
        EXPECT_EQ(rep.scheme, "bisection");
        EXPECT_EQ(rep.tetgenRuns, 0);
        EXPECT_LT(double(m.tets.size()), 0.9 * double(voxels.tets.size()));
        std::size_t perDepth = 0;
        for (std::size_t n : rep.bisectionLeaves) perDepth += n;
        EXPECT_EQ(perDepth, m.tets.size());
        EXPECT_GT(rep.fiveSplitCubes, 0u);  // the conformity checks below cover them too
        for (const auto& t : m.tets) ASSERT_GT(tetVolume(m, t), 0.0);

        // Conforming and the same region: equal volume and equal boundary area (a hanging
        // vertex would leave boundary faces inside), and every tet in a cell of the voxel split.
        EXPECT_NEAR(meshVolume(m), meshVolume(voxels), 1e-9 * meshVolume(voxels));
        const double area = boundaryArea(voxels);
        EXPECT_NEAR(boundaryArea(m), area, 1e-9 * area);
        tetcast::VdbFile f(file);
        const tetcast::VdbScalarGrid g = f.readScalarGrid("density");
        std::set<std::array<long, 3>> cells;
        for (std::size_t t = 0; t < voxels.tets.size(); ++t) {
            Vec3d c{};
            for (auto v : voxels.tets[t]) c += voxels.points[std::size_t(v)] * 0.25;
            const Vec3d i = g.worldToIndex(c);
            cells.insert({long(std::floor(i.x)), long(std::floor(i.y)), long(std::floor(i.z))});
        }
        for (std::size_t t = 0; t < m.tets.size(); ++t) {
            Vec3d c{};
            for (auto v : m.tets[t]) c += m.points[std::size_t(v)] * 0.25;
            const Vec3d i = g.worldToIndex(c);
            ASSERT_TRUE(
                cells.count({long(std::floor(i.x)), long(std::floor(i.y)), long(std::floor(i.z))}))
                << "tet " << t << " outside the voxel split's cells";
        }

        // Vertex values are the VDB's trilinear samples (bit for bit): on the lattice the
        // voxel's value, below a voxel the trilinear value of the cell's corners.
        tetcast::VdbSampler s = g.sampler();
        const auto& values = m.findField("density")->values;
        std::size_t subVoxel = 0;
        for (std::size_t i = 0; i < m.points.size(); ++i) {
            ASSERT_EQ(values[i], s.sample(m.points[i])) << "vertex " << i;
            const Vec3d x = g.worldToIndex(m.points[i]);
            const Vec3d r{std::round(x.x), std::round(x.y), std::round(x.z)};
            if (tetcast::length(x - r) < 1e-9) {
                ASSERT_NEAR(values[i],
                            s.voxel({std::int32_t(r.x), std::int32_t(r.y), std::int32_t(r.z)}),
                            1e-6)
                    << "vertex " << i;
                continue;
            }
            ++subVoxel;
            const Vec3d lo{std::floor(x.x), std::floor(x.y), std::floor(x.z)};
            double tri = 0.0;
            for (int d = 0; d < 8; ++d) {
                const int dx = d & 1, dy = (d >> 1) & 1, dz = (d >> 2) & 1;
                const double w = (dx ? x.x - lo.x : 1 - x.x + lo.x) *
                                 (dy ? x.y - lo.y : 1 - x.y + lo.y) *
                                 (dz ? x.z - lo.z : 1 - x.z + lo.z);
                tri += w * s.voxel({std::int32_t(lo.x) + dx, std::int32_t(lo.y) + dy,
                                    std::int32_t(lo.z) + dz});
            }
            ASSERT_NEAR(values[i], tri, 1e-6) << "vertex " << i;
        }
        EXPECT_GT(subVoxel, 0u);  // the tolerance needs tets below a voxel somewhere

        // The tolerance, at independent random points (not the library's).
        EXPECT_LE(rep.maxError, o.tolerance);
        EXPECT_EQ(rep.tetsOverTolerance, 0u);
        std::mt19937_64 rng(99);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        std::size_t over = 0, n = 0;
        double worst = 0.0;
        for (const auto& t : m.tets)
            for (int k = 0; k < 3; ++k) {
                double w[4], sum = 0;
                for (double& x : w) sum += (x = -std::log(1.0 - u(rng)));
                Vec3d p{};
                double lin = 0;
                for (int c = 0; c < 4; ++c) {
                    p += m.points[std::size_t(t[std::size_t(c)])] * (w[c] / sum);
                    lin += values[std::size_t(t[std::size_t(c)])] * (w[c] / sum);
                }
                const double e = std::abs(lin - s.sample(p));
                worst = std::max(worst, e);
                over += e > o.tolerance;
                ++n;
            }
        EXPECT_LT(double(over), 1e-4 * double(n));
        EXPECT_LT(worst, 1.5 * o.tolerance);
    }
}

TEST_F(Bisection, CoarseWhereTheFieldIsFlatAndLooserIsSmaller) {
    // The fog sphere is 1 inside: tets of cubes of 4 voxels and more stay there; only the ramp
    // at the edge needs voxel cubes (depth 18).
    VdbToTetReport vox;
    const TetMesh voxels = voxelSplit(tmpPath("sphere.vdb"), &vox);
    VdbToTetReport tight, loose;
    const TetMesh m = tetcast::vdbToTet(tmpPath("sphere.vdb"), bisection(vox.maxError), &tight);
    const TetMesh l = tetcast::vdbToTet(tmpPath("sphere.vdb"), bisection(4 * vox.maxError), &loose);
    EXPECT_LT(l.tets.size(), m.tets.size());
    EXPECT_LT(m.tets.size(), voxels.tets.size());
    std::size_t coarse = 0;
    for (std::size_t d = 0; d < 12 && d < tight.bisectionLeaves.size(); ++d)
        coarse += tight.bisectionLeaves[d];
    EXPECT_GT(coarse, 0u);  // cubes of 4 voxels and more
    EXPECT_LE(loose.maxError, 4 * vox.maxError);
    EXPECT_NEAR(meshVolume(l), meshVolume(voxels), 1e-9 * meshVolume(voxels));
}

TEST_F(Bisection, DeterministicForAnyThreadCount) {
    VdbToTetOptions o = bisection(0.03);
    o.threads = 1;
    const TetMesh a = tetcast::vdbToTet(tmpPath("cloud.vdb"), o);
    o.threads = 2;
    const TetMesh b = tetcast::vdbToTet(tmpPath("cloud.vdb"), o);
    ASSERT_EQ(a.points.size(), b.points.size());
    ASSERT_EQ(a.tets, b.tets);
    for (std::size_t i = 0; i < a.points.size(); ++i) ASSERT_TRUE(a.points[i] == b.points[i]);
    EXPECT_EQ(a.findField("density")->values, b.findField("density")->values);
}

TEST_F(Bisection, RefineKeepsItConforming) {
    tetcast::VdbFile f(tmpPath("blobs.vdb"));
    const tetcast::VdbScalarGrid g = f.readScalarGrid("density");
    tetcast::LatticeRegion region{&g, 0.0, false, true};
    tetcast::BisectionMesh mesh(region, {&g}, 0.01, 1'000'000);
    ASSERT_FALSE(mesh.overLimit());
    const tetcast::BisectionParts before = mesh.build();
    TetMesh a;
    a.points = before.points;
    a.tets = before.tets;
    const double volume = meshVolume(a), area = boundaryArea(a);
    EXPECT_GT(mesh.fiveSplitCubes(), 0u);
    EXPECT_EQ(mesh.size(), a.tets.size());
    // Refine every 7th tet (5-split cubes among them go back to Kuhn tets): the closure bisects
    // neighbours and never leaves a hanging vertex.
    std::vector<std::size_t> ids;
    for (std::size_t i = 0; i < before.tets.size(); i += 7) ids.push_back(i);
    EXPECT_GT(mesh.refine(ids), 0u);
    const tetcast::BisectionParts after = mesh.build();
    TetMesh b;
    b.points = after.points;
    b.tets = after.tets;
    EXPECT_GT(b.tets.size(), a.tets.size() + ids.size());
    EXPECT_EQ(mesh.size(), b.tets.size());
    EXPECT_NEAR(meshVolume(b), volume, 1e-9 * volume);
    EXPECT_NEAR(boundaryArea(b), area, 1e-9 * area);
}

TEST_F(Bisection, TetCapAndErrors) {
    VdbToTetOptions o = bisection(1e-5);
    o.maxTets = 40000;
    VdbToTetReport rep;
    const TetMesh m = tetcast::vdbToTet(tmpPath("blobs.vdb"), o, &rep);
    EXPECT_LE(m.tets.size(), o.maxTets);
    EXPECT_TRUE(rep.capped);
    EXPECT_GT(rep.maxError, o.tolerance);

    o = bisection(0.01);
    o.boundary = VdbToTetOptions::Boundary::Surface;
    try {
        tetcast::vdbToTet(tmpPath("blobs.vdb"), o);
        ADD_FAILURE() << "no error for the surface boundary";
    } catch (const tetcast::ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("cells boundary"), std::string::npos) << e.what();
    }

    tetcast::VdbFile f(tmpPath("blobs.vdb"));
    const tetcast::VdbScalarGrid g = f.readScalarGrid("density");
    tetcast::LatticeRegion region{&g, 0.0, false, true};
    EXPECT_THROW(tetcast::BisectionMesh(region, {&g}, 0.0, 100), tetcast::ValueError);
    EXPECT_THROW(tetcast::BisectionMesh(region, {}, 0.01, 100), tetcast::ValueError);
    EXPECT_THROW(tetcast::BisectionMesh(region, {&g}, 0.01, 100, 6, 0), tetcast::ValueError);
    region.cells = false;
    EXPECT_THROW(tetcast::BisectionMesh(region, {&g}, 0.01, 100), tetcast::ValueError);
    // Over the leaf limit the half-built mesh is not handed out.
    region.cells = true;
    tetcast::BisectionMesh small(region, {&g}, 1e-4, 1000);
    EXPECT_TRUE(small.overLimit());
    EXPECT_THROW(small.build(), tetcast::ConversionError);
}

}  // namespace
