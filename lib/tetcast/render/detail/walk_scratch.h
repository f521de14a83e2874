#pragma once
/// @file walk_scratch.h
/// @brief Internal: one thread's buffers of a walk kernel (Scratch): the hashed VDFI buffer, the
/// tile's entries, rays and lane groups, kept across the tiles of a frame.
///
/// A header of the walk kernel unit tet_walk.cpp (of no other unit): included after
/// detail/isa_begin.h, its code is in walk::TETCAST_ISA_NS and carries the unit's level; the
/// baseline headers it uses (tet_walk.h, exact_side.h, integrator.h, the standard library) the
/// unit includes before isa_begin.h. The numbered rules it cites are in tet_walk.cpp's header.
#if !defined(TETCAST_ISA_REGION)
#error "walk_scratch.h: a kernel unit's header, included after detail/isa_begin.h"
#endif
#include <tetcast/render/detail/lane_group.h>
#include <tetcast/render/detail/walk_ray.h>

namespace tetcast::walk {
namespace TETCAST_ISA_NS {
// Internal linkage, as when the walk was one file (tet_walk.cpp alone includes this): GCC
// inlines a function of internal linkage that is called once, whatever its size.
namespace {

// Division-free modulo by a constant (Lemire, Kaser, Kurz 2019).
struct FastMod {
    std::uint64_t m = 0;
    std::uint32_t d = 1;
    explicit FastMod(std::uint32_t divisor = 1) : m(~std::uint64_t(0) / divisor + 1), d(divisor) {}
    std::uint32_t operator()(std::uint32_t a) const {
        const std::uint64_t low = m * a;
        __extension__ using U128 = unsigned __int128;
        return std::uint32_t((U128(low) * d) >> 64);
    }
};

// Aligned to a cache line: one per thread, written on every buffer lookup (LRU clock).
struct alignas(64) Scratch final : ThreadScratch::State {
    // The hashed buffer: `sets` sets of `ways` slots; keys and ages apart from the records so
    // a lookup scans one short array.
    std::vector<FaceVdfi> slots;
    std::vector<Index> keys;
    std::vector<std::uint32_t> ages;
    int ways = 1;
    std::uint32_t clock = 0;  // LRU ages; persists across the tiles of a frame
    FastMod setOf;
    std::uint32_t sets = 1;
    std::vector<Entry> entries;
    std::vector<std::uint32_t> entryCount;
    std::vector<FaceVdfi> tileFaces;
    std::vector<WalkTet> tileTets;  // the tet of each of tileFaces
    // A tile's rays and the live ones of its group, kept across tiles: a RayState array on
    // the stack would be initialised (its accumulators) for the largest tile on every call.
    std::vector<RayState> rays;
    std::vector<int> active, stepping;
    // Group traversal's segments of a round, integrated together (Walker's kDeferred).
    std::vector<SegmentJob> jobs;
    std::vector<PendingSegment> pending;
    // The lanes walk's ray state, lane by lane (LaneWalk::walkLanes).
    std::vector<LaneGroup> laneGroups;
    std::vector<double> laneIntegrals;  // the rays' accumulators and cursors (LaneIntegrals)
    std::vector<int> groupSegments;     // the lanes with a segment to integrate, per group
    std::vector<int> fellBack;          // the lanes that took group's step this round

    /// Clears the hashed buffer for a new view: `slots` slots in sets of `ways`.
    void resetForView(int slotCount, int wayCount) {
        slotCount = std::max(1, slotCount);
        this->ways = effectiveWays(slotCount, wayCount);
        sets = std::uint32_t(slotCount / this->ways);
        const std::size_t n = std::size_t(sets) * std::size_t(this->ways);
        slots.assign(n, FaceVdfi{});
        keys.assign(n, kNoIndex);
        ages.assign(n, 0);
        setOf = FastMod(sets);
        clock = 0;
    }
};

/// The state of `scratch` for this level, made (or remade, after another level ran) here.
inline Scratch& scratchOf(ThreadScratch& scratch) {
    if (!scratch.state || scratch.state->level != TETCAST_ISA_LEVEL) {
        scratch.state = std::make_unique<Scratch>();
        scratch.state->level = TETCAST_ISA_LEVEL;
        scratch.reset = true;
    }
    Scratch& S = static_cast<Scratch&>(*scratch.state);
    if (scratch.reset) {
        S.resetForView(scratch.slots, scratch.ways);
        scratch.reset = false;
    }
    return S;
}

}  // namespace
}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::walk
