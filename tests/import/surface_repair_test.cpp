// repairSurface and the exact self-intersection test: flipped winding, nested pieces,
// duplicate points and zero-area triangles (also as PLY and STL files), what is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include <tetcast/core/error.h>
#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_intersections.h>
#include <tetcast/import/surface_reader.h>
#include <tetcast/import/surface_repair.h>
#include <tetcast/import/surface_shapes.h>
#include <tetcast/import/surface_to_tet.h>
#include <tetcast/tetgen/tetgen_bridge.h>

#include "surface_test_util.h"

using namespace tetcast;
using tetcast::test::merged;

namespace {

std::string tmpPath(const std::string& name) {
    return std::string(TETCAST_TEST_TMP) + "/" + name;
}

/// The icosphere with every triangle above z = 0 wound the other way.
SurfaceMesh halfFlippedSphere(std::size_t* flipped = nullptr) {
    SurfaceMesh s = makeIcosphere({0, 0, 0}, 1, 2);
    std::size_t n = 0;
    for (Triangle& t : s.triangles) {
        const double z = s.points[std::size_t(t[0])].z + s.points[std::size_t(t[1])].z +
                         s.points[std::size_t(t[2])].z;
        if (z > 0) std::swap(t[1], t[2]), ++n;
    }
    if (flipped) *flipped = n;
    return s;
}

SurfaceMesh inverted(SurfaceMesh s) {
    for (Triangle& t : s.triangles) std::swap(t[1], t[2]);
    return s;
}

/// Every triangle with its own three points (a triangle soup, as STL stores it).
SurfaceMesh soup(const SurfaceMesh& s) {
    SurfaceMesh out;
    for (const Triangle& t : s.triangles) {
        const auto base = Index(out.points.size());
        for (Index v : t) out.points.push_back(s.points[std::size_t(v)]);
        out.triangles.push_back({base, base + 1, base + 2});
    }
    return out;
}

/// The icosphere with (1) edge 0-q collapsed by moving q onto point 0 (its two triangles have
/// zero area, and a repeated point once merged) and (2) a sliver: triangle (p, r, s) split at
/// the midpoint m of its edge p-r into two, the gap closed by the zero-area triangle (p, r, m).
SurfaceMesh damagedSphere() {
    SurfaceMesh s = makeIcosphere({0, 0, 0}, 1, 2);
    // (1) A neighbour q of point 0, moved onto it: its point stays, as a duplicate.
    const Triangle first = s.triangles[0];
    const Index zero = first[0], q = first[1];
    s.points[std::size_t(q)] = s.points[std::size_t(zero)];
    // (2) Split a triangle far from point 0 at the midpoint of an edge.
    std::size_t far = 0;
    for (std::size_t t = 0; t < s.triangles.size(); ++t) {
        bool touches = false;
        for (Index v : s.triangles[t]) touches = touches || v == zero || v == q;
        if (!touches && s.points[std::size_t(s.triangles[t][0])].z < -0.5) far = t;
    }
    const Triangle t = s.triangles[far];
    const Vec3d& p = s.points[std::size_t(t[0])];
    const Vec3d& r = s.points[std::size_t(t[1])];
    const auto m = Index(s.points.size());
    s.points.push_back(p + (r - p) * 0.5);
    s.triangles[far] = {t[0], m, t[2]};
    s.triangles.push_back({m, t[1], t[2]});
    // The halves run p->m and m->r, the neighbour r->p: the sliver runs p->r, r->m, m->p.
    s.triangles.push_back({t[0], t[1], m});
    return s;
}

void writePly(const SurfaceMesh& s, const std::string& path) {
    std::ofstream f(path);
    f.precision(17);
    f << "ply\nformat ascii 1.0\nelement vertex " << s.points.size()
      << "\nproperty double x\nproperty double y\nproperty double z\nelement face "
      << s.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
    for (const auto& p : s.points) f << p.x << " " << p.y << " " << p.z << "\n";
    for (const auto& t : s.triangles) f << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
}

void writeStl(const SurfaceMesh& s, const std::string& path) {
    std::ofstream f(path);
    f.precision(17);
    f << "solid damaged\n";
    for (const auto& t : s.triangles) {
        f << "facet normal 0 0 0\nouter loop\n";
        for (Index v : t) {
            const Vec3d& p = s.points[std::size_t(v)];
            f << "vertex " << p.x << " " << p.y << " " << p.z << "\n";
        }
        f << "endloop\nendfacet\n";
    }
    f << "endsolid damaged\n";
}

bool mentions(const std::vector<std::string>& notes, const std::string& what) {
    for (const auto& n : notes)
        if (n.find(what) != std::string::npos) return true;
    return false;
}

}  // namespace

