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
#include <tetcast/render/preintegration_table.h>
#include <tetcast/render/segment_weights.h>
#include <tetcast/render/simd_transpose.h>

namespace tetcast {

namespace {

/// Transmittance below this is flushed to 0: it changes a pixel by < 1e-300 * max colour and
/// keeps long opaque rays out of denormal arithmetic.
constexpr double kMinTransmittance = 1e-300;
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

/// The spec integral of one linear piece by adaptive Gauss-Kronrod, per channel, with the
/// optical depth tau(u) = u (a + (b - a) u / 2) in closed form (exact for linear sigma).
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

#if defined(__AVX2__)
namespace {
inline __m256d select(__m256d mask, __m256d yes, __m256d no) {
    return _mm256_blendv_pd(no, yes, mask);
}

/// x > 0 ? (x < hi ? x : hi) : 0, lane by lane (NaN: 0): clampDepth's and evalInterval's clamps.
/// max_pd(x, 0) is x > 0 ? x : 0 (0 for NaN) and min_pd(y, hi) is y < hi ? y : hi, so the two
/// give those bits.
inline __m256d clampTo(__m256d x, double hi) {
    return _mm256_min_pd(_mm256_max_pd(x, _mm256_setzero_pd()), _mm256_set1_pd(hi));
}

/// All ones in the lanes of the low four bits of `mask`.
inline __m256d laneMask(int mask) {
    const __m256i bits = _mm256_setr_epi64x(1, 2, 4, 8);
    return _mm256_castsi256_pd(
        _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_set1_epi64x(mask), bits), bits));
}

/// Four rays' segments, one a lane, channels in registers: the segment (vFront, vBack, length),
/// the ray's accumulator (r, g, b, t) and cursor (v and sample), and the cursor interval's lo,
/// hi, invWidth, base and slope.
struct Batch4 {
    __m256d vf, vb, len;
    __m256d r, g, b, t;
    __m256d cv, fr, fg, fb, fs;
    __m256d lo, hi, inv;
    __m256d br, bg, bb, bs;  ///< the interval's base; on return, the sample at vBack
    __m256d sr, sg, sb, ss;
};

// integrate's fast path, lane by lane, in three parts. prepare4: the interval check
// (continuesInInterval), the back sample and the raw depths; returns the lanes of `candidates`
// that take the fast path (the others must take integrateImpl), their back samples (br..bs)
// updated. tierWeights4: segmentWeights' tiers (the closed form, depth > 1, lane by lane).
// composite4: the compositing into r, g, b, t.
// kSameBits (integrateBatch): the scalar operations in their order, so integrate's bits; each
// tier present among the four is computed for all four and kept where it applies. Otherwise
// (integrateLanes): one rule for all four, with fused multiply-adds, the deepest Gauss-Legendre
// tier present; the lanes' common case, every lane shallow enough for the series (99.7% of
// registers on the 4M-tet bench box, a throwaway build's count), integrateLanes takes to
// detail::LaneSeriesWeights before this is called.
// A tier is exact to its depth bound and beyond it for shallower pieces, so the accuracy is the
// same (Integrator.LanesAgreeWithIntegrate); the interval logic and back sample are integrate's
// bits.
__attribute__((always_inline)) inline int prepare4(Batch4& q, int candidates, __m256d& aRaw,
                                                   __m256d& bRaw) {
    const __m256d zero = _mm256_setzero_pd();
    const __m256d absMask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffff));
    __m256d cont = _mm256_cmp_pd(q.cv, q.vf, _CMP_EQ_OQ);
    cont = _mm256_and_pd(cont, _mm256_cmp_pd(q.lo, q.vf, _CMP_LE_OQ));
    cont = _mm256_and_pd(cont, _mm256_cmp_pd(q.vf, q.hi, _CMP_LT_OQ));
    cont = _mm256_and_pd(cont, _mm256_cmp_pd(q.lo, q.vb, _CMP_LE_OQ));
    cont = _mm256_and_pd(cont, _mm256_cmp_pd(q.vb, q.hi, _CMP_LE_OQ));
    cont = _mm256_and_pd(
        cont, _mm256_cmp_pd(_mm256_and_pd(q.vb, absMask), _mm256_set1_pd(DBL_MAX), _CMP_LE_OQ));
    cont = _mm256_and_pd(cont, _mm256_cmp_pd(q.len, zero, _CMP_GT_OQ));
    cont = _mm256_and_pd(cont, _mm256_cmp_pd(q.len, _mm256_set1_pd(DBL_MAX), _CMP_LE_OQ));
    cont = _mm256_and_pd(cont, _mm256_cmp_pd(q.t, zero, _CMP_GT_OQ));
    const int fast = _mm256_movemask_pd(cont) & candidates;
    if (!fast) return 0;
    // evalInterval(interval, vBack).
    const __m256d u = clampTo(_mm256_mul_pd(_mm256_sub_pd(q.vb, q.lo), q.inv), 1.0);
    q.br = _mm256_max_pd(_mm256_add_pd(q.br, _mm256_mul_pd(u, q.sr)), zero);
    q.bg = _mm256_max_pd(_mm256_add_pd(q.bg, _mm256_mul_pd(u, q.sg)), zero);
    q.bb = _mm256_max_pd(_mm256_add_pd(q.bb, _mm256_mul_pd(u, q.sb)), zero);
    q.bs = _mm256_max_pd(_mm256_add_pd(q.bs, _mm256_mul_pd(u, q.ss)), zero);
    // segmentWeights' depths.
    aRaw = _mm256_mul_pd(q.fs, q.len);
    bRaw = _mm256_mul_pd(q.bs, q.len);
    return fast;
}

