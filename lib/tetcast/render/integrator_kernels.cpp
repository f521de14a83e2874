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
using detail::Lanes4;
using detail::Mask4;

// integrate's fast path, lane by lane, written once over the register (Lanes4 or Lanes8,
// detail/simd_lanes.h): the interval check (continues), the back sample (intervalPosition,
// sampleAt), the compositing (compositeChannel, nextTransmittance), each the scalar operations in
// their order, so integrate's bits; the weights differ by caller (integrateBatch: the scalar
// tiers' bits, sameBitsWeights4; integrateLanes: one rule a group, tierWeights).

/// x > 0 ? (x < hi ? x : hi) : 0, lane by lane (NaN: 0): clampDepth's and evalInterval's clamps.
/// max(x, 0) is x > 0 ? x : 0 (0 for NaN) and min(y, hi) is y < hi ? y : hi, so the two give
/// those bits.
template <class L>
inline L clampTo(L x, double hi) {
    return min(max(x, L(0.0)), L(hi));
}

/// continuesInInterval: the segment (vf, vb, len) stays in the cursor's interval [lo, hi] from
/// the cursor's value cv, is finite and not empty, and light is left (t).
template <class L>
__attribute__((always_inline)) inline typename L::Mask continues(L cv, L vf, L vb, L lo, L hi,
                                                                 L len, L t) {
    const L zero(0.0), huge(DBL_MAX);
    typename L::Mask c = cv == vf;
    c = c & (lo <= vf);
    c = c & (vf < hi);
    c = c & (lo <= vb);
    c = c & (vb <= hi);
    c = c & (abs(vb) <= huge);
    c = c & (len > zero);
    c = c & (len <= huge);
    return c & (t > zero);
}

/// evalInterval(interval, v): the position u of v in the interval, and a channel's sample there.
template <class L>
inline L intervalPosition(L v, L lo, L invWidth) {
    return clampTo((v - lo) * invWidth, 1.0);
}
template <class L>
inline L sampleAt(L base, L slope, L u) {
    return max(base + u * slope, L(0.0));
}

/// compositeWeights: a channel's accumulator, and the transmittance after the segment.
template <class L>
inline L compositeChannel(L acc, L front, L back, L wf, L wb, L t) {
    return acc + t * (front * wf + back * wb);
}
template <class L>
inline L nextTransmittance(L t, L wt) {
    const L next = t * wt;
    return select(next >= L(kMinTransmittance), next, L(0.0));
}

/// The lanes of mDeep (of P parts of L, clamped depths a and b) take the closed form, lane by
/// lane (deepWeights); the other lanes keep their weights.
template <int P, class L>
void deepLanes(const L* a, const L* b, int mDeep, L* wf, L* wb, L* wt) {
    constexpr int W = L::kWidth;
    alignas(64) double fa[P * W], fb[P * W], ff[P * W], fk[P * W], fz[P * W];
    for (int p = 0; p < P; ++p) {
        a[p].store(fa + W * p);
        b[p].store(fb + W * p);
        wf[p].store(ff + W * p);
        wb[p].store(fk + W * p);
        wt[p].store(fz + W * p);
    }
    for (int m = mDeep; m; m &= m - 1) {
        const int k = __builtin_ctz(unsigned(m));
        const SegmentWeights w = detail::deepWeights(fa[k], fb[k]);
        ff[k] = w.front;
        fk[k] = w.back;
        fz[k] = w.transmittance;
    }
    for (int p = 0; p < P; ++p) {
        wf[p] = L::load(ff + W * p);
        wb[p] = L::load(fk + W * p);
        wt[p] = L::load(fz + W * p);
    }
}

/// Four jobs' segments, one a lane, channels in registers: the segment (vFront, vBack, length),
/// the ray's accumulator (r, g, b, t) and cursor (v and sample), and the cursor interval's lo,
/// hi, invWidth, base and slope.
struct Batch4 {
    Lanes4 vf, vb, len;
    Lanes4 r, g, b, t;
    Lanes4 cv, fr, fg, fb, fs;
    Lanes4 lo, hi, inv;
    Lanes4 br, bg, bb, bs;  ///< the interval's base; on return, the sample at vBack
    Lanes4 sr, sg, sb, ss;
};