TEST(SurfaceRepair, LeavesAGoodSurfaceAlone) {
    const SurfaceMesh s = makeTorus(2, 0.5, 24, 12);
    const RepairedSurface r = repairSurface(s);
    EXPECT_FALSE(r.report.changed());
    EXPECT_EQ(r.surface.points.size(), s.points.size());
    EXPECT_EQ(r.surface.triangles, s.triangles);
    EXPECT_EQ(r.report.components, 1);
}

TEST(SurfaceRepair, WindsAHalfFlippedSphereConsistentlyAndOutward) {
    std::size_t flipped = 0;
    const SurfaceMesh s = halfFlippedSphere(&flipped);
    ASSERT_GT(flipped, 0u);
    const SurfaceCheck before = checkSurface(s);
    EXPECT_GT(before.numInconsistentEdges, 0);
    const RepairedSurface r = repairSurface(s);
    // The smaller half is re-wound, then the whole turned outward if needed.
    EXPECT_EQ(r.report.flippedTriangles,
              std::int64_t(std::min(flipped, s.triangles.size() - flipped)));
    EXPECT_TRUE(mentions(r.report.notes, "inconsistent winding")) << r.report.notes[0];
    const SurfaceCheck after = checkSurface(r.surface);
    EXPECT_TRUE(after.ok()) << after.message();
    EXPECT_NEAR(after.enclosedVolume, enclosedVolume(makeIcosphere({0, 0, 0}, 1, 2)), 1e-12);
}

TEST(SurfaceRepair, TurnsAnInwardSphereOutward) {
    const SurfaceMesh s = inverted(makeIcosphere({0, 0, 0}, 1, 2));
    const RepairedSurface r = repairSurface(s);
    EXPECT_EQ(r.report.flippedTriangles, 0);
    EXPECT_EQ(r.report.componentsTurned, 1);
    EXPECT_TRUE(mentions(r.report.notes, "turned the surface outward"));
    EXPECT_GT(enclosedVolume(r.surface), 0);
}

TEST(SurfaceRepair, CavityInwardSeparatePiecesOutward) {
    // A hollow ball (both shells wound outward, as a careless writer leaves them) and a
    // separate inward sphere beside it. (TetGen fills the cavity: mesh2tet has no hole points,
    // so only the separate pieces are tetrahedralized below.)
    const SurfaceMesh outer = makeIcosphere({0, 0, 0}, 2, 2),
                      inner = makeIcosphere({0, 0, 0}, 1, 2);
    const SurfaceMesh beside = inverted(makeIcosphere({5, 0, 0}, 1, 2));
    const SurfaceMesh s = merged(merged(outer, inner), beside);
    const RepairedSurface r = repairSurface(s);
    EXPECT_EQ(r.report.components, 3);
    EXPECT_EQ(r.report.componentsTurned, 2);  // the cavity in, the sphere beside out
    const double expected = enclosedVolume(outer) - enclosedVolume(inner) +
                            enclosedVolume(makeIcosphere({5, 0, 0}, 1, 2));
    EXPECT_NEAR(enclosedVolume(r.surface), expected, 1e-9);
    // Two separate spheres, one inward: TetGen fills both (surfaceToTet checks the volume).
    SurfaceToTetReport report;
    const TetMesh m = surfaceToTet(merged(outer, beside), "two", {}, &report);
    const double both = enclosedVolume(outer) + enclosedVolume(makeIcosphere({5, 0, 0}, 1, 2));
    EXPECT_NEAR(test::totalVolume(m), both, 1e-9 * both);
    EXPECT_EQ(report.repair.componentsTurned, 1);
}

