// Half-face matching by lowest vertex, partitioned so each partition is sorted in cache.
//
// 1. Count (per fixed block of tets, per partition of 2^shift consecutive vertex ids) the
//    half-faces whose face has its lowest vertex in the partition. A vertex id out of range
//    stops everything here.
// 2. Scan the counts partition-major and scatter each half-face's code there: 4 bytes a
//    half-face, the only large scratch.
// 3. Each partition (a few thousand half-faces) on its own: re-read its tets, bucket the
//    half-faces by lowest vertex, sort each bucket (a few dozen) by face and code, pair.
// The order of codes within a partition depends on nothing but the mesh (blocks are fixed),
// and every bucket is fully sorted anyway, so the result is the same for any thread count.
#include <tetcast/tet/detail/face_matching.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <vector>

#include <tetcast/core/detail/huge_pages.h>
#include <tetcast/core/parallel.h>

#include <tetcast/tet/detail/sorted_faces.h>

namespace tetcast::detail {

namespace {

constexpr std::uint32_t kBoundary = 0xffffffffu;
// About 16 bytes of partition state a half-face: 8192 of them stay in a 256 KiB L2 share.
constexpr std::int64_t kDefaultPartition = 8192;

void atomicMin(std::atomic<std::int64_t>& slot, std::int64_t value) {
    std::int64_t cur = slot.load(std::memory_order_relaxed);
    while (value < cur && !slot.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
    }
}

// The lowest vertex of face k of a tet whose ascending vertices are s.
inline Index lowOf(const Tet& tet, const Tet& s, int k) {
    return tet[std::size_t(k)] == s[0] ? s[1] : s[0];
}

// One half-face within its partition: the face's two higher vertices, its code, the tet's
// fourth vertex (equal fourth vertices on both sides of a face: the same vertex set).
struct Entry {
    std::uint64_t key;  // mid << 32 | high
    std::uint32_t code;
    Index opposite;
    bool operator<(const Entry& o) const { return key != o.key ? key < o.key : code < o.code; }
};

void insertionSort(Entry* first, Entry* last) {
    for (Entry* i = first + 1; i < last; ++i) {
        const Entry x = *i;
        Entry* j = i;
        while (j > first && x < j[-1]) {
            *j = j[-1];
            --j;
        }
        *j = x;
    }
}

}  // namespace

FaceMatchResult matchFaces(const TetMesh& mesh, int threads, const FaceMatchOptions& options,
                           std::uint32_t* across) {
    FaceMatchResult result;
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    const std::int64_t nv = std::int64_t(mesh.points.size());
    if (nt == 0) return result;
    const Tet* tets = mesh.tets.data();
    const std::uint64_t* swapped = options.swapped;
    auto tetAt = [tets, swapped](std::int64_t t) {
        Tet q = tets[t];
        if (swapped && (swapped[t >> 6] >> (t & 63) & 1u)) std::swap(q[2], q[3]);
        return q;
    };

    // Partitions: 2^shift vertices, about `target` half-faces each on average.
    const std::int64_t total = nt * 4;
    const std::int64_t target =
        options.partitionHalfFaces > 0 ? options.partitionHalfFaces : kDefaultPartition;
    int shift = 0;
    while (shift < 30 &&
           (std::int64_t(2) << shift) * total <= target * std::max<std::int64_t>(nv, 1))
        ++shift;
    const std::int64_t np = nv > 0 ? ((nv - 1) >> shift) + 1 : 1;
    // Blocks of tets: enough to share out, few enough that the counts (blocks x partitions)
    // stay under a byte a tet.
    std::int64_t blockTets = std::max<std::int64_t>(std::int64_t(1) << 15, (nt + 255) / 256);
    const std::int64_t maxCounts = std::max<std::int64_t>(total / 16, std::int64_t(1) << 20);
    while ((nt + blockTets - 1) / blockTets * np > maxCounts && blockTets < nt) blockTets *= 2;
    const std::int64_t nb = (nt + blockTets - 1) / blockTets;
    std::unique_ptr<std::uint32_t[]> counts(new std::uint32_t[std::size_t(nb * np)]);

    // Step 1: counts.
    std::atomic<std::int64_t> badTet{FaceMatchResult::kNone};
    parallelFor(
        0, nb, 1,
        [&](std::int64_t bb, std::int64_t be) {
            for (std::int64_t blk = bb; blk < be; ++blk) {
                std::uint32_t* row = counts.get() + blk * np;
                std::fill(row, row + np, 0u);
                for (std::int64_t t = blk * blockTets, te = std::min(nt, t + blockTets); t < te;
                     ++t) {
                    const Tet q = tetAt(t);
                    if (std::uint32_t(q[0]) >= std::uint64_t(nv) ||
                        std::uint32_t(q[1]) >= std::uint64_t(nv) ||
                        std::uint32_t(q[2]) >= std::uint64_t(nv) ||
                        std::uint32_t(q[3]) >= std::uint64_t(nv)) {
                        atomicMin(badTet, t);
                        continue;
                    }
                    const Tet s = sortedTet(q);
                    for (int k = 0; k < 4; ++k) ++row[lowOf(q, s, k) >> shift];
                }
            }
        },
        threads);
    if (badTet.load() != FaceMatchResult::kNone) {
        result.badTet = badTet.load();
        return result;
    }

    // Step 2: partition-major offsets (each block's counts become its cursors), then scatter.
    std::vector<std::uint64_t> partStart(std::size_t(np) + 1, 0);
    constexpr std::int64_t kPartGrain = 1024;
    parallelFor(
        0, np, kPartGrain,
        [&](std::int64_t pb, std::int64_t pe) {
            for (std::int64_t blk = 0; blk < nb; ++blk) {
                const std::uint32_t* row = counts.get() + blk * np;
                for (std::int64_t p = pb; p < pe; ++p) partStart[std::size_t(p) + 1] += row[p];
            }
        },
        threads);
    for (std::int64_t p = 0; p < np; ++p)
        partStart[std::size_t(p) + 1] += partStart[std::size_t(p)];
    parallelFor(
        0, np, kPartGrain,
        [&](std::int64_t pb, std::int64_t pe) {
            for (std::int64_t p = pb; p < pe; ++p) {
                std::uint64_t at = partStart[std::size_t(p)];
                for (std::int64_t blk = 0; blk < nb; ++blk) {
                    std::uint32_t& c = counts[std::size_t(blk * np + p)];
                    const std::uint32_t n = c;
                    c = std::uint32_t(at);
                    at += n;
                }
            }
        },
        threads);
    std::unique_ptr<std::uint32_t[]> codes(new std::uint32_t[std::size_t(total)]);
    adviseHugePages(codes.get(), std::size_t(total) * sizeof(std::uint32_t));
    parallelFor(
        0, nb, 1,
        [&](std::int64_t bb, std::int64_t be) {
            for (std::int64_t blk = bb; blk < be; ++blk) {
                std::uint32_t* cursor = counts.get() + blk * np;
                for (std::int64_t t = blk * blockTets, te = std::min(nt, t + blockTets); t < te;
                     ++t) {
                    const Tet q = tetAt(t);
                    const Tet s = sortedTet(q);
                    const std::uint32_t c0 = std::uint32_t(t) * 4u;
                    for (int k = 0; k < 4; ++k)
                        codes[cursor[lowOf(q, s, k) >> shift]++] = c0 + std::uint32_t(k);
                }
            }
        },
        threads);
    counts.reset();

    // Step 3: each partition on its own.
    std::atomic<std::int64_t> faces{0}, boundaryFaces{0}, duplicate{FaceMatchResult::kNone};
    std::mutex sharedMutex;
    std::int64_t sharedVertex = FaceMatchResult::kNone;
    std::uint64_t sharedKey = 0;
    const bool findDuplicates = options.findDuplicates;
    const std::int64_t partVertices = std::int64_t(1) << shift;
    parallelFor(
        0, np, std::max<std::int64_t>(1, (std::int64_t(1) << 16) / target),
        [&](std::int64_t pb, std::int64_t pe) {
            std::vector<Entry> entries, sorted;
            std::vector<std::uint32_t> rel, start;
            std::int64_t nf = 0, nbf = 0;
            std::int64_t dup = FaceMatchResult::kNone;
            std::int64_t badVertex = FaceMatchResult::kNone;
            std::uint64_t badKey = 0;
            std::string badText;
            for (std::int64_t p = pb; p < pe; ++p) {
                const std::int64_t base = p << shift;
                const std::int64_t nvp = std::min(partVertices, nv - base);
                const std::uint64_t c0 = partStart[std::size_t(p)],
                                    c1 = partStart[std::size_t(p) + 1];
                const std::size_t n = std::size_t(c1 - c0);
                if (n == 0) continue;
                entries.resize(n);
                sorted.resize(n);
                rel.resize(n);
                start.assign(std::size_t(nvp) + 1, 0);
                for (std::size_t i = 0; i < n; ++i) {
                    const std::uint32_t c = codes[c0 + i];
                    const Tet q = tetAt(std::int64_t(c >> 2));
                    const int k = int(c & 3u);
                    const Triangle f = sortedFace(q, sortedTet(q), k);
                    const auto r = std::uint32_t(f[0] - base);
                    rel[i] = r;
                    ++start[r + 1];
                    entries[i] = {std::uint64_t(std::uint32_t(f[1])) << 32 | std::uint32_t(f[2]), c,
                                  q[std::size_t(k)]};
                }
                for (std::size_t v = 0; v < std::size_t(nvp); ++v) start[v + 1] += start[v];
                for (std::size_t i = 0; i < n; ++i) sorted[start[rel[i]]++] = entries[i];
                // start[v] is now the end of bucket v, the beginning of bucket v + 1.
                std::uint32_t first = 0;
                for (std::int64_t v = 0; v < nvp; ++v) {
                    Entry* g = sorted.data() + first;
                    Entry* last = sorted.data() + start[std::size_t(v)];
                    first = start[std::size_t(v)];
                    if (last - g > 1) insertionSort(g, last);
                    while (g != last) {
                        Entry* ge = g + 1;
                        while (ge != last && ge->key == g->key) ++ge;
                        const std::int64_t size = ge - g;
                        if (size == 1) {
                            if (across) across[g->code] = kBoundary;
                            ++nbf;
                        } else if (size == 2) {
                            if (across) {
                                across[g[0].code] = g[1].code;
                                across[g[1].code] = g[0].code;
                            }
                        }
                        if (findDuplicates && size > 1)
                            for (Entry* i = g; i != ge; ++i)
                                for (Entry* j = i + 1; j != ge; ++j) {
                                    const std::int64_t a = i->code >> 2, b = j->code >> 2;
                                    if (a != b && i->opposite == j->opposite)
                                        dup = std::min(dup, std::min(a, b) << 32 | std::max(a, b));
                                }
                        if (size > 2 && badVertex == FaceMatchResult::kNone) {
                            badVertex = base + v;
                            badKey = g->key;
                            std::string list;
                            for (Entry* i = g; i != ge; ++i)
                                list += (i == g ? "" : ", ") + std::to_string(i->code >> 2);
                            badText = "face (" + std::to_string(base + v) + ", " +
                                      std::to_string(g->key >> 32) + ", " +
                                      std::to_string(g->key & 0xffffffffu) + ") is shared by " +
                                      std::to_string(size) + " tets (" + list +
                                      "); at most two may share a face";
                        }
                        ++nf;
                        g = ge;
                    }
                }
            }
            faces.fetch_add(nf, std::memory_order_relaxed);
            boundaryFaces.fetch_add(nbf, std::memory_order_relaxed);
            if (dup != FaceMatchResult::kNone) atomicMin(duplicate, dup);
            if (badVertex != FaceMatchResult::kNone) {
                // The lowest (vertex, face) over all ranges: the same for any thread count.
                std::lock_guard<std::mutex> lock(sharedMutex);
                if (badVertex < sharedVertex || (badVertex == sharedVertex && badKey < sharedKey)) {
                    sharedVertex = badVertex;
                    sharedKey = badKey;
                    result.sharedFace = std::move(badText);
                }
            }
        },
        threads);
    result.numFaces = std::size_t(faces.load());
    result.numBoundaryFaces = std::size_t(boundaryFaces.load());
    if (const std::int64_t d = duplicate.load(); d != FaceMatchResult::kNone) {
        result.duplicateA = d >> 32;
        result.duplicateB = d & 0xffffffff;
    }
    return result;
}

}  // namespace tetcast::detail
