// vdbToTet on procedurally made VDBs. This is the only test source that includes OpenVDB: it
// writes every input volume, then checks volumes, sampled values, the error tolerance, the
// voxel split's conformity and every error path.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <set>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/LevelSetUtil.h>

#include <tetcast/core/error.h>
#include <tetcast/import/vdb_import.h>
#include <tetcast/tet/topology.h>

#include "volume_test_util.h"

namespace {

namespace fs = std::filesystem;
using tetcast::TetMesh;
using tetcast::VdbToTetOptions;
using tetcast::VdbToTetReport;
using tetcast::Vec3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kVoxel = 0.08;

// Per process: ctest runs each test of this suite as its own process, in parallel, and each
// process writes the suite's fixture files in SetUpTestSuite.
std::string tmpPath(const std::string& name) {
    return tetcast::test::processTmpPath("vdb_import", name);
}

void writeGrids(const std::string& path, const openvdb::GridPtrVec& grids) {
    openvdb::io::File f(path);
    f.write(grids);
    f.close();
}

openvdb::FloatGrid::Ptr sphereLevelSet(const std::string& name, double r = 1.0) {
    auto g = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        float(r), openvdb::Vec3f(0, 0, 0), float(kVoxel), 3.0f);
    g->setName(name);
    return g;
}

using tetcast::test::meshVolume;

