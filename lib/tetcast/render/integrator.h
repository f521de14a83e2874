#pragma once
/// @file integrator.h
/// @brief Per-segment emission-absorption integration (spec section 4), several policies.
///
/// The integrator never sees the mesh: a segment is (front value, back value, world length)
/// with the value linear in between, and the result is composited front to back into a
/// RayAccumulator. Model: associated colour (source = c * sigma).
#include <string>

#include <tetcast/render/transfer_function.h>

namespace tetcast {

enum class IntegratorKind {
    Exact,          ///< closed form per linear piece (split at control points)
    Constant,       ///< mean value per segment, one exp
    Preintegrated,  ///< lookup table
    Sampled,        ///< N midpoint samples per segment
    Reference,      ///< double-precision adaptive quadrature (slow; the yardstick)
};

struct IntegratorSpec {
    IntegratorKind kind = IntegratorKind::Exact;
    int samples = 8;  ///< for Sampled
    /// Parses "exact", "constant", "preintegrated", "sampled:N", "reference".
    /// @throws ValueError naming the text.
    static IntegratorSpec parse(const std::string& text);
    std::string toString() const;
};

/// Front-to-back accumulation state of one ray.
struct RayAccumulator {
    double r = 0, g = 0, b = 0;
    double transmittance = 1;
};

class SegmentIntegrator {
public:
    SegmentIntegrator(const TransferFunction& tf, const IntegratorSpec& spec);
    ~SegmentIntegrator();
    SegmentIntegrator(SegmentIntegrator&&) noexcept;
    SegmentIntegrator& operator=(SegmentIntegrator&&) noexcept;

    /// Composites a segment of `length` >= 0 whose scalar goes linearly from vFront to vBack.
    void integrate(double vFront, double vBack, double length, RayAccumulator& acc) const;
    /// Composites a segment with a constant scalar (cell data).
    void integrateConstant(double v, double length, RayAccumulator& acc) const;

    const IntegratorSpec& spec() const { return mSpec; }
    /// Bytes of tables held (preintegration).
    std::size_t memoryBytes() const;

private:
    struct Impl;
    const TransferFunction* mTf;
    IntegratorSpec mSpec;
    Impl* mImpl = nullptr;
};

}  // namespace tetcast
