// Tests of the transfer function, the per-segment closed forms, the Psi table and every
// integrator kind against quadrature references (docs/numerics.md sections 1 and 3, H8/H9/H13).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <boost/math/quadrature/gauss_kronrod.hpp>

#include <tetcast/core/error.h>
#include <tetcast/render/detail/preintegration_table.h>
#include <tetcast/render/detail/segment_weights.h>
#include <tetcast/render/integrator.h>
#include <tetcast/render/isa.h>
#include <tetcast/render/transfer_function.h>

#include <support/isa_levels.h>
#include <support/transfer_functions.h>

using namespace tetcast;
using namespace tetcast::test;

namespace {

using Real = long double;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

/// Integral of f on [0, end] by long double adaptive Gauss-Kronrod.
template <typename F>
Real quad(F f, Real end) {
    return boost::math::quadrature::gauss_kronrod<Real, 61>::integrate(f, Real(0), end, 12,
                                                                       Real(1e-16));
}

/// Where the optical depth u (a + (b-a) u/2) reaches 100 (1 if it never does).
Real depthEnd(Real a, Real b) {
    auto tau = [&](Real u) { return u * (a + (b - a) * u / 2); };
    if (tau(1) <= 100) return 1;
    Real lo = 0, hi = 1;
    for (int i = 0; i < 200; ++i) {
        const Real mid = (lo + hi) / 2;
        (tau(mid) > 100 ? hi : lo) = mid;
    }
    return hi;
}

struct RefWeights {
    Real psi, front, back;
};

/// Psi and the weights in long double, straight from their defining integrals.
RefWeights refWeights(Real a, Real b) {
    const Real end = depthEnd(a, b);
    auto t = [&](Real u) { return std::exp(-u * (a + (b - a) * u / 2)); };
    RefWeights r;
    r.psi = quad(t, end);
    r.front = quad([&](Real u) { return (1 - u) * (a + (b - a) * u) * t(u); }, end);
    r.back = quad([&](Real u) { return u * (a + (b - a) * u) * t(u); }, end);
    return r;
}

double relErr(double x, Real ref) {
    const Real d = std::fabs(Real(x) - ref);
    return ref == 0 ? double(d) : double(d / std::fabs(ref));
}

/// Independent reference of one segment (test-local code): breakpoints from a sorted list,
/// TF evaluated with operator(), long double quadrature per channel.
RayAccumulator independentSegment(const TransferFunction& tf, double vf, double vb, double len,
                                  RayAccumulator acc) {
    std::vector<Real> us = {0, 1};
    if (vf != vb) {
        for (double v : tf.values()) {
            const Real u = (Real(v) - vf) / (Real(vb) - vf);
            if (u > 0 && u < 1) us.push_back(u);
        }
    }
    std::sort(us.begin(), us.end());
    Real r = acc.r, g = acc.g, b = acc.b, tr = acc.transmittance;
    for (std::size_t i = 0; i + 1 < us.size(); ++i) {
        const Real l = (us[i + 1] - us[i]) * len;
        const double s0 = double(vf + us[i] * (Real(vb) - vf));
        const double s1 = double(vf + us[i + 1] * (Real(vb) - vf));
        // Piece ends at a control point take its exact sample.
        const TfSample f = i == 0 ? tf(vf) : tf(s0);
        const TfSample k = i + 2 == us.size() ? tf(vb) : tf(s1);
        const Real a = f.sigma * l, bb = k.sigma * l;
        const Real end = depthEnd(a, bb);
        auto ch = [&](Real cf, Real cb) {
            return quad(
                [&](Real u) {
                    return (cf + (cb - cf) * u) * (a + (bb - a) * u) *
                           std::exp(-u * (a + (bb - a) * u / 2));
                },
                end);
        };
        r += tr * ch(f.r, k.r);
        g += tr * ch(f.g, k.g);
        b += tr * ch(f.b, k.b);
        tr *= std::exp(-(a + bb) / 2);
    }
    return {double(r), double(g), double(b), double(tr)};
}

double maxDiff(const RayAccumulator& x, const RayAccumulator& y) {
    return std::max({std::fabs(x.r - y.r), std::fabs(x.g - y.g), std::fabs(x.b - y.b),
                     std::fabs(x.transmittance - y.transmittance)});
}

RayAccumulator run(const SegmentIntegrator& in, double vf, double vb, double len) {
    RayAccumulator acc;
    in.integrate(vf, vb, len, acc);
    return acc;
}

IntegratorSpec spec(const char* text) {
    return IntegratorSpec::parse(text);
}

}  // namespace

// ---------------------------------------------------------------- transfer function