TEST(SurfaceRepair, MergesASoupBackIntoTheSurface) {
    const SurfaceMesh sphere = makeIcosphere({0, 0, 0}, 1, 2);
    const SurfaceMesh s = soup(sphere);
    EXPECT_GT(checkSurface(s).numBoundaryEdges, 0);  // every edge open before merging
    const RepairedSurface r = repairSurface(s);
    EXPECT_EQ(r.report.mergedPoints, std::int64_t(s.points.size() - sphere.points.size()));
    EXPECT_EQ(r.surface.points.size(), sphere.points.size());
    const SurfaceCheck c = checkSurface(r.surface);
    EXPECT_TRUE(c.ok()) << c.message();
    EXPECT_NEAR(c.enclosedVolume, enclosedVolume(sphere), 1e-12);
}

TEST(SurfaceRepair, DropsCollapsedAndSplitsAwayZeroAreaTriangles) {
    const SurfaceMesh s = damagedSphere();
    const SurfaceCheck before = checkSurface(s);
    EXPECT_EQ(before.numDegenerateTriangles, 3);  // the sliver and the collapsed pair
    EXPECT_GT(before.numBoundaryEdges, 0);        // the moved point is not yet merged
    const RepairedSurface r = repairSurface(s);
    EXPECT_EQ(r.report.mergedPoints, 1);
    EXPECT_EQ(r.report.collapsedTriangles, 2);
    EXPECT_EQ(r.report.zeroAreaTriangles, 1);
    EXPECT_TRUE(mentions(r.report.notes, "merged 1 duplicate point"));
    EXPECT_TRUE(mentions(r.report.notes, "dropped 2 zero-area triangles with a repeated vertex"));
    EXPECT_TRUE(mentions(r.report.notes, "collinear corners"));
    // The sliver's id is the last one of the input.
    EXPECT_TRUE(mentions(r.report.notes, std::to_string(s.triangles.size() - 1)));
    const SurfaceCheck after = checkSurface(r.surface);
    EXPECT_TRUE(after.ok()) << after.message();
    EXPECT_EQ(r.surface.triangles.size(), s.triangles.size() - 2 - 1 + 1);
    EXPECT_NEAR(after.enclosedVolume, enclosedVolume(s), 1e-9);
    // Every triangle and point still knows its input id.
    ASSERT_EQ(r.triangleOrigin.size(), r.surface.triangles.size());
    ASSERT_EQ(r.pointOrigin.size(), r.surface.points.size());
    for (std::size_t i = 0; i < r.pointOrigin.size(); ++i)
        EXPECT_EQ(r.surface.points[i], s.points[std::size_t(r.pointOrigin[i])]);
}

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

TEST(SurfaceRepair, RefusesWhatItCannotRepairNamingTheInputsElements) {
    // Open: a triangle missing (after merging a soup, so the ids differ from the input's).
    SurfaceMesh open = makeIcosphere({0, 0, 0}, 1, 1);
    open.triangles.pop_back();
    try {
        surfaceToTet(soup(open), "open.off");
        FAIL() << "an open surface was accepted";
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("open.off: not closed: 3 boundary edges"),
                  std::string::npos)
            << e.what();
    }
    // Self-intersecting: two overlapping spheres, with a duplicate point in front so that the
    // repaired surface's ids are shifted by one from the input's.
    SurfaceMesh two = merged(makeIcosphere({0, 0, 0}, 1, 1), makeIcosphere({1, 0, 0}, 1, 1));
    SurfaceMesh shifted;
    shifted.points.push_back(two.points[0]);
    shifted.points.insert(shifted.points.end(), two.points.begin(), two.points.end());
    for (Triangle t : two.triangles) shifted.triangles.push_back({t[0] + 1, t[1] + 1, t[2] + 1});
    const std::vector<Index> truth = findSelfIntersectingTriangles(two);
    ASSERT_FALSE(truth.empty());
    try {
        surfaceToTet(shifted, "two.off");
        FAIL() << "a self-intersecting surface was accepted";
    } catch (const ValueError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("two.off: self-intersecting: triangles " + std::to_string(truth[0]) +
                         ", " + std::to_string(truth[1])),
                  std::string::npos)
            << m;
    }
    // Non-manifold after merging: two spheres touching in one point.
    SurfaceMesh a = makeIcosphere({0, 0, 0}, 1, 1), b = makeIcosphere({0, 0, 0}, 1, 1);
    const Vec3d top = a.points[0];
    for (Vec3d& p : b.points) p = p + top * 2.0;  // b's point opposite its first now touches a's
    SurfaceMesh touching = merged(a, b);
    bool found = false;
    for (std::size_t i = a.points.size(); i < touching.points.size(); ++i)
        if (touching.points[i] == top) found = true;
    ASSERT_TRUE(found) << "the icosphere's first point should have an opposite point";
    EXPECT_THROW(
        {
            try {
                surfaceToTet(touching, "touching.off");
            } catch (const ValueError& e) {
                EXPECT_NE(std::string(e.what()).find("non-manifold"), std::string::npos)
                    << e.what();
                throw;
            }
        },
        ValueError);
    // Without repairs, a flipped sphere is refused.
    SurfaceToTetOptions strict;
    strict.repair = false;
    EXPECT_THROW(surfaceToTet(halfFlippedSphere(), "flipped.off", strict), ValueError);
}

