#pragma once
/// @file integrator_access.h
/// @brief Internal: what the per-level integrator kernels (integrator_kernels.cpp) read of a
/// SegmentIntegrator and its TransferFunction. Baseline code (before detail/isa_begin.h).
#include <tetcast/render/integrator.h>
#include <tetcast/render/transfer_function.h>

namespace tetcast::detail {

struct IntegratorAccess {
    using Interval = TransferFunction::Interval;
    /// Transmittance below this is flushed to 0: it changes a pixel by < 1e-300 * max colour and
    /// keeps long opaque rays out of denormal arithmetic.
    static constexpr double kMinTransmittance = 1e-300;
    static const TransferFunction& tf(const SegmentIntegrator& s) { return *s.mTf; }
    static const Interval* intervals(const TransferFunction& tf) { return tf.mIntervals.data(); }
    static void integrateImpl(const SegmentIntegrator& s, double vFront, double vBack,
                              double length, RayAccumulator& acc, TfCursor* cursor) {
        s.integrateImpl(vFront, vBack, length, acc, cursor);
    }
};

}  // namespace tetcast::detail
