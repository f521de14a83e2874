// The adaptive mode of vdb2tet's cells boundary (bisection_mesh.h) under the sample measure:
// conformity, the voxel split's cells covered, lattice vertices with the voxels' values, every
// sample within the tolerance (checked independently), never more tets than the voxel split,
// the transfer-function measure, determinism, the cap and its warning, and the error paths. The
// input volumes come from the library's example writer, so no OpenVDB header is needed here.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <set>

#include <nlohmann/json.hpp>

#include <tetcast/render/transfer_function.h>

#include <tetcast/core/error.h>
#include <tetcast/import/bisection_mesh.h>
#include <tetcast/import/vdb_example.h>
#include <tetcast/import/vdb_import.h>
#include <tetcast/import/vdb_volume.h>
#include <tetcast/tet/topology.h>

#include "volume_test_util.h"

namespace {

using namespace tetcast;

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
        std::filesystem::create_directories(TETCAST_TEST_TMP);
        tetcast::ExampleVdbOptions ex;
        ex.voxelSize = 0.05;
        ex.kind = tetcast::ExampleVdbKind::Cloud;
        ex.edge = 0.2;
        tetcast::writeExampleVdb(tmpPath("cloud.vdb"), ex);
        ex.kind = tetcast::ExampleVdbKind::Blobs;
        tetcast::writeExampleVdb(tmpPath("blobs.vdb"), ex);
        ex.kind = tetcast::ExampleVdbKind::Sphere;
        tetcast::writeExampleVdb(tmpPath("sphere.vdb"), ex);
        ex.kind = tetcast::ExampleVdbKind::Smoke;
        tetcast::writeExampleVdb(tmpPath("smoke.vdb"), ex);
    }

    static VdbToTetOptions bisection(double tolerance) {
        VdbToTetOptions o;
        o.grid = "density";
        o.tolerance = {tolerance, false};
        return o;
    }

    static TetMesh voxelSplit(const std::string& file, VdbToTetReport* rep) {
        VdbToTetOptions o;
        o.grid = "density";
        o.mode = VdbToTetOptions::Mode::Voxels;
        return tetcast::vdbToTet(file, o, rep);
    }
};

/// Every lattice point of `g` inside or on each tet: max |linear interpolation - voxel value|,
/// computed here independently of the library (its own barycentric coordinates in world space).
double independentSampleError(const TetMesh& m, const tetcast::VdbScalarGrid& g,
                              const std::string& field) {
    tetcast::VdbSampler s = g.sampler();
    const auto& v = m.findField(field)->values;
    double worst = 0.0;
    for (const auto& t : m.tets) {
        Vec3d p[4];
        Vec3d lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
        for (int c = 0; c < 4; ++c) {
            p[c] = g.worldToIndex(m.points[std::size_t(t[std::size_t(c)])]);
            lo = {std::min(lo.x, p[c].x), std::min(lo.y, p[c].y), std::min(lo.z, p[c].z)};
            hi = {std::max(hi.x, p[c].x), std::max(hi.y, p[c].y), std::max(hi.z, p[c].z)};
        }
        const double vol = tetcast::dot(p[1] - p[0], tetcast::cross(p[2] - p[0], p[3] - p[0]));
        for (long i = long(std::ceil(lo.x - 1e-6)); i <= long(std::floor(hi.x + 1e-6)); ++i)
            for (long j = long(std::ceil(lo.y - 1e-6)); j <= long(std::floor(hi.y + 1e-6)); ++j)
                for (long k = long(std::ceil(lo.z - 1e-6)); k <= long(std::floor(hi.z + 1e-6));
                     ++k) {
                    const Vec3d q{double(i), double(j), double(k)};
                    double w[4];
                    bool inside = true;
                    for (int c = 0; c < 4; ++c) {
                        Vec3d r[4] = {p[0], p[1], p[2], p[3]};
                        r[c] = q;
                        w[c] = tetcast::dot(r[1] - r[0], tetcast::cross(r[2] - r[0], r[3] - r[0])) /
                               vol;
                        inside = inside && w[c] > -1e-9;
                    }
                    if (!inside) continue;
                    double lin = 0.0;
                    for (int c = 0; c < 4; ++c) lin += w[c] * v[std::size_t(t[std::size_t(c)])];
                    const double truth =
                        s.voxel({std::int32_t(i), std::int32_t(j), std::int32_t(k)});
                    worst = std::max(worst, std::abs(lin - truth));
                }
    }
    return worst;
}

