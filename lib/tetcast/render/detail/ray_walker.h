#pragma once
/// @file ray_walker.h
/// @brief Internal: the walker of group's and the ray-by-ray methods (Walker: one crossing of a
/// ray, its segment and its move to the next tet) and their drivers, walkRays and walkGroup.
///
/// A header of the walk kernel unit tet_walk.cpp (of no other unit): included after
/// detail/isa_begin.h, its code is in walk::TETCAST_ISA_NS and carries the unit's level; the
/// baseline headers it uses (tet_walk.h, exact_side.h, integrator.h, the standard library) the unit
/// includes before isa_begin.h. The numbered rules it cites are in tet_walk.cpp's header.
#if !defined(TETCAST_ISA_REGION)
#error "ray_walker.h: a kernel unit's header, included after detail/isa_begin.h"
#endif
#include <tetcast/render/detail/vdfi_store.h>
#include <tetcast/render/detail/walk_face_test.h>
#include <tetcast/render/detail/walk_ray.h>
#include <tetcast/render/detail/walk_scratch.h>

namespace tetcast::walk {
namespace TETCAST_ISA_NS {
// Internal linkage, as when the walk was one file (tet_walk.cpp alone includes this): GCC
// inlines a function of internal linkage that is called once, whatever its size.
namespace {

// The faces a ray may leave a tet by, in the order it tests them: order[e][h] lists the faces
// other than the entry face e (4: none, the ray started inside), the hinted face h first (4: no
// hint, the fixed ascending order), then the rest ascending; -1 pads.
struct CandidateOrders {
    std::int8_t order[5][5][4];
    constexpr CandidateOrders() : order{} {
        for (int e = 0; e < 5; ++e)
            for (int h = 0; h < 5; ++h) {
                int n = 0;
                if (h != 4 && h != e) order[e][h][n++] = std::int8_t(h);
                for (int k = 0; k < 4; ++k)
                    if (k != e && k != h) order[e][h][n++] = std::int8_t(k);
                while (n < 4) order[e][h][n++] = -1;
            }
    }
};
constexpr CandidateOrders kCandidateOrders{};

// kHints: group traversal's exit hints (rule 6). Rays walked one by one gain nothing from them:
// the last ray through a tet left it long ago (bunyk, measured: +2% instructions, +22% branch
// mispredicts).
// kDeferred (group traversal): step queues its segment of point data instead of integrating it;
// finishRound integrates the round's segments together (one ray each, so four go to a SIMD
// register) and sets the depth channel, and endOfRound applies early ray termination. The walk
// never reads the accumulated colour, so the image is the same bits (rule 7).
template <class Store, bool kHints, bool kDeferred = false>
class Walker {
  public:
    /// kDeferred: `jobs` and `pending` hold a segment for every ray of the tile.
    /// `fragments`: fragment mode, each run of a ray inside the mesh goes there (the walk then
    /// never terminates a ray early).
    Walker(const View& v, Store& s, const Entry* entries, WalkCounters& c,
           SegmentJob* jobs = nullptr, PendingSegment* pending = nullptr,
           std::vector<Fragment>* fragments = nullptr)
        : V(v),
          mStore(s),
          mEntries(entries),
          mC(c),
          mJobs(jobs),
          mPending(pending),
          mFragments(fragments) {}