TEST(TransferFunction, RejectsBadControlPoints) {
    auto expectError = [](const std::vector<double>& v, const std::vector<TfSample>& s,
                          const std::string& needle) {
        try {
            TransferFunction tf(v, s);
            ADD_FAILURE() << "no error for " << needle;
        } catch (const ValueError& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    };
    const TfSample ok{0.5, 0.5, 0.5, 1};
    expectError({}, {}, "no control points");
    expectError({0, 1}, {ok}, "2 values but 1 samples");
    expectError({0, 1, 1}, {ok, ok, ok}, "control point 2: value 1 is not greater");
    expectError({0, 2, 1}, {ok, ok, ok}, "control point 2");
    expectError({0, 1}, {ok, {0.1, -0.2, 0, 1}}, "control point 1: green is negative");
    expectError({0, 1}, {{0, 0, 0, -1}, ok}, "control point 0: sigma is negative");
    expectError({0, kNan}, {ok, ok}, "control point 1: value is not finite");
    expectError({0, 1}, {ok, {0, 0, 0, kInf}}, "control point 1: sigma is not finite");
    expectError({0, 1}, {{kNan, 0, 0, 0}, ok}, "control point 0: red is not finite");
    EXPECT_NO_THROW(TransferFunction({3.0}, {ok}));
}

TEST(TransferFunction, EvaluatesWithClamping) {
    const TransferFunction tf = tfFromRows({{0, 0, 0, 0, 0}, {1, 1, 2, 3, 4}, {3, 1, 0, 1, 0}});
    EXPECT_DOUBLE_EQ(tf(-5).sigma, 0);
    EXPECT_DOUBLE_EQ(tf(0.25).g, 0.5);
    EXPECT_DOUBLE_EQ(tf(1).b, 3);
    EXPECT_DOUBLE_EQ(tf(2).sigma, 2);
    EXPECT_DOUBLE_EQ(tf(2).r, 1);
    EXPECT_DOUBLE_EQ(tf(100).b, 1);
    EXPECT_DOUBLE_EQ(tf.maxSigma(), 4);
    EXPECT_DOUBLE_EQ(tf.maxColour(), 3);
    EXPECT_EQ(tf.upperIndex(kNan), 0u);
    const TransferFunction one = tfFromRows({{0.5, 0.2, 0.3, 0.4, 7}});
    EXPECT_DOUBLE_EQ(one(-1e300).sigma, 7);
    EXPECT_DOUBLE_EQ(one(1e300).g, 0.3);
}

TEST(TransferFunction, IntervalSampleIsTheLerpBitForBit) {
    // evalInterval keeps per-interval slopes and evaluates the channels in one register: the
    // bits must be those of the textbook lerp between the interval's two control points.
    const TransferFunction tf = tfFromRows({{-1, 0.3, 1.0, 0.2, 0},
                                            {-0.2, 0.0, 0.7, 1e-300, 5},
                                            {0.3, 1e300, 0.1, 0.0, 1e-12},
                                            {0.3 + 1e-12, 0.25, 0.5, 0.75, 2},
                                            {4, 1.0, 0.0, 0.0, 0.5}});
    const std::vector<double>& x = tf.values();
    const std::vector<TfSample>& c = tf.samples();
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> uni(-2, 5);
    for (int i = 0; i < 20000; ++i) {
        const double v = i % 10 == 0 ? x[std::size_t(rng() % x.size())] : uni(rng);
        const std::size_t j = tf.upperIndex(v);
        TfSample want;
        if (j == 0 || j >= x.size()) {
            want = c[j == 0 ? 0 : x.size() - 1];
        } else {
            double t = (v - x[j - 1]) * (1.0 / (x[j] - x[j - 1]));
            t = t > 0 ? (t < 1 ? t : 1) : 0;
            const TfSample &s0 = c[j - 1], &s1 = c[j];
            want = {s0.r + t * (s1.r - s0.r), s0.g + t * (s1.g - s0.g), s0.b + t * (s1.b - s0.b),
                    std::max(0.0, s0.sigma + t * (s1.sigma - s0.sigma))};
        }
        const TfSample got = tf.evalInterval(j, v);
        ASSERT_EQ(0, std::memcmp(&want, &got, sizeof want)) << "v = " << v;
    }
}

TEST(TransferFunction, FastLookupMatchesUpperBound) {
    for (int seed = 0; seed < 40; ++seed) {
        std::mt19937_64 rng(seed);
        std::uniform_real_distribution<double> uni(0, 1);
        const int n = 1 + int(rng() % 50);
        std::vector<double> v;
        double x = uni(rng) * 10 - 5;
        for (int i = 0; i < n; ++i) {
            v.push_back(x);
            // Mix of wide gaps and clusters (spikes), some a few ulps apart.
            const int kind = int(rng() % 3);
            x = kind == 0   ? x + uni(rng)
                : kind == 1 ? x + 1e-6 * uni(rng) + 1e-12
                            : std::nextafter(std::nextafter(x, 1e9), 1e9);
        }
        const TransferFunction tf(v, std::vector<TfSample>(n, TfSample{1, 1, 1, 1}));
        std::vector<double> queries;
        for (double c : v) {
            queries.insert(queries.end(), {c, std::nextafter(c, -1e9), std::nextafter(c, 1e9)});
        }
        for (int i = 0; i < 2000; ++i)
            queries.push_back(v.front() - 1 + uni(rng) * (x - v.front() + 2));
        for (double q : queries) {
            const auto expect = std::size_t(std::upper_bound(v.begin(), v.end(), q) - v.begin());
            ASSERT_EQ(tf.upperIndex(q), expect) << "seed " << seed << " q " << q;
        }
    }
}

// ---------------------------------------------------------------- closed forms

TEST(SegmentWeights, MatchLongDoubleQuadrature) {
    // Including both sides of the tiers (the series to mean depth 0.02, Gauss-Legendre with 6
    // nodes to 0.1 and 8 to 1).
    const std::vector<double> depths = {0,   1e-12, 1e-8, 1e-6, 1e-4, 1e-3, 1e-2, 0.0201, 0.05,
                                        0.1, 0.101, 0.3,  0.5,  0.99, 1,    1.01, 1.5,    2,
                                        5,   10,    30,   100,  1e3,  1e4,  1e5,  1e6};
    std::vector<std::pair<double, double>> pairs;
    for (double a : depths) {
        for (double b : depths) pairs.push_back({a, b});
        pairs.push_back({a, a * (1 + 1e-10)});  // b - a tiny: the closed form's hard case
        pairs.push_back({a * (1 + 1e-10), a});
        pairs.push_back({a, a * (1 + 1e-3)});
    }
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> ex(-9, 4);
    for (int i = 0; i < 300; ++i) pairs.push_back({std::pow(10, ex(rng)), std::pow(10, ex(rng))});
    double worstPsi = 0, worstFront = 0, worstBack = 0, worstZeta = 0;
    for (auto [a, b] : pairs) {
        const RefWeights r = refWeights(a, b);
        const SegmentWeights w = segmentWeights(a, b);
        const Real zeta = std::exp(-(Real(a) + b) / 2);
        worstPsi = std::max(worstPsi, relErr(meanTransmittance(a, b), r.psi));
        worstFront = std::max(worstFront, relErr(w.front, r.front));
        worstBack = std::max(worstBack, relErr(w.back, r.back));
        // Below the double range the transmittance is 0: compare absolutely there.
        if (zeta > 1e-300 && a + b < 2) {
            worstZeta = std::max(worstZeta, relErr(w.transmittance, zeta));
        }
        // exp amplifies the rounding of its argument (a+b)/2: eps * (a+b)/2 relative; for
        // depth <= 1 zeta is 1 - (front + back), good to ~1e-15 relative.
        const Real tol = 1e-300 + 2e-15 * (1 + (Real(a) + b) / 2) * zeta;
        ASSERT_LE(std::fabs(w.transmittance - zeta), tol) << a << " " << b;
        ASSERT_LE(relErr(w.front, r.front), 1e-13) << a << " " << b;
        ASSERT_LE(relErr(w.back, r.back), 1e-13) << a << " " << b;
        ASSERT_LE(relErr(meanTransmittance(a, b), r.psi), 1e-13) << a << " " << b;
    }
    EXPECT_LE(worstZeta, 2e-15);
    std::printf("segmentWeights worst relative error: psi %.2e front %.2e back %.2e zeta %.2e\n",
                worstPsi, worstFront, worstBack, worstZeta);
}

namespace {
// The Gauss-Legendre tiers one node at a time in doubles, in node order: what the vector lanes
// must reproduce.
template <int N, typename ExpFn>
SegmentWeights scalarGl(const detail::GlRule<N>& g, double a, double b, ExpFn expFn) {
    const double d = b - a, halfD = 0.5 * d;
    double sf = 0, sk = 0;
    for (int i = 0; i < N; ++i) {
        const double x = g.x[std::size_t(i)];
        const double p = (a + d * x) * expFn((a + halfD * x) * x);
        sf += g.front[std::size_t(i)] * p;
        sk += g.back[std::size_t(i)] * p;
    }
    SegmentWeights w;
    w.front = sf;
    w.back = sk;
    w.transmittance = 1 - (sf + sk);
    return w;
}
}  // namespace

TEST(SegmentWeights, VectorTiersAreTheScalarFormulaBitForBit) {
    // The nodes go four to an AVX2 register where there is one; each lane must do the scalar
    // operations in their order, so a build's images do not depend on its SIMD width. Pieces of
    // mean depth <= 0.02 take the series (no nodes), the others Gauss-Legendre by max depth.
    std::mt19937_64 rng(17);
    int checked[3] = {0, 0, 0};
    for (int i = 0; i < 30000; ++i) {
        const double top = i % 3 == 0 ? 0.04 : i % 3 == 1 ? 0.1 : 1.0;
        std::uniform_real_distribution<double> depth(0, top);
        const double a = depth(rng), b = i % 7 == 0 ? a : depth(rng);
        const double D = std::max(a, b);
        SegmentWeights want;
        if (a + b <= 2 * detail::kSeriesDepth) {
            detail::SeriesWeights{}(a, b, want.front, want.back, want.transmittance);
            ++checked[0];
        } else if (D <= 0.1) {
            want = scalarGl(detail::kGl6, a, b, detail::ExpSmall9{});
            ++checked[1];
        } else {
            want = scalarGl(detail::kGl8, a, b, detail::ExpUnit{});
            ++checked[2];
        }
        const SegmentWeights got = segmentWeights(a, b);
        ASSERT_EQ(0, std::memcmp(&want, &got, sizeof want)) << "a " << a << " b " << b;
    }
    for (int n : checked) EXPECT_GT(n, 5000);
}

namespace {
// Depth pairs (a, b) of the series tier, a + b <= 2 kSeriesDepth: b = 0, a = 0, a = b, b - a
// tiny, s at its bound and far below it, then n seeded random ones (half of them log-uniform).
std::vector<std::pair<double, double>> seriesPairs(int n, unsigned seed) {
    const double top = 2 * detail::kSeriesDepth;
    std::vector<std::pair<double, double>> pairs = {
        {0, 0}, {0, top}, {top, 0}, {top / 2, top / 2}, {1e-300, 0}, {0, 1e-12}, {0, 1e-30}};
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0, 1), ex(-12, 0);
    for (int i = 0; i < n; ++i) {
        const double sum = i % 2 ? top * unit(rng) : top * std::pow(10, ex(rng));
        const double share = i % 5 == 0 ? 0.5 : i % 5 == 1 ? 0.5 * (1 + 1e-9) : unit(rng);
        pairs.push_back({sum * share, sum * (1 - share)});
    }
    return pairs;
}
}  // namespace