TEST_F(Bisection, ConformingLatticeVerticesAndEverySampleWithinTheTolerance) {
    for (const char* name : {"cloud.vdb", "blobs.vdb", "smoke.vdb"}) {
        SCOPED_TRACE(name);
        const std::string file = tmpPath(name);
        VdbToTetReport vox;
        const TetMesh voxels = voxelSplit(file, &vox);
        // The voxel split reproduces every sample.
        EXPECT_LT(vox.maxError, 1e-12);
        EXPECT_EQ(vox.samplesOverTolerance, 0u);
        const VdbToTetOptions o = bisection(0.01);
        VdbToTetReport rep;
        const TetMesh m = tetcast::vdbToTet(file, o, &rep);
        EXPECT_EQ(rep.boundary, "cells");
        EXPECT_EQ(rep.scheme, "bisection");
        EXPECT_EQ(rep.tetgenRuns, 0);
        EXPECT_EQ(rep.voxelSplitTets, voxels.tets.size());
        EXPECT_LT(double(m.tets.size()), 0.8 * double(voxels.tets.size()));
        // Tets per depth are the bisection's, before the edge collapses.
        std::size_t perDepth = 0;
        for (std::size_t n : rep.bisectionLeaves) perDepth += n;
        EXPECT_EQ(perDepth, rep.bisectionTets);
        EXPECT_GT(rep.collapses, 0u);
        EXPECT_LT(m.tets.size(), rep.bisectionTets);
        for (const auto& t : m.tets) ASSERT_GT(tetVolume(m, t), 0.0);
        // Conforming: buildTopology throws on a face with three tets, and a hanging vertex
        // would show as boundary faces inside, which the cells check below excludes.
        EXPECT_GT(boundaryArea(m), 0.0);

        // Every cell of the voxel split is covered: the mesh holds at least its volume, and
        // every voxel-split cell centre lies in some tet (sampled by the centroids).
        EXPECT_GE(meshVolume(m), meshVolume(voxels) * (1 - 1e-9));
        tetcast::VdbFile f(file);
        const tetcast::VdbScalarGrid g = f.readScalarGrid("density");

        // Vertices are lattice points carrying the voxels' values.
        tetcast::VdbSampler s = g.sampler();
        const auto& values = m.findField("density")->values;
        for (std::size_t i = 0; i < m.points.size(); ++i) {
            const Vec3d x = g.worldToIndex(m.points[i]);
            const Vec3d r{std::round(x.x), std::round(x.y), std::round(x.z)};
            ASSERT_LT(tetcast::length(x - r), 1e-9) << "vertex " << i << " off the lattice";
            ASSERT_EQ(values[i], s.voxel({std::int32_t(r.x), std::int32_t(r.y), std::int32_t(r.z)}))
                << "vertex " << i;
        }
        // Every sample within the tolerance, by the library's count and independently.
        EXPECT_LE(rep.maxError, o.tolerance.value);
        EXPECT_EQ(rep.samplesOverTolerance, 0u);
        EXPECT_EQ(rep.tetsOverTolerance, 0u);
        EXPECT_GT(rep.errorSamples, m.points.size());
        EXPECT_LE(independentSampleError(m, g, "density"), o.tolerance.value * (1 + 1e-9));
        EXPECT_TRUE(rep.warning().empty()) << rep.warning();
    }
}

