#pragma once
/// @file kernels.h
/// @brief Internal: the render kernels of one instruction-set level, as a table of entry points.
///
/// Each kernel unit defines its entry points in namespace tetcast::isa_LEVEL (isa_begin.h);
/// kernels.cpp gathers them into one Table per level and picks the table of activeIsa().
#include <cstddef>

#include <tetcast/render/image.h>
#include <tetcast/render/integrator.h>
#include <tetcast/render/isa.h>
#include <tetcast/render/detail/tet_walk.h>

namespace tetcast::kernels {

struct Table {
    IsaLevel level;
    /// The lanes walk steps rays in SIMD lanes (else each lanes crossing is group's step, and
    /// walk::View::laneVertices need not be built).
    bool laneSteps;
    void (*castTile)(const walk::View& view, int tileIndex, walk::ThreadScratch& scratch,
                     Image& image, walk::WalkCounters& counters,
                     std::vector<Fragment>* fragments);
    void (*computeVdfi)(const walk::View& view, Index face, const Triangle& corners,
                        walk::FaceVdfi& out);
    void (*integrateBatch)(const SegmentIntegrator& self, const SegmentJob* jobs, std::size_t n);
    void (*integrateLanes)(const SegmentIntegrator& self, const LaneIntegrals& s, const int* masks,
                           std::size_t groups);
};

/// The table of activeIsa() (read once per call: a render keeps the table it started with).
const Table& active();

}  // namespace tetcast::kernels

// The entry points of each level's units, under the names kernels.cpp puts in its tables.
#define TETCAST_DECLARE_KERNELS(ns)                                                              \
    namespace tetcast::ns {                                                                      \
    extern const bool kLaneSteps;                                                                \
    void castTile(const walk::View& view, int tileIndex, walk::ThreadScratch& scratch,           \
                  Image& image, walk::WalkCounters& counters,                                    \
                  std::vector<Fragment>* fragments);                                             \
    void computeVdfi(const walk::View& view, Index face, const Triangle& corners,                \
                     walk::FaceVdfi& out);                                                       \
    void integrateBatch(const SegmentIntegrator& self, const SegmentJob* jobs, std::size_t n);   \
    void integrateLanes(const SegmentIntegrator& self, const LaneIntegrals& s, const int* masks, \
                        std::size_t groups);                                                     \
    }
// (A kernel unit declares its own level's after isa_begin.h, so that they carry its target.)
#if !defined(TETCAST_ISA_LEVEL)
#if defined(TETCAST_ISA_NATIVE)
TETCAST_DECLARE_KERNELS(isa_native)
#else
TETCAST_DECLARE_KERNELS(isa_sse4)
TETCAST_DECLARE_KERNELS(isa_avx2)
TETCAST_DECLARE_KERNELS(isa_avx512)
#endif
#endif
