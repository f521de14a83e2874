#include <tetcast/render/detail/segment_weights.h>

#include <cerf.h>

#include <algorithm>
#include <array>
#include <cmath>

#include <boost/math/quadrature/gauss.hpp>

namespace tetcast {

using detail::clampDepth;
using detail::GlRule;

namespace {

constexpr double kSqrtPi = 1.772453850905516027298167483341145;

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

namespace detail {

const GlRule<6> kGl6 = makeGl<6>();
const GlRule<8> kGl8 = makeGl<8>();

SegmentWeights deepWeights(double a, double b) {
    const double D = a > b ? a : b;
    if (D <= kGl6Depth) return glWeights(kGl6, a, b, ExpSmall9{});
    if (D <= kGl8Depth) return glWeights(kGl8, a, b, ExpUnit{});
    SegmentWeights w;
    const double zeta = std::exp(-0.5 * (a + b));
    // Psi lies in [zeta, 1] (T decreases from 1 to zeta); clamp away rounding.
    const double psi = std::min(std::max(psiClosed(a, b, zeta), zeta), 1.0);
    w.front = 1 - psi;
    w.back = psi - zeta;
    w.transmittance = zeta;
    return w;
}

}  // namespace detail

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
            const double x = detail::kGl8.x[std::size_t(i)];
            psi += (detail::kGl8.front[std::size_t(i)] + detail::kGl8.back[std::size_t(i)]) *
                   detail::ExpUnit{}((a + 0.5 * d * x) * x);
        }
        return psi;
    }
    return psiClosed(a, b, std::exp(-0.5 * (a + b)));
}

}  // namespace tetcast