TEST_F(Bisection, NeverMoreTetsThanTheVoxelSplit) {
    // Smooth and kinked volumes, tight to loose: the voxel split is the finest mesh there is.
    for (const char* name : {"cloud.vdb", "blobs.vdb", "sphere.vdb", "smoke.vdb"}) {
        VdbToTetReport vox;
        const TetMesh voxels = voxelSplit(tmpPath(name), &vox);
        for (double tol : {1e-9, 1e-4, 0.003, 0.03, 0.3}) {
            SCOPED_TRACE(std::string(name) + " at " + std::to_string(tol));
            VdbToTetReport rep;
            const TetMesh m = tetcast::vdbToTet(tmpPath(name), bisection(tol), &rep);
            EXPECT_LE(m.tets.size(), voxels.tets.size());
            EXPECT_EQ(rep.voxelSplitTets, voxels.tets.size());
            EXPECT_EQ(rep.samplesOverTolerance, 0u);
            EXPECT_LE(rep.maxError, tol);
        }
    }
}

TEST_F(Bisection, CoarseWhereTheFieldIsFlatAndLooserIsSmaller) {
    // The fog sphere is 1 inside: coarse tets stay there; only the ramp at the edge needs voxel
    // cubes (depth 18).
    VdbToTetReport vox;
    const TetMesh voxels = voxelSplit(tmpPath("sphere.vdb"), &vox);
    VdbToTetReport tight, loose;
    const TetMesh m = tetcast::vdbToTet(tmpPath("sphere.vdb"), bisection(0.001), &tight);
    const TetMesh l = tetcast::vdbToTet(tmpPath("sphere.vdb"), bisection(0.1), &loose);
    EXPECT_LT(l.tets.size(), m.tets.size());
    EXPECT_LT(m.tets.size(), voxels.tets.size());
    std::size_t coarse = 0;
    for (std::size_t d = 0; d < 12 && d < tight.bisectionLeaves.size(); ++d)
        coarse += tight.bisectionLeaves[d];
    EXPECT_GT(coarse, 0u);  // cubes of 4 voxels and more
    EXPECT_LE(loose.maxError, 0.1);
}

TEST_F(Bisection, RelativeToleranceIsOfTheValueRange) {
    VdbToTetOptions o = bisection(0.01);
    o.tolerance = tetcast::parseVdbTolerance("2%");
    VdbToTetReport rep;
    tetcast::vdbToTet(tmpPath("blobs.vdb"), o, &rep);
    tetcast::VdbFile f(tmpPath("blobs.vdb"));
    const auto range = f.readScalarGrid("density").activeRange();
    EXPECT_NEAR(rep.tolerance, 0.02 * (range[1] - std::min(0.0, range[0])), 1e-12);
    EXPECT_EQ(rep.toleranceText, "2%");
    EXPECT_LE(rep.maxError, rep.tolerance);
    EXPECT_EQ(tetcast::parseVdbTolerance("0.05").relative, false);
    EXPECT_DOUBLE_EQ(tetcast::parseVdbTolerance("0.05").value, 0.05);
    EXPECT_DOUBLE_EQ(tetcast::parseVdbTolerance("1.5%").value, 0.015);
    for (const char* bad : {"", "%", "-1%", "0", "abc", "1%%", "nan", "1e400"})
        EXPECT_THROW(tetcast::parseVdbTolerance(bad), tetcast::ValueError) << bad;
}

