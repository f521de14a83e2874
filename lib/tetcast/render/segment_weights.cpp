#include <tetcast/render/segment_weights.h>

#include <cerf.h>

#include <algorithm>
#include <array>
#include <cmath>

#include <boost/math/quadrature/gauss.hpp>

namespace tetcast {

namespace {

constexpr double kMaxDepth = 1e200;
constexpr double kSqrtPi = 1.772453850905516027298167483341145;
constexpr double kExpMinusHalf = 0.606530659712633423603799534991180;

/// N-point Gauss-Legendre on [0,1], premultiplied by the weights of the two integrals.
template <int N>
struct GlRule {
    std::array<double, N> x{};      ///< nodes
    std::array<double, N> front{};  ///< w_i (1 - x_i)
    std::array<double, N> back{};   ///< w_i x_i
};

template <int N>
GlRule<N> makeGl() {
    using Rule = boost::math::quadrature::gauss<double, N>;
    // Boost lists the non-negative abscissas of [-1,1] (0 first when N is odd).
    GlRule<N> g;
    int j = 0;
    for (std::size_t i = 0; i < Rule::abscissa().size(); ++i) {
        const double x = Rule::abscissa()[i];
        const double w = Rule::weights()[i];
        const int copies = x == 0 ? 1 : 2;
        for (int k = 0; k < copies; ++k) {
            const double node = k == 0 ? 0.5 * (1 - x) : 0.5 * (1 + x);
            g.x[std::size_t(j)] = node;
            g.front[std::size_t(j)] = 0.5 * w * (1 - node);
            g.back[std::size_t(j)] = 0.5 * w * node;
            ++j;
        }
    }
    return g;
}

const GlRule<5> kGl5 = makeGl<5>();
const GlRule<6> kGl6 = makeGl<6>();
const GlRule<8> kGl8 = makeGl<8>();

/// x * y + z, fused where the CPU has FMA (explicit, so -ffp-contract=off still holds
/// everywhere else and the result is the same on every call).
inline double mulAdd(double x, double y, double z) {
#if defined(__FMA__)
    return std::fma(x, y, z);
#else
    return x * y + z;
#endif
}

/// exp(-e) for e in [0,1]: e^(-1/2) exp(y) with |y| <= 1/2, Taylor to degree 14 (truncation
/// < 1e-16 relative) in Estrin's scheme (short dependency chains). Pure arithmetic, so a
/// loop of these vectorises.
inline double expUnit(double e) {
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
    const double y = 0.5 - e;
    const double y2 = y * y, y4 = y2 * y2, y8 = y4 * y4;
    const double q0 = mulAdd(c[1], y, c[0]), q1 = mulAdd(c[3], y, c[2]);
    const double q2 = mulAdd(c[5], y, c[4]), q3 = mulAdd(c[7], y, c[6]);
    const double q4 = mulAdd(c[9], y, c[8]), q5 = mulAdd(c[11], y, c[10]);
    const double q6 = mulAdd(c[13], y, c[12]);
    const double r0 = mulAdd(q1, y2, q0), r1 = mulAdd(q3, y2, q2);
    const double r2 = mulAdd(q5, y2, q4), r3 = mulAdd(c[14], y2, q6);
    const double s0 = mulAdd(r1, y4, r0), s1 = mulAdd(r3, y4, r2);
    return kExpMinusHalf * mulAdd(s1, y8, s0);
}

/// exp(-e) for e in [0, 0.01] by Taylor to degree 6 (truncation < 3e-18) and for e in [0, 0.1]
/// to degree 9 (< 3e-17): the depths of most pieces, where the full polynomial is wasted.
inline double expSmall6(double e) {
    const double y = -e;
    const double y2 = y * y;
    const double q0 = mulAdd(1.0, y, 1.0), q1 = mulAdd(1.0 / 6, y, 0.5);
    const double q2 = mulAdd(1.0 / 120, y, 1.0 / 24);
    return mulAdd(mulAdd(mulAdd(1.0 / 720, y2, q2), y2, q1), y2, q0);
}
inline double expSmall9(double e) {
    const double y = -e;
    const double y2 = y * y, y4 = y2 * y2;
    const double q0 = mulAdd(1.0, y, 1.0), q1 = mulAdd(1.0 / 6, y, 0.5);
    const double q2 = mulAdd(1.0 / 120, y, 1.0 / 24), q3 = mulAdd(1.0 / 5040, y, 1.0 / 720);
    const double q4 = mulAdd(1.0 / 362880, y, 1.0 / 40320);
    return mulAdd(mulAdd(q4, y4, mulAdd(q3, y2, q2)), y4, mulAdd(q1, y2, q0));
}

/// The weights of a piece of depth <= 1 by N-point Gauss-Legendre on the two integrands, with
/// exp(-tau) from `expFn` (exact to 1e-16 over the piece's depths).
template <int N, typename ExpFn>
inline SegmentWeights glWeights(const GlRule<N>& g, double a, double b, ExpFn expFn) {
    const double d = b - a;
    double f[N], k[N];
    for (int i = 0; i < N; ++i) {
        const double x = g.x[std::size_t(i)];
        const double p = (a + d * x) * expFn((a + 0.5 * d * x) * x);
        f[i] = g.front[std::size_t(i)] * p;
        k[i] = g.back[std::size_t(i)] * p;
    }
    SegmentWeights w;
    double sf = 0, sk = 0;
    for (int i = 0; i < N; ++i) {
        sf += f[i];
        sk += k[i];
    }
    w.front = sf;
    w.back = sk;
    // front + back = 1 - zeta, both accurate to ~1e-15 relative: rounding 1 - sum is then
    // as good as a correctly rounded exp, costs nothing, and conserves energy exactly.
    w.transmittance = 1 - (w.front + w.back);
    return w;
}

inline double clampDepth(double x) {
    return x > 0 ? (x < kMaxDepth ? x : kMaxDepth) : 0;  // NaN -> 0
}

/// Above this mean depth the zeta term of the closed form is below 1e-19 of the first term
/// (erfcx decreases; for Dawson the ratio is at most zeta (1 + 1.1 sqrt(depth))): skip it.
constexpr double kDropZetaTerm = 50;

double psiClosed(double a, double b, double zeta) {
    if (a == b) return a > 0 ? -std::expm1(-a) / a : 1.0;
    const bool dropZeta = 0.5 * (a + b) > kDropZetaTerm;
    if (b > a) {
        const double s = std::sqrt(2 * (b - a));
        return kSqrtPi / s * (erfcx(a / s) - (dropZeta ? 0.0 : zeta * erfcx(b / s)));
    }
    const double s = std::sqrt(2 * (a - b));
    return 2 / s * (dawson(a / s) - (dropZeta ? 0.0 : zeta * dawson(b / s)));
}

}  // namespace

SegmentWeights segmentWeights(double a, double b) {
    a = clampDepth(a);
    b = clampDepth(b);
    // Gauss-Legendre with N nodes errs by ~D^(N-1) relative for depth D = max(a, b) (the
    // exponent of a quadratic), so the rule shrinks with the depth at <= 2.2e-15 relative:
    // 5 nodes to 0.01, 6 to 0.1, 8 to 1.
    const double D = a > b ? a : b;
    if (D <= 0.01) return glWeights(kGl5, a, b, expSmall6);
    if (D <= 0.1) return glWeights(kGl6, a, b, expSmall9);
    if (D <= 1) return glWeights(kGl8, a, b, expUnit);
    SegmentWeights w;
    const double zeta = std::exp(-0.5 * (a + b));
    // Psi lies in [zeta, 1] (T decreases from 1 to zeta); clamp away rounding.
    const double psi = std::min(std::max(psiClosed(a, b, zeta), zeta), 1.0);
    w.front = 1 - psi;
    w.back = psi - zeta;
    w.transmittance = zeta;
    return w;
}

double meanTransmittanceClosedForm(double a, double b) {
    a = clampDepth(a);
    b = clampDepth(b);
    return psiClosed(a, b, std::exp(-0.5 * (a + b)));
}

double meanTransmittance(double a, double b) {
    a = clampDepth(a);
    b = clampDepth(b);
    if (a <= 1 && b <= 1) {
        double psi = 0;
        const double d = b - a;
        for (int i = 0; i < 8; ++i) {
            const double x = kGl8.x[i];
            psi += (kGl8.front[i] + kGl8.back[i]) * expUnit((a + 0.5 * d * x) * x);
        }
        return psi;
    }
    return psiClosed(a, b, std::exp(-0.5 * (a + b)));
}

}  // namespace tetcast
