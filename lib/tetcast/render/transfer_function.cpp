#include <tetcast/render/transfer_function.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <tetcast/core/error.h>

namespace tetcast {

namespace {

void checkEntry(std::size_t k, const char* name, double x) {
    if (!std::isfinite(x)) {
        fail<ValueError>("transfer function: control point ", k, ": ", name, " is not finite (", x,
                         ")");
    }
    if (x < 0) {
        fail<ValueError>("transfer function: control point ", k, ": ", name, " is negative (", x,
                         ")");
    }
}

}  // namespace

TransferFunction::TransferFunction(std::vector<double> values, std::vector<TfSample> samples)
    : mValues(std::move(values)), mSamples(std::move(samples)) {
    if (mValues.empty()) {
        fail<ValueError>("transfer function: no control points (at least one is needed)");
    }
    if (mValues.size() != mSamples.size()) {
        fail<ValueError>("transfer function: ", mValues.size(), " values but ", mSamples.size(),
                         " samples");
    }
    if (mValues.size() > std::size_t(UINT32_MAX)) {
        fail<ValueError>("transfer function: too many control points (", mValues.size(), ")");
    }
    for (std::size_t k = 0; k < mValues.size(); ++k) {
        if (!std::isfinite(mValues[k])) {
            fail<ValueError>("transfer function: control point ", k, ": value is not finite (",
                             mValues[k], ")");
        }
        if (k > 0 && !(mValues[k] > mValues[k - 1])) {
            fail<ValueError>("transfer function: control point ", k, ": value ", mValues[k],
                             " is not greater than the previous value ", mValues[k - 1],
                             " (values must be strictly increasing)");
        }
        checkEntry(k, "red", mSamples[k].r);
        checkEntry(k, "green", mSamples[k].g);
        checkEntry(k, "blue", mSamples[k].b);
        checkEntry(k, "sigma", mSamples[k].sigma);
    }
    buildLookup();
}

void TransferFunction::buildLookup() {
    const std::size_t n = mValues.size();
    constexpr double kInf = std::numeric_limits<double>::infinity();
    mIntervals.assign(n + 1, Interval{});
    mIntervals[0].base = mSamples[0];
    mIntervals[0].lo = -kInf;
    mIntervals[0].hi = mValues[0];
    mIntervals[n].base = mSamples[n - 1];
    mIntervals[n].lo = mValues[n - 1];
    mIntervals[n].hi = kInf;
    for (std::size_t j = 1; j < n; ++j) {
        Interval& I = mIntervals[j];
        const TfSample &s0 = mSamples[j - 1], &s1 = mSamples[j];
        I.base = s0;
        I.slope = {s1.r - s0.r, s1.g - s0.g, s1.b - s0.b, s1.sigma - s0.sigma};
        I.lo = mValues[j - 1];
        I.hi = mValues[j];
        // A width that underflows to 0 or overflows makes 1/w non-finite: those intervals
        // are then evaluated at their ends only (clamped t), still within the samples.
        const double w = mValues[j] - mValues[j - 1];
        const double inv = 1.0 / w;
        I.invWidth = std::isfinite(inv) ? inv : 0.0;
    }
    mBuckets.clear();
    mBucketScale = 0;
    if (n < 2) return;
    const double span = mValues[n - 1] - mValues[0];
    const std::size_t count = std::clamp<std::size_t>(4 * n, 16, 1 << 16);
    const double scale = double(count) / span;
    if (!std::isfinite(span) || !std::isfinite(scale) || scale <= 0) return;
    mBuckets.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
        const double start = mValues[0] + double(i) / scale;
        mBuckets[i] = std::uint32_t(std::upper_bound(mValues.begin(), mValues.end(), start) -
                                    mValues.begin());
    }
    mBucketScale = scale;
}

TfSample TransferFunction::operator()(double v) const {
    return evalInterval(upperIndex(v), v);
}

double TransferFunction::maxSigma() const {
    double m = 0;
    for (const TfSample& s : mSamples) m = std::max(m, s.sigma);
    return m;
}

double TransferFunction::maxColour() const {
    double m = 0;
    for (const TfSample& s : mSamples) m = std::max({m, s.r, s.g, s.b});
    return m;
}

}  // namespace tetcast