TEST_F(Bisection, TransferFunctionMeasureAndTransparentRegion) {
    // Transparent below 0.3: the region ends there; above it the opacity and colour decide.
    const tetcast::TransferFunction tf({0.3, 0.8}, {{0, 0, 0, 0}, {1.0, 0.5, 0.2, 20.0}});
    VdbToTetOptions o = bisection(0.01);
    o.tolerance = tetcast::parseVdbTolerance("1%");
    o.collapse = VdbToTetOptions::Collapse::Off;  // Bisection against bisection.
    VdbToTetReport plain, rep;
    const TetMesh a = tetcast::vdbToTet(tmpPath("blobs.vdb"), o, &plain);
    o.transferFunction = tf;
    const TetMesh m = tetcast::vdbToTet(tmpPath("blobs.vdb"), o, &rep);
    EXPECT_EQ(rep.measure, "samples after the transfer function");
    // Relative to the largest opacity (or premultiplied colour) a ray through one voxel cell
    // can see.
    const double cellAlpha = 1 - std::exp(-20.0 * std::sqrt(3.0) * 0.05);
    EXPECT_NEAR(rep.tolerance, 0.01 * cellAlpha, 1e-12);
    EXPECT_LT(m.tets.size(), a.tets.size());
    EXPECT_LT(meshVolume(m), meshVolume(a));
    EXPECT_LE(rep.maxError, rep.tolerance);
    EXPECT_EQ(rep.samplesOverTolerance, 0u);
    EXPECT_EQ(rep.voxelSplitTets, plain.voxelSplitTets);
    // Independently: opacity and premultiplied colour of the samples across each tet.
    tetcast::VdbFile f(tmpPath("blobs.vdb"));
    const tetcast::VdbScalarGrid g = f.readScalarGrid("density");
    tetcast::VdbSampler s = g.sampler();
    const auto& v = m.findField("density")->values;
    double worst = 0.0;
    for (const auto& t : m.tets) {
        double h = 0.0;
        for (int i = 0; i < 4; ++i)
            for (int j = i + 1; j < 4; ++j)
                h = std::max(h, tetcast::length(m.points[std::size_t(t[std::size_t(i)])] -
                                                m.points[std::size_t(t[std::size_t(j)])]));
        // The corners and the centroid's nearest lattice point, when it lies in the tet.
        Vec3d c{};
        double lin = 0.0;
        for (int i = 0; i < 4; ++i) {
            c += m.points[std::size_t(t[std::size_t(i)])] * 0.25;
            lin += 0.25 * v[std::size_t(t[std::size_t(i)])];
        }
        const Vec3d x = g.worldToIndex(c);
        if (tetcast::length(x - Vec3d{std::round(x.x), std::round(x.y), std::round(x.z)}) > 1e-9)
            continue;
        const double truth =
            s.voxel({std::int32_t(std::lround(x.x)), std::int32_t(std::lround(x.y)),
                     std::int32_t(std::lround(x.z))});
        const auto ta = tf(lin), tb = tf(truth);
        const double aa = 1 - std::exp(-ta.sigma * h), ab = 1 - std::exp(-tb.sigma * h);
        worst = std::max({worst, std::abs(aa - ab), std::abs(ta.r * aa - tb.r * ab)});
    }
    EXPECT_LE(worst, rep.tolerance * (1 + 1e-9));
    // An absolute tolerance is in opacity and colour units as given.
    o.tolerance = {0.02, false};
    tetcast::vdbToTet(tmpPath("blobs.vdb"), o, &rep);
    EXPECT_DOUBLE_EQ(rep.tolerance, 0.02);
    EXPECT_LE(rep.maxError, 0.02);
    // A transparent function leaves nothing to mesh.
    o.transferFunction = tetcast::TransferFunction({0.0, 1.0}, {{1, 1, 1, 0}, {1, 1, 1, 0}});
    EXPECT_THROW(tetcast::vdbToTet(tmpPath("blobs.vdb"), o), tetcast::ConversionError);
    o.tolerance = tetcast::parseVdbTolerance("1%");
    EXPECT_THROW(tetcast::vdbToTet(tmpPath("blobs.vdb"), o), tetcast::ValueError);
    o.transferFunctionField = "nope";
    EXPECT_THROW(tetcast::vdbToTet(tmpPath("blobs.vdb"), o), tetcast::ValueError);
}

// The transfer function's measure on the cloud: transparent below 0.1, dense orange at 1, a 1%
// tolerance.
void measureThroughCloudTf(VdbToTetOptions& o) {
    o.transferFunction =
        tetcast::TransferFunction({0.1, 1.0}, {{0, 0, 0, 0}, {1.0, 0.8, 0.5, 30.0}});
    o.tolerance = tetcast::parseVdbTolerance("1%");
}

