// Edge-collapse decimation of a lattice tet mesh: the star tests (boundary flatness, orientation,
// tolerance), the rounds of tet-disjoint collapses and the final compaction.
#include <tetcast/import/edge_collapse.h>

#include <algorithm>
#include <limits>
#include <utility>

#include <tetcast/core/parallel.h>

namespace tetcast::collapse {

Wide orient(const Coord& a, const Coord& b, const Coord& c, const Coord& d) {
    {
        // Mesh edges are short: with every offset below 2^19 the products stay below 2^60,
        // exact in 64 bits (most calls, at a fraction of the wide products' cost).
        const std::int64_t bx = b[0] - a[0], by = b[1] - a[1], bz = b[2] - a[2];
        const std::int64_t cx = c[0] - a[0], cy = c[1] - a[1], cz = c[2] - a[2];
        const std::int64_t dx = d[0] - a[0], dy = d[1] - a[1], dz = d[2] - a[2];
        constexpr std::int64_t kSmall = std::int64_t(1) << 19;
        auto small = [](std::int64_t v) { return v > -kSmall && v < kSmall; };
        if (small(bx) && small(by) && small(bz) && small(cx) && small(cy) && small(cz) &&
            small(dx) && small(dy) && small(dz))
            return bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx);
    }
    const Wide bx = b[0] - a[0], by = b[1] - a[1], bz = b[2] - a[2];
    const Wide cx = c[0] - a[0], cy = c[1] - a[1], cz = c[2] - a[2];
    const Wide dx = d[0] - a[0], dy = d[1] - a[1], dz = d[2] - a[2];
    return bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx);
}

namespace {

constexpr std::uint32_t kDead = std::numeric_limits<std::uint32_t>::max();

Coord minus(const Coord& a, const Coord& b) {
    return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}

constexpr int kMaxTargets = 32;   // In practice: every neighbour.
constexpr int kCachedCosts = 16;  // The cheapest targets' costs kept for a replan (memory).

/// What a vertex may collapse onto: its targets, cheapest first (valid while its star stays).
struct Plan {
    std::array<std::uint32_t, kMaxTargets> targets;
    /// The first targets' costs: a replan (the star changed) reuses those it finds here.
    std::array<double, kCachedCosts> costs;
    std::uint8_t count = 0;
    double priority = std::numeric_limits<double>::infinity();
};

struct Collapser {
    LatticeTets& m;
    const TetTest& tetOk;
    const CollapseCost& cost;
    const Options& o;
    /// The live tets round each vertex, ascending: star[first[v], first[v] + count[v]), room for
    /// room[v]. Updated in place by each collapse (a vertex that outgrows its room moves to the
    /// end of the pool).
    std::vector<std::uint32_t> first, count, room, star;

    const std::uint32_t* starBegin(std::uint32_t v) const { return star.data() + first[v]; }
    const std::uint32_t* starEnd(std::uint32_t v) const {
        return star.data() + first[v] + count[v];
    }

    void buildStars() {
        const std::size_t n = m.points.size();
        count.assign(n, 0);
        for (const auto& t : m.tets)
            for (std::uint32_t v : t) ++count[v];
        first.resize(n);
        std::uint32_t at = 0;
        for (std::size_t v = 0; v < n; ++v) {
            first[v] = at;
            at += count[v];
        }
        room = count;
        star.resize(at);
        std::vector<std::uint32_t> fill(first);
        for (std::size_t t = 0; t < m.tets.size(); ++t)
            for (std::uint32_t v : m.tets[t]) star[fill[v]++] = std::uint32_t(t);
    }

    /// Drops dead tet t from v's star (order kept).
    void dropFromStar(std::uint32_t v, std::uint32_t t) {
        std::uint32_t* b = star.data() + first[v];
        std::uint32_t* e = b + count[v];
        std::uint32_t* it = std::lower_bound(b, e, t);
        std::copy(it + 1, e, it);
        --count[v];
    }

    /// Merges the ascending tets `moved` into v's star.
    void mergeIntoStar(std::uint32_t v, const std::vector<std::uint32_t>& moved) {
        thread_local std::vector<std::uint32_t> merged;
        merged.resize(count[v] + moved.size());
        std::merge(starBegin(v), starEnd(v), moved.begin(), moved.end(), merged.begin());
        if (merged.size() > room[v]) {
            room[v] = std::uint32_t(merged.size() + merged.size() / 2);
            first[v] = std::uint32_t(star.size());
            star.resize(star.size() + room[v]);
        }
        std::copy(merged.begin(), merged.end(), star.begin() + first[v]);
        count[v] = std::uint32_t(merged.size());
    }

