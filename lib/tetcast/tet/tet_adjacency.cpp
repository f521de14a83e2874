// Adjacency: every half-face (tet, corner) is matched with the other half-face of its face by
// bucketing the faces by their lowest vertex, in slices of vertices, so the scratch stays small.
//
// 1. Count the half-faces of each lowest vertex (a vertex id out of range is reported here).
// 2. Cut the vertices into slices of at most `budget` half-faces. For each slice, in ascending
//    order: scatter (middle vertex, highest vertex, code) of the half-faces whose lowest vertex
//    is in the slice into per-vertex buckets; sort each bucket (a few dozen entries) and pair
//    equal triangles. Three or more equal ones are an error, reported for the lowest vertex
//    (slices go in vertex order), so the message is the same for any thread count.
// A slice rescans the tets: the price of the small scratch is one pass over them per slice.
#include <tetcast/tet/tet_adjacency.h>

#include <algorithm>
#include <atomic>
#include <limits>
#include <memory>
#include <string>

#include <tetcast/core/error.h>
#include <tetcast/core/huge_pages.h>
#include <tetcast/core/parallel.h>

#include "sorted_faces.h"

namespace tetcast {

namespace {

// One half-face in the bucket of its face's lowest vertex.
struct HalfFace {
    Index mid;
    Index high;
    std::uint32_t code;
    bool operator<(const HalfFace& o) const {
        if (mid != o.mid) return mid < o.mid;
        if (high != o.high) return high < o.high;
        return code < o.code;
    }
    bool sameFace(const HalfFace& o) const { return mid == o.mid && high == o.high; }
};

constexpr std::int64_t kBlock = 1 << 14;
constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();

void atomicMin(std::atomic<std::int64_t>& slot, std::int64_t value) {
    std::int64_t cur = slot.load(std::memory_order_relaxed);
    while (value < cur && !slot.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
    }
}

// The lowest vertex of face k of a tet whose ascending vertices are s.
inline Index lowOf(const Tet& tet, const Tet& s, int k) {
    return tet[std::size_t(k)] == s[0] ? s[1] : s[0];
}

}  // namespace

TetAdjacency buildAdjacency(const TetMesh& mesh, int threads, std::int64_t sliceHalfFaces) {
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    const std::int64_t nv = std::int64_t(mesh.points.size());
    if (nt > TetAdjacency::kMaxTets || nv > kMaxElements)
        fail<ValueError>("topology: ", nt, " tets and ", nv, " vertices: more than ",
                         TetAdjacency::kMaxTets, " tets or a 32-bit vertex index can address");
    using detail::sortedFace;
    using detail::sortedTet;

    // Step 1: half-faces per lowest vertex.
    std::unique_ptr<std::atomic<std::uint32_t>[]> cursor(
        new std::atomic<std::uint32_t>[std::size_t(nv + 1)]);
    parallelFor(
        0, nv + 1, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i)
                cursor[std::size_t(i)].store(0, std::memory_order_relaxed);
        },
        threads);
    std::atomic<std::int64_t> badTet{kNone};
    parallelFor(
        0, nt, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t) {
                const Tet& tet = mesh.tets[std::size_t(t)];
                bool ok = true;
                for (Index v : tet) ok = ok && v >= 0 && v < nv;
                if (!ok) {
                    atomicMin(badTet, t);
                    continue;
                }
                const Tet s = sortedTet(tet);
                for (int k = 0; k < 4; ++k)
                    cursor[std::size_t(lowOf(tet, s, k))].fetch_add(1, std::memory_order_relaxed);
            }
        },
        threads);
    if (badTet.load() != kNone) {
        const std::int64_t t = badTet.load();
        for (Index v : mesh.tets[std::size_t(t)])
            if (v < 0 || v >= nv)
                fail<ValueError>("topology: tet ", t, " has vertex ", v, " out of range [0, ", nv,
                                 ")");
    }
    std::vector<std::uint32_t> start(std::size_t(nv + 1));
    {
        std::uint32_t sum = 0;
        for (std::int64_t v = 0; v <= nv; ++v) {
            start[std::size_t(v)] = sum;
            sum += cursor[std::size_t(v)].load(std::memory_order_relaxed);
        }
    }

    TetAdjacency adj;
    detail::allocateHuge(adj.across, std::size_t(nt));
    const std::int64_t total = nt * 4;
    const std::int64_t budget =
        sliceHalfFaces > 0 ? sliceHalfFaces
                           : std::max<std::int64_t>((std::int64_t(32) << 20) / 16, total / 32);
    // The slices [cuts[i], cuts[i+1]): whole buckets, at least one each; the scratch is sized
    // once, for the largest.
    std::vector<std::int64_t> cuts{0};
    std::size_t largest = 0;
    for (std::int64_t v0 = 0; v0 < nv;) {
        std::int64_t v1 = v0 + 1;
        while (v1 < nv &&
               std::int64_t(start[std::size_t(v1 + 1)]) - std::int64_t(start[std::size_t(v0)]) <=
                   budget)
            ++v1;
        largest = std::max<std::size_t>(largest, start[std::size_t(v1)] - start[std::size_t(v0)]);
        cuts.push_back(v1);
        v0 = v1;
    }
    std::vector<HalfFace> slice;
    detail::allocateHuge(slice, largest);
    std::atomic<std::int64_t> faces{0}, boundaryFaces{0};

    for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
        const std::int64_t v0 = cuts[c], v1 = cuts[c + 1];
        const std::uint32_t base = start[std::size_t(v0)];
        const std::size_t n = std::size_t(start[std::size_t(v1)] - base);
        if (n == 0) continue;
        parallelFor(
            v0, v1, kBlock,
            [&](std::int64_t b, std::int64_t e) {
                for (std::int64_t v = b; v < e; ++v)
                    cursor[std::size_t(v)].store(start[std::size_t(v)] - base,
                                                 std::memory_order_relaxed);
            },
            threads);
        parallelFor(
            0, nt, kBlock,
            [&](std::int64_t b, std::int64_t e) {
                for (std::int64_t t = b; t < e; ++t) {
                    const Tet& tet = mesh.tets[std::size_t(t)];
                    const Tet s = sortedTet(tet);
                    if (s[3] < v0 || s[0] >= v1) continue;  // no face of it is in the slice
                    for (int k = 0; k < 4; ++k) {
                        const Index low = lowOf(tet, s, k);
                        if (low < v0 || low >= v1) continue;
                        const Triangle f = sortedFace(tet, s, k);
                        const std::uint32_t pos =
                            cursor[std::size_t(low)].fetch_add(1, std::memory_order_relaxed);
                        slice[pos] = {f[1], f[2], TetAdjacency::code(Index(t), k)};
                    }
                }
            },
            threads);
        std::atomic<std::int64_t> badBucket{kNone};
        parallelFor(
            v0, v1, 1024,
            [&](std::int64_t b, std::int64_t e) {
                std::int64_t nf = 0, nb = 0;
                for (std::int64_t v = b; v < e; ++v) {
                    HalfFace* first = slice.data() + (start[std::size_t(v)] - base);
                    HalfFace* last = slice.data() + (start[std::size_t(v + 1)] - base);
                    std::sort(first, last);
                    for (HalfFace* g = first; g != last;) {
                        HalfFace* ge = g + 1;
                        while (ge != last && ge->sameFace(*g)) ++ge;
                        const std::uint32_t c0 = g[0].code;
                        if (ge - g > 2) {
                            atomicMin(badBucket, v);
                        } else if (ge - g == 1) {
                            adj.across[c0 >> 2][c0 & 3u] = TetAdjacency::kBoundary;
                            ++nb;
                        } else {
                            const std::uint32_t c1 = g[1].code;
                            adj.across[c0 >> 2][c0 & 3u] = c1;
                            adj.across[c1 >> 2][c1 & 3u] = c0;
                        }
                        ++nf;
                        g = ge;
                    }
                }
                faces.fetch_add(nf, std::memory_order_relaxed);
                boundaryFaces.fetch_add(nb, std::memory_order_relaxed);
            },
            threads);
        if (badBucket.load() != kNone) {
            // The lowest such vertex, its first over-shared face: deterministic message.
            const std::int64_t v = badBucket.load();
            const HalfFace* first = slice.data() + (start[std::size_t(v)] - base);
            const HalfFace* last = slice.data() + (start[std::size_t(v + 1)] - base);
            for (const HalfFace* g = first; g != last;) {
                const HalfFace* ge = g + 1;
                while (ge != last && ge->sameFace(*g)) ++ge;
                if (ge - g > 2) {
                    std::string tets;
                    for (const HalfFace* i = g; i != ge; ++i)
                        tets += (i == g ? "" : ", ") + std::to_string(i->code / 4);
                    fail<ValueError>("topology: face (", v, ", ", g->mid, ", ", g->high,
                                     ") is shared by ", ge - g, " tets (", tets,
                                     "); at most two may share a face");
                }
                g = ge;
            }
        }
    }
    adj.numFaces = std::size_t(faces.load());
    adj.numBoundaryFaces = std::size_t(boundaryFaces.load());
    return adj;
}

}  // namespace tetcast
