#include <tetcast/tet/validation.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>

namespace tetcast {

namespace {

constexpr std::int64_t kBlock = 1 << 14;
constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();
constexpr std::size_t kMaxListed = 16;

void atomicMin(std::atomic<std::int64_t>& slot, std::int64_t value) {
    std::int64_t cur = slot.load(std::memory_order_relaxed);
    while (value < cur && !slot.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
    }
}

// The lowest i in [0, n) with bad(i), or kNone; the same for any thread count.
template <typename Pred>
std::int64_t firstWhere(std::int64_t n, int threads, const Pred& bad) {
    std::atomic<std::int64_t> first{kNone};
    parallelFor(
        0, n, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            if (b > first.load(std::memory_order_relaxed)) return;
            for (std::int64_t i = b; i < e; ++i)
                if (bad(i)) {
                    atomicMin(first, i);
                    return;
                }
        },
        threads);
    return first.load();
}

// Number of i in [0, n) with pred(i).
template <typename Pred>
std::size_t countWhere(std::int64_t n, int threads, const Pred& pred) {
    std::atomic<std::int64_t> count{0};
    parallelFor(
        0, n, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            std::int64_t c = 0;
            for (std::int64_t i = b; i < e; ++i) c += pred(i) ? 1 : 0;
            count.fetch_add(c, std::memory_order_relaxed);
        },
        threads);
    return std::size_t(count.load());
}

std::string tetText(const Tet& t) {
    std::ostringstream os;
    os << '(' << t[0] << ", " << t[1] << ", " << t[2] << ", " << t[3] << ')';
    return os.str();
}

std::string pointText(const Vec3d& p) {
    std::ostringstream os;
    os << '(' << p.x << ", " << p.y << ", " << p.z << ')';
    return os.str();
}

const char* associationText(FieldAssociation a) {
    return a == FieldAssociation::Point ? "vertex" : "tet";
}

// Two tets with the same vertex set, as (lower id, higher id) of the lowest such pair, or
// {kNone, kNone}. Tets are bucketed by their lowest vertex and each bucket sorted.
std::pair<std::int64_t, std::int64_t> firstDuplicate(const TetMesh& mesh, int threads) {
    struct Key {
        std::array<Index, 3> rest;
        Index tet;
        bool operator<(const Key& o) const { return rest != o.rest ? rest < o.rest : tet < o.tet; }
    };
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    const std::int64_t nv = std::int64_t(mesh.points.size());
    auto sorted = [&](std::int64_t t) {
        Tet s = mesh.tets[std::size_t(t)];
        std::sort(s.begin(), s.end());
        return s;
    };
    std::vector<std::atomic<std::int64_t>> cursor(std::size_t(nv) + 1);
    for (auto& c : cursor) c.store(0, std::memory_order_relaxed);
    parallelFor(
        0, nt, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t)
                cursor[std::size_t(sorted(t)[0])].fetch_add(1, std::memory_order_relaxed);
        },
        threads);
    std::vector<std::int64_t> start(std::size_t(nv) + 1);
    std::int64_t sum = 0;
    for (std::size_t v = 0; v < start.size(); ++v) {
        start[v] = sum;
        sum += cursor[v].load(std::memory_order_relaxed);
        cursor[v].store(start[v], std::memory_order_relaxed);
    }
    std::vector<Key> keys(static_cast<std::size_t>(nt));
    parallelFor(
        0, nt, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t) {
                const Tet s = sorted(t);
                const auto pos = cursor[std::size_t(s[0])].fetch_add(1, std::memory_order_relaxed);
                keys[std::size_t(pos)] = {{s[1], s[2], s[3]}, Index(t)};
            }
        },
        threads);
    // Per bucket, the lowest duplicate pair; then the lowest over all buckets.
    std::atomic<std::int64_t> best{kNone};
    parallelFor(
        0, nv, 1024,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t v = b; v < e; ++v) {
                Key* first = keys.data() + start[std::size_t(v)];
                Key* last = keys.data() + start[std::size_t(v) + 1];
                std::sort(first, last);
                for (Key* k = first; k + 1 < last; ++k)
                    if (k[0].rest == k[1].rest) atomicMin(best, std::int64_t(k[0].tet));
            }
        },
        threads);
    const std::int64_t a = best.load();
    if (a == kNone) return {kNone, kNone};
    // Lowest partner of tet a: a second look at its bucket, serially.
    const Tet sa = sorted(a);
    std::int64_t other = kNone;
    for (std::int64_t i = start[std::size_t(sa[0])]; i < start[std::size_t(sa[0]) + 1]; ++i) {
        const Key& k = keys[std::size_t(i)];
        if (k.tet != a && k.rest == std::array<Index, 3>{sa[1], sa[2], sa[3]})
            other = std::min<std::int64_t>(other, k.tet);
    }
    return {std::min(a, other), std::max(a, other)};
}

}  // namespace