// integrateBatch's fast path in three parts. prepare4: the interval check, the back sample and
// the raw depths; returns the lanes of `candidates` that take the fast path (the others must
// take integrateImpl), their back samples (br..bs) updated. sameBitsWeights4: segmentWeights'
// tiers lane by lane, each tier present among the four computed for all four and kept where it
// applies, so integrate's bits. composite4: the compositing into r, g, b, t.
__attribute__((always_inline)) inline int prepare4(Batch4& q, int candidates, Lanes4& aRaw,
                                                   Lanes4& bRaw) {
    const int fast = continues(q.cv, q.vf, q.vb, q.lo, q.hi, q.len, q.t).bits() & candidates;
    if (!fast) return 0;
    const Lanes4 u = intervalPosition(q.vb, q.lo, q.inv);
    q.br = sampleAt(q.br, q.sr, u);
    q.bg = sampleAt(q.bg, q.sg, u);
    q.bb = sampleAt(q.bb, q.sb, u);
    q.bs = sampleAt(q.bs, q.ss, u);
    // segmentWeights' depths.
    aRaw = q.fs * q.len;
    bRaw = q.bs * q.len;
    return fast;
}

__attribute__((always_inline)) inline void sameBitsWeights4(Lanes4 aRaw, Lanes4 bRaw, int fast,
                                                            Lanes4& wf, Lanes4& wb, Lanes4& wt) {
    const Lanes4 a = clampTo(aRaw, detail::kMaxDepth), b = clampTo(bRaw, detail::kMaxDepth);
    const Lanes4 depth = select(a > b, a, b);
    // segmentWeights' tiers: the series by mean depth, then Gauss-Legendre by max depth.
    const Mask4 inSeries = a + b <= Lanes4(2 * detail::kSeriesDepth);
    const Mask4 le6 = andNot(depth <= Lanes4(detail::kGl6Depth), inSeries);
    const Mask4 le8 = depth <= Lanes4(detail::kGl8Depth);
    const Mask4 in8 = andNot(le8, inSeries | le6);
    const int mSeries = inSeries.bits() & fast;
    const int m6 = le6.bits() & fast;
    const int m8 = in8.bits() & fast;
    const int mDeep = fast & ~(mSeries | m6 | m8);
    wf = wb = wt = Lanes4(0.0);
    auto keep = [&](Mask4 m, Lanes4 f, Lanes4 k, Lanes4 z) {
        wf = select(m, f, wf);
        wb = select(m, k, wb);
        wt = select(m, z, wt);
    };
    if (mSeries) {
        Lanes4 f(0.0), k(0.0), z(0.0);
        detail::SeriesWeights{}(a, b, f, k, z);
        keep(inSeries, f, k, z);
    }
    if (m6) {
        Lanes4 f(0.0), k(0.0), z(0.0);
        detail::glWeightsLanes<false>(detail::kGl6, a, b, detail::ExpSmall9{}, f, k, z);
        keep(le6, f, k, z);
    }
    if (m8) {
        Lanes4 f(0.0), k(0.0), z(0.0);
        detail::glWeightsLanes<false>(detail::kGl8, a, b, detail::ExpUnit{}, f, k, z);
        keep(in8, f, k, z);
    }
    if (mDeep) deepLanes<1>(&a, &b, mDeep, &wf, &wb, &wt);
}

