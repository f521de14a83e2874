#pragma once
/// @file transfer_function.h
/// @brief The 1D transfer function of the render model (docs/render-model.md section 3): control
/// points (v, r, g, b, sigma), piecewise linear between them, clamped beyond.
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

namespace detail {
struct IntegratorAccess;
}

/// Four doubles in this order: evalInterval and the integrator read them as one SIMD register.
struct TfSample {
    double r = 0, g = 0, b = 0;  ///< linear colour, >= 0
    double sigma = 0;            ///< extinction per world unit, >= 0
};
static_assert(sizeof(TfSample) == 4 * sizeof(double), "TfSample layout");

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
    /// The ends [lo, hi) of interval j <= size(): -inf and +inf at the clamped ends.
    double intervalLo(std::size_t j) const { return mIntervals[j].lo; }
    double intervalHi(std::size_t j) const { return mIntervals[j].hi; }

  private:
    // integrateBatch, integrateLanes and loadLane read the intervals directly.
    friend class SegmentIntegrator;
    friend struct detail::IntegratorAccess;
    void buildLookup();

    std::vector<double> mValues;
    std::vector<TfSample> mSamples;
    /// Interval j, [lo, hi), as evalInterval reads it: `base` plus t times `slope`, with
    /// t = (v - lo) * invWidth clamped to [0, 1]. The clamped ends have a zero slope and
    /// invWidth (their t is 0, or NaN for the infinite lo, which the clamp maps to 0).
    struct Interval {
        TfSample base;          ///< sample j-1 (the end's own sample at the ends)
        TfSample slope;         ///< sample j - sample j-1, channel by channel
        double lo = 0, hi = 0;  ///< v_{j-1} and v_j; -inf and +inf at the ends
        double invWidth = 0;    ///< 1 / (v_j - v_{j-1}), 0 where that is not finite
    };
    std::vector<Interval> mIntervals;     ///< size() + 1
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
    if (mIntervals.empty()) return {};
    const Interval& I = mIntervals[std::min(j, mIntervals.size() - 1)];
    double t = (v - I.lo) * I.invWidth;
    t = t > 0 ? (t < 1 ? t : 1) : 0;  // also maps NaN to 0
    TfSample out;
    out.r = I.base.r + t * I.slope.r;
    out.g = I.base.g + t * I.slope.g;
    out.b = I.base.b + t * I.slope.b;
    out.sigma = std::max(0.0, I.base.sigma + t * I.slope.sigma);
    return out;
}

}  // namespace tetcast