    // One crossing of ray R (taking its next boundary entry first if it is outside).
    // Returns false once the ray is finished: left for good, terminated, or lost. Not inlined
    // into the loops that call it (measured: inlined into the ray-by-ray loop, its branches
    // mispredicted twice as often under callgrind).
    __attribute__((noinline)) bool step(RayState& R) {
        if (R.tet == kNoIndex) {
            const Entry* e = nextEntry(R, R.t);
            if (!e) return false;
            // Fragment mode: a new run. The last one's segments are integrated by now (group
            // traversal integrates a round's before the next; the lanes walk takes re-entries
            // here, never in enterLane, see walkLanes).
            if (mFragments) {
                if (R.inRun) closeRun(R, *mFragments);
                R.acc = RayAccumulator{};
                R.runT0 = std::max(e->t, R.t);
                R.inRun = true;
            }
            R.tet = e->tet;
            R.entryK = e->k;
            R.t = std::max(e->t, R.t);
            R.v = e->v;
            R.entryPattern = e->pattern;
        }
        const WalkTet T = V.tet(R.tet);
        // Orientation of a flat (zero-volume) tet is not geometry's to say: the ray leaves it
        // going the way it came in, so the entry face's pattern fixes which way is "out".
        int sigma = 1;
        if ((T.sortedOutward & kFlatTet) && R.entryPattern != 0 && R.entryK != 4)
            sigma = -R.entryPattern * (((T.sortedOutward >> R.entryK) & 1u) ? 1 : -1);

        // Find the exit face among the faces the ray did not come through (in ascending k; a
        // ray that started inside has all four). A store's record is only valid until its next
        // lookup, so the fallback looks its faces up again.
        const int entryK = R.entryK;
        const std::int8_t* cand = kCandidateOrders.order[entryK][4];
        const int numCand = entryK == 4 ? 4 : 3;
        // Rule 6 (group traversal): the face the last ray through this tet left by, a neighbour
        // of this one a moment ago, is tested first. A tet of nonzero volume has exactly one
        // exit for a real line, so the order changes which faces are looked up (fewer, and
        // fewer buffer misses), never which one is the exit. Flat tets keep the fixed order.
        ExitHint* hint = nullptr;
        const std::int8_t* order = cand;
        if constexpr (kHints) {
            // Selected, not branched on: whether the hint holds is data a predictor cannot learn.
            hint = &mHints[std::uint32_t(R.tet) & (kHintSlots - 1)];
            int hintK = hint->tet == R.tet ? hint->k : 4;
            hintK = (T.sortedOutward & kFlatTet) || hintK == entryK ? 4 : hintK;
            order = kCandidateOrders.order[entryK][hintK];
        }
        auto wantOf = [&](int k) { return sigma * (((T.sortedOutward >> k) & 1u) ? 1 : -1); };
        int exitK = -1;
        double tExit = 0, vExit = 0;
        bool conditioned = true;
        for (int i = 0; i < numCand; ++i) {
            const int k = order[i];
            const FaceVdfi& F = mStore.get(T, k);
            const FaceHit h = testFace(V, F, T, k, R.X, R.Y, R.slack);
            const int want = wantOf(k);
            if (h.pattern == want) {
                exitK = k;
                conditioned = hitPoint(F, h, want, R.slack, tExit, vExit);
                break;
            }
        }
        if (exitK < 0) {  // Rule 3: the face whose smallest oriented side is largest
            float bestScore = -std::numeric_limits<float>::infinity();
            for (int i = 0; i < numCand; ++i) {
                const int k = cand[i];
                const FaceHit h = testFace(V, mStore.get(T, k), T, k, R.X, R.Y, R.slack);
                const float w = float(wantOf(k));
                const float score = std::min(std::min(h.s[0] * w, h.s[1] * w), h.s[2] * w);
                if (score > bestScore || exitK < 0) {
                    bestScore = score;
                    exitK = k;
                }
            }
            const FaceVdfi& F = mStore.get(T, exitK);
            conditioned = hitPoint(F, testFace(V, F, T, exitK, R.X, R.Y, R.slack), wantOf(exitK),
                                   R.slack, tExit, vExit);
            ++mC.degenerateExits;
        }
        if constexpr (kHints) *hint = {R.tet, std::int32_t(exitK)};
        const int exitWant = wantOf(exitK);
        // Leaving the mesh: as the entries, in double. A thin corner's chord at high extinction
        // shows its float rounding (interior exits telescope, these do not). An interior exit
        // whose float barycentrics are ill-conditioned is taken in double too, for the ray the
        // signs are exact for, the float screen point (rule 9).
        bool grazing = false;
        if (T.nb[exitK] == kNoIndex)
            grazing = !preciseHit(V, faceCorners(T, exitK), R.Xd, R.Yd, exitWant, tExit, vExit);
        else if (!conditioned)
            grazing = !preciseHit(V, faceCorners(T, exitK), R.X, R.Y, exitWant, tExit, vExit);
        // A ray in the exit face's plane: inside this tet it runs within that face, where this
        // tet and the next interpolate alike, so it may cross right where it is.
        if (grazing) {
            tExit = R.t;
            vExit = R.v;
        }
        return advance(R, T.id, T.across[exitK], exitWant, tExit, vExit);
    }