/// The lanes of `fast` whose mean depth is within the series tier (their depths are then finite
/// and >= 0: the samples' sigma >= 0, 0 < length <= DBL_MAX).
inline int seriesLanes(__m256d aRaw, __m256d bRaw, int fast) {
    return _mm256_movemask_pd(_mm256_cmp_pd(_mm256_add_pd(aRaw, bRaw),
                                            _mm256_set1_pd(2 * detail::kSeriesDepth), _CMP_LE_OQ)) &
           fast;
}

template <bool kSameBits>
__attribute__((always_inline)) inline void tierWeights4(__m256d aRaw, __m256d bRaw, int fast,
                                                        detail::Lanes4& wf, detail::Lanes4& wb,
                                                        detail::Lanes4& wt) {
    const __m256d a = clampTo(aRaw, detail::kMaxDepth), b = clampTo(bRaw, detail::kMaxDepth);
    const __m256d depth = select(_mm256_cmp_pd(a, b, _CMP_GT_OQ), a, b);
    // segmentWeights' tiers: the series by mean depth, then Gauss-Legendre by max depth.
    const __m256d inSeries =
        _mm256_cmp_pd(_mm256_add_pd(a, b), _mm256_set1_pd(2 * detail::kSeriesDepth), _CMP_LE_OQ);
    const __m256d le6 = _mm256_andnot_pd(
        inSeries, _mm256_cmp_pd(depth, _mm256_set1_pd(detail::kGl6Depth), _CMP_LE_OQ));
    const __m256d le8 = _mm256_cmp_pd(depth, _mm256_set1_pd(detail::kGl8Depth), _CMP_LE_OQ);
    const __m256d in8 = _mm256_andnot_pd(_mm256_or_pd(inSeries, le6), le8);
    const int mSeries = _mm256_movemask_pd(inSeries) & fast;
    const int m6 = _mm256_movemask_pd(le6) & fast;
    const int m8 = _mm256_movemask_pd(in8) & fast;
    const int mDeep = fast & ~(mSeries | m6 | m8);
    const detail::Lanes4 A(a), Bd(b);
    wf = wb = wt = detail::Lanes4(0.0);
    auto keep = [&](__m256d m, const detail::Lanes4& f, const detail::Lanes4& k,
                    const detail::Lanes4& z) {
        wf = detail::Lanes4(select(m, f.v, wf.v));
        wb = detail::Lanes4(select(m, k.v, wb.v));
        wt = detail::Lanes4(select(m, z.v, wt.v));
    };
    if constexpr (kSameBits) {
        if (mSeries) {
            detail::Lanes4 f(0.0), k(0.0), z(0.0);
            detail::SeriesWeights{}(A, Bd, f, k, z);
            keep(inSeries, f, k, z);
        }
        if (m6) {
            detail::Lanes4 f(0.0), k(0.0), z(0.0);
            detail::glWeightsLanes<false>(detail::kGl6, A, Bd, detail::ExpSmall9{}, f, k, z);
            keep(le6, f, k, z);
        }
        if (m8) {
            detail::Lanes4 f(0.0), k(0.0), z(0.0);
            detail::glWeightsLanes<false>(detail::kGl8, A, Bd, detail::ExpUnit{}, f, k, z);
            keep(in8, f, k, z);
        }
    } else if (m8) {
        detail::glWeightsLanes<true>(detail::kGl8, A, Bd, detail::ExpUnit{}, wf, wb, wt);
    } else if (m6 | mSeries) {
        detail::glWeightsLanes<true>(detail::kGl6, A, Bd, detail::ExpSmall9{}, wf, wb, wt);
    }
    if (mDeep) {
        alignas(32) double fa[4], fb[4], ff[4], fk[4], fz[4];
        _mm256_store_pd(fa, a);
        _mm256_store_pd(fb, b);
        wf.store(ff);
        wb.store(fk);
        wt.store(fz);
        for (int k = 0; k < 4; ++k)
            if ((mDeep >> k) & 1) {
                const SegmentWeights w = detail::deepWeights(fa[k], fb[k]);
                ff[k] = w.front;
                fk[k] = w.back;
                fz[k] = w.transmittance;
            }
        wf = detail::Lanes4::load(ff);
        wb = detail::Lanes4::load(fk);
        wt = detail::Lanes4::load(fz);
    }
}

