#pragma once
/// @file integrator.h
/// @brief Per-segment emission-absorption integration (docs/render-model.md section 4), several
/// policies.
///
/// The integrator never sees the mesh: a segment is (front value, back value, world length)
/// with the value linear in between, and the result is composited front to back into a
/// RayAccumulator. Model: associated colour (source = c * sigma).
///
/// @details Per kind (IntegratorKind), on a segment (vFront, vBack, length):
/// - Exact: the segment is split at every control point the scalar crosses strictly inside
///   it; each linear piece uses segmentWeights (segment_weights.h): a series for mean depth
///   <= 0.02, Gauss-Legendre (6 or 8 nodes by depth) to depth 1, erfcx / Dawson above.
///   Measured <= 1.1e-14 relative per piece (weights), any depth.
/// - Constant: the TF at the mean value, alpha = -expm1(-sigma L), C = c alpha.
/// - Preintegrated: partial pre-integration, split as Exact, Psi from a bilinear
///   PreintegrationTable (preintegration_table.h, N x N floats over gamma = x/(1+x),
///   N = IntegratorSpec::tableSize), zeta computed directly. Pieces with depth < 1e-3 use
///   the 4-term series of docs/numerics.md 1b instead (the table's relative error grows there).
/// - Sampled: N midpoint samples, alpha_i = -expm1(-sigma_i L / N).
/// - Reference: adaptive Gauss-Kronrod (tolerance 1e-13) of the render model's integrand on
///   each piece, with the analytic optical depth; no code shared with the closed forms.
/// integrateConstant is the homogeneous formula (exact) in every kind.
///
/// Non-finite values or length, and length <= 0, leave the accumulator unchanged (a tet with
/// a non-finite scalar is transparent). integrate allocates nothing and is thread-safe.
#include <cstddef>
#include <limits>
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
    int samples = 8;      ///< for Sampled
    int tableSize = 512;  ///< for Preintegrated: the Psi table is tableSize x tableSize
    /// Parses "exact", "constant", "preintegrated", "sampled:N", "reference"; also
    /// "sampled" (N = 8) and "preintegrated:N" (table size N, 2..4096). N for sampled is
    /// 1..65536.
    /// @throws ValueError naming the text.
    static IntegratorSpec parse(const std::string& text);
    std::string toString() const;
};

/// The transfer-function sample at the scalar where a ray's last segment ended, kept by the
/// caller between segments: the next segment starts at that scalar, so integrate reuses the
/// sample instead of searching for its interval and interpolating again. A sample is a function
/// of (value, interval) alone, so the result is the same bits with or without a cursor.
struct TfCursor {
    double v = std::numeric_limits<double>::quiet_NaN();  ///< scalar of `sample` (NaN: none)
    std::size_t interval = 0;  ///< the interval it was evaluated in (evalInterval's j)
    TfSample sample;
};

/// Front-to-back accumulation state of one ray.
struct RayAccumulator {
    double r = 0, g = 0, b = 0;
    double transmittance = 1;
};

/// One ray's segment for SegmentIntegrator::integrateBatch.
struct SegmentJob {
    double vFront, vBack, length;
    RayAccumulator* acc;
    TfCursor* cursor;
};

/// The accumulators and cursors of rays kept lane by lane, for a walk that steps rays eight to a
/// group in SIMD lanes: group g's state is a block of kFields rows of eight doubles (lane k of
/// row f at data[(g * kFields + f) * 8 + k]), so a group's state is contiguous and every row a
/// vector. Besides the accumulator and the cursor it caches the cursor interval's coefficients,
/// and holds the lane's next segment (SegFront, SegBack, SegLength: the walk writes them).
/// The rest is filled and read by SegmentIntegrator::loadLane and storeLane; the walk reads
/// field T (transmittance) directly.
struct LaneIntegrals {
    enum Field {
        SegFront,
        SegBack,
        SegLength,
        R,
        G,
        B,
        T,
        CursorV,
        CursorInterval,
        CursorR,
        CursorG,
        CursorB,
        CursorSigma,
        Lo,
        Hi,
        InvWidth,
        BaseR,
        BaseG,
        BaseB,
        BaseSigma,
        SlopeR,
        SlopeG,
        SlopeB,
        SlopeSigma,
        kFields
    };
    double* data = nullptr;
    /// Doubles for `lanes` lanes (a multiple of 8).
    static std::size_t size(std::size_t lanes) { return lanes * kFields; }
    double& at(int field, std::size_t lane) const {
        return data[((lane / 8) * kFields + std::size_t(field)) * 8 + lane % 8];
    }
};