/// Writes all inputs once for the whole suite.
class VdbImport : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        openvdb::initialize();
        fs::create_directories(TETCAST_TEST_TMP);

        // Level-set sphere plus its fog volume, a vector grid and an empty grid in one file.
        auto ls = sphereLevelSet("sphere");
        auto fog = ls->deepCopy();
        openvdb::tools::sdfToFogVolume(*fog);
        fog->setName("fog");
        auto vec = openvdb::Vec3SGrid::create();
        vec->setName("velocity");
        vec->tree().setValue(openvdb::Coord(1, 2, 3), openvdb::Vec3s(1, 0, 0));
        auto empty = openvdb::FloatGrid::create();
        empty->setName("empty");
        writeGrids(tmpPath("sphere.vdb"), {ls, fog, vec, empty});

        // The same sphere under a non-uniform scale and a translation: an ellipsoid.
        auto moved = sphereLevelSet("moved");
        auto xf = openvdb::math::Transform::createLinearTransform(1.0);
        xf->preScale(openvdb::Vec3d(0.1, 0.05, 0.08));
        xf->postTranslate(openvdb::Vec3d(2.0, -1.0, 0.5));
        moved->setTransform(xf);
        writeGrids(tmpPath("moved.vdb"), {moved});

        // A double-precision level set.
        auto dbl = openvdb::tools::createLevelSetSphere<openvdb::DoubleGrid>(
            0.8, openvdb::Vec3d(0, 0, 0), kVoxel, 3.0);
        dbl->setName("double_sphere");
        writeGrids(tmpPath("double.vdb"), {dbl});

        // Torus and noisy smoke through the library's example writer.
        tetcast::ExampleVdbOptions ex;
        ex.voxelSize = kVoxel;
        ex.kind = tetcast::ExampleVdbKind::Torus;
        tetcast::writeExampleVdb(tmpPath("torus.vdb"), ex);
        ex.kind = tetcast::ExampleVdbKind::Smoke;
        tetcast::writeExampleVdb(tmpPath("smoke.vdb"), ex);

        // Truncated copies: inside the header and inside the grid data.
        std::ifstream in(tmpPath("sphere.vdb"), std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), {});
        for (auto [name, n] : {std::pair<const char*, std::size_t>{"cut_header.vdb", 40},
                               {"cut_data.vdb", bytes.size() / 3}}) {
            std::ofstream out(tmpPath(name), std::ios::binary);
            out.write(bytes.data(), std::streamsize(n));
        }
        std::ofstream(tmpPath("garbage.vdb")) << "this is not a vdb file at all\n";
    }

    template <typename GridT>
    static typename GridT::Ptr readGrid(const std::string& file, const std::string& name) {
        openvdb::io::File f(file);
        f.open(false);
        auto g = openvdb::gridPtrCast<GridT>(f.readGrid(name));
        f.close();
        return g;
    }

    /// Every vertex value equals the VDB's trilinear sample there.
    static void expectSampledValues(const TetMesh& mesh, const std::string& file,
                                    const std::string& grid) {
        auto g = readGrid<openvdb::FloatGrid>(file, grid);
        openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> s(*g);
        const auto* f = mesh.findField(grid);
        ASSERT_NE(f, nullptr) << grid;
        ASSERT_EQ(f->values.size(), mesh.points.size());
        for (std::size_t i = 0; i < mesh.points.size(); ++i) {
            const Vec3d& p = mesh.points[i];
            // Lattice points carry the voxel's value, the trilinear sample there up to rounding.
            ASSERT_NEAR(f->values[i], double(s.wsSample(openvdb::Vec3R(p.x, p.y, p.z))),
                        1e-6 * (1 + std::abs(f->values[i])))
                << grid << " vertex " << i;
        }
    }

    /// Fraction of independent random interior points (not the library's) whose error exceeds
    /// `tol`, and the largest error seen.
    static std::pair<double, double> independentError(const TetMesh& mesh, const std::string& file,
                                                      const std::string& grid, double tol) {
        auto g = readGrid<openvdb::FloatGrid>(file, grid);
        openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> s(*g);
        const auto& v = mesh.findField(grid)->values;
        std::mt19937_64 rng(12345);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        std::size_t over = 0, n = 0;
        double worst = 0.0;
        for (std::size_t t = 0; t < mesh.tets.size(); ++t)
            for (int k = 0; k < 3; ++k) {
                double w[4], sum = 0;
                for (double& x : w) sum += (x = -std::log(1.0 - u(rng)));
                Vec3d p{};
                double lin = 0;
                for (int c = 0; c < 4; ++c) {
                    p += mesh.points[std::size_t(mesh.tets[t][std::size_t(c)])] * (w[c] / sum);
                    lin += v[std::size_t(mesh.tets[t][std::size_t(c)])] * (w[c] / sum);
                }
                const double e = std::abs(lin - s.wsSample(openvdb::Vec3R(p.x, p.y, p.z)));
                worst = std::max(worst, e);
                over += e > tol;
                ++n;
            }
        return {double(over) / double(n), worst};
    }

    /// Monte-Carlo volume of the VDB's own region {trilinear value > iso} (fog volumes).
    static double regionVolume(const std::string& file, const std::string& grid, double iso) {
        auto g = readGrid<openvdb::FloatGrid>(file, grid);
        openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> s(*g);
        const openvdb::CoordBBox b = g->evalActiveVoxelBoundingBox();
        const openvdb::Vec3d lo = g->indexToWorld(b.min().asVec3d() - openvdb::Vec3d(1));
        const openvdb::Vec3d hi = g->indexToWorld(b.max().asVec3d() + openvdb::Vec3d(1));
        std::mt19937_64 rng(7);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        const int n = 400000;
        int inside = 0;
        for (int i = 0; i < n; ++i) {
            const openvdb::Vec3d p(lo[0] + (hi[0] - lo[0]) * u(rng),
                                   lo[1] + (hi[1] - lo[1]) * u(rng),
                                   lo[2] + (hi[2] - lo[2]) * u(rng));
            inside += s.wsSample(p) > iso;
        }
        return double(inside) / n * (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
    }

    static void expectPositiveTets(const TetMesh& m) {
        for (std::size_t t = 0; t < m.tets.size(); ++t) {
            const auto& q = m.tets[t];
            ASSERT_GT(
                tetcast::orient3dFast(m.points[std::size_t(q[0])], m.points[std::size_t(q[1])],
                                      m.points[std::size_t(q[2])], m.points[std::size_t(q[3])]),
                0.0)
                << "tet " << t;
        }
    }

    template <typename E>
    static std::string errorOf(const std::string& file, const VdbToTetOptions& o) {
        try {
            tetcast::vdbToTet(file, o);
        } catch (const E& e) {
            return e.what();
        } catch (const std::exception& e) {
            ADD_FAILURE() << "wrong exception type: " << e.what();
            return e.what();
        }
        ADD_FAILURE() << "no exception for " << file;
        return "";
    }
};