// compositeWeights, lane by lane.
__attribute__((always_inline)) inline void composite4(Batch4& q, const detail::Lanes4& wf,
                                                      const detail::Lanes4& wb,
                                                      const detail::Lanes4& wt) {
    auto channel = [&](__m256d acc, __m256d f, __m256d bk) {
        const __m256d c = _mm256_add_pd(_mm256_mul_pd(f, wf.v), _mm256_mul_pd(bk, wb.v));
        return _mm256_add_pd(acc, _mm256_mul_pd(q.t, c));
    };
    q.r = channel(q.r, q.fr, q.br);
    q.g = channel(q.g, q.fg, q.bg);
    q.b = channel(q.b, q.fb, q.bb);
    const __m256d next = _mm256_mul_pd(q.t, wt.v);
    q.t = select(_mm256_cmp_pd(next, _mm256_set1_pd(kMinTransmittance), _CMP_GE_OQ), next,
                 _mm256_setzero_pd());
}
}  // namespace
#endif

// Exact kind with AVX2: four jobs at a time, one a lane, through prepare4, tierWeights4 and
// composite4. A job that leaves the
// cursor's interval (or is empty, or has no light left) takes integrate's general path instead.
// Per-ray data (accumulator, cursor sample, interval) are four doubles each: loaded a ray a row
// and transposed, channels to registers.
void SegmentIntegrator::integrateBatch(const SegmentJob* jobs, std::size_t n) const {
#if defined(__AVX2__)
    if (mSpec.kind == IntegratorKind::Exact) {
        const TransferFunction& tf = *mTf;
        const std::size_t nIntervals = tf.size();  // interval indices 0..size()
        RayAccumulator spareAcc{0, 0, 0, 0};       // fills the lanes past the end (never stored)
        TfCursor spareCursor;
        const SegmentJob spare{0, 0, 0, &spareAcc, &spareCursor};
        for (std::size_t i0 = 0; i0 < n; i0 += 4) {
            const SegmentJob* J[4];
            const TransferFunction::Interval* I[4];
            int laneOk = 0;
            for (int k = 0; k < 4; ++k) {
                J[k] = i0 + std::size_t(k) < n ? &jobs[i0 + std::size_t(k)] : &spare;
                const std::size_t j = J[k]->cursor->interval;
                const bool inRange = j <= nIntervals;
                laneOk |= int(inRange && J[k] != &spare) << k;
                I[k] = &tf.mIntervals[inRange ? j : 0];
            }
            // Built in registers (set), not stored a double at a time and loaded as a vector:
            // that load would wait for the four stores to retire (no store forwarding).
            auto lanes = [&](auto field) {
                return _mm256_setr_pd(field(0), field(1), field(2), field(3));
            };
            Batch4 q;
            q.vf = lanes([&](int k) { return J[k]->vFront; });
            q.vb = lanes([&](int k) { return J[k]->vBack; });
            q.len = lanes([&](int k) { return J[k]->length; });
            q.cv = lanes([&](int k) { return J[k]->cursor->v; });
            q.lo = lanes([&](int k) { return I[k]->lo; });
            q.hi = lanes([&](int k) { return I[k]->hi; });
            q.inv = lanes([&](int k) { return I[k]->invWidth; });
            q.r = _mm256_loadu_pd(&J[0]->acc->r), q.g = _mm256_loadu_pd(&J[1]->acc->r),
            q.b = _mm256_loadu_pd(&J[2]->acc->r), q.t = _mm256_loadu_pd(&J[3]->acc->r);
            simd::transpose4(q.r, q.g, q.b, q.t);
            q.fr = _mm256_loadu_pd(&J[0]->cursor->sample.r);
            q.fg = _mm256_loadu_pd(&J[1]->cursor->sample.r);
            q.fb = _mm256_loadu_pd(&J[2]->cursor->sample.r);
            q.fs = _mm256_loadu_pd(&J[3]->cursor->sample.r);
            simd::transpose4(q.fr, q.fg, q.fb, q.fs);
            q.br = _mm256_loadu_pd(&I[0]->base.r), q.bg = _mm256_loadu_pd(&I[1]->base.r);
            q.bb = _mm256_loadu_pd(&I[2]->base.r), q.bs = _mm256_loadu_pd(&I[3]->base.r);
            simd::transpose4(q.br, q.bg, q.bb, q.bs);
            q.sr = _mm256_loadu_pd(&I[0]->slope.r), q.sg = _mm256_loadu_pd(&I[1]->slope.r);
            q.sb = _mm256_loadu_pd(&I[2]->slope.r), q.ss = _mm256_loadu_pd(&I[3]->slope.r);
            simd::transpose4(q.sr, q.sg, q.sb, q.ss);
            __m256d aRaw, bRaw;
            const int fast = prepare4(q, laneOk, aRaw, bRaw);
            if (fast) {
                detail::Lanes4 wf(0.0), wb(0.0), wt(0.0);
                tierWeights4<true>(aRaw, bRaw, fast, wf, wb, wt);
                composite4(q, wf, wb, wt);
                simd::transpose4(q.r, q.g, q.b, q.t);
                simd::transpose4(q.br, q.bg, q.bb, q.bs);
                const __m256d rows[4] = {q.r, q.g, q.b, q.t}, backs[4] = {q.br, q.bg, q.bb, q.bs};
                for (int k = 0; k < 4; ++k)
                    if ((fast >> k) & 1) {
                        _mm256_storeu_pd(&J[k]->acc->r, rows[k]);
                        _mm256_storeu_pd(&J[k]->cursor->sample.r, backs[k]);
                        J[k]->cursor->v = J[k]->vBack;
                    }
            }
            for (int k = 0; k < 4; ++k)
                if (J[k] != &spare && !((fast >> k) & 1))
                    integrateImpl(J[k]->vFront, J[k]->vBack, J[k]->length, *J[k]->acc,
                                  J[k]->cursor);
        }
        return;
    }
#endif
    for (std::size_t i = 0; i < n; ++i)
        integrate(jobs[i].vFront, jobs[i].vBack, jobs[i].length, *jobs[i].acc, *jobs[i].cursor);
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
    const TransferFunction::Interval& I = tf.mIntervals[inRange ? cursor.interval : 0];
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

#if defined(__AVX2__)
namespace {
#if TETCAST_AVX512
// max and min through their masked forms (see detail::toFloat8).
inline __m512d max8(__m512d x, __m512d y) {
    return _mm512_mask_max_pd(x, __mmask8(0xff), x, y);
}
inline __m512d min8(__m512d x, __m512d y) {
    return _mm512_mask_min_pd(x, __mmask8(0xff), x, y);
}

// tierWeights4<false> for eight lanes: one rule for all eight, the deepest Gauss-Legendre tier
// present.
inline void tierWeights8(__m512d aRaw, __m512d bRaw, int fast, detail::Lanes8& wf,
                         detail::Lanes8& wb, detail::Lanes8& wt) {
    const __m512d zero = _mm512_setzero_pd(), hi = _mm512_set1_pd(detail::kMaxDepth);
    const __m512d a = min8(max8(aRaw, zero), hi), b = min8(max8(bRaw, zero), hi);
    const __m512d depth = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a, b, _CMP_GT_OQ), b, a);
    const int inSeries = _mm512_cmp_pd_mask(_mm512_add_pd(a, b),
                                            _mm512_set1_pd(2 * detail::kSeriesDepth), _CMP_LE_OQ);
    const int le6 =
        ~inSeries & _mm512_cmp_pd_mask(depth, _mm512_set1_pd(detail::kGl6Depth), _CMP_LE_OQ);
    const int le8 = _mm512_cmp_pd_mask(depth, _mm512_set1_pd(detail::kGl8Depth), _CMP_LE_OQ);
    const int m8 = ~(inSeries | le6) & le8 & fast;
    const int mDeep = fast & ~(inSeries | le6 | le8);
    const detail::Lanes8 A(a), Bd(b);
    if (m8)
        detail::glWeightsLanes<true>(detail::kGl8, A, Bd, detail::ExpUnit{}, wf, wb, wt);
    else if (fast & ~mDeep)
        detail::glWeightsLanes<true>(detail::kGl6, A, Bd, detail::ExpSmall9{}, wf, wb, wt);
    if (mDeep) {
        alignas(64) double fa[8], fb[8], ff[8], fk[8], fz[8];
        _mm512_store_pd(fa, a);
        _mm512_store_pd(fb, b);
        _mm512_store_pd(ff, wf.v);
        _mm512_store_pd(fk, wb.v);
        _mm512_store_pd(fz, wt.v);
        for (int m = mDeep; m; m &= m - 1) {
            const int k = __builtin_ctz(unsigned(m));
            const SegmentWeights w = detail::deepWeights(fa[k], fb[k]);
            ff[k] = w.front;
            fk[k] = w.back;
            fz[k] = w.transmittance;
        }
        wf = detail::Lanes8(_mm512_load_pd(ff));
        wb = detail::Lanes8(_mm512_load_pd(fk));
        wt = detail::Lanes8(_mm512_load_pd(fz));
    }
}