TEST(SegmentWeights, SeriesMatchesLongDoubleQuadrature) {
    // The lanes integrator's series tier (mean depth s <= kSeriesDepth), scalar and in AVX2
    // lanes (the same arithmetic): front, back and transmittance against the defining
    // integrals, on seriesPairs.
    const std::vector<std::pair<double, double>> pairs = seriesPairs(400, 23);
    double worst[3] = {0, 0, 0};
    for (auto [a, b] : pairs) {
        const RefWeights r = refWeights(a, b);
        const Real zeta = std::exp(-(Real(a) + b) / 2);
        double f, k, z;
        detail::SeriesWeights{}(a, b, f, k, z);
        const double err[3] = {relErr(f, r.front), relErr(k, r.back), relErr(z, zeta)};
        for (int j = 0; j < 3; ++j) {
            worst[j] = std::max(worst[j], err[j]);
            ASSERT_LE(err[j], 4e-15) << "a " << a << " b " << b << " weight " << j;
        }
        // Energy: what is emitted and what passes add up to 1 within rounding.
        EXPECT_LE(std::fabs((f + k) + z - 1), 2.3e-16) << a << " " << b;
#if defined(__AVX2__)
        detail::Lanes4 lf(0.0), lk(0.0), lz(0.0);
        detail::SeriesWeights{}(detail::Lanes4(a), detail::Lanes4(b), lf, lk, lz);
        alignas(32) double v[3][4];
        lf.store(v[0]), lk.store(v[1]), lz.store(v[2]);
        EXPECT_EQ(v[0][2], f);
        EXPECT_EQ(v[1][2], k);
        EXPECT_EQ(v[2][2], z);
#endif
    }
    std::printf("series worst relative error: front %.2e back %.2e zeta %.2e\n", worst[0], worst[1],
                worst[2]);
}