    /// How a vertex may move: anywhere (interior), within the plane of its boundary faces
    /// (coplanar, the mesh on one side) or not at all. The covered region never changes, so
    /// neither does this (the region's boundary near the vertex is what decides it).
    struct Kind {
        enum : std::uint8_t { kInterior, kFlat, kFixed } kind = kFixed;
        Coord normal{0, 0, 0};
    };
    std::vector<Kind> kinds;

    Kind classify(std::uint32_t a) const {
        Kind k;
        const Coord& pa = m.points[a];
        struct Face {
            std::uint64_t xy;  ///< The edge's ends, smaller first (one key: a cheaper sort).
            std::uint32_t opposite;
            std::uint32_t x() const { return std::uint32_t(xy >> 32); }
            std::uint32_t y() const { return std::uint32_t(xy); }
        };
        thread_local std::vector<Face> faces;
        faces.clear();
        for (const std::uint32_t* q = starBegin(a); q != starEnd(a); ++q) {
            const auto& t = m.tets[*q];
            std::uint32_t o3[3];
            int n = 0;
            for (std::uint32_t v : t)
                if (v != a) o3[n++] = v;
            for (int i = 0; i < 3; ++i) {
                const std::uint32_t x = o3[(i + 1) % 3], y = o3[(i + 2) % 3];
                faces.push_back({(std::uint64_t(std::min(x, y)) << 32) | std::max(x, y), o3[i]});
            }
        }
        std::sort(faces.begin(), faces.end(),
                  [](const Face& l, const Face& r) { return l.xy < r.xy; });
        bool boundary = false;
        Coord& normal = k.normal;
        int side = 0;
        auto dot = [&](const Coord& v) {
            return Wide(normal[0]) * v[0] + Wide(normal[1]) * v[1] + Wide(normal[2]) * v[2];
        };
        for (std::size_t i = 0; i < faces.size();) {
            std::size_t j = i + 1;
            while (j < faces.size() && faces[j].xy == faces[i].xy) ++j;
            if (j - i > 2) return k;  // Not a manifold star: leave it.
            if (j - i == 1) {
                const Coord ex = minus(m.points[faces[i].x()], pa);
                const Coord ey = minus(m.points[faces[i].y()], pa);
                const Coord eo = minus(m.points[faces[i].opposite], pa);
                if (!boundary) {
                    boundary = true;
                    normal = {ex[1] * ey[2] - ex[2] * ey[1], ex[2] * ey[0] - ex[0] * ey[2],
                              ex[0] * ey[1] - ex[1] * ey[0]};
                    // Lattice directions: reduce so that the products below stay small.
                    std::int64_t g = 0;
                    for (std::int64_t c : normal) {
                        std::int64_t u = c < 0 ? -c : c, w = g;
                        while (u != 0) {
                            const std::int64_t r = w % u;
                            w = u;
                            u = r;
                        }
                        g = w;
                    }
                    if (g > 1)
                        for (auto& c : normal) c /= g;
                }
                const Wide so = dot(eo);
                const int sd = so > 0 ? 1 : so < 0 ? -1 : 0;
                if (dot(ex) != 0 || dot(ey) != 0 || sd == 0 || (side != 0 && sd != side)) return k;
                side = sd;
            }
            i = j;
        }
        k.kind = boundary ? Kind::kFlat : Kind::kInterior;
        return k;
    }

