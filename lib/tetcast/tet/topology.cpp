// Topology: unique faces by bucketing every (tet, local face) by its lowest vertex.
//
// 1. Count the face incidences of each lowest vertex and prefix-sum them into buckets (CSR).
// 2. Scatter (middle vertex, highest vertex, tet*4+k) into the buckets.
// 3. Sort each bucket (a few dozen entries) and pair equal triangles: that gives every
//    incidence its partner, or none on the boundary; three or more equal ones are an error.
// 4. Number the faces in the order of their first incidence (tet order, then k), so a
//    space-filling order of the tets carries over to the faces.
// The scatter order inside a bucket depends on the threads, the sorted bucket does not, so
// the result is identical for any thread count. Memory beyond the result: 16 bytes per
// incidence (64 per tet) and 8 per vertex.
#include <tetcast/tet/topology.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>

#ifdef __linux__
#include <sys/mman.h>
#endif

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>

namespace tetcast {

std::size_t Topology::memoryBytes() const {
    return faceVertices.capacity() * sizeof(Triangle) +
           faceTets.capacity() * sizeof(std::array<Index, 2>) +
           tetFaces.capacity() * sizeof(std::array<Index, 4>) +
           tetNeighbors.capacity() * sizeof(std::array<Index, 4>) +
           boundaryFaces.capacity() * sizeof(Index);
}

namespace {

// One (tet, local face) incidence inside the bucket of the face's lowest vertex.
struct Incidence {
    Index mid;
    Index high;
    std::uint64_t code;  // tet * 4 + k
    bool operator<(const Incidence& o) const {
        if (mid != o.mid) return mid < o.mid;
        if (high != o.high) return high < o.high;
        return code < o.code;
    }
    bool sameFace(const Incidence& o) const { return mid == o.mid && high == o.high; }
};

// The tet's vertex ids, ascending (a sorting network).
Tet sortedTet(Tet t) {
    auto order = [&](int i, int j) {
        if (t[std::size_t(j)] < t[std::size_t(i)]) std::swap(t[std::size_t(i)], t[std::size_t(j)]);
    };
    order(0, 1);
    order(2, 3);
    order(0, 2);
    order(1, 3);
    order(1, 2);
    return t;
}

// The face opposite corner k, ascending: the sorted tet without t[k].
Triangle sortedFace(const Tet& t, const Tet& sorted, int k) {
    const Index skip = t[std::size_t(k)];
    Triangle f{};
    int n = 0;
    bool skipped = false;  // with a repeated vertex, drop one copy only
    for (Index v : sorted) {
        if (v == skip && !skipped) {
            skipped = true;
            continue;
        }
        if (n < 3) f[std::size_t(n++)] = v;
    }
    return f;
}

Triangle sortedFace(const Tet& t, int k) {
    return sortedFace(t, sortedTet(t), k);
}

// Page faults are expensive on virtual machines (a third of the build time with 4 KiB
// pages): ask for transparent huge pages on large buffers before their first touch.
void adviseHugePages(const void* p, std::size_t bytes) {
#ifdef __linux__
    constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
    if (bytes < 4 * kHuge) return;
    const std::uintptr_t b = (std::uintptr_t(p) + kHuge - 1) & ~(kHuge - 1);
    const std::uintptr_t e = (std::uintptr_t(p) + bytes) & ~(kHuge - 1);
    if (e > b) madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}

// v.resize(n), with huge pages advised before the zero fill touches the memory.
template <typename T>
void allocate(std::vector<T>& v, std::size_t n) {
    v.reserve(n);
    adviseHugePages(v.data(), n * sizeof(T));
    v.resize(n);
}

// Fixed blocks (independent of the thread count) for counts and scans.
constexpr std::int64_t kBlock = 1 << 14;

// Lowers `slot` to `value` (a first-offender index), whatever thread gets there first.
void atomicMin(std::atomic<std::int64_t>& slot, std::int64_t value) {
    std::int64_t cur = slot.load(std::memory_order_relaxed);
    while (value < cur && !slot.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
    }
}

}  // namespace

Topology buildTopology(const TetMesh& mesh, int threads) {
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    const std::int64_t nv = std::int64_t(mesh.points.size());
    if (nt > kMaxElements || nv > kMaxElements)
        fail<ValueError>("topology: ", nt, " tets and ", nv,
                         " vertices: more than a 32-bit index can address");
    const bool serial = resolveThreadCount(threads) == 1;
    constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();

    // Step 1: incidences per lowest vertex; also the first tet with a vertex out of range.
    // Stored below before any use.
    std::unique_ptr<std::atomic<std::int64_t>[]> counts(
        new std::atomic<std::int64_t>[std::size_t(nv + 1)]);
    adviseHugePages(counts.get(), std::size_t(nv + 1) * sizeof(std::atomic<std::int64_t>));
    parallelFor(
        0, nv + 1, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i)
                counts[std::size_t(i)].store(0, std::memory_order_relaxed);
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
                for (int k = 0; k < 4; ++k) {
                    // The lowest vertex of face k: s[0], unless corner k is that vertex.
                    auto& c = counts[std::size_t(tet[std::size_t(k)] == s[0] ? s[1] : s[0])];
                    if (serial)
                        c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
                    else
                        c.fetch_add(1, std::memory_order_relaxed);
                }
            }
        },
        threads);
    if (badTet.load() != kNone) {
        const std::int64_t t = badTet.load();
        const Tet& tet = mesh.tets[std::size_t(t)];
        for (Index v : tet)
            if (v < 0 || v >= nv)
                fail<ValueError>("topology: tet ", t, " has vertex ", v, " out of range [0, ", nv,
                                 ")");
    }
    // Prefix sum into bucket starts (serial: one pass over the vertices).
    std::vector<std::int64_t> start;
    allocate(start, std::size_t(nv + 1));
    {
        std::int64_t sum = 0;
        for (std::int64_t v = 0; v <= nv; ++v) {
            start[std::size_t(v)] = sum;
            sum += counts[std::size_t(v)].load(std::memory_order_relaxed);
            counts[std::size_t(v)].store(start[std::size_t(v)], std::memory_order_relaxed);
        }
    }

    // Step 2: scatter; counts[] now serve as write cursors.
    // Uninitialised: every slot is written by the scatter.
    std::unique_ptr<Incidence[]> inc(new Incidence[std::size_t(nt) * 4]);
    adviseHugePages(inc.get(), std::size_t(nt) * 4 * sizeof(Incidence));
    parallelFor(
        0, nt, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t) {
                const Tet& tet = mesh.tets[std::size_t(t)];
                const Tet s = sortedTet(tet);
                for (int k = 0; k < 4; ++k) {
                    const Triangle f = sortedFace(tet, s, k);
                    auto& c = counts[std::size_t(f[0])];
                    std::int64_t pos;
                    if (serial) {
                        pos = c.load(std::memory_order_relaxed);
                        c.store(pos + 1, std::memory_order_relaxed);
                    } else {
                        pos = c.fetch_add(1, std::memory_order_relaxed);
                    }
                    inc[std::size_t(pos)] = {f[1], f[2], std::uint64_t(t) * 4 + std::uint64_t(k)};
                }
            }
        },
        threads);
    counts.reset();

    // Step 3: sort each bucket and pair equal faces. partnerK holds the partner's local face
    // (0-3), or 4 on the boundary; the partner tet goes straight into tetNeighbors.
    Topology topo;
    allocate(topo.tetNeighbors, std::size_t(nt));
    std::vector<std::uint8_t> partnerK;
    allocate(partnerK, std::size_t(nt) * 4);
    std::atomic<std::int64_t> badBucket{kNone};
    parallelFor(
        0, nv, 1024,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t v = b; v < e; ++v) {
                Incidence* first = inc.get() + start[std::size_t(v)];
                Incidence* last = inc.get() + start[std::size_t(v + 1)];
                std::sort(first, last);
                for (Incidence* g = first; g != last;) {
                    Incidence* ge = g + 1;
                    while (ge != last && ge->sameFace(*g)) ++ge;
                    const auto n = ge - g;
                    if (n > 2) {
                        atomicMin(badBucket, v);
                    } else {
                        const std::uint64_t c0 = g[0].code;
                        if (n == 1) {
                            topo.tetNeighbors[c0 / 4][c0 % 4] = kNoIndex;
                            partnerK[c0] = 4;
                        } else {
                            const std::uint64_t c1 = g[1].code;
                            topo.tetNeighbors[c0 / 4][c0 % 4] = Index(c1 / 4);
                            topo.tetNeighbors[c1 / 4][c1 % 4] = Index(c0 / 4);
                            partnerK[c0] = std::uint8_t(c1 % 4);
                            partnerK[c1] = std::uint8_t(c0 % 4);
                        }
                    }
                    g = ge;
                }
            }
        },
        threads);
    if (badBucket.load() != kNone) {
        // The lowest such vertex, its first over-shared face: deterministic message.
        const std::int64_t v = badBucket.load();
        const Incidence* first = inc.get() + start[std::size_t(v)];
        const Incidence* last = inc.get() + start[std::size_t(v + 1)];
        for (const Incidence* g = first; g != last;) {
            const Incidence* ge = g + 1;
            while (ge != last && ge->sameFace(*g)) ++ge;
            if (ge - g > 2) {
                std::string tets;
                for (const Incidence* i = g; i != ge; ++i)
                    tets += (i == g ? "" : ", ") + std::to_string(i->code / 4);
                fail<ValueError>("topology: face (", v, ", ", g->mid, ", ", g->high,
                                 ") is shared by ", ge - g, " tets (", tets,
                                 "); at most two may share a face");
            }
            g = ge;
        }
    }
    inc.reset();
    start.clear();
    start.shrink_to_fit();

    // Step 4: an incidence owns its face if it comes before its partner (or has none).
    auto owns = [&](std::int64_t code) {
        const std::uint8_t pk = partnerK[std::size_t(code)];
        if (pk == 4) return true;
        const std::int64_t pt = topo.tetNeighbors[std::size_t(code / 4)][std::size_t(code % 4)];
        return pt * 4 + pk > code;
    };
    const std::int64_t nCodes = nt * 4;
    const std::int64_t nBlocks = (nCodes + kBlock - 1) / kBlock;
    std::vector<std::int64_t> blockFaces(std::size_t(nBlocks) + 1, 0);
    parallelFor(
        0, nBlocks, 1,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t blk = b; blk < e; ++blk) {
                std::int64_t n = 0;
                for (std::int64_t c = blk * kBlock, ce = std::min(nCodes, c + kBlock); c < ce; ++c)
                    n += owns(c);
                blockFaces[std::size_t(blk) + 1] = n;
            }
        },
        threads);
    std::partial_sum(blockFaces.begin(), blockFaces.end(), blockFaces.begin());
    const std::int64_t nf = blockFaces.back();
    if (nf > kMaxElements)
        fail<ValueError>("topology: ", nf, " faces: more than a 32-bit index can address");

    allocate(topo.faceVertices, std::size_t(nf));
    allocate(topo.faceTets, std::size_t(nf));
    allocate(topo.tetFaces, std::size_t(nt));
    parallelFor(
        0, nBlocks, 1,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t blk = b; blk < e; ++blk) {
                std::int64_t f = blockFaces[std::size_t(blk)];
                for (std::int64_t c = blk * kBlock, ce = std::min(nCodes, c + kBlock); c < ce;
                     ++c) {
                    if (!owns(c)) continue;
                    const auto t = std::size_t(c / 4), k = std::size_t(c % 4);
                    topo.faceVertices[std::size_t(f)] = sortedFace(mesh.tets[t], int(k));
                    topo.faceTets[std::size_t(f)] = {Index(t), topo.tetNeighbors[t][k]};
                    topo.tetFaces[t][k] = Index(f);
                    ++f;
                }
            }
        },
        threads);
    // The second incidence of each interior face takes its owner's face id.
    parallelFor(
        0, nt, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t)
                for (std::int64_t k = 0; k < 4; ++k) {
                    const std::int64_t c = t * 4 + k;
                    if (owns(c)) continue;
                    const auto pt = std::size_t(topo.tetNeighbors[std::size_t(t)][std::size_t(k)]);
                    topo.tetFaces[std::size_t(t)][std::size_t(k)] =
                        topo.tetFaces[pt][partnerK[std::size_t(c)]];
                }
        },
        threads);

    // Boundary faces, ascending: per-block counts, then a fill.
    const std::int64_t nfBlocks = (nf + kBlock - 1) / kBlock;
    std::vector<std::int64_t> blockBoundary(std::size_t(nfBlocks) + 1, 0);
    parallelFor(
        0, nfBlocks, 1,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t blk = b; blk < e; ++blk) {
                std::int64_t n = 0;
                for (std::int64_t f = blk * kBlock, fe = std::min(nf, f + kBlock); f < fe; ++f)
                    n += topo.faceTets[std::size_t(f)][1] == kNoIndex;
                blockBoundary[std::size_t(blk) + 1] = n;
            }
        },
        threads);
    std::partial_sum(blockBoundary.begin(), blockBoundary.end(), blockBoundary.begin());
    allocate(topo.boundaryFaces, std::size_t(blockBoundary.back()));
    parallelFor(
        0, nfBlocks, 1,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t blk = b; blk < e; ++blk) {
                std::int64_t out = blockBoundary[std::size_t(blk)];
                for (std::int64_t f = blk * kBlock, fe = std::min(nf, f + kBlock); f < fe; ++f)
                    if (topo.faceTets[std::size_t(f)][1] == kNoIndex)
                        topo.boundaryFaces[std::size_t(out++)] = Index(f);
            }
        },
        threads);
    return topo;
}

std::size_t countComponents(const TetMesh& mesh, const Topology& topo) {
    // Union-find over the interior faces, with path halving and union by index.
    const std::size_t nt = mesh.tets.size();
    if (topo.tetFaces.size() != nt)
        fail<ValueError>("components: topology has ", topo.tetFaces.size(), " tets, mesh has ", nt);
    std::vector<Index> parent(nt);
    std::iota(parent.begin(), parent.end(), Index(0));
    auto find = [&](Index x) {
        while (parent[std::size_t(x)] != x) {
            parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
            x = parent[std::size_t(x)];
        }
        return x;
    };
    std::size_t components = nt;
    for (const auto& ft : topo.faceTets) {
        if (ft[1] == kNoIndex) continue;
        Index a = find(ft[0]), b = find(ft[1]);
        if (a == b) continue;
        if (a < b) std::swap(a, b);
        parent[std::size_t(a)] = b;
        --components;
    }
    return components;
}

}  // namespace tetcast
