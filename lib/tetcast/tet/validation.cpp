#include <tetcast/tet/validation.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

#include <tetcast/core/error.h>
#include <tetcast/core/detail/huge_pages.h>
#include <tetcast/core/parallel.h>

#include <tetcast/tet/detail/face_matching.h>
#include <tetcast/tet/detail/morton_order.h>
#include <tetcast/tet/detail/validate_and_order.h>
#include <tetcast/tet/mesh_reorder.h>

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

// The checks before the tets': sizes, field value counts, non-finite coordinates and values.
ValidationReport checkFieldsAndPoints(const TetMesh& mesh, const ValidationOptions& options,
                                      const std::string& name) {
    const int threads = options.threads;
    const std::int64_t nv = std::int64_t(mesh.points.size());
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    if (nv > kMaxElements || nt > kMaxElements)
        fail<ValueError>(name, ": ", nt, " tets and ", nv,
                         " vertices: more than a 32-bit index can address");
    ValidationReport report;

    // Fields: value counts, then finiteness.
    for (const auto& f : mesh.fields) {
        if (f.components < 1 || f.components > kMaxFieldComponents)
            fail<ValueError>(name, ": field '", f.name, "' has ", f.components,
                             " components (1 to ", kMaxFieldComponents, " allowed)");
        const std::size_t expected =
            (f.association == FieldAssociation::Point ? mesh.points.size() : mesh.tets.size()) *
            std::size_t(f.components);
        if (f.values.size() != expected)
            fail<ValueError>(name, ": field '", f.name, "' has ", f.values.size(),
                             " values, expected ", expected, " (",
                             f.components == 1 ? "one" : std::to_string(f.components), " per ",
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

    return report;
}

struct BlockResult {
    std::size_t inverted = 0, zero = 0;
    std::int64_t firstInverted = kNone, firstBad = kNone;
    std::vector<Index> zeroTets;
};

// What the pass over the tets found, per fixed block.
struct TetChecks {
    std::vector<BlockResult> blocks;
    std::vector<std::uint64_t> swapBits;  // inverted tets (with fixOrientation)
    std::size_t inverted = 0;
};

// One pass over the tets: vertex ids in range and distinct, then the orientation by the
// exact predicate, in fixed blocks so the first offender and the zero-volume list are the
// same for any thread count. An inverted tet is only marked here: the mesh changes once
// every check has passed, so the messages show the file's tets. With `words`, each tet's
// Morton sort word (morton_order.h) of the tet as it will be after the fix, from the points
// the orientation reads anyway. Throws on an id out of range or repeated.
TetChecks checkTets(const TetMesh& mesh, const ValidationOptions& options, const std::string& name,
                    const ValidationReport& report, const detail::MortonFrame* frame,
                    std::uint64_t* words) {
    const int threads = options.threads;
    const std::int64_t nv = std::int64_t(mesh.points.size());
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    std::vector<std::uint8_t> finitePoint;
    if (report.nonFinitePoints > 0) {
        finitePoint.resize(std::size_t(nv));
        for (std::int64_t i = 0; i < nv; ++i)
            finitePoint[std::size_t(i)] = isFinite(mesh.points[std::size_t(i)]);
    }
    static_assert(kBlock % 64 == 0, "a block owns whole words of the swap bits");
    TetChecks out;
    std::vector<BlockResult>& blocks = out.blocks;
    std::vector<std::uint64_t>& swapBits = out.swapBits;
    blocks.resize(std::size_t(blockCount(nt, kBlock)));
    swapBits.assign(std::size_t((nt + 63) / 64), 0);
    std::atomic<bool> anyBad{false};
    parallelForBlocks(
        nt, kBlock,
        [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
            BlockResult& r = blocks[std::size_t(blk)];
            for (std::int64_t t = b; t < e; ++t) {
                const Tet& q = mesh.tets[std::size_t(t)];
                bool bad = false;
                for (int i = 0; i < 4; ++i) {
                    bad |= q[std::size_t(i)] < 0 || q[std::size_t(i)] >= nv;
                    for (int j = 0; j < i; ++j) bad |= q[std::size_t(i)] == q[std::size_t(j)];
                }
                if (bad) {
                    if (r.firstBad == kNone) r.firstBad = t;
                    anyBad.store(true, std::memory_order_relaxed);
                    continue;
                }
                // An error is coming: the orientations no longer matter.
                if (anyBad.load(std::memory_order_relaxed)) continue;
                if (!finitePoint.empty() &&
                    !(finitePoint[std::size_t(q[0])] && finitePoint[std::size_t(q[1])] &&
                      finitePoint[std::size_t(q[2])] && finitePoint[std::size_t(q[3])]))
                    continue;
                const Vec3d& p0 = mesh.points[std::size_t(q[0])];
                const Vec3d& p1 = mesh.points[std::size_t(q[1])];
                const Vec3d& p2 = mesh.points[std::size_t(q[2])];
                const Vec3d& p3 = mesh.points[std::size_t(q[3])];
                const int s = orient3dSign(p0, p1, p2, p3);
                if (words)
                    words[t] = s < 0 && options.fixOrientation
                                   ? detail::mortonWord(p0, p1, p3, p2, *frame, std::uint64_t(t))
                                   : detail::mortonWord(p0, p1, p2, p3, *frame, std::uint64_t(t));
                if (s < 0) {
                    if (r.firstInverted == kNone) r.firstInverted = t;
                    if (options.fixOrientation)
                        swapBits[std::size_t(t >> 6)] |= std::uint64_t(1) << (t & 63);
                    ++r.inverted;
                } else if (s == 0) {
                    ++r.zero;
                    if (r.zeroTets.size() < kMaxListed) r.zeroTets.push_back(Index(t));
                }
            }
        },
        threads);
    for (const auto& r : blocks) {
        if (r.firstBad == kNone) continue;
        const std::int64_t t = r.firstBad;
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
    for (const auto& r : blocks) out.inverted += r.inverted;
    return out;
}

}  // namespace

ValidationReport validateMesh(TetMesh& mesh, const ValidationOptions& options, Topology* topology,
                              TetAdjacency* adjacency) {
    const std::string name = options.name.empty() ? std::string("mesh") : options.name;
    const int threads = options.threads;
    const std::int64_t nv = std::int64_t(mesh.points.size());
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    ValidationReport report = checkFieldsAndPoints(mesh, options, name);
    TetChecks checks = checkTets(mesh, options, name, report, nullptr, nullptr);
    const std::vector<BlockResult>& blocks = checks.blocks;
    std::vector<std::uint64_t>& swapBits = checks.swapBits;
    const std::size_t inverted = checks.inverted;

    // Duplicate tets (they share all four faces) and faces of more than two tets, in one
    // matching of the half-faces, of the tets as they will be after the fix.
    const bool faces = topology || adjacency || options.checkFaces;
    if (nt > TetAdjacency::kMaxTets)
        fail<ValueError>(name, ": ", nt, " tets and ", nv, " vertices: more than ",
                         TetAdjacency::kMaxTets, " tets or a 32-bit vertex index can address");
    const auto faceStart = std::chrono::steady_clock::now();
    TetAdjacency adj;
    if (topology || adjacency) detail::allocateHuge(adj.across, std::size_t(nt), threads);
    detail::FaceMatchOptions match;
    match.swapped = options.fixOrientation && inverted > 0 ? swapBits.data() : nullptr;
    match.findDuplicates = true;
    const detail::FaceMatchResult m = detail::matchFaces(
        mesh, threads, match, adj.across.empty() ? nullptr : adj.across[0].data());
    if (m.duplicateA != kNone)
        fail<ValueError>(name, ": tets ", m.duplicateA, " and ", m.duplicateB,
                         " have the same vertices ", tetText(mesh.tets[std::size_t(m.duplicateA)]),
                         " and ", tetText(mesh.tets[std::size_t(m.duplicateB)]));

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
    if (faces && !m.sharedFace.empty()) fail<ValueError>(name, ": ", m.sharedFace);

    // Every check passed: fix the orientations.
    if (match.swapped)
        parallelFor(
            0, std::int64_t(swapBits.size()), kBlock / 64,
            [&](std::int64_t b, std::int64_t e) {
                for (std::int64_t w = b; w < e; ++w)
                    for (std::uint64_t bits = swapBits[std::size_t(w)]; bits; bits &= bits - 1) {
                        Tet& q = mesh.tets[std::size_t(w * 64 + __builtin_ctzll(bits))];
                        std::swap(q[2], q[3]);
                    }
            },
            threads);
    adj.numFaces = m.numFaces;
    adj.numBoundaryFaces = m.numBoundaryFaces;
    if (options.checkFolds && !adj.across.empty())
        report.folds = findFolds(mesh, adj, threads);  // of the fixed mesh
    if (topology) *topology = buildTopology(mesh, adj, threads);
    if (adjacency) *adjacency = std::move(adj);
    report.faceSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - faceStart).count();
    return report;
}

}  // namespace tetcast