ValidationReport validateMesh(TetMesh& mesh, const ValidationOptions& options, Topology* topology,
                              TetAdjacency* adjacency) {
    const std::string name = options.name.empty() ? std::string("mesh") : options.name;
    const int threads = options.threads;
    const std::int64_t nv = std::int64_t(mesh.points.size());
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    if (nv > kMaxElements || nt > kMaxElements)
        fail<ValueError>(name, ": ", nt, " tets and ", nv,
                         " vertices: more than a 32-bit index can address");
    ValidationReport report;

    // Fields: value counts, then finiteness.
    for (const auto& f : mesh.fields) {
        const std::size_t expected =
            f.association == FieldAssociation::Point ? mesh.points.size() : mesh.tets.size();
        if (f.values.size() != expected)
            fail<ValueError>(name, ": field '", f.name, "' has ", f.values.size(),
                             " values, expected ", expected, " (one per ",
                             associationText(f.association), ")");
    }

    // Non-finite coordinates.
    const std::int64_t badPoint = firstWhere(
        nv, threads, [&](std::int64_t i) { return !isFinite(mesh.points[std::size_t(i)]); });
    if (badPoint != kNone) {
        if (!options.allowNonFinite)
            fail<ValueError>(name, ": vertex ", badPoint, " has a non-finite coordinate ",
                             pointText(mesh.points[std::size_t(badPoint)]));
        report.nonFinitePoints = countWhere(
            nv, threads, [&](std::int64_t i) { return !isFinite(mesh.points[std::size_t(i)]); });
    }

    // Non-finite field values.
    for (const auto& f : mesh.fields) {
        const auto n = std::int64_t(f.values.size());
        auto bad = [&](std::int64_t i) { return !std::isfinite(f.values[std::size_t(i)]); };
        const std::int64_t first = firstWhere(n, threads, bad);
        if (first == kNone) continue;
        if (!options.allowNonFinite)
            fail<ValueError>(name, ": field '", f.name, "' has a non-finite value (",
                             f.values[std::size_t(first)], ") at ", associationText(f.association),
                             " ", first);
        report.nonFiniteValues += countWhere(n, threads, bad);
    }

    // Vertex ids: in range and distinct within each tet.
    auto badTet = [&](std::int64_t t) {
        const Tet& q = mesh.tets[std::size_t(t)];
        for (int i = 0; i < 4; ++i) {
            if (q[std::size_t(i)] < 0 || q[std::size_t(i)] >= nv) return true;
            for (int j = 0; j < i; ++j)
                if (q[std::size_t(i)] == q[std::size_t(j)]) return true;
        }
        return false;
    };
    if (const std::int64_t t = firstWhere(nt, threads, badTet); t != kNone) {
        const Tet& q = mesh.tets[std::size_t(t)];
        for (Index v : q)
            if (v < 0 || v >= nv)
                fail<ValueError>(name, ": tet ", t, " has vertex ", v, " out of range [0, ", nv,
                                 ")");
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < i; ++j)
                if (q[std::size_t(i)] == q[std::size_t(j)])
                    fail<ValueError>(name, ": tet ", t, " repeats vertex ", q[std::size_t(i)], " ",
                                     tetText(q));
    }

    // Duplicate tets (same vertex set, any order).
    if (const auto [a, b] = firstDuplicate(mesh, threads); a != kNone)
        fail<ValueError>(name, ": tets ", a, " and ", b, " have the same vertices ",
                         tetText(mesh.tets[std::size_t(a)]), " and ",
                         tetText(mesh.tets[std::size_t(b)]));

    // Orientation by the exact predicate, in fixed blocks so the zero-volume list is ordered.
    std::vector<std::uint8_t> finitePoint;
    if (report.nonFinitePoints > 0) {
        finitePoint.resize(std::size_t(nv));
        for (std::int64_t i = 0; i < nv; ++i)
            finitePoint[std::size_t(i)] = isFinite(mesh.points[std::size_t(i)]);
    }
    struct BlockResult {
        std::size_t inverted = 0, zero = 0;
        std::int64_t firstInverted = kNone;
        std::vector<Index> zeroTets;
    };
    const std::int64_t nBlocks = (nt + kBlock - 1) / kBlock;
    std::vector<BlockResult> blocks(static_cast<std::size_t>(nBlocks));
    parallelFor(
        0, nBlocks, 1,
        [&](std::int64_t bb, std::int64_t be) {
            for (std::int64_t blk = bb; blk < be; ++blk) {
                BlockResult& r = blocks[std::size_t(blk)];
                for (std::int64_t t = blk * kBlock, te = std::min(nt, t + kBlock); t < te; ++t) {
                    Tet& q = mesh.tets[std::size_t(t)];
                    if (!finitePoint.empty() &&
                        !(finitePoint[std::size_t(q[0])] && finitePoint[std::size_t(q[1])] &&
                          finitePoint[std::size_t(q[2])] && finitePoint[std::size_t(q[3])]))
                        continue;
                    const int s = orient3dSign(
                        mesh.points[std::size_t(q[0])], mesh.points[std::size_t(q[1])],
                        mesh.points[std::size_t(q[2])], mesh.points[std::size_t(q[3])]);
                    if (s < 0) {
                        if (r.firstInverted == kNone) r.firstInverted = t;
                        if (options.fixOrientation) std::swap(q[2], q[3]);
                        ++r.inverted;
                    } else if (s == 0) {
                        ++r.zero;
                        if (r.zeroTets.size() < kMaxListed) r.zeroTets.push_back(Index(t));
                    }
                }
            }
        },
        threads);
    for (const auto& r : blocks) {
        if (!options.fixOrientation && r.firstInverted != kNone)
            fail<ValueError>(name, ": tet ", r.firstInverted, " ",
                             tetText(mesh.tets[std::size_t(r.firstInverted)]),
                             " is inverted (negative volume)");
        report.invertedFixed += r.inverted;
        report.zeroVolume += r.zero;
        for (Index t : r.zeroTets)
            if (report.zeroVolumeTets.size() < kMaxListed) report.zeroVolumeTets.push_back(t);
    }

    // Faces shared by more than two tets come out of the topology build.
    if (topology || adjacency || options.checkFaces) {
        try {
            if (topology) *topology = buildTopology(mesh, threads);
            if (adjacency || !topology) {
                TetAdjacency adj = buildAdjacency(mesh, threads);
                if (adjacency) *adjacency = std::move(adj);
            }
        } catch (const ValueError& e) {
            std::string what = e.what();
            const std::string prefix = "topology: ";
            if (what.compare(0, prefix.size(), prefix) == 0) what = what.substr(prefix.size());
            fail<ValueError>(name, ": ", what);
        }
    }
    return report;
}

}  // namespace tetcast
