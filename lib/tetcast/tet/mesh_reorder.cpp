// Morton order in parallel: a key per tet, a stable radix sort on it, the vertices' first use
// found block by block, then every array scattered into its new order.
#include <tetcast/tet/mesh_reorder.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include <tetcast/core/error.h>
#include <tetcast/core/detail/huge_pages.h>
#include <tetcast/core/parallel.h>
#include <tetcast/tet/detail/morton_order.h>

namespace tetcast {

namespace {

constexpr std::int64_t kBlock = 1 << 14;
constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();

void atomicMin(std::atomic<std::int64_t>& slot, std::int64_t value) {
    std::int64_t cur = slot.load(std::memory_order_relaxed);
    while (value < cur && !slot.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
    }
}

// A fresh array of `size` elements (on huge pages) that replaces `dst` once put(out, i) has
// run for every i in [0, n), in parallel.
template <typename T, typename Put>
void refill(std::vector<T>& dst, std::size_t size, std::size_t n, const Put& put, int threads) {
    std::vector<T> out;
    detail::allocateHuge(out, size, threads);
    parallelFor(
        0, std::int64_t(n), kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i) put(out, std::size_t(i));
        },
        threads);
    dst = std::move(out);
}

// out[newOf(t)] = map(rows[t]) for every old position t, into a fresh array that replaces
// `rows`: the reads go in order (and a row's neighbours, which map() may look up, are near it
// in the old order too), the one random access per row is the write.
template <typename Row, typename NewOf, typename Map>
void scatter(std::vector<Row>& rows, const NewOf& newOf, const Map& map, int threads) {
    refill(
        rows, rows.size(), rows.size(),
        [&](std::vector<Row>& out, std::size_t t) { out[std::size_t(newOf(t))] = map(rows[t]); },
        threads);
}

// A field's tuples (its `components` values per row) into a fresh array: for each t in order,
// new tuple dstOf(t) = old tuple srcOf(t).
template <typename DstOf, typename SrcOf>
void moveTuples(ScalarField& f, const DstOf& dstOf, const SrcOf& srcOf, int threads) {
    const std::size_t c = std::size_t(f.components);
    refill(
        f.values, f.values.size(), f.tuples(),
        [&](std::vector<double>& out, std::size_t t) {
            for (std::size_t k = 0; k < c; ++k)
                out[std::size_t(dstOf(t)) * c + k] = f.values[std::size_t(srcOf(t)) * c + k];
        },
        threads);
}

// A field's tuples moved as scatter moves rows.
template <typename NewOf>
void scatterField(ScalarField& f, const NewOf& newOf, int threads) {
    if (f.components == 1)
        return scatter(
            f.values, newOf, [](double x) { return x; }, threads);
    moveTuples(
        f, newOf, [](std::size_t t) { return t; }, threads);
}

// out[i] = row(srcOf(i)) for every new position i, into a fresh array that replaces `rows`:
// the writes go in order, the one random access per row is the read.
template <typename Row, typename SrcOf, typename RowAt>
void gather(std::vector<Row>& rows, const SrcOf& srcOf, const RowAt& row, int threads) {
    refill(
        rows, rows.size(), rows.size(),
        [&](std::vector<Row>& out, std::size_t i) { out[i] = row(srcOf(i)); }, threads);
}

// A field's tuples moved as gather moves rows.
template <typename SrcOf>
void gatherField(ScalarField& f, const SrcOf& srcOf, int threads) {
    moveTuples(
        f, [](std::size_t i) { return i; }, srcOf, threads);
}

// Every tet's vertex ids v replaced by newId[v].
void renumberVertices(std::vector<Tet>& tets, const std::vector<Index>& newId, int threads) {
    parallelFor(
        0, std::int64_t(tets.size()), kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i)
                for (Index& v : tets[std::size_t(i)]) v = newId[std::size_t(v)];
        },
        threads);
}

}  // namespace

