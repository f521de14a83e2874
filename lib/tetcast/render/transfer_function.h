#pragma once
/// @file transfer_function.h
/// @brief The 1D transfer function of the render model (spec section 3): control points
/// (v, r, g, b, sigma), piecewise linear between them, clamped beyond.
#include <array>
#include <vector>

namespace tetcast {

struct TfSample {
    double r = 0, g = 0, b = 0;  ///< linear colour, >= 0
    double sigma = 0;           ///< extinction per world unit, >= 0
};

class TransferFunction {
public:
    TransferFunction() = default;
    /// @throws ValueError if empty, values not strictly increasing, negative colour or sigma,
    /// or anything non-finite. `what` names the control point.
    explicit TransferFunction(std::vector<double> values, std::vector<TfSample> samples);

    std::size_t size() const { return mValues.size(); }
    const std::vector<double>& values() const { return mValues; }
    const std::vector<TfSample>& samples() const { return mSamples; }

    /// Colour and extinction at scalar v (clamped outside the control points).
    TfSample operator()(double v) const;
    /// Largest sigma of all control points.
    double maxSigma() const;

private:
    std::vector<double> mValues;
    std::vector<TfSample> mSamples;
};

}  // namespace tetcast