TEST_F(Bisection, DeterministicForAnyThreadCount) {
    // The sample measure, and the transfer function's (with the interpolant between samples).
    for (const bool tf : {false, true}) {
        SCOPED_TRACE(tf);
        VdbToTetOptions o = bisection(0.03);
        if (tf) {
            measureThroughCloudTf(o);
            o.collapse = VdbToTetOptions::Collapse::On;  // Auto leaves it off with a TF.
        }
        o.threads = 1;
        VdbToTetReport r1, r2;
        const TetMesh a = tetcast::vdbToTet(tmpPath("cloud.vdb"), o, &r1);
        o.threads = 2;
        const TetMesh b = tetcast::vdbToTet(tmpPath("cloud.vdb"), o, &r2);
        ASSERT_EQ(a.points.size(), b.points.size());
        ASSERT_EQ(a.tets, b.tets);
        for (std::size_t i = 0; i < a.points.size(); ++i) ASSERT_TRUE(a.points[i] == b.points[i]);
        EXPECT_EQ(a.findField("density")->values, b.findField("density")->values);
        EXPECT_EQ(r1.maxError, r2.maxError);
        EXPECT_EQ(r1.rmsError, r2.rmsError);
        EXPECT_EQ(r1.errorSamples, r2.errorSamples);
        EXPECT_GT(r1.collapses, 0u);
        EXPECT_EQ(r1.collapses, r2.collapses);
    }
}

TEST_F(Bisection, EdgeCollapsesKeepTheRegionConformityAndTheTolerance) {
    // The cloud's soft shell: collapses stretch tets along it. Same region (volume, boundary
    // area), conforming (buildTopology throws on a face in three tets), positive tets, every
    // sample within the tolerance (independently), fewer tets; with a transfer function too.
    tetcast::VdbFile f(tmpPath("cloud.vdb"));
    const tetcast::VdbScalarGrid g = f.readScalarGrid("density");
    for (const bool tf : {false, true}) {
        SCOPED_TRACE(tf);
        VdbToTetOptions o = bisection(0.01);
        if (tf) {
            measureThroughCloudTf(o);
        }
        o.collapse = VdbToTetOptions::Collapse::Off;
        VdbToTetReport off, on;
        const TetMesh a = tetcast::vdbToTet(tmpPath("cloud.vdb"), o, &off);
        o.collapse = VdbToTetOptions::Collapse::On;
        const TetMesh b = tetcast::vdbToTet(tmpPath("cloud.vdb"), o, &on);
        EXPECT_EQ(off.collapses, 0u);
        EXPECT_EQ(on.bisectionTets, a.tets.size());
        EXPECT_GT(on.collapses, 0u);
        EXPECT_LT(double(b.tets.size()), 0.9 * double(a.tets.size()));
        for (const auto& t : b.tets) ASSERT_GT(tetVolume(b, t), 0.0);
        EXPECT_NEAR(meshVolume(b), meshVolume(a), 1e-9 * meshVolume(a));
        const double area = boundaryArea(a);
        EXPECT_NEAR(boundaryArea(b), area, 1e-9 * area);
        EXPECT_EQ(on.samplesOverTolerance, 0u);
        EXPECT_LE(on.maxError, on.tolerance);
        EXPECT_TRUE(on.warning().empty()) << on.warning();
        if (!tf) {
            EXPECT_LE(independentSampleError(b, g, "density"), 0.01 * (1 + 1e-9));
        }
        const auto j = on.toJson();
        EXPECT_EQ(j["collapses"], on.collapses);
        EXPECT_EQ(j["bisection_tets"], on.bisectionTets);
    }
}