TEST_F(VdbImport, LevelSetSphereVolumeValuesAndTolerance) {
    VdbToTetOptions o;
    o.grid = "sphere";
    // The SDF is clamped at the inner edge of the narrow band: a kink that needs sub-voxel
    // tets for tighter tolerances (refinement stops at half a voxel).
    o.tolerance = {0.03, false};
    VdbToTetReport rep;
    const TetMesh m = tetcast::vdbToTet(tmpPath("sphere.vdb"), o, &rep);
    EXPECT_TRUE(rep.levelSet);
    EXPECT_EQ(rep.tets, m.tets.size());
    EXPECT_EQ(rep.vertices, m.points.size());
    EXPECT_NEAR(meshVolume(m), 4.0 / 3.0 * kPi, 0.02 * 4.0 / 3.0 * kPi);
    EXPECT_NEAR(rep.volume, meshVolume(m), 1e-9);
    expectPositiveTets(m);
    expectSampledValues(m, tmpPath("sphere.vdb"), "sphere");
    EXPECT_FALSE(rep.capped);
    // Refinement stops at a quarter voxel, where the kink may still miss by a little.
    EXPECT_LE(rep.maxError, 1.5 * o.tolerance.value);
    EXPECT_LT(double(rep.tetsOverTolerance), 0.002 * double(rep.tets));
    EXPECT_GT(rep.maxError, 0.0);
    EXPECT_LE(rep.rmsError, rep.maxError);
    const auto [overFraction, worst] =
        independentError(m, tmpPath("sphere.vdb"), "sphere", o.tolerance.value);
    EXPECT_LT(overFraction, 1e-3);
    EXPECT_LT(worst, 2.0 * o.tolerance.value);
}

TEST_F(VdbImport, TorusLevelSetVolume) {
    VdbToTetOptions o;
    o.grid = "sdf";
    o.tolerance = {0.03, false};
    VdbToTetReport rep;
    const TetMesh m = tetcast::vdbToTet(tmpPath("torus.vdb"), o, &rep);
    EXPECT_TRUE(rep.levelSet);
    const double R = 1.0, r = 1.0 / 3.0;
    EXPECT_NEAR(meshVolume(m), 2 * kPi * kPi * R * r * r, 0.03 * 2 * kPi * kPi * R * r * r);
    expectSampledValues(m, tmpPath("torus.vdb"), "sdf");
}

TEST_F(VdbImport, FogSphereVolumeAndRange) {
    VdbToTetOptions o;
    o.grid = "fog";
    o.boundary = VdbToTetOptions::Boundary::Surface;
    // sdfToFogVolume saturates at 1 inside the band: a kink again.
    o.tolerance = {0.15, false};
    VdbToTetReport rep;
    const TetMesh m = tetcast::vdbToTet(tmpPath("sphere.vdb"), o, &rep);
    EXPECT_FALSE(rep.levelSet);
    // The trilinear fog is > 0 up to the first outside voxel centres (a blocky region up to a
    // voxel beyond the sphere); volumeToMesh's smooth surface lies between the two.
    const double blocky = regionVolume(tmpPath("sphere.vdb"), "fog", rep.meshedIso);
    EXPECT_GT(meshVolume(m), 4.0 / 3.0 * kPi);
    EXPECT_LT(meshVolume(m), blocky);
    for (double v : m.findField("fog")->values) {
        EXPECT_GE(v, 0.0);
        EXPECT_LE(v, 1.0);
    }
    expectSampledValues(m, tmpPath("sphere.vdb"), "fog");
    EXPECT_LE(rep.maxError, 1.5 * o.tolerance.value);  // the saturation kink, as above
    EXPECT_LT(double(rep.tetsOverTolerance), 0.002 * double(rep.tets));
}

TEST_F(VdbImport, FogCutoffShrinksTheRegion) {
    // sdfToFogVolume ramps 0..1 over the 3-voxel inner band, so density > 0.5 is the sphere of
    // radius 1 - 1.5 voxels.
    VdbToTetOptions o;
    o.grid = "fog";
    o.cutoff = 0.5;
    o.tolerance = {0.1, false};
    const TetMesh m = tetcast::vdbToTet(tmpPath("sphere.vdb"), o);
    const double r = 1.0 - 1.5 * kVoxel;
    EXPECT_NEAR(meshVolume(m), 4.0 / 3.0 * kPi * r * r * r, 0.03 * 4.0 / 3.0 * kPi * r * r * r);
    for (double v : m.findField("fog")->values) EXPECT_GE(v, 0.5 - 1e-4);
}