namespace tetcast::detail {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The bounds of the points (all finite), per fixed block, the blocks merged in order.
Bounds3d pointBounds(const std::vector<Vec3d>& points, int threads) {
    const std::int64_t n = std::int64_t(points.size());
    constexpr std::int64_t kPointBlock = kBlock << 2;
    std::vector<Bounds3d> part(std::size_t(blockCount(n, kPointBlock)));
    parallelForBlocks(
        n, kPointBlock,
        [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
            Bounds3d box;
            for (std::int64_t i = b; i < e; ++i) box.extend(points[std::size_t(i)]);
            part[std::size_t(blk)] = box;
        },
        threads);
    Bounds3d box;
    for (const Bounds3d& b : part) box.extend(b);
    return box;
}

}  // namespace

ValidationReport validateAndMortonOrder(TetMesh& mesh, const ValidationOptions& options,
                                        TetAdjacency& adjacency, ValidateAndOrderTimes* times) {
    const int threads = options.threads;
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    auto filePath = [&] {
        ValidationReport r = validateMesh(mesh, options, nullptr, &adjacency);
        auto t0 = std::chrono::steady_clock::now();
        mortonOrder(mesh, &adjacency, threads);
        if (times) {
            times->faces = r.faceSeconds;
            times->order = secondsSince(t0);
        }
        return r;
    };
    if (options.checkFolds || nt == 0 || nt > TetAdjacency::kMaxTets ||
        std::int64_t(mesh.points.size()) > kMaxElements)
        return filePath();
    const std::string name = options.name.empty() ? std::string("mesh") : options.name;
    ValidationReport report = checkFieldsAndPoints(mesh, options, name);
    if (report.nonFinitePoints > 0) return filePath();
    const MortonFrame frame = MortonFrame::of(pointBounds(mesh.points, threads));
    // The heap's order matters here (fresh pages cost a fault and a clear each): the map first,
    // then the words and the sort's buffer side by side, which together leave the hole the
    // tets' new array takes; the old tets' place is then the adjacency's.
    std::vector<std::uint32_t> oldOf;
    allocateHuge(oldOf, std::size_t(nt), threads);
    std::vector<std::uint64_t> words;
    allocateHuge(words, std::size_t(nt), threads);
    TetChecks checks = checkTets(mesh, options, name, report, &frame, words.data());
    // An inverted tet is an error then, reported after any face error: as the file's path.
    if (!options.fixOrientation && checks.inverted > 0) {
        std::vector<std::uint64_t>().swap(words);
        std::vector<std::uint32_t>().swap(oldOf);
        return filePath();
    }

    auto t0 = std::chrono::steady_clock::now();
    sortByHigh32(words, threads);
    parallelFor(
        0, nt, kBlock,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i)
                oldOf[std::size_t(i)] = std::uint32_t(words[std::size_t(i)] & kMortonId);
        },
        threads);
    std::vector<std::uint64_t>().swap(words);
    const std::uint64_t* swapped = checks.inverted > 0 ? checks.swapBits.data() : nullptr;
    gatherTets(mesh, oldOf, swapped, threads);
    TetAdjacency adj;
    allocateHuge(adj.across, std::size_t(nt), threads);
    const std::vector<Index> newVertex = orderVertices(mesh, oldOf, threads);
    const double orderSeconds = secondsSince(t0);

    t0 = std::chrono::steady_clock::now();
    FaceMatchOptions match;
    match.findDuplicates = true;
    const FaceMatchResult m = matchFaces(mesh, threads, match, adj.across[0].data());
    if (m.duplicateA != kNone || !m.sharedFace.empty()) {
        // A face error names the file's tets and vertices: back to the file's order.
        adj = TetAdjacency{};
        undoMortonOrder(mesh, oldOf, swapped, newVertex, threads);
        std::vector<std::uint32_t>().swap(oldOf);
        return filePath();
    }
    std::vector<std::uint32_t>().swap(oldOf);
    adj.numFaces = m.numFaces;
    adj.numBoundaryFaces = m.numBoundaryFaces;
    for (const auto& r : checks.blocks) {
        report.invertedFixed += r.inverted;
        report.zeroVolume += r.zero;
        for (Index t : r.zeroTets)
            if (report.zeroVolumeTets.size() < kMaxListed) report.zeroVolumeTets.push_back(t);
    }
    adjacency = std::move(adj);
    report.faceSeconds = secondsSince(t0);
    if (times) {
        times->faces = report.faceSeconds;
        times->order = orderSeconds;
    }
    return report;
}

}  // namespace tetcast::detail