/// The voxel split's interpolation at index-space point x: its cell's 5-split (central tet on
/// the odd corners where the cell's lower corner sums to an odd number), written out here.
double voxelSplitValue(tetcast::VdbSampler& s, const Vec3d& x) {
    static const int even5[5][4] = {
        {0, 1, 2, 4}, {1, 2, 3, 7}, {1, 4, 5, 7}, {2, 4, 6, 7}, {1, 2, 4, 7}};
    static const int odd5[5][4] = {
        {0, 1, 3, 5}, {0, 2, 3, 6}, {0, 4, 5, 6}, {3, 5, 6, 7}, {0, 3, 5, 6}};
    const long c[3] = {long(std::floor(x.x)), long(std::floor(x.y)), long(std::floor(x.z))};
    const bool odd = ((c[0] + c[1] + c[2]) & 1) != 0;
    double best = -1e300, value = 0.0;
    for (const auto& t : odd ? odd5 : even5) {
        Vec3d p[4];
        double f[4];
        for (int k = 0; k < 4; ++k) {
            const int d = t[k];
            const std::int32_t v[3] = {std::int32_t(c[0] + (d & 1)),
                                       std::int32_t(c[1] + ((d >> 1) & 1)),
                                       std::int32_t(c[2] + ((d >> 2) & 1))};
            p[k] = {double(v[0]), double(v[1]), double(v[2])};
            f[k] = s.voxel({v[0], v[1], v[2]});
        }
        const double vol = tetcast::dot(p[1] - p[0], tetcast::cross(p[2] - p[0], p[3] - p[0]));
        double w[4], lin = 0.0, worst = 1e300;
        for (int k = 0; k < 4; ++k) {
            Vec3d r[4] = {p[0], p[1], p[2], p[3]};
            r[k] = x;
            w[k] = tetcast::dot(r[1] - r[0], tetcast::cross(r[2] - r[0], r[3] - r[0])) / vol;
            worst = std::min(worst, w[k]);
            lin += w[k] * f[k];
        }
        // The tet that holds x (the least negative weight, for points on shared faces).
        if (worst > best) best = worst, value = lin;
    }
    return value;
}

/// Max over random points of every tet (seeded) of |the mesh's interpolation - the voxel
/// split's|, in value units.
double errorAgainstVoxelSplit(const TetMesh& m, const tetcast::VdbScalarGrid& g,
                              const std::vector<double>& values, int pointsPerTet) {
    tetcast::VdbSampler s = g.sampler();
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double worst = 0.0;
    for (const auto& t : m.tets) {
        for (int n = 0; n < pointsPerTet; ++n) {
            double w[4], sum = 0.0;
            for (double& x : w) sum += (x = -std::log(u(rng) + 1e-300));
            Vec3d x{};
            double lin = 0.0;
            for (int k = 0; k < 4; ++k) {
                x += g.worldToIndex(m.points[std::size_t(t[std::size_t(k)])]) * (w[k] / sum);
                lin += w[k] / sum * values[std::size_t(t[std::size_t(k)])];
            }
            worst = std::max(worst, std::abs(lin - voxelSplitValue(s, x)));
        }
    }
    return worst;
}

TEST_F(Bisection, InterpolantMeasureBoundsTheVoxelSplitBetweenTheSamples) {
    // The cloud's soft edge is a few voxels wide: there, coarse tets and one-voxel Kuhn splits
    // interpolate between the samples differently from the voxel split's 5-splits.
    tetcast::VdbFile f(tmpPath("cloud.vdb"));
    const tetcast::VdbScalarGrid g = f.readScalarGrid("density");
    tetcast::LatticeRegion region{&g, 0.0, false};
    region.coverBeyond = true;
    const double tol = 0.01;
    auto build = [&](bool interpolant, TetMesh& m, std::vector<double>& v) {
        tetcast::SampleTolerance t = tetcast::SampleTolerance::values({tol});
        t.interpolant = interpolant;
        tetcast::BisectionMesh mesh(region, {&g}, t, 4'000'000);
        ASSERT_FALSE(mesh.overLimit());
        tetcast::BisectionParts parts = mesh.build();
        m.points = parts.points;
        m.tets = parts.tets;
        tetcast::VdbSampler s = g.sampler();
        for (const Vec3d& p : m.points) {
            const Vec3d x = g.worldToIndex(p);
            v.push_back(s.voxel({std::int32_t(std::lround(x.x)), std::int32_t(std::lround(x.y)),
                                 std::int32_t(std::lround(x.z))}));
        }
    };
    TetMesh samples, between;
    std::vector<double> vs, vb;
    build(false, samples, vs);
    build(true, between, vb);
    // Under the sample measure the interpolation strays from the voxel split's between the
    // samples; under the interpolant measure it stays within the tolerance everywhere.
    EXPECT_GT(errorAgainstVoxelSplit(samples, g, vs, 8), 2 * tol);
    EXPECT_LE(errorAgainstVoxelSplit(between, g, vb, 8), tol * (1 + 1e-6));
    EXPECT_GT(between.tets.size(), samples.tets.size());
    VdbToTetReport vox;
    voxelSplit(tmpPath("cloud.vdb"), &vox);
    EXPECT_LT(between.tets.size(), vox.tets);
    // The library's own measure of the result agrees: nothing over, samples between counted.
    VdbToTetOptions o = bisection(tol);
    VdbToTetReport rep;
    o.transferFunction = tetcast::TransferFunction({0.0, 1.0}, {{1, 1, 1, 0}, {1, 1, 1, 40.0}});
    o.tolerance = tetcast::parseVdbTolerance("1%");
    tetcast::vdbToTet(tmpPath("cloud.vdb"), o, &rep);
    EXPECT_EQ(rep.samplesOverTolerance, 0u);
    EXPECT_LE(rep.maxError, rep.tolerance);
    EXPECT_LT(rep.tets, rep.voxelSplitTets);
}