TEST_F(VdbImport, NoisySmokeToleranceAndSecondGrid) {
    for (const auto boundary :
         {VdbToTetOptions::Boundary::Cells, VdbToTetOptions::Boundary::Surface}) {
        SCOPED_TRACE(boundary == VdbToTetOptions::Boundary::Cells ? "cells" : "surface");
        VdbToTetOptions o;
        o.sampleGrids = {"", "temperature"};
        o.tolerance = {0.02, false};
        o.boundary = boundary;
        VdbToTetReport rep;
        const TetMesh m = tetcast::vdbToTet(tmpPath("smoke.vdb"), o, &rep);
        EXPECT_EQ(rep.gridName, "density");
        ASSERT_EQ(m.fieldNames(), (std::vector<std::string>{"density", "temperature"}));
        expectSampledValues(m, tmpPath("smoke.vdb"), "density");
        expectSampledValues(m, tmpPath("smoke.vdb"), "temperature");
        expectPositiveTets(m);
        if (boundary == VdbToTetOptions::Boundary::Surface) {
            const double blocky = regionVolume(tmpPath("smoke.vdb"), "density", rep.meshedIso);
            EXPECT_LT(meshVolume(m), blocky);
            EXPECT_NEAR(meshVolume(m), 4.0 / 3.0 * kPi, 0.05 * 4.0 / 3.0 * kPi);  // r < 1, roughly
        }
        EXPECT_LE(rep.maxError, o.tolerance.value);
        EXPECT_EQ(rep.tetsOverTolerance, 0u);
        for (const char* g : {"density", "temperature"}) {
            const auto [overFraction, worst] =
                independentError(m, tmpPath("smoke.vdb"), g, o.tolerance.value);
            EXPECT_LT(overFraction, 1e-3) << g;
            EXPECT_LT(worst, 2.0 * o.tolerance.value) << g;
        }
        // A looser tolerance needs fewer tets.
        o.tolerance = {0.06, false};
        VdbToTetReport loose;
        tetcast::vdbToTet(tmpPath("smoke.vdb"), o, &loose);
        EXPECT_LT(loose.tets, rep.tets);
        EXPECT_LE(loose.maxError, 0.06);
    }
}

TEST_F(VdbImport, HonoursTheTransform) {
    VdbToTetOptions o;
    o.tolerance = {0.05, false};
    const TetMesh m = tetcast::vdbToTet(tmpPath("moved.vdb"), o);
    // Index radius 1/kVoxel = 12.5 voxels, scaled to semi-axes 1.25, 0.625, 1.0.
    const double a = 1.0 / kVoxel * 0.1, b = 1.0 / kVoxel * 0.05, c = 1.0 / kVoxel * 0.08;
    const double expected = 4.0 / 3.0 * kPi * a * b * c;
    EXPECT_NEAR(meshVolume(m), expected, 0.02 * expected);
    const auto box = m.bounds();
    EXPECT_NEAR(box.center().x, 2.0, 0.02);
    EXPECT_NEAR(box.center().y, -1.0, 0.02);
    EXPECT_NEAR(box.center().z, 0.5, 0.02);
    EXPECT_NEAR(box.diagonal().x, 2 * a, 0.05 * a);
    EXPECT_NEAR(box.diagonal().y, 2 * b, 0.05 * b);
    EXPECT_NEAR(box.diagonal().z, 2 * c, 0.05 * c);
    expectSampledValues(m, tmpPath("moved.vdb"), "moved");
}

