// Half-face matching by lowest vertex, partitioned so each partition is matched in cache.
//
// A face's lowest vertex is its tet's lowest (three faces) or second lowest (the face
// opposite the lowest), so a tet has faces in one or two partitions of 2^shift consecutive
// vertex ids: the partitions of those two vertices.
// 1. Count (per fixed block of tets, per partition) the tets with a face whose lowest vertex
//    is in the partition. A vertex id out of range stops everything here.
// 2. Scan the counts partition-major and scatter each tet's id to its one or two partitions:
//    4 bytes a tet and partition, the only large scratch (4 to 8 bytes a tet).
// 3. Each partition (a few thousand half-faces) on its own: re-read its tets, pair their
//    half-faces in the partition through a hash table of faces (in L2). Where a face has three
//    or more (an error, reported from the lowest such face), bucket the half-faces by lowest
//    vertex and sort each bucket (a few dozen) by face and code instead.
// The pairs do not depend on the order of the half-faces, and the order of ids within a
// partition depends on nothing but the mesh (blocks are fixed), so the result is the same for
// any thread count.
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
constexpr std::uint32_t kEmpty = 0xffffffffu;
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
    while (blockCount(nt, blockTets) * np > maxCounts && blockTets < nt) blockTets *= 2;
    const std::int64_t nb = blockCount(nt, blockTets);
    std::unique_ptr<std::uint32_t[]> counts(new std::uint32_t[std::size_t(nb * np)]);

    // Step 1: counts.
    std::atomic<std::int64_t> badTet{FaceMatchResult::kNone};
    parallelForBlocks(
        nt, blockTets,
        [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
            std::uint32_t* row = counts.get() + blk * np;
            std::fill(row, row + np, 0u);
            for (std::int64_t t = b; t < e; ++t) {
                const Tet q = tetAt(t);
                if (std::uint32_t(q[0]) >= std::uint64_t(nv) ||
                    std::uint32_t(q[1]) >= std::uint64_t(nv) ||
                    std::uint32_t(q[2]) >= std::uint64_t(nv) ||
                    std::uint32_t(q[3]) >= std::uint64_t(nv)) {
                    atomicMin(badTet, t);
                    continue;
                }
                const Tet s = sortedTet(q);
                const std::int64_t p0 = s[0] >> shift, p1 = s[1] >> shift;
                ++row[p0];
                if (p1 != p0) ++row[p1];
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
    const std::uint64_t listed = partStart[std::size_t(np)];
    std::unique_ptr<std::uint32_t[]> ids(new std::uint32_t[std::size_t(listed)]);
    adviseHugePages(ids.get(), std::size_t(listed) * sizeof(std::uint32_t));
    parallelForBlocks(
        nt, blockTets,
        [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
            std::uint32_t* cursor = counts.get() + blk * np;
            for (std::int64_t t = b; t < e; ++t) {
                const Tet s = sortedTet(tetAt(t));
                const std::int64_t p0 = s[0] >> shift, p1 = s[1] >> shift;
                ids[cursor[p0]++] = std::uint32_t(t);
                if (p1 != p0) ids[cursor[p1]++] = std::uint32_t(t);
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
            std::vector<std::uint32_t> rel, start, slots, mate;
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
                if (c1 == c0) continue;
                entries.resize(std::size_t(c1 - c0) * 4);
                rel.resize(entries.size());
                start.assign(std::size_t(nvp) + 1, 0);
                std::size_t n = 0;
                for (std::uint64_t i = c0; i < c1; ++i) {
                    const std::uint32_t t = ids[i];
                    const Tet q = tetAt(std::int64_t(t));
                    const Tet s = sortedTet(q);
                    for (int k = 0; k < 4; ++k) {
                        const Index low = lowOf(q, s, k);
                        if ((low >> shift) != p) continue;
                        const Triangle f = sortedFace(q, s, k);
                        const auto r = std::uint32_t(f[0] - base);
                        rel[n] = r;
                        ++start[r + 1];
                        entries[n++] = {std::uint64_t(std::uint32_t(f[1])) << 32 |
                                            std::uint32_t(f[2]),
                                        t * 4u + std::uint32_t(k), q[std::size_t(k)]};
                    }
                }
                // Pair the half-faces through a small hash table of faces (in L2): no sort.
                // A face of three or more tets (an error, to be reported from the lowest
                // one) takes the sorted path below.
                int bits = 4;
                while ((std::size_t(1) << bits) < 2 * n) ++bits;
                const std::size_t mask = (std::size_t(1) << bits) - 1;
                slots.assign(mask + 1, kEmpty);
                mate.assign(n, kEmpty);
                bool overShared = false;
                for (std::size_t i = 0; i < n && !overShared; ++i) {
                    const std::uint64_t key = entries[i].key;
                    std::size_t h = std::size_t(
                        ((key ^ (std::uint64_t(rel[i]) * 0xff51afd7ed558ccdULL)) *
                         0x9e3779b97f4a7c15ULL) >>
                        (64 - bits));
                    for (;; h = (h + 1) & mask) {
                        const std::uint32_t o = slots[h];
                        if (o == kEmpty) {
                            slots[h] = std::uint32_t(i);
                            break;
                        }
                        if (entries[o].key == key && rel[o] == rel[i]) {
                            if (mate[o] != kEmpty) overShared = true;
                            mate[o] = std::uint32_t(i);
                            mate[i] = o;
                            break;
                        }
                    }
                }
                if (!overShared) {
                    for (std::size_t i = 0; i < n; ++i) {
                        const std::uint32_t o = mate[i];
                        if (o == kEmpty) {
                            if (across) across[entries[i].code] = kBoundary;
                            ++nbf;
                            ++nf;
                        } else if (o > i) {
                            const Entry& x = entries[i];
                            const Entry& y = entries[o];
                            if (across) {
                                across[x.code] = y.code;
                                across[y.code] = x.code;
                            }
                            const std::int64_t a = x.code >> 2, b = y.code >> 2;
                            if (findDuplicates && a != b && x.opposite == y.opposite)
                                dup = std::min(dup, std::min(a, b) << 32 | std::max(a, b));
                            ++nf;
                        }
                    }
                    continue;
                }
                sorted.resize(n);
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