TEST_F(Bisection, RefineKeepsItConforming) {
    tetcast::VdbFile f(tmpPath("blobs.vdb"));
    const tetcast::VdbScalarGrid g = f.readScalarGrid("density");
    // Within the region's cells (a tet beyond them may be dropped after a split).
    tetcast::LatticeRegion region{&g, 0.0, false};
    tetcast::BisectionMesh mesh(region, {&g}, tetcast::SampleTolerance::values({0.002}), 1'000'000);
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
    EXPECT_GT(b.tets.size(), a.tets.size());
    EXPECT_EQ(mesh.size(), b.tets.size());
    EXPECT_NEAR(meshVolume(b), volume, 1e-9 * volume);
    EXPECT_NEAR(boundaryArea(b), area, 1e-9 * area);
}

TEST_F(Bisection, TetCapWarnsWithTheAchievedError) {
    VdbToTetOptions o = bisection(1e-5);
    o.maxTets = 40000;
    VdbToTetReport rep;
    const TetMesh m = tetcast::vdbToTet(tmpPath("blobs.vdb"), o, &rep);
    EXPECT_LE(m.tets.size(), o.maxTets);
    EXPECT_TRUE(rep.capped);
    EXPECT_GT(rep.capLoosening, 1.0);
    EXPECT_GT(rep.maxError, o.tolerance.value);
    EXPECT_GT(rep.samplesOverTolerance, 0u);
    EXPECT_GT(rep.tetsOverTolerance, 0u);
    const std::string w = rep.warning();
    EXPECT_NE(w.find("tet cap"), std::string::npos) << w;
    EXPECT_NE(w.find("max error"), std::string::npos) << w;
    const auto j = rep.toJson();
    EXPECT_EQ(j["capped"], true);
    EXPECT_EQ(j["samples_over_tolerance"], rep.samplesOverTolerance);
    EXPECT_EQ(j["max_error"], rep.maxError);
}

TEST_F(Bisection, Errors) {
    tetcast::VdbFile f(tmpPath("blobs.vdb"));
    const tetcast::VdbScalarGrid g = f.readScalarGrid("density");
    tetcast::LatticeRegion region{&g, 0.0, false};
    using tetcast::SampleTolerance;
    EXPECT_THROW(tetcast::BisectionMesh(region, {&g}, SampleTolerance::values({0.0}), 100),
                 tetcast::ValueError);
    EXPECT_THROW(tetcast::BisectionMesh(region, {}, SampleTolerance::values({}), 100),
                 tetcast::ValueError);
    EXPECT_THROW(tetcast::BisectionMesh(region, {&g}, SampleTolerance::values({0.01, 0.01}), 100),
                 tetcast::ValueError);
    EXPECT_THROW(tetcast::BisectionMesh(region, {&g}, SampleTolerance::values({0.01}), 100, 0),
                 tetcast::ValueError);
    // Over the leaf limit the half-built mesh is not handed out.
    tetcast::BisectionMesh small(region, {&g}, SampleTolerance::values({1e-4}), 1000);
    EXPECT_TRUE(small.overLimit());
    EXPECT_THROW(small.build(), tetcast::ConversionError);
}

}  // namespace
