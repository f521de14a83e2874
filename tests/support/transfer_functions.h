#pragma once
/// @file transfer_functions.h
/// @brief The transfer functions the tests and the benchmarks share, each named after its
/// shape. `sigma` (or `sigmaScale`) scales the extinction of every control point.
#include <vector>

#include <tetcast/render/transfer_function.h>

namespace tetcast::test {

/// A transfer function from rows {value, r, g, b, sigma}, values ascending.
inline TransferFunction tfFromRows(const std::vector<std::vector<double>>& rows) {
    std::vector<double> v;
    std::vector<TfSample> s;
    for (const auto& r : rows) {
        v.push_back(r[0]);
        s.push_back({r[1], r[2], r[3], r[4]});
    }
    return TransferFunction(v, s);
}

/// Smooth: five control points over [0, 1], colour and extinction all varying.
inline TransferFunction smoothTf(double sigma) {
    return tfFromRows({{0.0, 0.1, 0.2, 0.9, 0.2 * sigma},
                       {0.2, 0.3, 0.8, 0.4, 1.0 * sigma},
                       {0.45, 1.0, 0.6, 0.1, 0.5 * sigma},
                       {0.7, 0.2, 0.3, 0.7, 2.0 * sigma},
                       {1.0, 0.9, 0.9, 0.2, 0.1 * sigma}});
}

/// A spike of width 1e-3 at v = 0.5 over nothing: zero colour and extinction elsewhere.
inline TransferFunction isolatedSpikeTf(double sigma) {
    return tfFromRows({{0.0, 0, 0, 0, 0},
                       {0.4995, 0, 0, 0, 0},
                       {0.5, 1.0, 0.5, 0.25, sigma},
                       {0.5005, 0, 0, 0, 0},
                       {1.0, 0, 0, 0, 0}});
}

/// A spike of width 1e-3 at v = 0.5 over a faint haze (extinction 0.02 sigma elsewhere).
inline TransferFunction hazeSpikeTf(double sigma) {
    return tfFromRows({{0.0, 0.05, 0.05, 0.1, 0.02 * sigma},
                       {0.4995, 0.05, 0.05, 0.1, 0.02 * sigma},
                       {0.5, 1.0, 0.5, 0.25, sigma},
                       {0.5005, 0.05, 0.05, 0.1, 0.02 * sigma},
                       {1.0, 0.05, 0.05, 0.1, 0.02 * sigma}});
}

/// A jump at v = 0.5, 1e-9 wide: dim blue and thin below, bright red and dense above.
inline TransferFunction jumpTf(double sigma) {
    return tfFromRows({{0.0, 0.1, 0.1, 0.8, 0.1 * sigma},
                       {0.5, 0.1, 0.1, 0.8, 0.1 * sigma},
                       {0.5 + 1e-9, 1.0, 0.2, 0.1, sigma},
                       {1.0, 1.0, 0.2, 0.1, sigma}});
}

/// A step at v = 0.55, 1e-4 wide: thin blue below, ten times denser orange above.
inline TransferFunction narrowStepTf(double sigma) {
    return tfFromRows({{0.0, 0.1, 0.3, 0.8, 0.1 * sigma},
                       {0.55, 0.1, 0.3, 0.8, 0.1 * sigma},
                       {0.5501, 0.9, 0.5, 0.1, 1.0 * sigma},
                       {1.0, 0.9, 0.5, 0.1, 1.0 * sigma}});
}

/// Three control points (blue, orange, yellow at 0, 0.5, 1), extinction 0.5, 1.5 and 0.8
/// times `sigmaScale`: the renderer tests' default.
inline TransferFunction threeStopTf(double sigmaScale = 2.0) {
    return TransferFunction({0.0, 0.5, 1.0}, {{0.1, 0.2, 0.9, 0.5 * sigmaScale},
                                              {0.9, 0.6, 0.2, 1.5 * sigmaScale},
                                              {1.0, 1.0, 0.3, 0.8 * sigmaScale}});
}

/// Three control points at 0, 0.4 and 1, extinction 1 to 3: the ISA and lanes comparisons'.
inline TransferFunction skewedThreeStopTf() {
    return TransferFunction({0.0, 0.4, 1.0},
                            {{0.1, 0.2, 0.9, 1.0}, {0.9, 0.6, 0.2, 3.0}, {1.0, 1.0, 0.3, 1.6}});
}

}  // namespace tetcast::test