// integrateLanes' fast path for a group's eight lanes, one register each: prepare4, the weights
// (LaneSeriesWeights where every fast lane is in the series tier, else tierWeights8) and
// composite4, with the same operations; so where the series applies, the bits of the two
// halves. Returns the fast lanes of `candidates`.
__attribute__((always_inline)) inline int fastGroup8(double* d, int candidates) {
    auto load = [&](int f) { return _mm512_loadu_pd(d + 8 * f); };
    const __m512d zero = _mm512_setzero_pd();
    const __m512d vf = load(LaneIntegrals::SegFront), vb = load(LaneIntegrals::SegBack);
    const __m512d len = load(LaneIntegrals::SegLength), t = load(LaneIntegrals::T);
    const __m512d lo = load(LaneIntegrals::Lo), hi = load(LaneIntegrals::Hi);
    __mmask8 cont = _mm512_cmp_pd_mask(load(LaneIntegrals::CursorV), vf, _CMP_EQ_OQ);
    cont = _mm512_mask_cmp_pd_mask(cont, lo, vf, _CMP_LE_OQ);
    cont = _mm512_mask_cmp_pd_mask(cont, vf, hi, _CMP_LT_OQ);
    cont = _mm512_mask_cmp_pd_mask(cont, lo, vb, _CMP_LE_OQ);
    cont = _mm512_mask_cmp_pd_mask(cont, vb, hi, _CMP_LE_OQ);
    cont = _mm512_mask_cmp_pd_mask(cont, _mm512_abs_pd(vb), _mm512_set1_pd(DBL_MAX), _CMP_LE_OQ);
    cont = _mm512_mask_cmp_pd_mask(cont, len, zero, _CMP_GT_OQ);
    cont = _mm512_mask_cmp_pd_mask(cont, len, _mm512_set1_pd(DBL_MAX), _CMP_LE_OQ);
    cont = _mm512_mask_cmp_pd_mask(cont, t, zero, _CMP_GT_OQ);
    const int fast = cont & candidates;
    if (!fast) return 0;
    // evalInterval(interval, vBack); clampTo's min(max(x, 0), 1).
    const __m512d u =
        min8(max8(_mm512_mul_pd(_mm512_sub_pd(vb, lo), load(LaneIntegrals::InvWidth)), zero),
             _mm512_set1_pd(1.0));
    auto back = [&](int base, int slope) {
        return max8(_mm512_add_pd(load(base), _mm512_mul_pd(u, load(slope))), zero);
    };
    const __m512d bs = back(LaneIntegrals::BaseSigma, LaneIntegrals::SlopeSigma);
    const __m512d aRaw = _mm512_mul_pd(load(LaneIntegrals::CursorSigma), len);
    const __m512d bRaw = _mm512_mul_pd(bs, len);
    const int series = _mm512_cmp_pd_mask(_mm512_add_pd(aRaw, bRaw),
                                          _mm512_set1_pd(2 * detail::kSeriesDepth), _CMP_LE_OQ) &
                       fast;
    detail::Lanes8 wf(0.0), wb(0.0), wt(0.0);
    if (series == fast)
        detail::LaneSeriesWeights{}(aRaw, bRaw, wf, wb, wt);
    else
        tierWeights8(aRaw, bRaw, fast, wf, wb, wt);
    const __mmask8 m = __mmask8(fast);
    auto store = [&](int f, __m512d x) { _mm512_mask_storeu_pd(d + 8 * f, m, x); };
    auto channel = [&](int acc, int front, __m512d bk) {
        const __m512d c = _mm512_add_pd(_mm512_mul_pd(load(front), wf.v), _mm512_mul_pd(bk, wb.v));
        store(acc, _mm512_add_pd(load(acc), _mm512_mul_pd(t, c)));
    };
    const __m512d br = back(LaneIntegrals::BaseR, LaneIntegrals::SlopeR);
    const __m512d bg = back(LaneIntegrals::BaseG, LaneIntegrals::SlopeG);
    const __m512d bb = back(LaneIntegrals::BaseB, LaneIntegrals::SlopeB);
    channel(LaneIntegrals::R, LaneIntegrals::CursorR, br);
    channel(LaneIntegrals::G, LaneIntegrals::CursorG, bg);
    channel(LaneIntegrals::B, LaneIntegrals::CursorB, bb);
    const __m512d next = _mm512_mul_pd(t, wt.v);
    store(LaneIntegrals::T,
          _mm512_maskz_mov_pd(
              _mm512_cmp_pd_mask(next, _mm512_set1_pd(kMinTransmittance), _CMP_GE_OQ), next));
    store(LaneIntegrals::CursorV, vb);
    store(LaneIntegrals::CursorR, br);
    store(LaneIntegrals::CursorG, bg);
    store(LaneIntegrals::CursorB, bb);
    store(LaneIntegrals::CursorSigma, bs);
    return fast;
}
#else
// Half a group of the lanes walk between prepareHalf and finishHalf: its fast lanes, those of
// them in the series tier, their depths and back samples.
struct LaneHalf {
    __m256d aRaw = _mm256_setzero_pd(), bRaw = _mm256_setzero_pd();
    __m256d br = _mm256_setzero_pd(), bg = br, bb = br, bs = br;
    int fast = 0, series = 0;
};

