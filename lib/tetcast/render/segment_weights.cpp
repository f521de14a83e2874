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

/// 8-point Gauss-Legendre on [0,1], premultiplied by the weights of the two integrals.
struct Gl8 {
    std::array<double, 8> x{};      ///< nodes
    std::array<double, 8> front{};  ///< w_i (1 - x_i)
    std::array<double, 8> back{};   ///< w_i x_i
};

Gl8 makeGl8() {
    using Rule = boost::math::quadrature::gauss<double, 8>;
    Gl8 g;
    for (int i = 0; i < 4; ++i) {
        const double x = Rule::abscissa()[i];
        const double w = Rule::weights()[i];
        const double nodes[2] = {0.5 * (1 - x), 0.5 * (1 + x)};
        for (int k = 0; k < 2; ++k) {
            const int j = 2 * i + k;
            g.x[j] = nodes[k];
            g.front[j] = 0.5 * w * (1 - nodes[k]);
            g.back[j] = 0.5 * w * nodes[k];
        }
    }
    return g;
}

const Gl8 kGl8 = makeGl8();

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
    SegmentWeights w;
    if (a <= 1 && b <= 1) {
        const double d = b - a;
        double p[8];
        for (int i = 0; i < 8; ++i) {
            const double x = kGl8.x[i];
            p[i] = (a + d * x) * expUnit((a + 0.5 * d * x) * x);
        }
        double f[8], k[8];
        for (int i = 0; i < 8; ++i) {
            f[i] = kGl8.front[i] * p[i];
            k[i] = kGl8.back[i] * p[i];
        }
        w.front = ((f[0] + f[1]) + (f[2] + f[3])) + ((f[4] + f[5]) + (f[6] + f[7]));
        w.back = ((k[0] + k[1]) + (k[2] + k[3])) + ((k[4] + k[5]) + (k[6] + k[7]));
        // front + back = 1 - zeta, both accurate to ~1e-15 relative: rounding 1 - sum is then
        // as good as a correctly rounded exp, costs nothing, and conserves energy exactly.
        w.transmittance = 1 - (w.front + w.back);
        return w;
    }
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