    // Ray R's next boundary entry once it is outside the mesh at depth t, or null (it is done).
    // Entries behind the point where the ray left are skipped, up to rounding: a component
    // touching the one just left starts at the same t, computed on another face.
    const Entry* nextEntry(RayState& R, double t) {
        while (R.nextEntry < R.endEntry && mEntries[R.nextEntry].t < t - V.reentryTolerance)
            ++R.nextEntry;
        if (R.nextEntry >= R.endEntry) return nullptr;
        ++mC.entries;
        return &mEntries[R.nextEntry++];
    }

  private:
    // The rest of a step once the exit is known: integrates [R.t, tExit] (queues it, kDeferred),
    // moves the ray across face `across` (TetAdjacency::across of the exit face of `tet`) and
    // tells whether it goes on.
    __attribute__((always_inline)) bool advance(RayState& R, Index tet, std::uint32_t across,
                                                int exitWant, double tExit, double vExit) {
        if (!(tExit >= R.t)) tExit = R.t;  // also catches NaN

        // Integrate [R.t, tExit]; nothing behind the ray origin counts.
        double t0 = R.t, v0 = R.v;
        const double t1 = tExit, v1 = V.pointField() ? vExit : 0.0;
        if (t1 > 0) {
            if (t0 < 0) {
                if (V.pointField()) v0 = v0 + (v1 - v0) * (-t0 / (t1 - t0));
                t0 = 0;
            }
            const double len = (t1 - t0) * R.dscale;
            const double tBefore = R.acc.transmittance;
            if (kDeferred && V.pointField()) {
                if (V.wantDepth) mPending[mQueued] = {&R, t0, t1, tBefore};
                mJobs[mQueued++] = {v0, v1, len, &R.acc, &R.tf};
            } else {
                if (V.pointField())
                    V.integrator->integrate(v0, v1, len, R.acc, R.tf);
                else
                    V.integrator->integrateConstant(V.cellValues[tet], len, R.acc);
                updateDepth(R, t0, t1, tBefore);
            }
        }
        ++R.crossings;
        ++mC.crossings;

        // Move on.
        R.t = t1;
        R.v = v1;
        R.entryK = TetAdjacency::cornerOf(across);  // on the boundary: unused
        R.entryPattern = exitWant;
        R.tet = TetAdjacency::tetOrNone(across);
        // Group traversal comes back to this ray after the other rays of its tile have stepped:
        // the next tet's cache line is in by then.
        if (R.tet != kNoIndex) V.prefetchTet(R.tet);
        if (!kDeferred && terminated(R)) return false;
        if (++R.steps > V.maxSteps) {
            R.lost = true;
            return false;
        }
        return true;
    }

  public:
    // kDeferred: integrates the segments the steps of a round queued and updates their rays'
    // depth. Then endOfRound tells for each ray stepped whether it goes on.
    void finishRound() {
        if constexpr (kDeferred) {
            tetcast::TETCAST_ISA_NS::integrateBatch(*V.integrator, mJobs, std::size_t(mQueued));
            for (int i = 0; V.wantDepth && i < mQueued; ++i) {
                const PendingSegment& p = mPending[i];
                updateDepth(*p.ray, p.t0, p.t1, p.tBefore);
            }
            mQueued = 0;
        }
    }
    // Whether ray R, stepped this round (step's result in R.alive), goes on: with kDeferred, a
    // ray that terminated ends here, as step would have ended it right after its segment
    // (termination comes before the step count: such a ray is not lost).
    bool endOfRound(RayState& R) const {
        if (kDeferred && terminated(R)) {
            R.alive = false;
            R.lost = false;
        }
        return R.alive;
    }