#if defined(__AVX2__)
TEST(SegmentWeights, LaneSeriesMatchesLongDoubleQuadrature) {
    // The lanes walk's series (detail::LaneSeriesWeights, its terms of degree 3 and up in float)
    // on the same pairs as SeriesMatchesLongDoubleQuadrature, eight lanes at a time: front and
    // back within 1e-10 relative, and 1 - zeta (front + back: what a segment takes from the
    // light) within 1e-10 relative, so transmittance errs by less than 1e-10 of the segment's
    // depth.
    std::vector<std::pair<double, double>> pairs = seriesPairs(4000, 29);
    while (pairs.size() % 8) pairs.push_back({0, 0});
    double worst[3] = {0, 0, 0};
    for (std::size_t i = 0; i < pairs.size(); i += 8) {
        alignas(32) double a[8], b[8], out[3][8];
        for (int k = 0; k < 8; ++k) a[k] = pairs[i + k].first, b[k] = pairs[i + k].second;
        const detail::Lanes4 la[2] = {detail::Lanes4::load(a), detail::Lanes4::load(a + 4)};
        const detail::Lanes4 lb[2] = {detail::Lanes4::load(b), detail::Lanes4::load(b + 4)};
        detail::Lanes4 lf[2], lk[2], lz[2];
        detail::LaneSeriesWeights{}(la, lb, lf, lk, lz);
        for (int p = 0; p < 2; ++p)
            lf[p].store(out[0] + 4 * p), lk[p].store(out[1] + 4 * p), lz[p].store(out[2] + 4 * p);
        for (int k = 0; k < 8; ++k) {
            const RefWeights r = refWeights(a[k], b[k]);
            const Real taken = -std::expm1(-(Real(a[k]) + b[k]) / 2);
            const double err[3] = {relErr(out[0][k], r.front), relErr(out[1][k], r.back),
                                   relErr(out[0][k] + out[1][k], taken)};
            for (int j = 0; j < 3; ++j) {
                worst[j] = std::max(worst[j], err[j]);
                ASSERT_LE(err[j], 1e-10) << "a " << a[k] << " b " << b[k] << " weight " << j;
            }
            EXPECT_LE(std::fabs((out[0][k] + out[1][k]) + out[2][k] - 1), 2.3e-16);
        }
    }
    std::printf("lane series worst relative error: front %.2e back %.2e 1 - zeta %.2e\n", worst[0],
                worst[1], worst[2]);
}
#endif

TEST(SegmentWeights, ClosedFormAccurateWhereUsed) {
    // The erfcx / Dawson branch (max depth > 1), including b ~ a and extreme ratios.
    for (double a : {0.0, 0.3, 1.0, 1.2, 3.0, 50.0, 1e3, 1e6}) {
        for (double b : {0.0, 0.7, 1.0, 1.1, 2.5, 60.0, 1e4, 1e6, a * (1 + 1e-12)}) {
            if (std::max(a, b) <= 1) continue;
            const RefWeights r = refWeights(a, b);
            EXPECT_LE(relErr(meanTransmittanceClosedForm(a, b), r.psi), 1e-13) << a << " " << b;
        }
    }
    // b == a exactly: -expm1(-a)/a, and Psi(0,0) = 1.
    EXPECT_DOUBLE_EQ(meanTransmittanceClosedForm(2, 2), -std::expm1(-2.0) / 2);
    EXPECT_EQ(meanTransmittanceClosedForm(0, 0), 1.0);
}

TEST(SegmentWeights, ExtremeAndInvalidDepths) {
    for (double a : {0.0, 1e-300, 1e6, 1e200, 1e308, kInf, kNan, -1.0}) {
        for (double b : {0.0, 1e-300, 1e6, 1e200, 1e308, kInf, kNan, -1.0}) {
            const SegmentWeights w = segmentWeights(a, b);
            ASSERT_TRUE(std::isfinite(w.front) && std::isfinite(w.back)) << a << " " << b;
            ASSERT_GE(w.front, 0);
            ASSERT_GE(w.back, 0);
            ASSERT_LE(w.front + w.back, 1 + 1e-15);
            ASSERT_GE(w.transmittance, 0);
            ASSERT_LE(w.transmittance, 1);
        }
    }
    // Opaque at the front: all light is the front colour.
    const SegmentWeights w = segmentWeights(1e6, 1e6);
    EXPECT_NEAR(w.front, 1, 2e-6);
    EXPECT_EQ(w.transmittance, 0);
}

// ---------------------------------------------------------------- Psi table

TEST(PreintegrationTable, BilinearErrorBound) {
    const auto table = PreintegrationTable::shared(512);
    EXPECT_EQ(table->memoryBytes(), 512u * 512u * 4u);
    EXPECT_EQ(PreintegrationTable::shared(512).get(), table.get());  // shared, built once
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> ex(-4, 6);
    double worst = 0;
    for (int i = 0; i < 20000; ++i) {
        const double a = std::pow(10, ex(rng)), b = std::pow(10, ex(rng));
        worst = std::max(worst, std::fabs(table->psi(a, b) - meanTransmittance(a, b)));
    }
    std::printf("Psi table 512 bilinear: max abs error %.2e\n", worst);
    // Measured 2.3e-4, at (a, b) ~ (760, 1e6): near the corner gamma = (1, 1) Psi depends on
    // a / sqrt(b), which no separable depth map makes smooth. Elsewhere ~1e-6.
    EXPECT_LE(worst, 6e-4);
    for (double x : {0.0, 1e-9, 0.5, 3.0, 1e6}) {
        EXPECT_NEAR(PreintegrationTable::depthOf(PreintegrationTable::gammaOf(x)), x, 1e-9 * x);
    }
    EXPECT_EQ(table->psi(kInf, 0), 0);
    EXPECT_EQ(table->psi(kNan, 0), 1);
    EXPECT_THROW(PreintegrationTable(1), ValueError);
    EXPECT_THROW(PreintegrationTable(5000), ValueError);
}

// ---------------------------------------------------------------- spec

TEST(IntegratorSpec, ParseAndPrint) {
    for (const char* text : {"exact", "constant", "preintegrated", "preintegrated:1024",
                             "sampled:1", "sampled:32", "reference"}) {
        EXPECT_EQ(IntegratorSpec::parse(text).toString(), text);
    }
    EXPECT_EQ(IntegratorSpec::parse("sampled").samples, 8);
    EXPECT_EQ(IntegratorSpec::parse("sampled:17").samples, 17);
    EXPECT_EQ(IntegratorSpec::parse("preintegrated:256").tableSize, 256);
    for (const char* bad : {"", "Exact", "exact:2", "sampled:", "sampled:0", "sampled:-3",
                            "sampled:3x", "sampled:99999999", "preintegrated:1", "linear"}) {
        try {
            IntegratorSpec::parse(bad);
            ADD_FAILURE() << "accepted \"" << bad << "\"";
        } catch (const ValueError& e) {
            EXPECT_NE(std::string(e.what()).find(std::string("\"") + bad + "\""), std::string::npos)
                << e.what();
        }
    }
    const TransferFunction empty;
    EXPECT_THROW(SegmentIntegrator(empty, IntegratorSpec()), ValueError);
    IntegratorSpec s;
    s.kind = IntegratorKind::Sampled;
    s.samples = 0;
    EXPECT_THROW(SegmentIntegrator(smoothTf(1), s), ValueError);
}

