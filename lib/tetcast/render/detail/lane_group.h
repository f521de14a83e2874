#pragma once
/// @file lane_group.h
/// @brief Internal: the lanes walk's state of eight rays, a row of eight a field (LaneGroup).
///
/// A header of the walk kernel unit tet_walk.cpp (of no other unit): included after
/// detail/isa_begin.h, its code is in walk::TETCAST_ISA_NS and carries the unit's level; the
/// baseline headers it uses (tet_walk.h, exact_side.h, integrator.h, the standard library) the
/// unit includes before isa_begin.h. The numbered rules it cites are in tet_walk.cpp's header.
#if !defined(TETCAST_ISA_REGION)
#error "lane_group.h: a kernel unit's header, included after detail/isa_begin.h"
#endif

namespace tetcast::walk {
namespace TETCAST_ISA_NS {
// Internal linkage, as when the walk was one file (tet_walk.cpp alone includes this): GCC
// inlines a function of internal linkage that is called once, whatever its size.
namespace {

// A group's eight lanes of the lanes walk (LaneWalk::walkLanes): its rays' hot state, a row of
// eight per field, contiguous, so a step loads and stores each row as a vector.
struct alignas(64) LaneGroup {
    std::int32_t tet[8], entryK[8], pattern[8];  // as RayState's
    std::int32_t faceId[3][8];                   // the entry face (laneSteps)
    alignas(32) float rel[9][8];      // the entry face's corners: dx, dy, n + laneSlack (laneSteps)
    alignas(32) float shift[8];       // |X - Xd| + |Y - Yd|, rounded up (the o bound)
    alignas(32) double Xf[8], Yf[8];  // RayState's X, Y (float: the signs' ray) in double
    double t[8], v[8], scale[8], Xd[8], Yd[8];  // RayState's t, v, dscale, Xd, Yd
    double face[12][8];              // the entry face: x - Xd, y - Yd, a, w by corner (laneSteps)
    double t0[8], t1[8], before[8];  // the round's segment (depth)
    std::uint32_t crossings[8];      // as RayState's
    int alive = 0, faceKnown = 0;    // the lanes walking; those whose entry face is known
};

}  // namespace
}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::walk
