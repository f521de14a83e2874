// The exact side predicate the traversal falls back on (lib/tetcast/render/detail/exact_side.h):
// agreement with high-precision evaluation, antisymmetry, and the symbolic perturbation's
// meaning (an exact zero takes the sign of the ray moved by eps along r, eps^2 along u).
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <boost/multiprecision/cpp_bin_float.hpp>

#include <tetcast/render/detail/exact_side.h>
#include <tetcast/render/detail/tet_walk.h>

namespace tetcast::walk {
namespace {

using Big = boost::multiprecision::cpp_bin_float_100;

struct BigVec {
    Big x, y, z;
};
BigVec big(const Vec3d& v) {
    return {Big(v.x), Big(v.y), Big(v.z)};
}
BigVec sub(const BigVec& a, const BigVec& b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
BigVec crossB(const BigVec& a, const BigVec& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Big dotB(const BigVec& a, const BigVec& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

// The side of the ray at (X, Y) against edge (A, B) in 100 digits, from the same double
// offsets A - O, B - O the predicate uses.
Big side(const View& V, const Vec3d& A, const Vec3d& B, const Big& X, const Big& Y) {
    const BigVec a = big(A - V.O), b = big(B - V.O), f = big(V.f), r = big(V.r), u = big(V.u);
    if (!V.ortho) {
        const BigVec D{f.x + X * r.x + Y * u.x, f.y + X * r.y + Y * u.y, f.z + X * r.z + Y * u.z};
        return dotB(D, crossB(a, b));
    }
    const BigVec p{X * r.x + Y * u.x, X * r.y + Y * u.y, X * r.z + Y * u.z};
    return dotB(f, crossB(sub(a, p), sub(b, p)));
}

View camera(bool ortho, const Vec3d& eye) {
    View V;
    V.ortho = ortho;
    V.O = eye;
    V.f = normalize(Vec3d{0.3, -0.2, 1.0});
    V.r = normalize(cross(V.f, Vec3d{0, 1, 0}));
    V.u = cross(V.r, V.f);
    return V;
}

TEST(ExactSide, AgreesWithHighPrecisionAndIsAntisymmetric) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> uni(-1, 1);
    for (bool ortho : {false, true}) {
        const View V = camera(ortho, {0.1, 0.2, -3});
        int checked = 0;
        for (int i = 0; i < 3000; ++i) {
            const Vec3d A{uni(rng), uni(rng), uni(rng)};
            // Half the edges nearly through the ray of (X, Y): the float side is noise there.
            const float X = float(0.4 * uni(rng)), Y = float(0.4 * uni(rng));
            Vec3d B{uni(rng), uni(rng), uni(rng)};
            if (i % 2) {
                const Vec3d D = V.f + V.r * double(X) + V.u * double(Y);
                const Vec3d onRay =
                    ortho ? V.O + V.r * double(X) + V.u * double(Y) + V.f * 2.0 : V.O + D * 2.5;
                B = onRay + (onRay - A) * 0.7 + Vec3d{1e-13 * uni(rng), 1e-13 * uni(rng), 0};
            }
            const int s = exactEdgeSign(V, A, B, X, Y);
            ASSERT_TRUE(s == 1 || s == -1);
            EXPECT_EQ(exactEdgeSign(V, B, A, X, Y), -s) << i;
            const Big h = side(V, A, B, Big(X), Big(Y));
            if (h != 0) {
                EXPECT_EQ(s, h > 0 ? 1 : -1) << "edge " << i << (ortho ? " ortho" : "");
                ++checked;
            }
        }
        EXPECT_GT(checked, 2900);
    }
}

TEST(ExactSide, ExactZerosTakeTheSignOfThePerturbedRay) {
    // Rays exactly through a vertex: a grid of dyadic coordinates makes the zeros exact.
    std::mt19937_64 rng(11);
    std::uniform_int_distribution<int> cell(-8, 8);
    for (bool ortho : {false, true}) {
        View V;
        V.ortho = ortho;
        V.O = {0, 0, 0};
        V.f = {0, 0, 1};
        V.r = {1, 0, 0};
        V.u = {0, 1, 0};
        int decided = 0;
        for (int i = 0; i < 500; ++i) {
            const float X = float(cell(rng)) / 8, Y = float(cell(rng)) / 8;
            const double z = 2 + cell(rng) / 4.0;
            const Vec3d A = ortho ? Vec3d{X, Y, z} : Vec3d{X * z, Y * z, z};
            const Vec3d B{cell(rng) / 4.0, cell(rng) / 4.0, 2 + cell(rng) / 4.0};
            ASSERT_EQ(side(V, A, B, Big(X), Big(Y)), 0) << i;  // the ray passes through A
            const Big eps("1e-30");
            const Big moved = side(V, A, B, Big(X) + eps, Big(Y) + eps * eps);
            if (moved == 0) continue;  // edge along the ray: the shifted-eye rule decides
            EXPECT_EQ(exactEdgeSign(V, A, B, X, Y), moved > 0 ? 1 : -1) << i;
            ++decided;
        }
        EXPECT_GT(decided, 450);
    }
}

// The VDFI's edge coefficients (View::computeVdfi, from the corners in the view frame) are the
// world edge functions (f, r, u) . (A x B) (perspective) or f . (A x B), (r, u) . (f x (B - A))
// (orthographic) within the slack the side filter assumes (View::sideSlack, as the renderer
// sets it) plus their float rounding: the filter's promise that a side beyond its bound has
// the exact side's sign rests on it. Both handednesses, far from the origin, and an edge
// through a perspective eye (its coefficients vanish; computeVdfi's perturbation stands in).
TEST(Vdfi, CoefficientsAreTheEdgeFunctionsWithinTheFilterSlack) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> uni(-1, 1);
    int checked = 0, degenerate = 0;
    for (bool ortho : {false, true})
        for (double far : {0.0, 1e4})
            for (bool mirrored : {true, false}) {
                View V = camera(ortho, {0.1 + far, 0.2, -3});
                if (!mirrored) V.u = -V.u;
                V.setFrame();
                std::vector<Vec3d> pts(200);
                for (Vec3d& p : pts) p = Vec3d{far + uni(rng), uni(rng), uni(rng)};
                pts[0] = V.O;  // edges through the eye
                double reach = 0;
                for (const Vec3d& p : pts) reach = std::max(reach, length(p - V.O));
                const double span = 1 + 2 * reach;
                const double slack = 16 * DBL_EPSILON * span * span;
                V.points = pts.data();
                const BigVec f = big(V.f), r = big(V.r), u = big(V.u);
                std::uniform_int_distribution<int> pick(0, int(pts.size()) - 1);
                for (int i = 0; i < 2000; ++i) {
                    int c[3] = {i % 50 == 0 ? 0 : pick(rng), pick(rng), pick(rng)};
                    std::sort(c, c + 3);
                    if (c[0] == c[1] || c[1] == c[2]) continue;
                    const Triangle tri{c[0], c[1], c[2]};
                    FaceVdfi F;
                    V.computeVdfi(7, tri, F);
                    ASSERT_EQ(F.face, 7);
                    static constexpr int kEdge[3][2] = {{0, 1}, {1, 2}, {0, 2}};
                    for (int k = 0; k < 3; ++k) {
                        const BigVec a = big(pts[tri[kEdge[k][0]]] - V.O);
                        const BigVec b = big(pts[tri[kEdge[k][1]]] - V.O);
                        const BigVec ab = crossB(a, b);
                        Big want[3];
                        if (!ortho) {
                            want[0] = dotB(f, ab), want[1] = dotB(r, ab), want[2] = dotB(u, ab);
                        } else {
                            const BigVec d = crossB(f, sub(b, a));
                            want[0] = dotB(f, ab), want[1] = dotB(r, d), want[2] = dotB(u, d);
                        }
                        if (want[0] == 0 && want[1] == 0 && want[2] == 0) {
                            // The perturbation: tiny, and not all zero.
                            EXPECT_TRUE(F.coef[0][k] != 0 || F.coef[1][k] != 0 ||
                                        F.coef[2][k] != 0);
                            ++degenerate;
                            continue;
                        }
                        for (int q = 0; q < 3; ++q) {
                            const Big err = abs(Big(F.coef[q][k]) - want[q]);
                            const Big bound = abs(want[q]) * Big(0x1p-24) + Big(slack) * 1.0001;
                            EXPECT_LE(err, bound) << "edge " << k << " coefficient " << q
                                                  << (ortho ? " ortho" : "") << " far " << far;
                            ++checked;
                        }
                    }
                    for (int k = 0; k < 3; ++k) EXPECT_EQ(F.z[k], dot(pts[tri[k]] - V.O, V.f));
                }
            }
    EXPECT_GT(checked, 40000);
    EXPECT_GT(degenerate, 10);
}

}  // namespace
}  // namespace tetcast::walk