// ---------------------------------------------------------------- integrators

TEST(Integrator, ReferenceMatchesIndependentQuadrature) {
    for (int which = 0; which < 3; ++which) {
        const TransferFunction tf = which == 0   ? smoothTf(3)
                                    : which == 1 ? isolatedSpikeTf(300)
                                                 : jumpTf(5);
        const SegmentIntegrator ref(tf, spec("reference"));
        std::mt19937_64 rng(11 + which);
        std::uniform_real_distribution<double> uni(-0.1, 1.1), ex(-3, 1);
        for (int i = 0; i < 150; ++i) {
            const double vf = uni(rng), vb = uni(rng), len = std::pow(10, ex(rng));
            const RayAccumulator a = run(ref, vf, vb, len);
            const RayAccumulator b = independentSegment(tf, vf, vb, len, RayAccumulator());
            ASSERT_LE(maxDiff(a, b), 1e-12) << which << " " << vf << " " << vb << " " << len;
        }
    }
}

namespace {

/// Max abs error of one kind against the reference over random segments (fresh accumulator):
/// `spread` is the largest change of the value along a segment (0.05: as along a ray through
/// a fine mesh; 1.2: anything across the TF range).
double kindError(const TransferFunction& tf, const char* kind, int seed, int count, double spread) {
    const SegmentIntegrator ref(tf, spec("reference"));
    const SegmentIntegrator in(tf, spec(kind));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uni(-0.1, 1.1), sym(-0.5, 0.5), ex(-3, 0.5);
    double worst = 0;
    for (int i = 0; i < count; ++i) {
        const double vf = uni(rng);
        const double vb = vf + spread * sym(rng);
        const double len = std::pow(10, ex(rng));
        worst = std::max(worst, maxDiff(run(in, vf, vb, len), run(ref, vf, vb, len)));
    }
    return worst;
}

}  // namespace

TEST(Integrator, EveryKindAgainstReference) {
    struct Bound {
        const char* kind;
        double smoothShort, smoothLong, spike, step;
    };
    // Measured worst cases over these seeds (printed below), times ~3 for margin. Constant and
    // sampled miss the spike entirely on some segments (an O(1) error, bounded by max c = 1).
    const Bound bounds[] = {
        {"exact", 1e-10, 1e-10, 1e-10, 1e-10},           {"preintegrated", 5e-7, 5e-6, 3e-6, 1e-10},
        {"preintegrated:1024", 1e-7, 1e-6, 1e-6, 1e-10}, {"sampled:16", 1e-3, 2e-2, 1.0, 0.1},
        {"sampled:64", 6e-5, 1.5e-3, 1.0, 7e-2},         {"constant", 8e-2, 1.0, 1.0, 1.0},
    };
    for (const Bound& bound : bounds) {
        const double smoothShort = kindError(smoothTf(3), bound.kind, 21, 300, 0.05);
        const double smoothLong = kindError(smoothTf(3), bound.kind, 24, 300, 1.2);
        const double spike = kindError(isolatedSpikeTf(300), bound.kind, 22, 300, 1.2);
        const double step = kindError(jumpTf(5), bound.kind, 23, 300, 1.2);
        std::printf(
            "%-20s max abs error vs reference: smooth short %.2e long %.2e, spike %.2e, "
            "step %.2e\n",
            bound.kind, smoothShort, smoothLong, spike, step);
        EXPECT_LE(smoothShort, bound.smoothShort) << bound.kind;
        EXPECT_LE(smoothLong, bound.smoothLong) << bound.kind;
        EXPECT_LE(spike, bound.spike) << bound.kind;
        EXPECT_LE(step, bound.step) << bound.kind;
    }
}

TEST(Integrator, ExactSplitsAreConsistent) {
    // Cutting a segment anywhere and integrating both parts must give the same result.
    const TransferFunction tf = smoothTf(20);
    const SegmentIntegrator in(tf, spec("exact"));
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> uni(-0.2, 1.2), u01(0, 1);
    for (int i = 0; i < 2000; ++i) {
        const double vf = uni(rng), vb = uni(rng), len = u01(rng), u = u01(rng);
        const RayAccumulator whole = run(in, vf, vb, len);
        RayAccumulator parts;
        in.integrate(vf, vf + u * (vb - vf), u * len, parts);
        in.integrate(vf + u * (vb - vf), vb, (1 - u) * len, parts);
        ASSERT_LE(maxDiff(whole, parts), 1e-13) << vf << " " << vb << " " << len << " " << u;
    }
}

TEST(Integrator, CursorGivesTheSameBits) {
    // A ray's chain of segments, each starting where the last ended: the cursor must change
    // nothing. Values land on control points exactly, repeat (constant segments), run up and
    // down across several intervals, and leave the range; a segment now and then starts
    // elsewhere (the walk clips a segment at the eye) or has no length.
    for (const TransferFunction& tf : {smoothTf(3), isolatedSpikeTf(40), jumpTf(5)}) {
        for (const char* kind : {"exact", "preintegrated"}) {
            const SegmentIntegrator in(tf, spec(kind));
            const std::vector<double>& cps = tf.values();
            std::mt19937_64 rng(11);
            std::uniform_real_distribution<double> uni(-0.3, 1.3), u01(0, 1);
            RayAccumulator plain, cursored;
            TfCursor cursor;
            double v = 0.5;
            for (int i = 0; i < 20000; ++i) {
                const double r = u01(rng);
                double next = r < 0.2   ? cps[std::size_t(rng() % cps.size())]
                              : r < 0.3 ? v
                                        : uni(rng);
                double start = v;
                if (r > 0.97) start = uni(rng);
                const double len = r > 0.95 && r < 0.96 ? 0.0 : 0.02 * u01(rng);
                in.integrate(start, next, len, plain);
                in.integrate(start, next, len, cursored, cursor);
                ASSERT_EQ(0, std::memcmp(&plain, &cursored, sizeof plain))
                    << kind << " segment " << i << ": " << start << " -> " << next;
                v = next;
                if (plain.transmittance < 1e-3) plain = cursored = RayAccumulator{};
            }
        }
    }
}

