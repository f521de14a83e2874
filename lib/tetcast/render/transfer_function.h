#pragma once
/// @file transfer_function.h
/// @brief The 1D transfer function of the render model (spec section 3): control points
/// (v, r, g, b, sigma), piecewise linear between them, clamped beyond.
///
/// Lookup is O(1) on average: a uniform bucket grid over [v_0, v_{n-1}] stores, per bucket,
/// the number of control points at or below the bucket's start, and a short forward scan
/// finishes the search (binary search where the value range is not finite).
#include <algorithm>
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
    /// The ends of the intervals, size() + 2 values: interval j is [bounds[j], bounds[j+1]),
    /// with -inf and +inf for the clamped ends.
    const double* intervalBounds() const { return mBounds.data(); }

  private:
    void buildLookup();

    std::vector<double> mValues;
    std::vector<TfSample> mSamples;
    std::vector<double> mBounds;          ///< -inf, the values, +inf
    std::vector<double> mInvWidth;        ///< 1 / (v_j - v_{j-1}) for interval j (index j-1)
    std::vector<std::uint32_t> mBuckets;  ///< upper index of each bucket's start value
    double mBucketScale = 0;              ///< buckets per unit of v; 0: use binary search
};

inline std::size_t TransferFunction::upperIndex(double v) const {
    const std::size_t n = mValues.size();
    if (n == 0 || !(v >= mValues[0])) return 0;  // also NaN
    if (v >= mValues[n - 1]) return n;
    if (mBucketScale == 0) {
        return std::size_t(std::upper_bound(mValues.begin(), mValues.end(), v) - mValues.begin());
    }
    auto bucket = std::size_t((v - mValues[0]) * mBucketScale);
    bucket = std::min(bucket, mBuckets.size() - 1);
    // The bucket start may round above v by an ulp: step back before scanning forward.
    std::size_t j = mBuckets[bucket];
    while (j > 0 && mValues[j - 1] > v) --j;
    while (j < n && mValues[j] <= v) ++j;
    return j;
}

inline TfSample TransferFunction::evalInterval(std::size_t j, double v) const {
    const std::size_t n = mSamples.size();
    if (n == 0) return {};
    if (j == 0) return mSamples[0];
    if (j >= n) return mSamples[n - 1];
    const TfSample& s0 = mSamples[j - 1];
    const TfSample& s1 = mSamples[j];
    double t = (v - mValues[j - 1]) * mInvWidth[j - 1];
    t = t > 0 ? (t < 1 ? t : 1) : 0;  // also maps NaN to 0
    TfSample out;
    out.r = s0.r + t * (s1.r - s0.r);
    out.g = s0.g + t * (s1.g - s0.g);
    out.b = s0.b + t * (s1.b - s0.b);
    out.sigma = std::max(0.0, s0.sigma + t * (s1.sigma - s0.sigma));
    return out;
}

}  // namespace tetcast