namespace detail {

// LSD radix, three passes of 11 bits, per-block counts over fixed blocks.
void sortByHigh32(std::vector<std::uint64_t>& a, int threads) {
    const std::int64_t n = std::int64_t(a.size());
    if (n < (std::int64_t(1) << 16)) {
        std::sort(a.begin(), a.end());
        return;
    }
    constexpr int kBits = 11;
    constexpr std::int64_t kRadix = std::int64_t(1) << kBits;
    const std::int64_t blockSize = std::max<std::int64_t>(std::int64_t(1) << 16, n / 64);
    const std::int64_t nb = blockCount(n, blockSize);
    std::vector<std::uint64_t> tmp;
    detail::allocateHuge(tmp, std::size_t(n), threads);
    std::vector<std::uint64_t> counts(std::size_t(nb * kRadix));
    for (int pass = 0; pass < 3; ++pass) {
        const int shift = 32 + kBits * pass;
        const std::uint64_t* src = a.data();
        std::uint64_t* dst = tmp.data();
        parallelForBlocks(
            n, blockSize,
            [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
                std::uint64_t* c = counts.data() + blk * kRadix;
                std::fill(c, c + kRadix, 0);
                for (std::int64_t i = b; i < e; ++i) ++c[(src[i] >> shift) & (kRadix - 1)];
            },
            threads);
        // Digit-major, then block: each block's counts become its cursors.
        std::uint64_t sum = 0;
        for (std::int64_t d = 0; d < kRadix; ++d)
            for (std::int64_t blk = 0; blk < nb; ++blk) {
                std::uint64_t& c = counts[std::size_t(blk * kRadix + d)];
                const std::uint64_t k = c;
                c = sum;
                sum += k;
            }
        parallelForBlocks(
            n, blockSize,
            [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
                std::uint64_t* c = counts.data() + blk * kRadix;
                for (std::int64_t i = b; i < e; ++i)
                    dst[c[(src[i] >> shift) & (kRadix - 1)]++] = src[i];
            },
            threads);
        a.swap(tmp);
    }
}

std::vector<Index> numberByFirstUse(const std::vector<Tet>& tets, std::size_t nv, int threads) {
    const std::int64_t nt = std::int64_t(tets.size());
    // Vertices in order of first use, block by block of new positions: the first block that
    // uses each vertex, then each block numbers the vertices it uses first, in its order.
    const std::int64_t nBlocks = blockCount(nt, kBlock);
    constexpr std::uint32_t kUnused = 0xffffffffu;
    std::unique_ptr<std::atomic<std::uint32_t>[]> firstBlock(new std::atomic<std::uint32_t>[nv]);
    std::vector<Index> newId(nv, kNoIndex);
    parallelFor(
        0, std::int64_t(nv), kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t v = b; v < e; ++v)
                firstBlock[std::size_t(v)].store(kUnused, std::memory_order_relaxed);
        },
        threads);
    parallelForBlocks(
        nt, kBlock,
        [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i)
                for (Index v : tets[std::size_t(i)]) {
                    std::atomic<std::uint32_t>& slot = firstBlock[std::size_t(v)];
                    std::uint32_t cur = slot.load(std::memory_order_relaxed);
                    while (std::uint32_t(blk) < cur &&
                           !slot.compare_exchange_weak(cur, std::uint32_t(blk),
                                                       std::memory_order_relaxed)) {
                    }
                }
        },
        threads);
    std::vector<Index> blockBase(std::size_t(nBlocks) + 1, 0);
    parallelForBlocks(
        nt, kBlock,
        [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
            Index local = 0;
            for (std::int64_t i = b; i < e; ++i)
                for (Index v : tets[std::size_t(i)])
                    if (firstBlock[std::size_t(v)].load(std::memory_order_relaxed) ==
                            std::uint32_t(blk) &&
                        newId[std::size_t(v)] == kNoIndex)
                        newId[std::size_t(v)] = local++;
            blockBase[std::size_t(blk) + 1] = local;
        },
        threads);
    for (std::size_t b = 0; b < std::size_t(nBlocks); ++b) blockBase[b + 1] += blockBase[b];
    parallelFor(
        0, std::int64_t(nv), kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t v = b; v < e; ++v) {
                const std::uint32_t fb = firstBlock[std::size_t(v)].load(std::memory_order_relaxed);
                if (fb != kUnused) newId[std::size_t(v)] += blockBase[fb];
            }
        },
        threads);
    {
        Index next = blockBase[std::size_t(nBlocks)];
        for (std::size_t v = 0; v < nv; ++v)
            if (firstBlock[v].load(std::memory_order_relaxed) == kUnused) newId[v] = next++;
    }
    return newId;
}