// prepare4 on the lanes `candidates` of the half whose rows start at d.
__attribute__((always_inline)) inline LaneHalf prepareHalf(const double* d, int candidates) {
    auto load = [&](int f) { return _mm256_loadu_pd(d + 8 * f); };
    Batch4 b;
    b.vf = load(LaneIntegrals::SegFront);
    b.vb = load(LaneIntegrals::SegBack);
    b.len = load(LaneIntegrals::SegLength);
    b.t = load(LaneIntegrals::T);
    b.cv = load(LaneIntegrals::CursorV);
    b.fs = load(LaneIntegrals::CursorSigma);
    b.lo = load(LaneIntegrals::Lo), b.hi = load(LaneIntegrals::Hi);
    b.inv = load(LaneIntegrals::InvWidth);
    b.br = load(LaneIntegrals::BaseR), b.bg = load(LaneIntegrals::BaseG);
    b.bb = load(LaneIntegrals::BaseB), b.bs = load(LaneIntegrals::BaseSigma);
    b.sr = load(LaneIntegrals::SlopeR), b.sg = load(LaneIntegrals::SlopeG);
    b.sb = load(LaneIntegrals::SlopeB), b.ss = load(LaneIntegrals::SlopeSigma);
    LaneHalf h;
    h.fast = prepare4(b, candidates, h.aRaw, h.bRaw);
    h.series = seriesLanes(h.aRaw, h.bRaw, h.fast);
    h.br = b.br, h.bg = b.bg, h.bb = b.bb, h.bs = b.bs;
    return h;
}