TEST_F(VdbImport, DoubleGrid) {
    VdbToTetOptions o;
    o.tolerance = {0.05, false};
    VdbToTetReport rep;
    const TetMesh m = tetcast::vdbToTet(tmpPath("double.vdb"), o, &rep);
    EXPECT_EQ(rep.gridName, "double_sphere");
    EXPECT_NEAR(meshVolume(m), 4.0 / 3.0 * kPi * 0.512, 0.02 * 4.0 / 3.0 * kPi * 0.512);
    auto g = readGrid<openvdb::DoubleGrid>(tmpPath("double.vdb"), "double_sphere");
    openvdb::tools::GridSampler<openvdb::DoubleGrid, openvdb::tools::BoxSampler> s(*g);
    const auto& v = m.findField("double_sphere")->values;
    for (std::size_t i = 0; i < m.points.size(); i += 7)
        ASSERT_NEAR(v[i], s.wsSample(openvdb::Vec3R(m.points[i].x, m.points[i].y, m.points[i].z)),
                    1e-12);
    // Voxel mode on the double grid: the voxels' own double values, zero error.
    o.mode = VdbToTetOptions::Mode::Voxels;
    const TetMesh vox = tetcast::vdbToTet(tmpPath("double.vdb"), o, &rep);
    EXPECT_LT(rep.maxError, 1e-12);
    EXPECT_EQ(rep.samplesOverTolerance, 0u);
    const auto& vv = vox.findField("double_sphere")->values;
    for (std::size_t i = 0; i < vox.points.size(); i += 7) {
        const openvdb::Vec3d x =
            g->worldToIndex(openvdb::Vec3d(vox.points[i].x, vox.points[i].y, vox.points[i].z));
        ASSERT_EQ(vv[i],
                  g->tree().getValue(openvdb::Coord(int(std::lround(x[0])), int(std::lround(x[1])),
                                                    int(std::lround(x[2])))));
    }
}

TEST_F(VdbImport, VoxelSplitIsExactAndConforming) {
    VdbToTetOptions o;
    o.grid = "fog";
    o.mode = VdbToTetOptions::Mode::Voxels;
    VdbToTetReport rep;
    const TetMesh m = tetcast::vdbToTet(tmpPath("sphere.vdb"), o, &rep);
    ASSERT_EQ(m.tets.size() % 5, 0u);
    expectPositiveTets(m);
    // Vertices sit on voxel centres and carry the voxel's exact value.
    auto g = readGrid<openvdb::FloatGrid>(tmpPath("sphere.vdb"), "fog");
    auto acc = g->getConstAccessor();
    const auto& v = m.findField("fog")->values;
    std::set<std::array<int, 3>> cells;
    for (std::size_t i = 0; i < m.points.size(); ++i) {
        const Vec3d& p = m.points[i];
        const openvdb::Vec3d ijk = g->worldToIndex(openvdb::Vec3d(p.x, p.y, p.z));
        const openvdb::Coord c(int(std::lround(ijk[0])), int(std::lround(ijk[1])),
                               int(std::lround(ijk[2])));
        ASSERT_NEAR((ijk - c.asVec3d()).length(), 0.0, 1e-9);
        ASSERT_EQ(v[i], double(acc.getValue(c))) << "vertex " << i;
    }
    // Every cell touches the region (some corner has density > 0).
    for (std::size_t t = 0; t < m.tets.size(); t += 5) {
        Vec3d lo = m.points[std::size_t(m.tets[t][0])];
        for (std::size_t k = t; k < t + 5; ++k)
            for (auto vi : m.tets[k]) lo = tetcast::min(lo, m.points[std::size_t(vi)]);
        cells.insert({int(std::lround(lo.x / kVoxel)), int(std::lround(lo.y / kVoxel)),
                      int(std::lround(lo.z / kVoxel))});
    }
    ASSERT_EQ(cells.size() * 5, m.tets.size());
    // Conforming: the only boundary faces are the two triangles of each exposed cell face. A
    // mismatched diagonal between neighbours would leave four more boundary triangles inside.
    std::size_t exposed = 0;
    for (const auto& c : cells)
        for (int a = 0; a < 3; ++a)
            for (int s : {-1, 1}) {
                auto n = c;
                n[std::size_t(a)] += s;
                exposed += cells.count(n) == 0;
            }
    const tetcast::Topology topo = tetcast::buildTopology(m, 1);
    EXPECT_EQ(topo.boundaryFaces.size(), 2 * exposed);
    const double h = g->voxelSize()[0];  // 0.08 in float
    EXPECT_NEAR(meshVolume(m), double(cells.size()) * h * h * h, 1e-9);
    EXPECT_GE(meshVolume(m), 4.0 / 3.0 * kPi);  // the cells cover the region
    EXPECT_GT(rep.maxError, 0.0);
    EXPECT_LT(rep.maxError, 0.1);
}

