// The integrator's kernels, compiled once per instruction-set level (detail/isa_begin.h):
// SegmentIntegrator::integrateBatch and integrateLanes dispatch here (kernels.h). Below AVX2 both
// are integrate's loop.
#include <tetcast/render/integrator.h>

#include <tetcast/render/detail/integrator_access.h>
#include <tetcast/render/detail/isa_begin.h>

#include <tetcast/render/detail/segment_weights.h>
#include <tetcast/render/detail/simd_transpose.h>

namespace tetcast {
namespace TETCAST_ISA_NS {

namespace {
using Access = detail::IntegratorAccess;
constexpr double kMinTransmittance = detail::IntegratorAccess::kMinTransmittance;
}  // namespace

#if TETCAST_SIMD_AVX2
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
        detail::glWeightsLanes<true>(detail::kGl8, A, Bd, detail::ExpUnitRule<true>{}, wf, wb, wt);
    } else if (m6 | mSeries) {
        detail::glWeightsLanes<true>(detail::kGl6, A, Bd, detail::ExpSmall9Rule<true>{}, wf, wb,
                                     wt);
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
void integrateBatch(const SegmentIntegrator& self, const SegmentJob* jobs, std::size_t n) {
    [[maybe_unused]] const IntegratorSpec& mSpec = self.spec();
#if TETCAST_SIMD_AVX2
    if (mSpec.kind == IntegratorKind::Exact) {
        const TransferFunction& tf = Access::tf(self);
        const std::size_t nIntervals = tf.size();  // interval indices 0..size()
        RayAccumulator spareAcc{0, 0, 0, 0};       // fills the lanes past the end (never stored)
        TfCursor spareCursor;
        const SegmentJob spare{0, 0, 0, &spareAcc, &spareCursor};
        for (std::size_t i0 = 0; i0 < n; i0 += 4) {
            const SegmentJob* J[4];
            const Access::Interval* I[4];
            int laneOk = 0;
            for (int k = 0; k < 4; ++k) {
                J[k] = i0 + std::size_t(k) < n ? &jobs[i0 + std::size_t(k)] : &spare;
                const std::size_t j = J[k]->cursor->interval;
                const bool inRange = j <= nIntervals;
                laneOk |= int(inRange && J[k] != &spare) << k;
                I[k] = &Access::intervals(tf)[inRange ? j : 0];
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
                    Access::integrateImpl(self, J[k]->vFront, J[k]->vBack, J[k]->length, *J[k]->acc,
                                          J[k]->cursor);
        }
        return;
    }
#endif
    for (std::size_t i = 0; i < n; ++i)
        self.integrate(jobs[i].vFront, jobs[i].vBack, jobs[i].length, *jobs[i].acc,
                       *jobs[i].cursor);
}

#if TETCAST_SIMD_AVX2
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
        detail::glWeightsLanes<true>(detail::kGl8, A, Bd, detail::ExpUnitRule<true>{}, wf, wb, wt);
    else if (fast & ~mDeep)
        detail::glWeightsLanes<true>(detail::kGl6, A, Bd, detail::ExpSmall9Rule<true>{}, wf, wb,
                                     wt);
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
    // A constructor of its own, not default member initializers: GCC does not give an implicit
    // constructor the unit's #pragma GCC target, and the AVX intrinsics would not inline there.
    LaneHalf() {
        aRaw = bRaw = br = bg = bb = bs = _mm256_setzero_pd();
        fast = series = 0;
    }
    __m256d aRaw, bRaw;
    __m256d br, bg, bb, bs;
    int fast, series;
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
void integrateLanes(const SegmentIntegrator& self, const LaneIntegrals& s, const int* masks,
                    std::size_t groups) {
    [[maybe_unused]] const IntegratorSpec& mSpec = self.spec();
    for (std::size_t g = 0; g < groups; ++g) {
        const int mask = masks[g] & 0xff;
        if (!mask) continue;
        int slow = mask;
#if TETCAST_SIMD_AVX2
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
            self.storeLane(s, i, acc, cursor);
            self.integrate(s.at(LaneIntegrals::SegFront, i), s.at(LaneIntegrals::SegBack, i),
                           s.at(LaneIntegrals::SegLength, i), acc, cursor);
            self.loadLane(s, i, acc, cursor);
        }
    }
}

}  // namespace TETCAST_ISA_NS
}  // namespace tetcast

#include <tetcast/render/detail/isa_end.h>
