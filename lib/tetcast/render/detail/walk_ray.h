#pragma once
/// @file walk_ray.h
/// @brief Internal: a ray's state in the walk (RayState), fragment mode's runs, and a queued
/// segment of group traversal.
///
/// A header of the walk kernel unit tet_walk.cpp (of no other unit): included after
/// detail/isa_begin.h, its code is in walk::TETCAST_ISA_NS and carries the unit's level; the
/// baseline headers it uses (tet_walk.h, exact_side.h, integrator.h, the standard library) the
/// unit includes before isa_begin.h. The numbered rules it cites are in tet_walk.cpp's header.
#if !defined(TETCAST_ISA_REGION)
#error "walk_ray.h: a kernel unit's header, included after detail/isa_begin.h"
#endif

namespace tetcast::walk {
namespace TETCAST_ISA_NS {
// Internal linkage, as when the walk was one file (tet_walk.cpp alone includes this): GCC
// inlines a function of internal linkage that is called once, whatever its size.
namespace {

struct RayState {
    float X, Y;        // screen position of the pixel centre, as the side tests see it
    double Xd, Yd;     // the same, exact (entry and exit points of the mesh use it)
    float slack;       // raySlack(V, X, Y)
    double dscale;     // world length per unit of t
    Index tet;         // current tet, kNoIndex while outside the mesh
    int entryK;        // corner of the current tet opposite the face the ray came in through
                       // (4: it started inside)
    double t, v;       // parameter and field value where the current segment starts
    int entryPattern;  // crossing pattern of the entry face for this ray (0: unknown)
    std::uint32_t nextEntry, endEntry;
    std::uint64_t steps;
    std::uint32_t crossings;
    RayAccumulator acc;
    TfCursor tf;  // the transfer function's sample where the last segment ended
    float depth;
    bool lost;
    bool alive;  // group traversal: still walking
    // Fragment mode (castTile given a fragment list): the run the ray is in, from runT0.
    bool inRun;
    double runT0;
    std::uint32_t pixel;  // row-major index in the image
};

// Fragment mode: ends R's run at R.t, its accumulator the run's own (a run with no effect,
// transparent, adds nothing to any composite and is left out).
inline void closeRun(const RayState& R, std::vector<Fragment>& out) {
    const RayAccumulator& a = R.acc;
    if (a.r == 0 && a.g == 0 && a.b == 0 && a.transmittance == 1) return;
    out.push_back({R.pixel, float(a.r), float(a.g), float(a.b), R.runT0, R.t, a.transmittance});
}

// A queued segment's part of the walk's state (kDeferred): what the depth channel needs (queued
// only when it is wanted).
struct PendingSegment {
    RayState* ray;
    double t0, t1, tBefore;
};

}  // namespace
}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::walk