TEST_F(VdbImport, TetCapIsHonoured) {
    VdbToTetOptions o;
    o.tolerance = {1e-4, false};
    o.maxTets = 60000;
    o.boundary = VdbToTetOptions::Boundary::Surface;
    VdbToTetReport rep;
    const TetMesh m = tetcast::vdbToTet(tmpPath("smoke.vdb"), o, &rep);
    EXPECT_LE(m.tets.size(), o.maxTets);
    EXPECT_TRUE(rep.capped);
    EXPECT_GT(rep.maxError, o.tolerance.value);
    // Cells: under a cap below the voxel split's count the blocks loosen their tolerance.
    o.boundary = VdbToTetOptions::Boundary::Cells;
    o.maxTets = 40000;
    const TetMesh c = tetcast::vdbToTet(tmpPath("smoke.vdb"), o, &rep);
    EXPECT_LE(c.tets.size(), o.maxTets);
    EXPECT_TRUE(rep.capped);
    o.mode = VdbToTetOptions::Mode::Voxels;
    o.maxTets = 40000;
    EXPECT_NE(errorOf<tetcast::ConversionError>(tmpPath("smoke.vdb"), o).find("cap"),
              std::string::npos);
}

TEST_F(VdbImport, MeasurementIsThreadIndependent) {
    VdbToTetOptions o;
    o.tolerance = {0.05, false};
    const TetMesh m = tetcast::vdbToTet(tmpPath("smoke.vdb"), o);
    auto g = readGrid<openvdb::FloatGrid>(tmpPath("smoke.vdb"), "density");
    const auto& v = m.findField("density")->values;
    auto ref = [&](int, const Vec3d& p) {
        // The tree sampler is read-only, so it may be shared here.
        return double(
            openvdb::tools::BoxSampler::sample(g->tree(), g->worldToIndex({p.x, p.y, p.z})));
    };
    const auto e1 = tetcast::measureInterpolationError(m, v, 4, ref, 1);
    const auto e2 = tetcast::measureInterpolationError(m, v, 4, ref, 2);
    EXPECT_EQ(e1.max, e2.max);
    EXPECT_EQ(e1.rms, e2.rms);
    EXPECT_EQ(e1.tetMax, e2.tetMax);
    EXPECT_GT(e1.max, 0.0);
}

TEST_F(VdbImport, SampleAndListGrids) {
    VdbToTetOptions o;
    o.tolerance = {0.05, false};
    TetMesh m = tetcast::vdbToTet(tmpPath("smoke.vdb"), o);
    m.fields.clear();
    tetcast::sampleVdbGrids(m, tmpPath("smoke.vdb"), {"temperature"});
    expectSampledValues(m, tmpPath("smoke.vdb"), "temperature");
    const auto names = tetcast::listVdbGrids(tmpPath("sphere.vdb"));
    ASSERT_EQ(names.size(), 4u);
    // OpenVDB lists grids by name.
    EXPECT_EQ(names[2], "sphere (float, level set)");
    EXPECT_EQ(names[3], "velocity (vec3s, unknown)");
}

