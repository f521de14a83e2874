// The parts of the walk that are the same on every instruction-set level (baseline code): the
// view's frame, counters, the scratch's settings, and the dispatch to the running level's kernel.
#include <tetcast/render/detail/tet_walk.h>

#include <algorithm>

#include <tetcast/render/detail/kernels.h>

namespace tetcast::walk {

void View::setFrame() {
    for (int c = 0; c < 3; ++c) {
        frame[c][0] = r[c];
        frame[c][1] = u[c];
        frame[c][2] = f[c];
        frame[c][3] = 0;
    }
    frame[3][0] = O.x;
    frame[3][1] = O.y;
    frame[3][2] = O.z;
    frame[3][3] = 0;
    // (f, r, u) . (A x B) = -det(r, u, f) (B' x A'): the renderer's camera has det = -1.
    handedness = dot(cross(r, u), f) < 0 ? 1.0 : -1.0;
}

void View::computeVdfi(Index face, const Triangle& corners, FaceVdfi& out) const {
    kernels::active().computeVdfi(*this, face, corners, out);
}

void WalkCounters::add(const WalkCounters& o) {
    rays += o.rays;
    crossings += o.crossings;
    lostRays += o.lostRays;
    degenerateExits += o.degenerateExits;
    entries += o.entries;
    insideStarts += o.insideStarts;
    lookups += o.lookups;
    hits += o.hits;
    laneSteps += o.laneSteps;
    nanPixels += o.nanPixels;
}

int effectiveWays(int slots, int ways) {
    slots = std::max(1, slots);
    int w = std::clamp(ways, 1, slots);
    while (slots % w != 0) --w;
    return w;
}

void ThreadScratch::resetForView(int slotCount, int wayCount) {
    slots = slotCount;
    ways = wayCount;
    reset = true;
}

bool laneStepsCompiled() {
    return kernels::active().laneSteps;
}

std::size_t hashedBufferBytes(int slots) {
    return std::size_t(std::max(1, slots)) *
           (sizeof(FaceVdfi) + sizeof(Index) + sizeof(std::uint32_t));
}

void castTile(const View& view, int tileIndex, ThreadScratch& scratch, Image& image,
              WalkCounters& counters, std::vector<Fragment>* fragments) {
    kernels::active().castTile(view, tileIndex, scratch, image, counters, fragments);
}

}  // namespace tetcast::walk