class SegmentIntegrator {
  public:
    /// Keeps a pointer to `tf`, which must outlive the integrator.
    /// @throws ValueError if tf is empty or the spec's N is out of range.
    SegmentIntegrator(const TransferFunction& tf, const IntegratorSpec& spec);
    ~SegmentIntegrator();
    SegmentIntegrator(SegmentIntegrator&&) noexcept;
    SegmentIntegrator& operator=(SegmentIntegrator&&) noexcept;

    /// Composites a segment of `length` >= 0 whose scalar goes linearly from vFront to vBack.
    void integrate(double vFront, double vBack, double length, RayAccumulator& acc) const;
    /// The same, reusing `cursor`'s sample where vFront is its scalar and leaving in it the
    /// sample at vBack (exact and preintegrated kinds; the others ignore it).
    void integrate(double vFront, double vBack, double length, RayAccumulator& acc,
                   TfCursor& cursor) const;
    /// Each job as integrate(vFront, vBack, length, *acc, *cursor), the same bits, for jobs of
    /// distinct rays (no two share an accumulator or a cursor). Exact kind with AVX2: jobs that
    /// take integrate's fast path (one piece in the cursor's interval) go four to a register,
    /// one job a lane, the closed form (depth > 1) lane by lane; the others take integrate's
    /// general path.
    void integrateBatch(const SegmentJob* jobs, std::size_t n) const;
    /// Lane i of `s` takes a ray's accumulator and cursor (the cursor's interval must be one of
    /// this integrator's transfer function, or out of range).
    void loadLane(const LaneIntegrals& s, std::size_t i, const RayAccumulator& acc,
                  const TfCursor& cursor) const;
    /// Lane i of `s` as an accumulator and a cursor.
    void storeLane(const LaneIntegrals& s, std::size_t i, RayAccumulator& acc,
                   TfCursor& cursor) const;
    /// For each lane i = 8 g + k of `s` (g < groups) where bit k of masks[g] is set: integrate(
    /// its SegFront, SegBack, SegLength) on the lane's accumulator and cursor. Exact kind with
    /// AVX2: four lanes a register (with AVX-512 eight, a group in one), as integrateBatch
    /// without its pointer loads and transposes, one rule per register with fused multiply-adds:
    /// the series tier where every lane's mean depth is at most 0.02 (detail::LaneSeriesWeights:
    /// its terms of degree 3 and up in float, eight lanes a register, within 1e-10 relative of
    /// the exact weights; the same bits for four lanes a register or eight), else the deepest
    /// Gauss-Legendre tier its lanes need. The cursor has integrate's bits, the accumulator is
    /// within 2e-11 relative of integrate's (tested; measured 4.6e-12). Deterministic: a lane's
    /// result depends on the lanes it shares a register with, never on the threads.
    void integrateLanes(const LaneIntegrals& s, const int* masks, std::size_t groups) const;
    /// Composites a segment with a constant scalar (cell data).
    void integrateConstant(double v, double length, RayAccumulator& acc) const;

    const IntegratorSpec& spec() const { return mSpec; }
    /// Bytes of tables held (preintegration).
    std::size_t memoryBytes() const;

  private:
    friend struct detail::IntegratorAccess;  // the per-level kernels (integrator_kernels.cpp)
    void integrateImpl(double vFront, double vBack, double length, RayAccumulator& acc,
                       TfCursor* cursor) const;
    struct Impl;
    const TransferFunction* mTf;
    IntegratorSpec mSpec;
    Impl* mImpl = nullptr;
};

}  // namespace tetcast