TEST(SurfaceIntersections, ExactCasesOfTouchingTriangles) {
    const std::vector<Vec3d> p{{0, 0, 0},     {1, 0, 0},   {0, 1, 0},        {1, 1, 0},
                               {0.2, 0.2, 0}, {0, 0, 1},   {0.25, 0.25, -1}, {0.25, 0.25, 1},
                               {-1, 0, 0},    {-1, -1, 0}, {0.5, 0.5, 0},    {2, 2, 0}};
    // Sharing edge 0-1: folded flat onto each other (same side) meets, opposite sides do not,
    // out of plane does not.
    EXPECT_TRUE(trianglesIntersect(p, {0, 1, 2}, {1, 0, 4}));
    EXPECT_FALSE(trianglesIntersect(p, {0, 1, 2}, {1, 0, 9}));
    EXPECT_FALSE(trianglesIntersect(p, {0, 1, 2}, {1, 0, 5}));
    // Sharing vertex 0: in plane and overlapping, in plane and apart, out of plane.
    EXPECT_TRUE(trianglesIntersect(p, {0, 1, 2}, {0, 3, 9}));  // edge 0-3 runs into the first
    EXPECT_FALSE(trianglesIntersect(p, {0, 1, 2}, {0, 8, 9}));
    EXPECT_FALSE(trianglesIntersect(p, {0, 1, 2}, {0, 5, 8}));
    EXPECT_TRUE(trianglesIntersect(p, {0, 1, 2}, {0, 6, 7}));  // far edge 6-7 pierces it
    // Disjoint ids: piercing, touching with a vertex (10 lies on edge 1-2), apart.
    EXPECT_TRUE(trianglesIntersect(p, {0, 1, 2}, {6, 7, 5}));
    EXPECT_TRUE(trianglesIntersect(p, {0, 1, 2}, {10, 3, 11}));
    EXPECT_FALSE(trianglesIntersect(p, {0, 1, 2}, {3, 11, 7}));
}

TEST(SurfaceIntersections, BvhFindsWhatBruteForceFinds) {
    std::mt19937 rng(26);
    std::uniform_real_distribution<double> u(0, 10), d(-0.8, 0.8);
    SurfaceMesh s;
    for (int t = 0; t < 600; ++t) {
        const Vec3d c{u(rng), u(rng), u(rng)};
        const auto base = Index(s.points.size());
        for (int k = 0; k < 3; ++k) s.points.push_back(c + Vec3d{d(rng), d(rng), d(rng)});
        s.triangles.push_back({base, base + 1, base + 2});
    }
    // Some triangles sharing corners with others, so every case of the pair test runs.
    for (int t = 0; t < 200; ++t) {
        const Triangle& a = s.triangles[std::size_t(t)];
        const auto base = Index(s.points.size());
        s.points.push_back(s.points[std::size_t(a[0])] + Vec3d{d(rng), d(rng), d(rng)});
        s.triangles.push_back({a[0], t % 2 ? a[1] : base, base});
        if (t % 2 == 0)
            s.points.push_back(s.points[std::size_t(a[2])] + Vec3d{d(rng), d(rng), d(rng)});
        if (t % 2 == 0) s.triangles.back()[1] = base + 1;
    }
    std::vector<Index> brute;
    for (std::size_t i = 0; i < s.triangles.size(); ++i)
        for (std::size_t j = 0; j < s.triangles.size(); ++j)
            if (i != j && trianglesIntersect(s.points, s.triangles[i], s.triangles[j])) {
                brute.push_back(Index(i));
                break;
            }
    ASSERT_GT(brute.size(), 20u);
    EXPECT_EQ(findSelfIntersectingTriangles(s, 1), brute);
    EXPECT_EQ(findSelfIntersectingTriangles(s, 2), brute);
}