void gatherTets(TetMesh& mesh, const std::vector<std::uint32_t>& oldOf,
                const std::uint64_t* swapped, int threads) {
    // Reads random, writes in order.
    gather(
        mesh.tets, [&](std::size_t i) { return std::size_t(oldOf[i]); },
        [&](std::size_t t) {
            Tet q = mesh.tets[t];
            if (swapped && (swapped[t >> 6] >> (t & 63) & 1u)) std::swap(q[2], q[3]);
            return q;
        },
        threads);
}

std::vector<Index> orderVertices(TetMesh& mesh, const std::vector<std::uint32_t>& oldOf,
                                 int threads) {
    const std::vector<Index> newId = numberByFirstUse(mesh.tets, mesh.points.size(), threads);
    renumberVertices(mesh.tets, newId, threads);
    auto old = [&](std::size_t i) { return std::size_t(oldOf[i]); };
    for (auto& f : mesh.fields)
        if (f.association == FieldAssociation::Cell) gatherField(f, old, threads);
    auto newVertex = [&](std::size_t v) { return std::size_t(newId[v]); };
    scatter(
        mesh.points, newVertex, [](const Vec3d& p) { return p; }, threads);
    for (auto& f : mesh.fields)
        if (f.association == FieldAssociation::Point) scatterField(f, newVertex, threads);
    return newId;
}

void undoMortonOrder(TetMesh& mesh, const std::vector<std::uint32_t>& oldOf,
                     const std::uint64_t* swapped, const std::vector<Index>& newVertex,
                     int threads) {
    const std::size_t nv = mesh.points.size();
    auto newOfVertex = [&](std::size_t v) { return std::size_t(newVertex[v]); };
    gather(
        mesh.points, newOfVertex, [&](std::size_t i) { return mesh.points[i]; }, threads);
    for (auto& f : mesh.fields)
        if (f.association == FieldAssociation::Point) gatherField(f, newOfVertex, threads);
    std::vector<Index> oldVertex(nv);
    for (std::size_t v = 0; v < nv; ++v) oldVertex[std::size_t(newVertex[v])] = Index(v);
    auto old = [&](std::size_t i) { return std::size_t(oldOf[i]); };
    scatter(
        mesh.tets, old,
        [&](const Tet& q) {
            Tet r;
            for (std::size_t k = 0; k < 4; ++k) r[k] = oldVertex[std::size_t(q[k])];
            return r;
        },
        threads);
    if (swapped)
        for (std::size_t t = 0; t < mesh.tets.size(); ++t)
            if (swapped[t >> 6] >> (t & 63) & 1u) std::swap(mesh.tets[t][2], mesh.tets[t][3]);
    for (auto& f : mesh.fields)
        if (f.association == FieldAssociation::Cell) scatterField(f, old, threads);
}

}  // namespace detail