// The rest of the fast path for the half's fast lanes: the tiers' weights where the series'
// (wf, wb, wt) do not apply, the compositing, and the new state (the other lanes keep theirs).
__attribute__((always_inline)) inline void finishHalf(double* d, const LaneHalf& h,
                                                      detail::Lanes4 wf, detail::Lanes4 wb,
                                                      detail::Lanes4 wt) {
    if (h.series != h.fast) tierWeights4<false>(h.aRaw, h.bRaw, h.fast, wf, wb, wt);
    auto load = [&](int f) { return _mm256_loadu_pd(d + 8 * f); };
    Batch4 b;
    b.r = load(LaneIntegrals::R), b.g = load(LaneIntegrals::G);
    b.b = load(LaneIntegrals::B), b.t = load(LaneIntegrals::T);
    b.fr = load(LaneIntegrals::CursorR), b.fg = load(LaneIntegrals::CursorG);
    b.fb = load(LaneIntegrals::CursorB);
    b.br = h.br, b.bg = h.bg, b.bb = h.bb;
    composite4(b, wf, wb, wt);
    const __m256d m = laneMask(h.fast);
    auto store = [&](int f, __m256d now) {
        _mm256_storeu_pd(d + 8 * f, h.fast == 15 ? now : select(m, now, load(f)));
    };
    store(LaneIntegrals::R, b.r);
    store(LaneIntegrals::G, b.g);
    store(LaneIntegrals::B, b.b);
    store(LaneIntegrals::T, b.t);
    store(LaneIntegrals::CursorV, load(LaneIntegrals::SegBack));
    store(LaneIntegrals::CursorR, h.br);
    store(LaneIntegrals::CursorG, h.bg);
    store(LaneIntegrals::CursorB, h.bb);
    store(LaneIntegrals::CursorSigma, h.bs);
}
#endif
}  // namespace
#endif