TEST_F(VdbImport, ErrorPaths) {
    VdbToTetOptions o;
    std::string msg = errorOf<tetcast::IoError>(tmpPath("missing.vdb"), o);
    EXPECT_NE(msg.find("missing.vdb"), std::string::npos) << msg;
    for (const char* f : {"cut_header.vdb", "cut_data.vdb", "garbage.vdb"}) {
        msg = errorOf<tetcast::IoError>(tmpPath(f), o);
        EXPECT_NE(msg.find(f), std::string::npos) << msg;
    }
    o.grid = "nope";
    msg = errorOf<tetcast::ValueError>(tmpPath("sphere.vdb"), o);
    for (const char* g : {"nope", "sphere", "fog", "velocity", "empty"})
        EXPECT_NE(msg.find(g), std::string::npos) << msg;
    o.grid = "velocity";
    msg = errorOf<tetcast::ValueError>(tmpPath("sphere.vdb"), o);
    EXPECT_NE(msg.find("vec3s"), std::string::npos) << msg;
    o.grid = "empty";
    msg = errorOf<tetcast::ValueError>(tmpPath("sphere.vdb"), o);
    EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
    o.grid = "fog";
    o.cutoff = 2.0;
    msg = errorOf<tetcast::ValueError>(tmpPath("sphere.vdb"), o);
    EXPECT_NE(msg.find("selects nothing"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'fog'"), std::string::npos) << msg;
    o.cutoff = -1.0;
    msg = errorOf<tetcast::ValueError>(tmpPath("sphere.vdb"), o);
    EXPECT_NE(msg.find("unbounded"), std::string::npos) << msg;
    o.cutoff.reset();
    o.grid = "sphere";
    o.isoValue = -5.0;
    msg = errorOf<tetcast::ValueError>(tmpPath("sphere.vdb"), o);
    EXPECT_NE(msg.find("selects nothing"), std::string::npos) << msg;
    o.isoValue = 0.0;
    o.sampleGrids = {"velocity"};
    msg = errorOf<tetcast::ValueError>(tmpPath("sphere.vdb"), o);
    EXPECT_NE(msg.find("velocity"), std::string::npos) << msg;
}

}  // namespace

namespace {

// Grids whose transform or values would give degenerate tets or NaN fields.
TEST_F(VdbImport, ZeroAndNanScalesAndInfiniteValuesAreRefused) {
    // OpenVDB refuses to build a singular transform in memory; files carry whatever bytes
    // they hold, so write a valid one and patch its scale and voxel size.
    auto fog = [](float value) {
        auto g = openvdb::FloatGrid::create(0.0f);
        g->setName("density");
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j)
                for (int k = 0; k < 4; ++k) g->tree().setValue(openvdb::Coord(i, j, k), 0.5f);
        g->tree().setValue(openvdb::Coord(1, 1, 1), value);
        g->setTransform(openvdb::math::Transform::createLinearTransform(0.1));
        return g;
    };
    auto patchScale = [](const std::string& path, double scale) {
        std::string bytes;
        {
            std::ifstream in(path, std::ios::binary);
            bytes.assign(std::istreambuf_iterator<char>(in), {});
        }
        const std::string type = "UniformScaleMap";
        const std::size_t at = bytes.find(type);
        ASSERT_NE(at, std::string::npos);
        for (int k = 0; k < 6; ++k)  // the scale values and the voxel size
            std::memcpy(&bytes[at + type.size() + 8 * std::size_t(k)], &scale, 8);
        std::ofstream(path, std::ios::binary) << bytes;
    };
    struct Case {
        const char* file;
        double scale;
        float value;
        const char* needle;
    };
    const float inf = std::numeric_limits<float>::infinity();
    for (const Case& c : {Case{"zero_scale.vdb", 0.0, 0.5f, "degenerate"},
                          Case{"nan_scale.vdb", std::nan(""), 0.5f, "degenerate"},
                          Case{"inf_value.vdb", 0.1, inf, "non-finite"}}) {
        writeGrids(tmpPath(c.file), {fog(c.value)});
        if (c.scale != 0.1) patchScale(tmpPath(c.file), c.scale);
        VdbToTetOptions o;
        o.mode = VdbToTetOptions::Mode::Voxels;
        const std::string msg = errorOf<tetcast::IoError>(tmpPath(c.file), o);
        EXPECT_NE(msg.find(c.file), std::string::npos) << msg;
        EXPECT_NE(msg.find(c.needle), std::string::npos) << msg;
    }
    // --sample with no float grid names the file (it sampled nothing before).
    auto vec = openvdb::Vec3SGrid::create();
    vec->setName("velocity");
    vec->tree().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3s(1, 0, 0));
    writeGrids(tmpPath("vectors.vdb"), {vec});
    TetMesh m;
    try {
        tetcast::sampleVdbGrids(m, tmpPath("vectors.vdb"), {});
        ADD_FAILURE() << "no error";
    } catch (const tetcast::Error& e) {
        EXPECT_NE(std::string(e.what()).find("no float or double grid"), std::string::npos)
            << e.what();
    }
}

}  // namespace
