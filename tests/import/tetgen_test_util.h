#pragma once
// Helpers of the surface tests that run TetGen.
#include <algorithm>
#include <array>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <tetcast/import/surface_check.h>
#include <tetcast/tetgen/tetgen_bridge.h>

#include "surface_test_util.h"

namespace tetcast::test {

/// The triangles, each as its sorted vertex triple.
inline std::set<std::array<Index, 3>> sortedTriangles(const SurfaceMesh& s) {
    std::set<std::array<Index, 3>> out;
    for (Triangle t : s.triangles) {
        std::sort(t.begin(), t.end());
        out.insert(t);
    }
    return out;
}

/// Tetrahedralizes with the surface preserved and checks volume, orientation and boundary.
inline void expectFaithful(const SurfaceMesh& s, const TetgenOptions& options,
                           const std::string& what) {
    const TetMesh m = tetrahedralize(s, options);
    ASSERT_GT(m.numTets(), 0u) << what;
    EXPECT_EQ(nonPositiveTets(m), 0u) << what;
    const double enclosed = enclosedVolume(s);
    EXPECT_NEAR(totalVolume(m), enclosed, 0.01 * enclosed) << what;
    // With the surface preserved the input points come first, unchanged, and the boundary
    // is exactly the input triangles.
    ASSERT_GE(m.numPoints(), s.points.size()) << what;
    for (std::size_t i = 0; i < s.points.size(); ++i) ASSERT_EQ(m.points[i], s.points[i]) << what;
    if (options.preserveSurface) {
        EXPECT_EQ(boundaryFaces(m), sortedTriangles(s)) << what;
    }
}

}  // namespace tetcast::test
