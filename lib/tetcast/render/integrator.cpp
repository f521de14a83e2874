#include <tetcast/render/integrator.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <memory>

#include <boost/math/quadrature/gauss_kronrod.hpp>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include <tetcast/core/error.h>
#include <tetcast/render/detail/integrator_access.h>
#include <tetcast/render/detail/kernels.h>
#include <tetcast/render/detail/preintegration_table.h>
#include <tetcast/render/detail/segment_weights.h>

namespace tetcast {

namespace {

/// Transmittance below this is flushed to 0: it changes a pixel by < 1e-300 * max colour and
/// keeps long opaque rays out of denormal arithmetic.
constexpr double kMinTransmittance = detail::IntegratorAccess::kMinTransmittance;
/// Below this piece depth the preintegrated kind uses the series (the table's relative error
/// grows as the depth goes to 0).
constexpr double kSeriesDepth = 1e-3;
constexpr int kMaxSamples = 65536;

/// Number of control points <= v (TransferFunction::upperIndex), trying `hint` first: two
/// comparisons where a ray's next segment starts in the interval its last one ended in.
inline std::size_t upperIndexFrom(const TransferFunction& tf, double v, std::size_t hint) {
    const double* x = tf.values().data();
    const std::size_t n = tf.size();
    if (hint <= n && (hint == 0 || x[hint - 1] <= v) && (hint == n || v < x[hint])) return hint;
    return tf.upperIndex(v);
}

/// Calls piece(front sample, back sample, piece length) for each linear piece of the segment,
/// front to back: the segment is split wherever the scalar crosses a control point strictly
/// inside it. Allocates nothing; the control points are walked incrementally. With a cursor,
/// the front sample is taken from it where it holds vf in the same interval, and it is left
/// holding the back sample.
template <typename PieceFn>
inline void forEachPiece(const TransferFunction& tf, double vf, double vb, double length,
                         TfCursor* cursor, PieceFn&& piece) {
    const double* v = tf.values().data();
    const TfSample* s = tf.samples().data();
    const std::size_t n = tf.size();
    const bool cached = cursor && cursor->v == vf;
    // v[j-1] <= vf < v[j]
    const std::size_t j = cached ? upperIndexFrom(tf, vf, cursor->interval) : tf.upperIndex(vf);
    auto frontAt = [&](std::size_t jf) {
        return cached && cursor->interval == jf ? cursor->sample : tf.evalInterval(jf, vf);
    };
    auto backAt = [&](std::size_t jb) {
        const TfSample out = tf.evalInterval(jb, vb);
        if (cursor) *cursor = TfCursor{vb, jb, out};
        return out;
    };
    if (vb > vf) {
        if (j >= n || v[j] >= vb) {
            const TfSample front = frontAt(j);
            piece(front, backAt(j), length);
            return;
        }
        const double span = vb - vf;
        TfSample front = frontAt(j);
        double u0 = 0;
        std::size_t k = j;
        for (; k < n && v[k] < vb; ++k) {
            double u = (v[k] - vf) / span;
            u = u > u0 ? (u < 1 ? u : 1) : u0;
            piece(front, s[k], (u - u0) * length);
            front = s[k];
            u0 = u;
        }
        piece(front, backAt(k), (1 - u0) * length);
    } else if (vb < vf) {
        // Interval j2 holds vf from below: v[j2-1] < vf <= v[j2].
        const std::size_t j2 = (j > 0 && v[j - 1] == vf) ? j - 1 : j;
        if (j2 == 0 || v[j2 - 1] <= vb) {
            const TfSample front = frontAt(j2);
            piece(front, backAt(j2), length);
            return;
        }
        const double span = vf - vb;
        TfSample front = frontAt(j2);
        double u0 = 0;
        std::size_t k = j2;
        for (; k > 0 && v[k - 1] > vb; --k) {
            double u = (vf - v[k - 1]) / span;
            u = u > u0 ? (u < 1 ? u : 1) : u0;
            piece(front, s[k - 1], (u - u0) * length);
            front = s[k - 1];
            u0 = u;
        }
        piece(front, backAt(k), (1 - u0) * length);
    } else {
        const TfSample c = frontAt(j);
        if (cursor) *cursor = TfCursor{vb, j, c};
        piece(c, c, length);
    }
}

inline void composite(RayAccumulator& acc, double r, double g, double b, double zeta) {
    const double t = acc.transmittance;
    acc.r += t * r;
    acc.g += t * g;
    acc.b += t * b;
    const double next = t * zeta;
    acc.transmittance = next >= kMinTransmittance ? next : 0;
}

/// Homogeneous segment: exact for constant colour and extinction.
inline void compositeHomogeneous(const TfSample& c, double length, RayAccumulator& acc) {
    const double x = c.sigma * length;
    // One transcendental, accurate both ways: expm1 where alpha is small, exp where T is.
    double alpha, zeta;
    if (x < 0.5) {
        alpha = -std::expm1(-x);
        zeta = 1 - alpha;
    } else {
        zeta = std::exp(-x);
        alpha = 1 - zeta;
    }
    composite(acc, c.r * alpha, c.g * alpha, c.b * alpha, zeta);
}

/// Whether a segment adds anything: a finite positive length, finite values, and light left.
inline bool segmentCounts(double vFront, double vBack, double length, const RayAccumulator& acc) {
    return length > 0 && length <= DBL_MAX && std::isfinite(vFront) && std::isfinite(vBack) &&
           acc.transmittance > 0;
}

inline void compositeWeights(const TfSample& f, const TfSample& b, const SegmentWeights& w,
                             RayAccumulator& acc) {
#if defined(__AVX2__)
    // composite's operations with the channels a lane each (the same bits); lane 3 of the sum
    // is sigma's, replaced by the transmittance.
    static_assert(sizeof(RayAccumulator) == 4 * sizeof(double), "RayAccumulator layout");
    const __m256d c = _mm256_add_pd(_mm256_mul_pd(_mm256_loadu_pd(&f.r), _mm256_set1_pd(w.front)),
                                    _mm256_mul_pd(_mm256_loadu_pd(&b.r), _mm256_set1_pd(w.back)));
    const double t = acc.transmittance;
    const __m256d sum = _mm256_add_pd(_mm256_loadu_pd(&acc.r), _mm256_mul_pd(_mm256_set1_pd(t), c));
    const double next = t * w.transmittance;
    const __m256d T = _mm256_set1_pd(next >= kMinTransmittance ? next : 0);
    _mm256_storeu_pd(&acc.r, _mm256_blend_pd(sum, T, 8));
#else
    composite(acc, f.r * w.front + b.r * w.back, f.g * w.front + b.g * w.back,
              f.b * w.front + b.b * w.back, w.transmittance);
#endif
}

/// The exact kind's piece: closed-form weights (segment_weights.h), composited.
struct ExactPiece {
    RayAccumulator& acc;
    void operator()(const TfSample& f, const TfSample& b, double len) const {
        if (len > 0) compositeWeights(f, b, segmentWeights(f.sigma * len, b.sigma * len), acc);
    }
};

/// W_b by the series of docs/numerics.md 1b (relative error ~1e-15 for max(a,b) < 1e-3).
inline double seriesBack(double a, double b) {
    const double a2 = a * a, b2 = b * b, ab = a * b;
    const double t1 = (a + 2 * b) / 6;
    const double t2 = (7 * a2 + 21 * ab + 12 * b2) / 120;
    const double t3 = (19 * a2 * a + 76 * a2 * b + 85 * a * b2 + 30 * b2 * b) / 1680;
    const double t4 =
        (187 * a2 * a2 + 935 * a2 * ab + 1545 * a2 * b2 + 1085 * ab * b2 + 280 * b2 * b2) / 120960;
    return t1 - t2 + t3 - t4;
}

inline SegmentWeights tableWeights(const PreintegrationTable& table, double a, double b) {
    SegmentWeights w;
    if (a < kSeriesDepth && b < kSeriesDepth) {
        const double oneMinusZeta = -std::expm1(-0.5 * (a + b));
        w.back = seriesBack(a, b);
        w.front = oneMinusZeta - w.back;
        w.transmittance = 1 - oneMinusZeta;
        return w;
    }
    const double zeta = std::exp(-0.5 * (a + b));
    double psi = table.psi(a, b);
    psi = psi > zeta ? (psi < 1 ? psi : 1) : zeta;
    w.front = 1 - psi;
    w.back = psi - zeta;
    w.transmittance = zeta;
    return w;
}

/// The render model's integral (docs/render-model.md section 4) of one linear piece by adaptive
/// Gauss-Kronrod, per channel, with the optical depth tau(u) = u (a + (b - a) u / 2) in closed
/// form (exact for linear sigma).
void referencePiece(const TfSample& f, const TfSample& bk, double length, RayAccumulator& acc) {
    const double a = std::fmin(f.sigma * length, 1e200);
    const double b = std::fmin(bk.sigma * length, 1e200);
    const double d = b - a;
    auto tau = [a, d](double u) { return u * (a + 0.5 * d * u); };
    // Beyond optical depth 200 the integrand is below e^-200 of its peak: stop there.
    constexpr double kTauEnd = 200;
    double uEnd = 1;
    if (tau(1) > kTauEnd) {
        double lo = 0, hi = 1;
        for (int it = 0; it < 200 && hi - lo > 1e-17 * hi; ++it) {
            const double mid = 0.5 * (lo + hi);
            (tau(mid) > kTauEnd ? hi : lo) = mid;
        }
        uEnd = hi;
    }
    auto channel = [&](double cf, double cb) {
        if (cf == 0 && cb == 0) return 0.0;
        auto integrand = [&](double u) {
            return (cf + (cb - cf) * u) * (a + d * u) * std::exp(-tau(u));
        };
        return boost::math::quadrature::gauss_kronrod<double, 31>::integrate(integrand, 0.0, uEnd,
                                                                             15, 1e-13);
    };
    composite(acc, channel(f.r, bk.r), channel(f.g, bk.g), channel(f.b, bk.b),
              std::exp(-0.5 * (a + b)));
}

/// Whether a counting segment is one piece in the interval of the cursor's sample, which holds
/// vFront. A cursor is only meaningful to the integrator that wrote it; the bound check keeps
/// one kept across transfer functions from reading past this one's intervals.
inline bool continuesInInterval(const TransferFunction& tf, const TfCursor& cursor, double vFront,
                                double vBack, double length, const RayAccumulator& acc) {
    const std::size_t j = cursor.interval;
    if (j > tf.size()) return false;
    const double lo = tf.intervalLo(j), hi = tf.intervalHi(j);
    // One branch: all the comparisons are evaluated (cursor.v is finite or NaN, so equality
    // makes vFront finite).
    return bool(int(cursor.v == vFront) & int(lo <= vFront) & int(vFront < hi) & int(lo <= vBack) &
                int(vBack <= hi) & int(std::fabs(vBack) <= DBL_MAX) & int(length > 0) &
                int(length <= DBL_MAX) & int(acc.transmittance > 0));
}

bool parseCount(const std::string& digits, int& out) {
    if (digits.empty() || digits.size() > 7) return false;
    int n = 0;
    for (char ch : digits) {
        if (ch < '0' || ch > '9') return false;
        n = n * 10 + (ch - '0');
    }
    out = n;
    return true;
}

}  // namespace

IntegratorSpec IntegratorSpec::parse(const std::string& text) {
    IntegratorSpec spec;
    const std::size_t colon = text.find(':');
    const std::string name = text.substr(0, colon);
    const bool hasCount = colon != std::string::npos;
    const std::string count = hasCount ? text.substr(colon + 1) : std::string();
    auto bad = [&text](const char* why) -> IntegratorSpec {
        fail<ValueError>("integrator \"", text, "\": ", why,
                         " (expected exact, constant, preintegrated[:N], sampled:N or reference)");
    };
    if (name == "exact" || name == "constant" || name == "reference") {
        if (hasCount) return bad("takes no parameter");
        spec.kind = name == "exact"      ? IntegratorKind::Exact
                    : name == "constant" ? IntegratorKind::Constant
                                         : IntegratorKind::Reference;
        return spec;
    }
    if (name == "sampled") {
        spec.kind = IntegratorKind::Sampled;
        if (hasCount &&
            (!parseCount(count, spec.samples) || spec.samples < 1 || spec.samples > kMaxSamples)) {
            return bad("the sample count must be an integer from 1 to 65536");
        }
        return spec;
    }
    if (name == "preintegrated") {
        spec.kind = IntegratorKind::Preintegrated;
        if (hasCount &&
            (!parseCount(count, spec.tableSize) || spec.tableSize < PreintegrationTable::MIN_SIZE ||
             spec.tableSize > PreintegrationTable::MAX_SIZE)) {
            return bad("the table size must be an integer from 2 to 4096");
        }
        return spec;
    }
    return bad("unknown integrator");
}

std::string IntegratorSpec::toString() const {
    switch (kind) {
        case IntegratorKind::Exact:
            return "exact";
        case IntegratorKind::Constant:
            return "constant";
        case IntegratorKind::Preintegrated:
            return tableSize == IntegratorSpec().tableSize
                       ? std::string("preintegrated")
                       : "preintegrated:" + std::to_string(tableSize);
        case IntegratorKind::Sampled:
            return "sampled:" + std::to_string(samples);
        case IntegratorKind::Reference:
            return "reference";
    }
    return "unknown";
}

struct SegmentIntegrator::Impl {
    std::shared_ptr<const PreintegrationTable> table;
};

SegmentIntegrator::SegmentIntegrator(const TransferFunction& tf, const IntegratorSpec& spec)
    : mTf(&tf), mSpec(spec) {
    if (tf.size() == 0) fail<ValueError>("integrator: the transfer function has no control points");
    if (spec.kind == IntegratorKind::Sampled && (spec.samples < 1 || spec.samples > kMaxSamples)) {
        fail<ValueError>("integrator: sample count ", spec.samples, " is outside [1, ", kMaxSamples,
                         "]");
    }
    auto impl = std::make_unique<Impl>();
    if (spec.kind == IntegratorKind::Preintegrated) {
        impl->table = PreintegrationTable::shared(spec.tableSize);
    }
    mImpl = impl.release();
}

SegmentIntegrator::~SegmentIntegrator() {
    delete mImpl;
}

SegmentIntegrator::SegmentIntegrator(SegmentIntegrator&& other) noexcept
    : mTf(other.mTf), mSpec(other.mSpec), mImpl(other.mImpl) {
    other.mImpl = nullptr;
}

SegmentIntegrator& SegmentIntegrator::operator=(SegmentIntegrator&& other) noexcept {
    if (this != &other) {
        delete mImpl;
        mTf = other.mTf;
        mSpec = other.mSpec;
        mImpl = other.mImpl;
        other.mImpl = nullptr;
    }
    return *this;
}

std::size_t SegmentIntegrator::memoryBytes() const {
    return mImpl && mImpl->table ? mImpl->table->memoryBytes() : 0;
}

void SegmentIntegrator::integrate(double vFront, double vBack, double length,
                                  RayAccumulator& acc) const {
    integrateImpl(vFront, vBack, length, acc, nullptr);
}

void SegmentIntegrator::integrate(double vFront, double vBack, double length, RayAccumulator& acc,
                                  TfCursor& cursor) const {
    // The renderer's call. Most segments start where the last one ended (the cursor holds
    // vFront) and stay in that interval of the transfer function: then the segment is one
    // piece whose front sample is the cursor's, as forEachPiece would find it. Here and not in
    // forEachPiece: there GCC no longer inlines the weights into it (callgrind, group: 6.52G
    // against 6.25G instructions).
    if (mSpec.kind == IntegratorKind::Exact &&
        continuesInInterval(*mTf, cursor, vFront, vBack, length, acc)) {
        const TfSample back = mTf->evalInterval(cursor.interval, vBack);
        ExactPiece{acc}(cursor.sample, back, length);
        cursor.v = vBack;
        cursor.sample = back;
        return;
    }
    integrateImpl(vFront, vBack, length, acc, &cursor);
}

void SegmentIntegrator::integrateBatch(const SegmentJob* jobs, std::size_t n) const {
    kernels::active().integrateBatch(*this, jobs, n);
}

void SegmentIntegrator::integrateLanes(const LaneIntegrals& s, const int* masks,
                                       std::size_t groups) const {
    kernels::active().integrateLanes(*this, s, masks, groups);
}

void SegmentIntegrator::loadLane(const LaneIntegrals& s, std::size_t i, const RayAccumulator& acc,
                                 const TfCursor& cursor) const {
    auto put = [&](int field, double x) { s.at(field, i) = x; };
    put(LaneIntegrals::R, acc.r);
    put(LaneIntegrals::G, acc.g);
    put(LaneIntegrals::B, acc.b);
    put(LaneIntegrals::T, acc.transmittance);
    put(LaneIntegrals::CursorV, cursor.v);
    put(LaneIntegrals::CursorInterval, double(cursor.interval));
    put(LaneIntegrals::CursorR, cursor.sample.r);
    put(LaneIntegrals::CursorG, cursor.sample.g);
    put(LaneIntegrals::CursorB, cursor.sample.b);
    put(LaneIntegrals::CursorSigma, cursor.sample.sigma);
    // The cursor's interval, as prepare4 reads it; one out of range fails its check (NaN lo).
    const TransferFunction& tf = *mTf;
    const bool inRange = cursor.interval <= tf.size();
    const auto& I = tf.mIntervals[inRange ? cursor.interval : 0];
    put(LaneIntegrals::Lo, inRange ? I.lo : std::numeric_limits<double>::quiet_NaN());
    put(LaneIntegrals::Hi, I.hi);
    put(LaneIntegrals::InvWidth, I.invWidth);
    const double* base = &I.base.r;
    const double* slope = &I.slope.r;
    for (int c = 0; c < 4; ++c) {
        put(LaneIntegrals::BaseR + c, base[c]);
        put(LaneIntegrals::SlopeR + c, slope[c]);
    }
}

void SegmentIntegrator::storeLane(const LaneIntegrals& s, std::size_t i, RayAccumulator& acc,
                                  TfCursor& cursor) const {
    auto get = [&](int field) { return s.at(field, i); };
    acc.r = get(LaneIntegrals::R);
    acc.g = get(LaneIntegrals::G);
    acc.b = get(LaneIntegrals::B);
    acc.transmittance = get(LaneIntegrals::T);
    cursor.v = get(LaneIntegrals::CursorV);
    cursor.interval = std::size_t(get(LaneIntegrals::CursorInterval));
    cursor.sample.r = get(LaneIntegrals::CursorR);
    cursor.sample.g = get(LaneIntegrals::CursorG);
    cursor.sample.b = get(LaneIntegrals::CursorB);
    cursor.sample.sigma = get(LaneIntegrals::CursorSigma);
}

void SegmentIntegrator::integrateImpl(double vFront, double vBack, double length,
                                      RayAccumulator& acc, TfCursor* cursor) const {
    if (!segmentCounts(vFront, vBack, length, acc)) return;
    const TransferFunction& tf = *mTf;
    switch (mSpec.kind) {
        case IntegratorKind::Exact:
            forEachPiece(tf, vFront, vBack, length, cursor, ExactPiece{acc});
            return;
        case IntegratorKind::Constant:
            compositeHomogeneous(tf(0.5 * vFront + 0.5 * vBack), length, acc);
            return;
        case IntegratorKind::Preintegrated: {
            const PreintegrationTable& table = *mImpl->table;
            forEachPiece(tf, vFront, vBack, length, cursor,
                         [&acc, &table](const TfSample& f, const TfSample& b, double len) {
                             if (len > 0) {
                                 compositeWeights(
                                     f, b, tableWeights(table, f.sigma * len, b.sigma * len), acc);
                             }
                         });
            return;
        }
        case IntegratorKind::Sampled: {
            const int n = mSpec.samples;
            const double step = length / n;
            for (int i = 0; i < n && acc.transmittance > 0; ++i) {
                const double u = (i + 0.5) / n;
                compositeHomogeneous(tf(vFront * (1 - u) + vBack * u), step, acc);
            }
            return;
        }
        case IntegratorKind::Reference:
            forEachPiece(tf, vFront, vBack, length, nullptr,
                         [&acc](const TfSample& f, const TfSample& b, double len) {
                             if (len > 0) referencePiece(f, b, len, acc);
                         });
            return;
    }
}

void SegmentIntegrator::integrateConstant(double v, double length, RayAccumulator& acc) const {
    if (!(length > 0 && length <= DBL_MAX) || !std::isfinite(v) || !(acc.transmittance > 0)) {
        return;
    }
    compositeHomogeneous((*mTf)(v), length, acc);
}

}  // namespace tetcast