    // What the lanes driver (LaneWalk) shares with the walker that takes its fallback steps.
    const View& view() const { return V; }
    WalkCounters& counters() const { return mC; }
    std::vector<Fragment>* fragments() const { return mFragments; }
    bool terminated(const RayState& R) const {
        return V.termination > 0 && R.acc.transmittance < V.termination;
    }
    void updateDepth(RayState& R, double t0, double t1, double tBefore) const {
        updateDepth(R, t0, t1, tBefore, R.acc.transmittance);
    }
    void updateDepth(RayState& R, double t0, double t1, double tBefore, double tAfter) const {
        if (V.wantDepth && R.depth < 0 && 1.0 - tAfter >= V.depthThreshold)
            R.depth = float(depthInSegment(t0, t1, tBefore, tAfter) * R.dscale);
    }

    // Where inside [t0, t1] alpha reaches the threshold, with optical depth linear in t.
  private:
    double depthInSegment(double t0, double t1, double T0, double T1) const {
        const double target = -std::log(1.0 - V.depthThreshold);
        const double d0 = -std::log(std::max(T0, 1e-300)), d1 = -std::log(std::max(T1, 1e-300));
        if (!(d1 > d0)) return t1;
        return t0 + (t1 - t0) * std::clamp((target - d0) / (d1 - d0), 0.0, 1.0);
    }

    struct ExitHint {
        Index tet = kNoIndex;
        std::int32_t k = 4;
    };
    static constexpr std::uint32_t kHintSlots = 64;  // a tile's worth of tets, 512 bytes

    const View& V;
    Store& mStore;
    const Entry* mEntries;
    WalkCounters& mC;
    ExitHint mHints[kHints ? kHintSlots : 1];
    SegmentJob* mJobs;
    PendingSegment* mPending;
    std::vector<Fragment>* mFragments;
    int mQueued = 0;
};

// The ray-by-ray driver (bunyk, vf, index): each ray walks to its end before the next starts.
template <class W>
void walkRays(W& walker, RayState* R, int n) {
    for (int i = 0; i < n; ++i)
        while (walker.step(R[i])) {
        }
}

// The group driver (group): the rays of a tile step breadth first, one crossing each a round,
// those within View::frontDepth of the group's front only (rule 5).
template <class W>
void walkGroup(W& walker, RayState* R, int n, Scratch& S) {
    const View& V = walker.view();
    // Breadth first: every live ray of the tile near the group's front takes one step in
    // turn. Which rays are near the front is data a branch cannot predict, so a round
    // selects them without branches, and takes the next front from the t of the rays it
    // passed over and of those it stepped. The live list is compacted only in the rare
    // rounds where a ray finished.
    if (S.active.size() < std::size_t(n)) S.active.resize(std::size_t(n));
    if (S.stepping.size() < std::size_t(n)) S.stepping.resize(std::size_t(n));
    int* act = S.active.data();
    int* sel = S.stepping.data();
    int live = n;
    double front = INFINITY;
    for (int i = 0; i < n; ++i) {
        act[i] = i;
        R[i].alive = true;
        front = std::min(front, R[i].t);
    }
    while (live > 0) {
        // The ray at the front always steps, so every round makes progress.
        double limit = front + V.frontDepth;
        if (std::isnan(limit)) limit = INFINITY;  // -inf (ortho start) + inf
        int ns = 0;
        double next = INFINITY;  // the smallest t of the live rays after this round
        for (int a = 0; a < live; ++a) {
            const double t = R[act[a]].t;
            const bool steps = t <= limit;
            sel[ns] = act[a];
            ns += steps;
            next = std::min(next, steps ? INFINITY : t);
        }
        for (int s = 0; s < ns; ++s) {
            RayState& r = R[sel[s]];
            r.alive = walker.step(r);
        }
        walker.finishRound();
        int finished = 0;
        for (int s = 0; s < ns; ++s) {
            RayState& r = R[sel[s]];
            const bool alive = walker.endOfRound(r);
            finished += !alive;
            next = alive ? std::min(next, r.t) : next;
        }
        front = next;
        if (finished) {
            int w2 = 0;
            for (int a = 0; a < live; ++a) {
                act[w2] = act[a];
                w2 += R[act[a]].alive;
            }
            live = w2;
        }
    }
}

}  // namespace
}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::walk