// Random segment chains of rays stepped in rounds: a ray's next segment starts where its last
// ended (mostly), and its values land on control points, repeat, leave the range, jump, or are
// NaN; some lengths are 0, and the depths span every Gauss-Legendre tier and the closed form.
class SegmentChains {
  public:
    SegmentChains(const TransferFunction& tf, std::uint64_t seed) : mCps(tf.values()), mRng(seed) {}
    // The next segment of the chain now at v (v moves on), or false: not stepped this round.
    bool step(double& v, double& start, double& next, double& len) {
        const double r = mU01(mRng);
        if (r < 0.3) return false;
        next = r < 0.4    ? mCps[std::size_t(mRng() % mCps.size())]
               : r < 0.5  ? v
               : r < 0.51 ? kNan
                          : mUni(mRng);
        start = r > 0.98 ? mUni(mRng) : v;
        len = r > 0.96 && r < 0.97 ? 0.0 : std::pow(10.0, mDecades(mRng));
        v = std::isnan(next) ? 0.5 : next;
        return true;
    }

  private:
    const std::vector<double>& mCps;
    std::mt19937_64 mRng;
    std::uniform_real_distribution<double> mUni{-0.3, 1.3}, mU01{0, 1}, mDecades{-4, 2};
};

// The matrix of the batch and lanes tests: every level this CPU has, three transfer functions,
// the exact, preintegrated and constant kinds, each with fresh chains seeded `seed`:
// f(level, kind, integrator, chains), the level restored at the end. Stops at a fatal failure.
template <class F>
void forEachLevelTfAndKind(std::uint64_t seed, F&& f) {
    RestoreIsa restore;
    for (IsaLevel level : supportedLevels())
        for (const TransferFunction& tf : {smoothTf(3), isolatedSpikeTf(40), jumpTf(5)})
            for (const char* kind : {"exact", "preintegrated", "constant"}) {
                const SegmentIntegrator in(tf, spec(kind));
                SegmentChains chains(tf, seed);
                f(level, kind, in, chains);
                if (::testing::Test::HasFatalFailure()) return;
            }
}

TEST(Integrator, BatchGivesTheSameBits) {
    // Rays of a group: each round a random subset of seven rays takes one segment of its
    // chain (seven, so the last lanes of a batch are often empty), integrated in one batch;
    // the same segments one by one, with and without a cursor, must give the same bits
    // (SegmentChains: every tier, control points, NaN, zero lengths). On every level this CPU
    // has (the batch kernel is each level's).
    constexpr int kRays = 7;
    forEachLevelTfAndKind(23, [&](IsaLevel level, const char* kind, const SegmentIntegrator& in,
                                  SegmentChains& chains) {
        RayAccumulator single[kRays], batched[kRays], plain[kRays];
        TfCursor singleCursor[kRays], batchCursor[kRays];
        double v[kRays];
        std::fill(v, v + kRays, 0.5);
        for (int round = 0; round < 6000; ++round) {
            std::vector<SegmentJob> jobs;
            for (int ray = 0; ray < kRays; ++ray) {
                double start, next, len;
                if (!chains.step(v[ray], start, next, len)) continue;
                in.integrate(start, next, len, single[ray], singleCursor[ray]);
                in.integrate(start, next, len, plain[ray]);
                jobs.push_back({start, next, len, &batched[ray], &batchCursor[ray]});
            }
            forceIsa(level);
            in.integrateBatch(jobs.data(), jobs.size());
            for (int ray = 0; ray < kRays; ++ray) {
                ASSERT_EQ(0, std::memcmp(&single[ray], &batched[ray], sizeof single[ray]))
                    << isaName(level) << " " << kind << " round " << round << " ray " << ray;
                ASSERT_EQ(0, std::memcmp(&plain[ray], &batched[ray], sizeof plain[ray]))
                    << isaName(level) << " " << kind << " round " << round << " ray " << ray;
                if (batched[ray].transmittance < 1e-3)
                    single[ray] = batched[ray] = plain[ray] = RayAccumulator{};
            }
        }
    });
}

// Relative distance of two accumulators, channel by channel (0 where both are 0).
double relativeGap(const RayAccumulator& x, const RayAccumulator& y) {
    auto gap = [](double a, double b) {
        const double m = std::max(std::fabs(a), std::fabs(b));
        return m > 0 ? std::fabs(a - b) / m : 0.0;
    };
    return std::max(
        {gap(x.r, y.r), gap(x.g, y.g), gap(x.b, y.b), gap(x.transmittance, y.transmittance)});
}