TEST(SurfaceIntersections, AgreesWithTetgenOnOverlappingShapes) {
    for (const SurfaceMesh& s :
         {merged(makeCubeSurface({0, 0, 0}, {1, 1, 1}),
                 makeCubeSurface({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5})),
          merged(makeIcosphere({0, 0, 0}, 1, 2), makeIcosphere({0.7, 0.3, 0.1}, 0.8, 2)),
          merged(makeTorus(2, 0.5, 24, 12), makeIcosphere({2, 0, 0}, 0.7, 2))}) {
        const std::vector<Index> mine = findSelfIntersectingTriangles(s);
        EXPECT_FALSE(mine.empty());
        EXPECT_EQ(mine, findSelfIntersections(s));
    }
    // A sphere inside a torus's tube intersects nothing.
    EXPECT_TRUE(findSelfIntersectingTriangles(
                    merged(makeTorus(2, 0.5, 24, 12), makeIcosphere({2, 0, 0}, 0.2, 2)))
                    .empty());
}

TEST(SurfaceIntersections, RealCadSurfacesAreClean) {
    TETCAST_REQUIRE_REAL_MESHES("fandisk.off", "cheese.off");
    for (const char* name : {"fandisk.off", "cheese.off"}) {
        const SurfaceMesh& s = test::realSurface(name);
        const SurfaceCheck c = checkSurface(s);
        EXPECT_TRUE(c.ok()) << name << ": " << c.message();
        EXPECT_TRUE(c.selfIntersectionsChecked);
    }
}

TEST(SurfaceRepair, RealSurfaceScrambledAndSouped) {
    TETCAST_REQUIRE_REAL_MESHES("elephant.off");
    const SurfaceMesh& original = test::realSurface("elephant.off");
    SurfaceMesh s = original;
    std::mt19937 rng(26);
    std::size_t flipped = 0;
    for (Triangle& t : s.triangles)
        if (rng() % 3 == 0) std::swap(t[1], t[2]), ++flipped;
    const RepairedSurface r = repairSurface(soup(s));
    EXPECT_EQ(r.report.mergedPoints, std::int64_t(3 * s.triangles.size() - s.points.size()));
    EXPECT_EQ(r.report.flippedTriangles, std::int64_t(flipped));
    EXPECT_EQ(r.report.componentsTurned, 0);
    const SurfaceCheck c = checkSurface(r.surface);
    EXPECT_TRUE(c.ok()) << c.message();
    EXPECT_NEAR(c.enclosedVolume, enclosedVolume(original), 1e-12 * enclosedVolume(original));
    // The same triangles, wound as in the file.
    ASSERT_EQ(r.surface.triangles.size(), original.triangles.size());
    for (std::size_t t = 0; t < original.triangles.size(); ++t) {
        const Triangle& a = original.triangles[std::size_t(r.triangleOrigin[t])];
        const Triangle& b = r.surface.triangles[t];
        const Vec3d na =
            cross(original.points[std::size_t(a[1])] - original.points[std::size_t(a[0])],
                  original.points[std::size_t(a[2])] - original.points[std::size_t(a[0])]);
        const Vec3d nb =
            cross(r.surface.points[std::size_t(b[1])] - r.surface.points[std::size_t(b[0])],
                  r.surface.points[std::size_t(b[2])] - r.surface.points[std::size_t(b[0])]);
        ASSERT_GT(dot(na, nb), 0) << "triangle " << t;
    }
}
