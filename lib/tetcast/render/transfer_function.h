#pragma once
/// @file transfer_function.h
/// @brief The 1D transfer function of the render model (spec section 3): control points
/// (v, r, g, b, sigma), piecewise linear between them, clamped beyond.
///
/// Lookup is O(1) on average: a uniform bucket grid over [v_0, v_{n-1}] stores, per bucket,
/// the number of control points at or below the bucket's start, and a short forward scan
/// finishes the search (binary search where the value range is not finite).
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tetcast {

struct TfSample {
    double r = 0, g = 0, b = 0;  ///< linear colour, >= 0
    double sigma = 0;            ///< extinction per world unit, >= 0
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

    /// Colour and extinction at scalar v (clamped outside the control points). An empty
    /// function gives a zero sample; a NaN v gives the first control point's sample.
    TfSample operator()(double v) const;
    /// Largest sigma of all control points.
    double maxSigma() const;
    /// Largest colour channel of all control points (bounds every pixel under the model).
    double maxColour() const;

    /// Number of control points with value <= v (what std::upper_bound gives), in O(1) on
    /// average. 0 for a NaN v.
    std::size_t upperIndex(double v) const;
    /// The sample at v, v known to lie in interval `j` (between control points j-1 and j;
    /// 0 and size() are the clamped ends): no search.
    TfSample evalInterval(std::size_t j, double v) const;

  private:
    void buildLookup();

    std::vector<double> mValues;
    std::vector<TfSample> mSamples;
    std::vector<double> mInvWidth;        ///< 1 / (v_j - v_{j-1}) for interval j (index j-1)
    std::vector<std::uint32_t> mBuckets;  ///< upper index of each bucket's start value
    double mBucketScale = 0;              ///< buckets per unit of v; 0: use binary search
};

}  // namespace tetcast