TEST(Integrator, LanesAgreeWithIntegrate) {
    // The lanes walk's integrator: two groups of eight lanes, each round a random subset takes
    // one segment of its chain (the same chains as BatchGivesTheSameBits), against integrate
    // segment by segment. The cursor must be the same bits (the walk's interval logic), the
    // accumulator within 2e-11 relative (measured: 6.2e-12): the lanes compute one rule per four
    // lanes (the series, its high-order terms in float, where all are shallow, else the deepest
    // Gauss-Legendre tier they need) with fused multiply-adds, not integrate's bits. A lane given
    // a rule too coarse for its depth fails (tried, before the series: the shallowest
    // Gauss-Legendre tier present gave 1.2e-9; with the series' double terms of degree 2 in float,
    // 2.5e-10).
    // On every level this CPU has (the SSE level: the same rules unfused).
    constexpr int kLanes = 16;
    forEachLevelTfAndKind(29, [&](IsaLevel level, const char* kind, const SegmentIntegrator& in,
                                  SegmentChains& chains) {
        std::vector<double> store(LaneIntegrals::size(kLanes));
        const LaneIntegrals lanes{store.data()};
        RayAccumulator single[kLanes];
        TfCursor singleCursor[kLanes];
        double v[kLanes];
        std::fill(v, v + kLanes, 0.5);
        for (int i = 0; i < kLanes; ++i)
            in.loadLane(lanes, std::size_t(i), RayAccumulator{}, TfCursor{});
        double worst = 0;
        for (int round = 0; round < 4000; ++round) {
            int masks[2] = {0, 0};
            for (int i = 0; i < kLanes; ++i) {
                double start, next, len;
                if (!chains.step(v[i], start, next, len)) continue;
                in.integrate(start, next, len, single[i], singleCursor[i]);
                lanes.at(LaneIntegrals::SegFront, std::size_t(i)) = start;
                lanes.at(LaneIntegrals::SegBack, std::size_t(i)) = next;
                lanes.at(LaneIntegrals::SegLength, std::size_t(i)) = len;
                masks[i / 8] |= 1 << (i % 8);
            }
            forceIsa(level);
            in.integrateLanes(lanes, masks, 2);
            for (int i = 0; i < kLanes; ++i) {
                RayAccumulator acc;
                TfCursor cursor;
                in.storeLane(lanes, std::size_t(i), acc, cursor);
                ASSERT_EQ(
                    0, std::memcmp(&cursor.sample, &singleCursor[i].sample, sizeof cursor.sample))
                    << kind << " round " << round << " lane " << i;
                ASSERT_EQ(cursor.interval, singleCursor[i].interval);
                ASSERT_TRUE(cursor.v == singleCursor[i].v ||
                            (std::isnan(cursor.v) && std::isnan(singleCursor[i].v)));
                const double gap = relativeGap(acc, single[i]);
                worst = std::max(worst, gap);
                ASSERT_LE(gap, 2e-11)
                    << isaName(level) << " " << kind << " round " << round << " lane " << i;
                if (acc.transmittance < 1e-3) {
                    single[i] = RayAccumulator{};
                    in.loadLane(lanes, std::size_t(i), RayAccumulator{}, cursor);
                }
            }
        }
        char text[32];
        std::snprintf(text, sizeof text, "%.3g", worst);
        RecordProperty(std::string("worst_relative_gap_") + isaName(level) + "_" + kind, text);
    });
}

TEST(Integrator, CursorFromElsewhereIsIgnored) {
    // A cursor naming an interval this transfer function lacks, or holding another value,
    // changes nothing.
    const TransferFunction tf = smoothTf(3);
    const SegmentIntegrator in(tf, spec("exact"));
    // 0.5 lies in interval 3, [0.45, 0.7): there the cursor's (here bogus) sample is used.
    for (std::size_t interval :
         {std::size_t(3), std::size_t(2), tf.size(), tf.size() + 1, std::size_t(1) << 40}) {
        RayAccumulator plain, cursored;
        TfCursor cursor;
        cursor.v = 0.5;
        cursor.interval = interval;
        cursor.sample = TfSample{9, 9, 9, 9};
        in.integrate(0.5, 0.52, 0.1, plain);
        in.integrate(0.5, 0.52, 0.1, cursored, cursor);
        const bool same = std::memcmp(&plain, &cursored, sizeof plain) == 0;
        EXPECT_EQ(interval != 3, same) << "interval " << interval;
    }
}

TEST(Integrator, ExtremeSegments) {
    const TransferFunction tf = smoothTf(1);
    const SegmentIntegrator exact(tf, spec("exact"));
    const SegmentIntegrator ref(tf, spec("reference"));
    std::vector<SegmentIntegrator> all;
    for (const char* k : {"exact", "constant", "preintegrated", "sampled:8", "reference"}) {
        all.emplace_back(tf, spec(k));
    }
    // Optical depth per segment from 1e-8 to 1e6, both directions (a >> b and b >> a).
    for (double scale : {1e-8, 1e-5, 1e-2, 1.0, 1e2, 1e4, 1e6}) {
        for (auto [vf, vb] :
             {std::pair{0.2, 0.45}, {0.45, 0.2}, {0.7, 1.0}, {1.0, 0.7}, {0.0, 1.0}, {1.0, 0.0}}) {
            const double len = scale;  // sigma is 0.1 .. 2 here
            const RayAccumulator e = run(exact, vf, vb, len);
            const RayAccumulator r = run(ref, vf, vb, len);
            EXPECT_LE(maxDiff(e, r), 1e-10 * std::max(1.0, 0.0)) << scale << " " << vf;
            // Relative accuracy where the light is tiny.
            EXPECT_LE(std::fabs(e.r - r.r), 1e-12 * r.r + 1e-300) << scale << " " << vf;
        }
    }
    // Opaque front: the front colour (H8).
    const RayAccumulator opaque = run(exact, 0.45, 0.7, 1e6);
    EXPECT_NEAR(opaque.r, 1.0, 1e-5);
    EXPECT_NEAR(opaque.g, 0.6, 1e-5);
    EXPECT_EQ(opaque.transmittance, 0);
    for (const SegmentIntegrator& in : all) {
        const std::string name = in.spec().toString();
        // Length 0 changes nothing.
        RayAccumulator acc{0.25, 0.5, 0.125, 0.5};
        in.integrate(0.1, 0.9, 0, acc);
        EXPECT_EQ(acc.r, 0.25);
        EXPECT_EQ(acc.transmittance, 0.5);
        // vFront == vBack equals the homogeneous segment (exact for every kind but the table).
        const double tol = in.spec().kind == IntegratorKind::Preintegrated ? 1e-5 : 1e-14;
        for (double v : {-1.0, 0.0, 0.3, 0.45, 1.0, 7.0}) {
            for (double len : {1e-8, 0.3, 50.0}) {
                RayAccumulator c;
                in.integrateConstant(v, len, c);
                EXPECT_LE(maxDiff(run(in, v, v, len), c), tol) << name << " " << v << " " << len;
            }
        }
        // Outside the TF range: clamped, so both ends below v_0 is the homogeneous v_0.
        RayAccumulator low;
        in.integrateConstant(0.0, 0.7, low);
        EXPECT_LE(maxDiff(run(in, -3, -1, 0.7), low), tol) << name;
    }
    // Control points exactly at the segment ends (pieces of zero length) and across all.
    const std::vector<double>& cps = tf.values();
    for (std::size_t i = 0; i < cps.size(); ++i) {
        for (std::size_t j = 0; j < cps.size(); ++j) {
            const RayAccumulator e = run(exact, cps[i], cps[j], 0.8);
            const RayAccumulator r = independentSegment(tf, cps[i], cps[j], 0.8, {});
            EXPECT_LE(maxDiff(e, r), 1e-10) << i << " " << j;
        }
    }
    EXPECT_LE(maxDiff(run(exact, -1, 2, 3), independentSegment(tf, -1, 2, 3, {})), 1e-10);
    EXPECT_LE(maxDiff(run(exact, 2, -1, 3), independentSegment(tf, 2, -1, 3, {})), 1e-10);
}

