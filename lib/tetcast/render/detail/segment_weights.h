#pragma once
/// @file segment_weights.h
/// @brief Closed forms of the associated-colour integral over one linear piece.
///
/// On a piece where colour c and extinction sigma are linear in u in [0,1] (front to back),
/// with optical depths a = sigma_f L and b = sigma_b L, the piece emits
/// `I = c_f * front + c_b * back` and transmits `transmittance = exp(-(a+b)/2)`, where
/// `front = 1 - Psi`, `back = Psi - zeta` and `Psi(a,b) = int_0^1 T(u) du` is the mean
/// transmittance, `T(u) = exp(-(a u + (b-a) u^2 / 2))` (docs/numerics.md, section 1b).
///
/// @details Evaluation, chosen for relative accuracy ~1e-15 everywhere:
/// - mean depth s = (a+b)/2 <= 0.02 (most of the renderer's pieces): a series in s and
///   (b-a)/2 with no exponential per node (SeriesWeights), within 7.1e-16 relative of long-double
///   quadrature. The lanes walk's integrator takes its terms of degree 3 and up in float, eight
///   lanes a register (LaneSeriesWeights), within 2.1e-11 relative.
/// - max(a,b) <= 1: Gauss-Legendre applied to front = int (1-u) sigma L T du and
///   back = int u sigma L T du directly. Both integrands are positive, so nothing cancels as
///   the depth goes to 0. The exponent is quadratic in u, so an N-point rule errs by about
///   D^(N-1) relative at depth D = max(a,b): 6 nodes up to 0.1 and 8 up to 1 keep it below
///   2.2e-15 (1e-14 at depth 1; bench/accuracy/gauss_legendre_error.py prints the table), with
///   the exponentials as branch-free Taylor polynomials of the degree each range needs.
/// - otherwise the closed form with erfcx (b > a) or Dawson's function (b < a), written so
///   that the exponential factor is exactly zeta (never exp of a difference of large
///   squares), and -expm1(-a)/a for b == a.
/// Depths above 1e200 (and +inf) are clamped to 1e200: the result is then 0 transmittance
/// and the front colour to within 1e-100. NaN or negative depths count as 0.
///
/// The series is inline; the Gauss-Legendre tiers and the closed form are out of line
/// (deepWeights).
#include <array>
#include <cmath>
#include <type_traits>

#include <tetcast/render/detail/isa_namespace.h>
#include <tetcast/render/detail/simd_lanes.h>