    /// Targets of vertex a: every neighbour if a is interior, those in its boundary plane if
    /// it is flat, none if it is fixed. `old` is a's previous plan (its costs are reused).
    Plan plan(std::uint32_t a, const Plan& old) const {
        Plan p;
        const Kind& kind = kinds[a];
        if (kind.kind == Kind::kFixed) return p;
        const Coord& pa = m.points[a];
        const bool boundary = kind.kind == Kind::kFlat;
        const Coord& normal = kind.normal;
        // Per-thread scratch: plan and tryCollapse run millions of times.
        // The link's vertices, once each (by a per-thread stamp; the ranking below orders them).
        thread_local std::vector<std::uint32_t> link, seen;
        thread_local std::uint32_t stamp = 0;
        if (seen.size() < m.points.size()) seen.assign(m.points.size(), stamp);
        if (++stamp == 0) {
            std::fill(seen.begin(), seen.end(), 0);
            stamp = 1;
        }
        link.clear();
        seen[a] = stamp;
        for (const std::uint32_t* q = starBegin(a); q != starEnd(a); ++q)
            for (std::uint32_t v : m.tets[*q])
                if (seen[v] != stamp) {
                    seen[v] = stamp;
                    link.push_back(v);
                }
        thread_local std::vector<std::pair<double, std::uint32_t>> ranked;
        ranked.clear();
        for (std::uint32_t b : link) {
            if (boundary) {
                const Coord eb = minus(m.points[b], pa);
                if (Wide(normal[0]) * eb[0] + Wide(normal[1]) * eb[1] + Wide(normal[2]) * eb[2] !=
                    0)
                    continue;
            }
            const std::size_t cached = std::min<std::size_t>(old.count, kCachedCosts);
            const std::size_t w = std::size_t(
                std::find(old.targets.data(), old.targets.data() + cached, b) - old.targets.data());
            ranked.push_back({w < cached ? old.costs[w] : cost(pa, m.points[b]), b});
        }
        std::sort(ranked.begin(), ranked.end());
        const std::size_t keep = std::size_t(std::clamp(o.maxTargets, 1, kMaxTargets));
        if (ranked.size() > keep) ranked.resize(keep);
        for (const auto& r : ranked) {
            if (p.count < kCachedCosts) p.costs[p.count] = r.first;
            p.targets[p.count++] = r.second;
        }
        if (!ranked.empty()) p.priority = ranked.front().first;
        return p;
    }

    /// The first target whose collapse passes, or kDead.
    std::uint32_t tryCollapse(std::uint32_t a, const Plan& p, std::uint32_t& tests) const {
        thread_local std::vector<std::array<Coord, 4>> fresh;
        const Coord& pa = m.points[a];
        for (std::uint8_t ti = 0; ti < p.count; ++ti) {
            const std::uint32_t b = p.targets[ti];
            fresh.clear();
            bool ok = true;
            for (const std::uint32_t* k = starBegin(a); k != starEnd(a) && ok; ++k) {
                const auto& t = m.tets[*k];
                if (t[0] == b || t[1] == b || t[2] == b || t[3] == b) continue;
                std::array<Coord, 4> c;
                for (int i = 0; i < 4; ++i)
                    c[std::size_t(i)] = m.points[t[std::size_t(i)] == a ? b : t[std::size_t(i)]];
                ok = orient(c[0], c[1], c[2], c[3]) > 0;
                fresh.push_back(c);
            }
            if (!ok) continue;
            // The new tet that holds a first: its sample there is the one most likely missed.
            for (std::size_t f = 0; f < fresh.size(); ++f) {
                const auto& c = fresh[f];
                if (orient(pa, c[1], c[2], c[3]) >= 0 && orient(c[0], pa, c[2], c[3]) >= 0 &&
                    orient(c[0], c[1], pa, c[3]) >= 0 && orient(c[0], c[1], c[2], pa) >= 0) {
                    std::swap(fresh[0], fresh[f]);
                    break;
                }
            }
            for (const auto& c : fresh)
                if (++tests, !tetOk(c)) {
                    ok = false;
                    break;
                }
            if (ok) return b;
        }
        return kDead;
    }