TEST(Integrator, ThinRayMatchesFirstOrder) {
    // H9: 1e4 segments of optical depth ~1e-8 each; TF linear on [0,1], values in [0.2, 0.8].
    const TransferFunction tf = tfFromRows({{0, 0.2, 0.9, 0.5, 0.5}, {1, 1.0, 0.1, 0.5, 2.0}});
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> uni(0.2, 0.8);
    struct Seg {
        double vf, vb, len;
    };
    std::vector<Seg> segs;
    double v = 0.5;
    for (int i = 0; i < 10000; ++i) {
        const double next = uni(rng);
        segs.push_back({v, next, 1e-8});
        v = next;
    }
    Real r = 0, depth = 0;
    for (const Seg& s : segs) {
        const TfSample f = tf(s.vf), b = tf(s.vb);
        const Real a = Real(f.sigma) * s.len, bb = Real(b.sigma) * s.len;
        r += std::exp(-depth) * (f.r * (2 * a + bb) + b.r * (a + 2 * bb)) / 6;
        depth += (a + bb) / 2;
    }
    for (const char* kind : {"exact", "preintegrated", "reference", "constant", "sampled:8"}) {
        const SegmentIntegrator in(tf, spec(kind));
        RayAccumulator acc;
        for (const Seg& s : segs) in.integrate(s.vf, s.vb, s.len, acc);
        ASSERT_TRUE(acc.r > 0);
        const double rel = relErr(acc.r, r);
        const double relAlpha = relErr(1 - acc.transmittance, -std::expm1(-depth));
        std::printf("thin ray %-14s relative error: colour %.2e alpha %.2e\n", kind, rel, relAlpha);
        // Second-order terms are ~1e-8 relative; the constant kind's mean-value error is first
        // order in (c_b - c_f)(sigma_b - sigma_f) (measured 2.4e-2 here).
        const double bound = std::string(kind) == "constant"    ? 5e-2
                             : std::string(kind) == "sampled:8" ? 1e-3
                                                                : 1e-7;
        EXPECT_LE(rel, bound) << kind;
        // Alpha near 1e-4 from a transmittance near 1 carries ~1e-12 absolute rounding.
        EXPECT_LE(relAlpha, 1e-7) << kind;
    }
}

TEST(Integrator, EarlyTerminationBound) {
    const TransferFunction tf = smoothTf(4);
    const SegmentIntegrator in(tf, spec("exact"));
    std::mt19937_64 rng(13);
    std::uniform_real_distribution<double> uni(0, 1);
    for (double eps : {1e-2, 1e-4, 1e-8}) {
        RayAccumulator full, cut;
        double v = uni(rng);
        bool terminated = false;
        for (int i = 0; i < 3000; ++i) {
            const double next = uni(rng), len = 0.05 * uni(rng);
            in.integrate(v, next, len, full);
            if (cut.transmittance >= eps) {
                in.integrate(v, next, len, cut);
            } else {
                terminated = true;
            }
            v = next;
        }
        ASSERT_TRUE(terminated);
        const double bound = eps * tf.maxColour();
        EXPECT_LE(std::fabs(full.r - cut.r), bound);
        EXPECT_LE(std::fabs(full.g - cut.g), bound);
        EXPECT_LE(std::fabs(full.b - cut.b), bound);
        EXPECT_GT(std::fabs(full.r - cut.r), 0);  // the cut really dropped something
    }
}

TEST(Integrator, NeverNanAndEnergyBounded) {
    const TransferFunction tf = tfFromRows({{-1, 0.3, 1.0, 0.2, 0},
                                            {0, 1.0, 0.5, 0.0, 1e6},
                                            {1e-12, 0.0, 0.0, 1.0, 0},
                                            {1, 0.5, 0.5, 0.5, 3}});
    const double values[] = {-2, -1,    0,      1e-12,    5e-13, 0.5,  1,
                             2,  1e308, -1e308, 4.9e-324, kNan,  kInf, -kInf};
    const double lengths[] = {0, -1, 4.9e-324, 1e-300, 1e-8, 1, 1e6, 1e300, kInf, kNan};
    std::mt19937_64 rng(17);
    for (const char* kind : {"exact", "constant", "preintegrated", "sampled:4", "reference"}) {
        const SegmentIntegrator in(tf, spec(kind));
        const int count = std::string(kind) == "reference" ? 600 : 30000;
        for (int i = 0; i < count; ++i) {
            RayAccumulator acc;
            acc.transmittance = (rng() % 4) ? 1.0 : 0.5;
            const double t0 = acc.transmittance;
            const double vf = values[rng() % 14], vb = values[rng() % 14];
            const double len = lengths[rng() % 10];
            in.integrate(vf, vb, len, acc);
            ASSERT_TRUE(std::isfinite(acc.r) && std::isfinite(acc.g) && std::isfinite(acc.b) &&
                        std::isfinite(acc.transmittance))
                << kind << " " << vf << " " << vb << " " << len;
            ASSERT_GE(std::min({acc.r, acc.g, acc.b}), 0);
            ASSERT_GE(acc.transmittance, 0);
            ASSERT_LE(acc.transmittance, t0);
            // Associated colour: the light added never exceeds max c times the opacity added.
            // Slack: the transmittance of a very thin segment rounds to 1 (eps relative).
            const double limit =
                ((t0 - acc.transmittance) * (1 + 1e-12) + 1e-15 * t0) * tf.maxColour();
            ASSERT_LE(std::max({acc.r, acc.g, acc.b}), limit)
                << kind << " " << vf << " " << vb << " " << len;
        }
    }
}