namespace tetcast {

/// The weights of one linear piece: I = c_f * front + c_b * back, T *= transmittance.
struct SegmentWeights {
    double front = 0;          ///< 1 - Psi, >= 0
    double back = 0;           ///< Psi - zeta, >= 0
    double transmittance = 1;  ///< zeta = exp(-(a+b)/2)
};

namespace detail {

/// N-point Gauss-Legendre on [0,1], premultiplied by the weights of the two integrals.
template <int N>
struct GlRule {
    std::array<double, N> x{};      ///< nodes
    std::array<double, N> front{};  ///< w_i (1 - x_i)
    std::array<double, N> back{};   ///< w_i x_i
};

/// From Boost's tables, in segment_weights.cpp.
extern const GlRule<6> kGl6;
extern const GlRule<8> kGl8;

constexpr double kMaxDepth = 1e200;
/// The largest depth max(a, b) of each Gauss-Legendre tier (6 and 8 nodes); beyond the last,
/// the closed form.
constexpr double kGl6Depth = 0.1, kGl8Depth = 1;
constexpr double kExpMinusHalf = 0.606530659712633423603799534991180;

inline namespace TETCAST_ISA_NS {

/// x * y + z in two roundings, never fused: the scalar weights, integrateBatch's lanes and the
/// renderer's every method give the same bits on every instruction-set level and build.
inline double mulAdd(double x, double y, double z) {
    return x * y + z;
}

/// mulAdd, or (kFused, Lanes4 and Lanes8 with FMA) fusedMulAdd: the lanes integrator's rules.
template <bool kFused, typename T>
inline T mulAddIf(T x, T y, T z) {
    if constexpr (kFused)
        return fusedMulAdd(x, y, z);
    else
        return mulAdd(x, y, z);
}

/// exp(-e) for e in [0,1]: e^(-1/2) exp(y) with |y| <= 1/2, Taylor to degree 14 (truncation
/// < 1e-16 relative) in Estrin's scheme (short dependency chains). Pure arithmetic, for a
/// double or a Lanes4; kFused: fused multiply-adds (the lanes integrator's).
template <bool kFused>
struct ExpUnitRule {
    template <typename T>
    T operator()(T e) const {
        auto mulAdd = [](T x, T y, T z) { return mulAddIf<kFused>(x, y, z); };
        constexpr double c[15] = {1.0,
                                  1.0,
                                  1.0 / 2,
                                  1.0 / 6,
                                  1.0 / 24,
                                  1.0 / 120,
                                  1.0 / 720,
                                  1.0 / 5040,
                                  1.0 / 40320,
                                  1.0 / 362880,
                                  1.0 / 3628800,
                                  1.0 / 39916800,
                                  1.0 / 479001600,
                                  1.0 / 6227020800.0,
                                  1.0 / 87178291200.0};
        const T y = T(0.5) - e;
        const T y2 = y * y, y4 = y2 * y2, y8 = y4 * y4;
        const T q0 = mulAdd(T(c[1]), y, T(c[0])), q1 = mulAdd(T(c[3]), y, T(c[2]));
        const T q2 = mulAdd(T(c[5]), y, T(c[4])), q3 = mulAdd(T(c[7]), y, T(c[6]));
        const T q4 = mulAdd(T(c[9]), y, T(c[8])), q5 = mulAdd(T(c[11]), y, T(c[10]));
        const T q6 = mulAdd(T(c[13]), y, T(c[12]));
        const T r0 = mulAdd(q1, y2, q0), r1 = mulAdd(q3, y2, q2);
        const T r2 = mulAdd(q5, y2, q4), r3 = mulAdd(T(c[14]), y2, q6);
        const T s0 = mulAdd(r1, y4, r0), s1 = mulAdd(r3, y4, r2);
        return T(kExpMinusHalf) * mulAdd(s1, y8, s0);
    }
};
using ExpUnit = ExpUnitRule<false>;

/// exp(-e) for e in [0, 0.1] by Taylor to degree 9 (truncation < 3e-17): the 6-node tier's
/// depths, where the full polynomial is wasted.
template <bool kFused>
struct ExpSmall9Rule {
    template <typename T>
    T operator()(T e) const {
        auto mulAdd = [](T x, T y, T z) { return mulAddIf<kFused>(x, y, z); };
        const T y = T(0.0) - e;
        const T y2 = y * y, y4 = y2 * y2;
        const T q0 = mulAdd(T(1.0), y, T(1.0)), q1 = mulAdd(T(1.0 / 6), y, T(0.5));
        const T q2 = mulAdd(T(1.0 / 120), y, T(1.0 / 24)),
                q3 = mulAdd(T(1.0 / 5040), y, T(1.0 / 720));
        const T q4 = mulAdd(T(1.0 / 362880), y, T(1.0 / 40320));
        return mulAdd(mulAdd(q4, y4, mulAdd(q3, y2, q2)), y4, mulAdd(q1, y2, q0));
    }
};
using ExpSmall9 = ExpSmall9Rule<false>;

/// The weights of a piece of depth <= 1 by N-point Gauss-Legendre on the two integrands, with
/// exp(-tau) from `expFn` (exact to 1e-16 over the piece's depths). The nodes go four to a
/// register where there is AVX2; the sums add them in node order either way.
template <int N, typename ExpFn>
inline SegmentWeights glWeights(const GlRule<N>& g, double a, double b, ExpFn expFn) {
    const double d = b - a;
    const double halfD = 0.5 * d;
    double f[N], k[N];
    int i = 0;
#if TETCAST_SIMD_AVX2
    for (; i + 4 <= N; i += 4) {
        const Lanes4 x = Lanes4::load(&g.x[std::size_t(i)]);
        const Lanes4 p = (Lanes4(a) + Lanes4(d) * x) * expFn((Lanes4(a) + Lanes4(halfD) * x) * x);
        (Lanes4::load(&g.front[std::size_t(i)]) * p).store(f + i);
        (Lanes4::load(&g.back[std::size_t(i)]) * p).store(k + i);
    }
#endif
    for (; i < N; ++i) {
        const double x = g.x[std::size_t(i)];
        const double p = (a + d * x) * expFn((a + halfD * x) * x);
        f[i] = g.front[std::size_t(i)] * p;
        k[i] = g.back[std::size_t(i)] * p;
    }
    double sf = 0, sk = 0;
    for (int j = 0; j < N; ++j) {
        sf += f[j];
        sk += k[j];
    }
    SegmentWeights w;
    w.front = sf;
    w.back = sk;
    // front + back = 1 - zeta, both accurate to ~1e-15 relative: rounding 1 - sum is then
    // as good as a correctly rounded exp, costs nothing, and conserves energy exactly.
    w.transmittance = 1 - (w.front + w.back);
    return w;
}

#if TETCAST_SIMD_AVX2
/// glWeights for four pieces (Lanes4) or eight (Lanes8), one a lane. kFused false: lane i holds
/// the bits of glWeights(g, a[i], b[i], expFn), node by node the same operations, and the sums
/// in node order. kFused true: fused multiply-adds throughout, the same rule and accuracy in fewer
/// operations, not glWeights' bits (the lanes walk's integrator,
/// SegmentIntegrator::integrateLanes).
template <bool kFused, int N, typename ExpFn, typename L>
inline void glWeightsLanes(const GlRule<N>& g, L a, L b, ExpFn expFn, L& front, L& back,
                           L& transmittance) {
    // x * y + z, fused or not.
    auto madd = [](L x, L y, L z) { return mulAddIf<kFused>(x, y, z); };
    const L d = b - a;
    const L halfD = L(0.5) * d;
    L sf(0.0), sk(0.0);
    for (int i = 0; i < N; ++i) {
        const L x(g.x[std::size_t(i)]);
        const L p = madd(d, x, a) * expFn(madd(halfD, x, a) * x);
        sf = madd(L(g.front[std::size_t(i)]), p, sf);
        sk = madd(L(g.back[std::size_t(i)]), p, sk);
    }
    front = sf;
    back = sk;
    transmittance = L(1.0) - (sf + sk);
}
#endif

/// The series tier, for pieces of mean depth s = (a + b) / 2 <= kSeriesDepth. With
/// beta = (b - a) / 2, the depth still ahead of point u is s - tau(u) = (1 - u)(s + beta u), x(u):
///   back = Psi - zeta = zeta int (e^x - 1) du
///        = zeta sum_{n>=1} sum_{k<=n} c_nk s^(n-k) beta^k,  c_nk = n! / ((n-k)! (n+k+1)!),
///   front = (1 - zeta) - back.
/// Every sum of degree n is int x^n / n! >= 0 and |beta| <= s, so nothing cancels beyond a
/// factor 3; 0 <= x <= s makes the truncation after n = 7 below 3e-17 relative at s = 0.02.
/// 1 - zeta is -expm1(-s) by Taylor to degree 8 (< 1e-19 relative). No exponential per node:
/// about half of Gauss-Legendre's operations, measured within 7.1e-16 relative of long-double
/// quadrature (with FMA).
}  // namespace TETCAST_ISA_NS

constexpr double kSeriesDepth = 0.02;
constexpr int kSeriesOrder = 7;

constexpr double factorial(int n) {
    return n <= 1 ? 1.0 : n * factorial(n - 1);
}
/// c_nk (row n, column k), correctly rounded: numerator and denominator are exact in double.
struct SeriesTable {
    double c[kSeriesOrder + 1][kSeriesOrder + 1] = {};
    double inverseFactorial[9] = {};
    constexpr SeriesTable() {
        for (int n = 1; n <= kSeriesOrder; ++n)
            for (int k = 0; k <= n; ++k)
                c[n][k] = factorial(n) / (factorial(n - k) * factorial(n + k + 1));
        for (int j = 0; j <= 8; ++j) inverseFactorial[j] = 1.0 / factorial(j);
    }
};
inline constexpr SeriesTable kSeries{};

inline namespace TETCAST_ISA_NS {

/// sum_{i<=D} c(i) x^i in Estrin's scheme (depth log2 D, not D as in Horner's), from the powers
/// x, x^2, x^4 (x4 unused below degree 4). c(i) gives a coefficient as a T.
template <int D, typename T, typename Coef>
inline T estrin(const Coef& c, T x, T x2, T x4) {
    if constexpr (D == 0) {
        return c(0);
    } else if constexpr (D == 1) {
        return mulAdd(c(1), x, c(0));
    } else {
        constexpr int m = D >= 4 ? 4 : 2;
        const T low = estrin<m - 1>(c, x, x2, x4);
        const T high = estrin<D - m>([&](int i) { return c(i + m); }, x, x2, x4);
        return mulAdd(high, m == 4 ? x4 : x2, low);
    }
}

struct SeriesWeights {
    /// Pure arithmetic, for a double or a Lanes4, never fused (mulAdd).
    template <typename T>
    void operator()(T a, T b, T& front, T& back, T& transmittance) const {
        constexpr int N = kSeriesOrder;
        static_assert(N == 7, "the Estrin shapes below assume order 7");
        const T s = T(0.5) * (a + b), beta = T(0.5) * (b - a);
        const T s2 = s * s, s4 = s2 * s2, b2 = beta * beta, b4 = b2 * b2;
        // -expm1(-s) = s sum_{j<8} (-s)^j / (j+1)!: in -s, whose even powers are s's.
        const T y = T(0.0) - s;
        const T oneMinusZeta =
            s * estrin<7>([](int j) { return T(kSeries.inverseFactorial[j + 1]); }, y, s2, s4);
        // sum_k beta^k Q_k(s), Q_k(s) = sum_{n = max(k,1)}^{N} c_nk s^(n-k) (Q_0 from s^1).
        T q[N + 1] = {T(0.0), T(0.0), T(0.0), T(0.0), T(0.0), T(0.0), T(0.0), T(0.0)};
        auto row = [&](auto kTag) {
            constexpr int k = decltype(kTag)::value, n0 = k > 0 ? k : 1;
            q[k] = estrin<N - n0>([](int i) { return T(kSeries.c[n0 + i][k]); }, s, s2, s4);
        };
        row(std::integral_constant<int, 0>{});
        row(std::integral_constant<int, 1>{});
        row(std::integral_constant<int, 2>{});
        row(std::integral_constant<int, 3>{});
        row(std::integral_constant<int, 4>{});
        row(std::integral_constant<int, 5>{});
        row(std::integral_constant<int, 6>{});
        row(std::integral_constant<int, 7>{});
        q[0] = q[0] * s;
        const T sum = estrin<N>([&](int k) { return q[k]; }, beta, b2, b4);
        transmittance = T(1.0) - oneMinusZeta;
        back = transmittance * sum;
        front = oneMinusZeta - back;
    }
};

#if TETCAST_SIMD_AVX2
/// The series tier for the eight lanes of the lanes walk (SegmentIntegrator::integrateLanes),
/// as two registers of four or one of eight: SeriesWeights' expansion with its terms of degree <= 2
/// in (s, beta) in double and the rest, at most s^3 / 12 of the weights (s <= kSeriesDepth), in
/// float, eight lanes a register:
///   1 - zeta = s - s^2 / 2 + s^3 E(s),  E = 1/6 - s/24 + s^2/120 - s^3/720  (float),
///   sum = s/2 + beta/6 + s^2/6 + s beta/12 + beta^2/60 + T(s, beta),  T: degrees 3..5 (float).
/// The float parts err by a few ulps of themselves (T cancels by at most a factor 3, |beta| <=
/// s) and are at most s^2 / 4 of the weights, the truncations s^6 / 5040 and 6 s^5 / 5040 of
/// them: the weights are then within ~1e-10 relative of the exact ones at s = 0.02, their error
/// shrinking as s^2 (SegmentWeights.LaneSeriesMatchesLongDoubleQuadrature: measured front
/// 2.1e-11, back 7.9e-12, 1 - zeta 4.8e-12 relative; bound 1e-10). Energy is conserved to
/// rounding: front = (1 - zeta) - back. About half the instructions of SeriesWeights on two
/// registers.
struct LaneSeriesWeights {
    /// The group's eight lanes as 8 / L::kWidth parts of L (Lanes4 or Lanes8: the same
    /// operations, so the same bits): front, back and transmittance from depths a and b.
    template <class L>
    __attribute__((always_inline)) void operator()(const L* a, const L* b, L* front, L* back,
                                                   L* transmittance) const {
        constexpr int P = 8 / L::kWidth;
        L s[P], beta[P], Td[P], Ed[P];
        for (int p = 0; p < P; ++p) {
            s[p] = L(0.5) * (a[p] + b[p]);
            beta[p] = L(0.5) * (b[p] - a[p]);
        }
        __m256 T, E;
        floatTerms(toFloat8(s), toFloat8(beta), T, E);
        fromFloat8(T, Td);
        fromFloat8(E, Ed);
        for (int p = 0; p < P; ++p)
            doubleTerms(s[p], beta[p], Td[p], Ed[p], front[p], back[p], transmittance[p]);
    }

  private:
    /// T(s, beta) and E(s) of eight lanes, in float.
    __attribute__((always_inline)) static void floatTerms(__m256 sf, __m256 bf, __m256& T,
                                                          __m256& E) {
        auto fma = [](__m256 x, __m256 y, __m256 z) {
#if TETCAST_SIMD_FMA
            return _mm256_fmadd_ps(x, y, z);
#else
            return _mm256_add_ps(_mm256_mul_ps(x, y), z);
#endif
        };
        auto c = [](double x) { return _mm256_set1_ps(float(x)); };
        // c_nk = n! / ((n-k)! (n+k+1)!) of SeriesWeights, for n = 3..5.
        constexpr double c30 = 1.0 / 24, c40 = 1.0 / 120, c50 = 1.0 / 720;
        constexpr double c31 = 1.0 / 40, c41 = 1.0 / 180, c51 = 1.0 / 1008;
        constexpr double c32 = 1.0 / 120, c42 = 1.0 / 420, c52 = 1.0 / 2016;
        constexpr double c33 = 1.0 / 840, c43 = 1.0 / 1680, c53 = 1.0 / 6048;
        constexpr double c44 = 1.0 / 15120, c54 = 1.0 / 30240, c55 = 1.0 / 332640;
        const __m256 s2f = _mm256_mul_ps(sf, sf);
        // T = s^3 P0 + beta (s^2 P1 + beta (s P2 + beta (P3 + beta (P4 + beta c55)))),
        // P_k = sum_n c_nk s^(n - max(3, k)).
        const __m256 P0 = fma(fma(c(c50), sf, c(c40)), sf, c(c30));
        const __m256 P1 = fma(fma(c(c51), sf, c(c41)), sf, c(c31));
        const __m256 P2 = fma(fma(c(c52), sf, c(c42)), sf, c(c32));
        const __m256 P3 = fma(fma(c(c53), sf, c(c43)), sf, c(c33));
        const __m256 P4 = fma(c(c54), sf, c(c44));
        __m256 inner = fma(bf, c(c55), P4);
        inner = fma(bf, inner, P3);
        inner = fma(bf, inner, _mm256_mul_ps(sf, P2));
        inner = fma(bf, inner, _mm256_mul_ps(s2f, P1));
        T = fma(bf, inner, _mm256_mul_ps(_mm256_mul_ps(s2f, sf), P0));
        E = fma(fma(fma(c(-1.0 / 720), sf, c(1.0 / 120)), sf, c(-1.0 / 24)), sf, c(1.0 / 6));
    }
    /// The terms of degree <= 2 in double, and the weights, for Lanes4 or Lanes8.
    template <class L>
    __attribute__((always_inline)) static void doubleTerms(L S, L B, L Td, L Ed, L& front, L& back,
                                                           L& transmittance) {
        const L S2 = S * S;
        const L oneMinusZeta = S + fusedMulAdd(S2 * S, Ed, L(-0.5) * S2);
        const L low =
            fusedMulAdd(S, fusedMulAdd(S, L(1.0 / 6), L(0.5)),
                        B * fusedMulAdd(B, L(1.0 / 60), fusedMulAdd(S, L(1.0 / 12), L(1.0 / 6))));
        transmittance = L(1.0) - oneMinusZeta;
        back = transmittance * (low + Td);
        front = oneMinusZeta - back;
    }
};
#endif

inline double clampDepth(double x) {
    return x > 0 ? (x < kMaxDepth ? x : kMaxDepth) : 0;  // NaN -> 0
}

}  // namespace TETCAST_ISA_NS

/// The 6- and 8-node tiers and the closed form, for clamped depths of mean above kSeriesDepth.
SegmentWeights deepWeights(double a, double b);

}  // namespace detail

/// Weights of a linear piece with front and back optical depths a and b (see file doc): the
/// series to mean depth 0.02 (inline: most pieces), then Gauss-Legendre, whose N-node rule errs
/// by ~D^(N-1) relative at depth D = max(a, b) (the exponent of a quadratic): 6 nodes to 0.1, 8
/// to 1, <= 2.2e-15 relative, then the closed form.
inline namespace TETCAST_ISA_NS {
inline SegmentWeights segmentWeights(double a, double b) {
    a = detail::clampDepth(a);
    b = detail::clampDepth(b);
    if (a + b <= 2 * detail::kSeriesDepth) {
        SegmentWeights w;
        detail::SeriesWeights{}(a, b, w.front, w.back, w.transmittance);
        return w;
    }
    return detail::deepWeights(a, b);
}
}  // namespace TETCAST_ISA_NS

/// Psi(a,b) by the closed form alone (erfcx / Dawson / expm1), for any a, b >= 0. Loses
/// relative accuracy in 1 - Psi as the depth goes to 0; segmentWeights avoids that.
double meanTransmittanceClosedForm(double a, double b);

/// Psi(a,b), the mean transmittance over the piece, accurate everywhere.
double meanTransmittance(double a, double b);

}  // namespace tetcast