    Stats run() {
        Stats s;
        s.tetsBefore = m.tets.size();
        const std::size_t n = m.points.size();
        // dirty: to be tried (its star changed since it last failed). Priorities order the
        // round's candidates and may be stale (a neighbour's collapse changed the star): the
        // chosen ones are planned afresh before they are tried.
        std::vector<std::uint8_t> dirty(n, 1), stale(n, 0), used(m.tets.size(), 0);
        std::vector<Plan> plans(n);
        buildStars();
        kinds.resize(n);
        parallelFor(
            0, std::int64_t(n), 1024,
            [&](std::int64_t b, std::int64_t e) {
                for (std::int64_t v = b; v < e; ++v) {
                    kinds[std::size_t(v)] = classify(std::uint32_t(v));
                    plans[std::size_t(v)] = plan(std::uint32_t(v), Plan{});
                }
            },
            o.threads);
        s.work = n;
        std::vector<std::uint32_t> cand, chosen, onto, tests, moved;
        std::vector<std::pair<double, std::uint32_t>> order;
        for (; s.rounds < o.maxRounds; ++s.rounds) {
            // The budget is checked between rounds, whose work does not depend on the threads.
            if (o.maxWork != 0 && s.work >= o.maxWork) {
                s.budgetSpent = true;
                break;
            }
            cand.clear();
            for (std::uint32_t v = 0; v < n; ++v)
                if (dirty[v] && count[v] > 0) cand.push_back(v);
            if (cand.empty()) break;
            // (priority, candidate) pairs: the sort stays in one array (ties: vertex order).
            order.clear();
            for (std::uint32_t i = 0; i < cand.size(); ++i) {
                if (plans[cand[i]].count == 0 && !stale[cand[i]])
                    dirty[cand[i]] = 0;
                else
                    order.push_back({plans[cand[i]].priority, i});
            }
            if (order.empty()) break;
            std::sort(order.begin(), order.end());
            // Tet-disjoint stars: no tet holds two of the chosen vertices, so their collapses
            // touch disjoint tets and meet only in faces both keep.
            chosen.clear();
            for (const auto& r : order) {
                const std::uint32_t i = r.second, a = cand[i];
                bool free = true;
                for (const std::uint32_t* k = starBegin(a); k != starEnd(a) && free; ++k)
                    free = !used[*k];
                if (!free) continue;
                for (const std::uint32_t* k = starBegin(a); k != starEnd(a); ++k) used[*k] = 1;
                chosen.push_back(i);
            }
            onto.assign(chosen.size(), kDead);
            tests.assign(chosen.size(), 0);
            parallelFor(
                0, std::int64_t(chosen.size()), 8,
                [&](std::int64_t b, std::int64_t e) {
                    for (std::int64_t i = b; i < e; ++i) {
                        const std::uint32_t v = cand[chosen[std::size_t(i)]];
                        if (stale[v]) {
                            plans[v] = plan(v, plans[v]);
                            tests[std::size_t(i)] = 1;
                        }
                        stale[v] = 0;
                        onto[std::size_t(i)] = tryCollapse(v, plans[v], tests[std::size_t(i)]);
                    }
                },
                // A late round's few collapses: serially (waking workers costs more).
                chosen.size() < 256 ? 1 : o.threads);
            for (std::size_t i = 0; i < chosen.size(); ++i) {
                s.work += tests[i];
                const std::uint32_t a = cand[chosen[i]], b = onto[i];
                for (const std::uint32_t* k = starBegin(a); k != starEnd(a); ++k) used[*k] = 0;
                dirty[a] = 0;
                if (b == kDead) continue;
                ++s.collapses;
                moved.clear();
                for (const std::uint32_t* k = starBegin(a); k != starEnd(a); ++k) {
                    auto& t = m.tets[*k];
                    for (std::uint32_t v : t)
                        if (v != a) dirty[v] = stale[v] = 1;
                    if (t[0] == b || t[1] == b || t[2] == b || t[3] == b) {
                        for (std::uint32_t v : t)
                            if (v != a) dropFromStar(v, *k);
                        t[0] = kDead;
                        continue;
                    }
                    for (auto& v : t)
                        if (v == a) v = b;
                    moved.push_back(*k);
                }
                count[a] = 0;
                mergeIntoStar(b, moved);
            }
        }
        // Compaction: live tets in order, the points they use in order.
        std::vector<std::uint32_t> remap(n, kDead);
        std::size_t nt = 0, np = 0;
        for (const auto& t : m.tets) {
            if (t[0] == kDead) continue;
            for (std::uint32_t v : t)
                if (remap[v] == kDead) remap[v] = 0;
        }
        for (std::size_t v = 0; v < n; ++v)
            if (remap[v] != kDead) {
                m.points[np] = m.points[v];
                remap[v] = std::uint32_t(np++);
            }
        m.points.resize(np);
        for (const auto& t : m.tets) {
            if (t[0] == kDead) continue;
            m.tets[nt++] = {remap[t[0]], remap[t[1]], remap[t[2]], remap[t[3]]};
        }
        m.tets.resize(nt);
        s.tetsAfter = nt;
        return s;
    }
};

}  // namespace

Stats collapseEdges(LatticeTets& mesh, const TetTest& tetOk, const CollapseCost& cost,
                    const Options& options) {
    Collapser c{mesh, tetOk, cost, options, {}, {}, {}, {}, {}};
    return c.run();
}

}  // namespace tetcast::collapse