__attribute__((always_inline)) inline void composite4(Batch4& q, Lanes4 wf, Lanes4 wb, Lanes4 wt) {
    q.r = compositeChannel(q.r, q.fr, q.br, wf, wb, q.t);
    q.g = compositeChannel(q.g, q.fg, q.bg, wf, wb, q.t);
    q.b = compositeChannel(q.b, q.fb, q.bb, wf, wb, q.t);
    q.t = nextTransmittance(q.t, wt);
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
                return Lanes4(_mm256_setr_pd(field(0), field(1), field(2), field(3)));
            };
            Batch4 q;
            q.vf = lanes([&](int k) { return J[k]->vFront; });
            q.vb = lanes([&](int k) { return J[k]->vBack; });
            q.len = lanes([&](int k) { return J[k]->length; });
            q.cv = lanes([&](int k) { return J[k]->cursor->v; });
            q.lo = lanes([&](int k) { return I[k]->lo; });
            q.hi = lanes([&](int k) { return I[k]->hi; });
            q.inv = lanes([&](int k) { return I[k]->invWidth; });
            // Four rows of four (a ray or an interval each), transposed to channels.
            auto rows = [](Lanes4& a, Lanes4& b, Lanes4& c, Lanes4& d, auto row) {
                a = Lanes4::load(row(0)), b = Lanes4::load(row(1));
                c = Lanes4::load(row(2)), d = Lanes4::load(row(3));
                simd::transpose4(a.v, b.v, c.v, d.v);
            };
            rows(q.r, q.g, q.b, q.t, [&](int k) { return &J[k]->acc->r; });
            rows(q.fr, q.fg, q.fb, q.fs, [&](int k) { return &J[k]->cursor->sample.r; });
            rows(q.br, q.bg, q.bb, q.bs, [&](int k) { return &I[k]->base.r; });
            rows(q.sr, q.sg, q.sb, q.ss, [&](int k) { return &I[k]->slope.r; });
            Lanes4 aRaw, bRaw;
            const int fast = prepare4(q, laneOk, aRaw, bRaw);
            if (fast) {
                Lanes4 wf(0.0), wb(0.0), wt(0.0);
                sameBitsWeights4(aRaw, bRaw, fast, wf, wb, wt);
                composite4(q, wf, wb, wt);
                simd::transpose4(q.r.v, q.g.v, q.b.v, q.t.v);
                simd::transpose4(q.br.v, q.bg.v, q.bb.v, q.bs.v);
                const Lanes4 accs[4] = {q.r, q.g, q.b, q.t}, backs[4] = {q.br, q.bg, q.bb, q.bs};
                for (int k = 0; k < 4; ++k)
                    if ((fast >> k) & 1) {
                        accs[k].store(&J[k]->acc->r);
                        backs[k].store(&J[k]->cursor->sample.r);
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
// integrateLanes' weights where not every fast lane is in the series tier: one rule for the
// group, the deepest Gauss-Legendre tier among its fast lanes (with fused multiply-adds), the
// closed form lane by lane beyond. The group's eight lanes are 8 / L::kWidth parts of L.
template <class L>
__attribute__((always_inline)) inline void tierWeights(const L* aRaw, const L* bRaw, int fast,
                                                       L* wf, L* wb, L* wt) {
    constexpr int W = L::kWidth, P = 8 / W;
    L a[P], b[P];
    int inSeries = 0, le6 = 0, le8 = 0;
    for (int p = 0; p < P; ++p) {
        a[p] = clampTo(aRaw[p], detail::kMaxDepth);
        b[p] = clampTo(bRaw[p], detail::kMaxDepth);
        const L depth = select(a[p] > b[p], a[p], b[p]);
        inSeries |= (a[p] + b[p] <= L(2 * detail::kSeriesDepth)).bits() << (W * p);
        le6 |= (depth <= L(detail::kGl6Depth)).bits() << (W * p);
        le8 |= (depth <= L(detail::kGl8Depth)).bits() << (W * p);
        wf[p] = wb[p] = wt[p] = L(0.0);
    }
    le6 &= ~inSeries;
    const int m8 = ~(inSeries | le6) & le8 & fast;
    const int mDeep = fast & ~(inSeries | le6 | le8);
    if (m8) {
        for (int p = 0; p < P; ++p)
            detail::glWeightsLanes<true>(detail::kGl8, a[p], b[p], detail::ExpUnitRule<true>{},
                                         wf[p], wb[p], wt[p]);
    } else if (fast & ~mDeep) {
        for (int p = 0; p < P; ++p)
            detail::glWeightsLanes<true>(detail::kGl6, a[p], b[p], detail::ExpSmall9Rule<true>{},
                                         wf[p], wb[p], wt[p]);
    }
    if (mDeep) deepLanes<P>(a, b, mDeep, wf, wb, wt);
}

// integrateLanes' fast path for a group's eight lanes (the block d of LaneIntegrals' rows), as
// 8 / L::kWidth parts of L: the interval check, the back samples, the weights
// (detail::LaneSeriesWeights where every fast lane is in the series tier, else tierWeights) and
// the compositing; the lanes that take it get their new state (masked stores), the others keep
// theirs. One rule for the whole group, so the same bits at either width. Returns the fast lanes
// of `candidates`.
template <class L>
__attribute__((always_inline)) inline int fastGroup(double* d, int candidates) {
    using M = typename L::Mask;
    constexpr int W = L::kWidth, P = 8 / W, kPart = (1 << W) - 1;
    using LI = LaneIntegrals;
    auto load = [&](int p, int f) { return L::load(d + 8 * f + W * p); };
    int fast = 0;
    for (int p = 0; p < P; ++p)
        fast |= continues(load(p, LI::CursorV), load(p, LI::SegFront), load(p, LI::SegBack),
                          load(p, LI::Lo), load(p, LI::Hi), load(p, LI::SegLength), load(p, LI::T))
                    .bits()
                << (W * p);
    fast &= candidates;
    if (!fast) return 0;
    L u[P], bs[P], aRaw[P], bRaw[P];
    int series = 0;
    for (int p = 0; p < P; ++p) {
        u[p] = intervalPosition(load(p, LI::SegBack), load(p, LI::Lo), load(p, LI::InvWidth));
        bs[p] = sampleAt(load(p, LI::BaseSigma), load(p, LI::SlopeSigma), u[p]);
        const L len = load(p, LI::SegLength);
        aRaw[p] = load(p, LI::CursorSigma) * len;
        bRaw[p] = bs[p] * len;
        series |= (aRaw[p] + bRaw[p] <= L(2 * detail::kSeriesDepth)).bits() << (W * p);
    }
    series &= fast;
    L wf[P], wb[P], wt[P];
    if (series == fast)
        detail::LaneSeriesWeights{}(aRaw, bRaw, wf, wb, wt);
    else
        tierWeights(aRaw, bRaw, fast, wf, wb, wt);
    for (int p = 0; p < P; ++p) {
        const int part = (fast >> (W * p)) & kPart;
        if (!part) continue;
        const M m = M::fromBits(part);
        auto store = [&](int f, L x) { storeLanes(d + 8 * f + W * p, m, x); };
        auto back = [&](int base, int slope) {
            return sampleAt(load(p, base), load(p, slope), u[p]);
        };
        const L t = load(p, LI::T);
        const L br = back(LI::BaseR, LI::SlopeR);
        const L bg = back(LI::BaseG, LI::SlopeG);
        const L bb = back(LI::BaseB, LI::SlopeB);
        store(LI::R, compositeChannel(load(p, LI::R), load(p, LI::CursorR), br, wf[p], wb[p], t));
        store(LI::G, compositeChannel(load(p, LI::G), load(p, LI::CursorG), bg, wf[p], wb[p], t));
        store(LI::B, compositeChannel(load(p, LI::B), load(p, LI::CursorB), bb, wf[p], wb[p], t));
        store(LI::T, nextTransmittance(t, wt[p]));
        store(LI::CursorV, load(p, LI::SegBack));
        store(LI::CursorR, br);
        store(LI::CursorG, bg);
        store(LI::CursorB, bb);
        store(LI::CursorSigma, bs[p]);
    }
    return fast;
}
}  // namespace
#endif

// Exact kind with AVX2: a group's eight lanes through fastGroup, in the unit's widest registers
// (detail::WideLanes: one of eight at AVX-512, two of four below), the state loaded and stored
// as vectors (no transposes, no pointers); a lane that leaves its interval takes integrate on its
// unpacked state.
void integrateLanes(const SegmentIntegrator& self, const LaneIntegrals& s, const int* masks,
                    std::size_t groups) {
    [[maybe_unused]] const IntegratorSpec& mSpec = self.spec();
    for (std::size_t g = 0; g < groups; ++g) {
        const int mask = masks[g] & 0xff;
        if (!mask) continue;
        int slow = mask;
#if TETCAST_SIMD_AVX2
        if (mSpec.kind == IntegratorKind::Exact)
            slow &= ~fastGroup<detail::WideLanes>(s.data + g * LaneIntegrals::kFields * 8, mask);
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