// Exact kind with AVX2: each half of a group's eight lanes through prepare4, the state loaded
// and stored as vectors (no transposes, no pointers); the weights of the two halves together by
// detail::LaneSeriesWeights where every lane's mean depth allows (eight lanes a float register),
// else by tierWeights4; a lane that leaves its interval takes integrate on its unpacked state.
void SegmentIntegrator::integrateLanes(const LaneIntegrals& s, const int* masks,
                                       std::size_t groups) const {
    for (std::size_t g = 0; g < groups; ++g) {
        const int mask = masks[g] & 0xff;
        if (!mask) continue;
        int slow = mask;
#if defined(__AVX2__)
        if (mSpec.kind == IntegratorKind::Exact) {
            double* block = s.data + g * LaneIntegrals::kFields * 8;
#if TETCAST_AVX512
            slow &= ~fastGroup8(block, mask);  // the whole group in one register
#else
            LaneHalf h0, h1;
            if (mask & 15) h0 = prepareHalf(block, mask & 15);
            if (mask >> 4) h1 = prepareHalf(block + 4, mask >> 4);
            if (h0.fast | h1.fast) {
                detail::Lanes4 f0(0.0), k0(0.0), z0(0.0), f1(0.0), k1(0.0), z1(0.0);
                if (h0.series | h1.series)
                    detail::LaneSeriesWeights{}(h0.aRaw, h0.bRaw, h1.aRaw, h1.bRaw, f0, k0, z0, f1,
                                                k1, z1);
                if (h0.fast) finishHalf(block, h0, f0, k0, z0);
                if (h1.fast) finishHalf(block + 4, h1, f1, k1, z1);
                slow &= ~(h0.fast | (h1.fast << 4));
            }
#endif
        }
#endif
        for (; slow; slow &= slow - 1) {
            const std::size_t i = 8 * g + std::size_t(__builtin_ctz(unsigned(slow)));
            RayAccumulator acc;
            TfCursor cursor;
            storeLane(s, i, acc, cursor);
            integrate(s.at(LaneIntegrals::SegFront, i), s.at(LaneIntegrals::SegBack, i),
                      s.at(LaneIntegrals::SegLength, i), acc, cursor);
            loadLane(s, i, acc, cursor);
        }
    }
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