void mortonOrder(TetMesh& mesh, TetAdjacency* adjacency, int threads) {
    const std::size_t nt = mesh.tets.size(), nv = mesh.points.size();
    if (std::int64_t(nt) > TetAdjacency::kMaxTets)
        fail<ValueError>("morton order: ", nt, " tets, more than ", TetAdjacency::kMaxTets);
    {
        std::atomic<std::int64_t> bad{kNone};
        parallelFor(
            0, std::int64_t(nt), kBlock,
            [&](std::int64_t b, std::int64_t e) {
                for (std::int64_t t = b; t < e; ++t)
                    for (Index v : mesh.tets[std::size_t(t)])
                        if (v < 0 || std::size_t(v) >= nv) {
                            atomicMin(bad, t);
                            return;
                        }
            },
            threads);
        if (const std::int64_t t = bad.load(); t != kNone)
            for (Index v : mesh.tets[std::size_t(t)])
                if (v < 0 || std::size_t(v) >= nv)
                    fail<ValueError>("morton order: tet ", t, " has vertex ", v,
                                     " out of range [0, ", nv, ")");
    }
    // Check the fields first so a bad one leaves the mesh untouched.
    for (const auto& f : mesh.fields) {
        const std::size_t expected =
            (f.association == FieldAssociation::Point ? nv : nt) * std::size_t(f.components);
        if (f.components < 1 || f.values.size() != expected)
            fail<ValueError>("morton order: field '", f.name, "' has ", f.values.size(),
                             " values, expected ", expected);
    }
    if (adjacency && adjacency->across.size() != nt)
        fail<ValueError>("morton order: the adjacency has ", adjacency->across.size(),
                         " tets, the mesh ", nt);
    // One 64-bit word per tet: first the sort key (the centroid's Morton code on a 2^21 lattice
    // over the finite bounds, its top 32 bits, then the old id: ties keep the old order);
    // sorted, the low bits are the old id at each new position.
    Bounds3d box;
    for (const auto& p : mesh.points)
        if (isFinite(p)) box.extend(p);
    const detail::MortonFrame frame = detail::MortonFrame::of(box);
    // The new id of each old tet (4 bytes a tet), allocated before the words and the sort's
    // buffer so that those two lie side by side and leave one hole, which the first scatter's
    // new array then takes (fresh pages cost a fault and a clear each).
    std::vector<std::uint32_t> newIdOf;
    detail::allocateHuge(newIdOf, nt, threads);
    std::vector<std::uint64_t> word;
    detail::allocateHuge(word, nt, threads);
    parallelFor(
        0, std::int64_t(nt), 1 << 15,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t) {
                const Tet& q = mesh.tets[std::size_t(t)];
                word[std::size_t(t)] = detail::mortonWord(
                    mesh.points[std::size_t(q[0])], mesh.points[std::size_t(q[1])],
                    mesh.points[std::size_t(q[2])], mesh.points[std::size_t(q[3])], frame,
                    std::uint64_t(t));
            }
        },
        threads);
    detail::sortByHigh32(word, threads);
    // The sorted words go before the scatters, so they hold no more than one array beside the
    // mesh and the adjacency.
    parallelFor(
        0, std::int64_t(nt), kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i)
                newIdOf[std::size_t(word[std::size_t(i)] & detail::kMortonId)] = std::uint32_t(i);
        },
        threads);
    std::vector<std::uint64_t>().swap(word);
    auto newOf = [&](std::size_t old) { return newIdOf[old]; };

    // The adjacency first: the tets' new array then takes the old adjacency's place in the heap
    // (the same size), and the old tets' place is left for the vertex arrays and the rest, so
    // the reorder needs no fresh pages beyond its 4-byte map.
    if (adjacency)
        scatter(
            adjacency->across, newOf,
            [&](const std::array<std::uint32_t, 4>& row) {
                std::array<std::uint32_t, 4> out;
                for (int k = 0; k < 4; ++k) {
                    const std::uint32_t h = row[std::size_t(k)];
                    out[std::size_t(k)] = h == TetAdjacency::kBoundary
                                              ? h
                                              : newOf(std::size_t(h >> 2)) * 4u + (h & 3u);
                }
                return out;
            },
            threads);
    // The tets into their new order (still with the old vertex ids), so the passes below read
    // them in order.
    scatter(
        mesh.tets, newOf, [](const Tet& t) { return t; }, threads);

    const std::vector<Index> newId = detail::numberByFirstUse(mesh.tets, nv, threads);
    // Every array into its new order, one at a time.
    renumberVertices(mesh.tets, newId, threads);
    for (auto& f : mesh.fields)
        if (f.association == FieldAssociation::Cell) scatterField(f, newOf, threads);
    std::vector<std::uint32_t>().swap(newIdOf);
    auto newVertex = [&](std::size_t v) { return std::size_t(newId[v]); };
    scatter(
        mesh.points, newVertex, [](const Vec3d& p) { return p; }, threads);
    for (auto& f : mesh.fields)
        if (f.association == FieldAssociation::Point) scatterField(f, newVertex, threads);
}

void mortonOrder(TetMesh& mesh) {
    mortonOrder(mesh, nullptr);
}

}  // namespace tetcast
