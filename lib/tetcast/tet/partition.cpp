#include <tetcast/tet/partition.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>

namespace tetcast {

namespace {
struct Centroid {
    std::array<float, 3> c;  // float: the cut needs order, not precision (12 bytes a tet)
    Index tet;
};

// Splits [b, e) into `pieces` pieces numbered from `first`, writing owner[] of each tet.
void bisect(Centroid* b, Centroid* e, int pieces, int first, std::vector<int>& owner) {
    if (pieces == 1) {
        for (Centroid* p = b; p != e; ++p) owner[std::size_t(p->tet)] = first;
        return;
    }
    std::array<float, 3> lo{b->c}, hi{b->c};
    for (Centroid* p = b; p != e; ++p)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], p->c[a]);
            hi[a] = std::max(hi[a], p->c[a]);
        }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
    const int left = pieces / 2;
    const std::int64_t n = e - b;
    // The left half gets its share of tets, rounded down: sizes stay within one tet.
    Centroid* mid = b + n * left / pieces;
    std::nth_element(b, mid, e, [axis](const Centroid& x, const Centroid& y) {
        return x.c[axis] < y.c[axis] || (x.c[axis] == y.c[axis] && x.tet < y.tet);
    });
    bisect(b, mid, left, first, owner);
    bisect(mid, e, pieces - left, first + left, owner);
}
}  // namespace

std::vector<int> partitionTets(const TetMesh& mesh, int pieces, int threads) {
    const std::size_t n = mesh.numTets();
    if (pieces < 1) fail<ValueError>("partition: pieces must be at least 1, got ", pieces);
    if (std::size_t(pieces) > n)
        fail<ValueError>("partition: ", pieces, " pieces for ", n, " tets (at most one a tet)");
    std::vector<Centroid> cs(n);
    const std::size_t np = mesh.numPoints();
    std::atomic<bool> bad{false};
    parallelFor(
        0, std::int64_t(n), 1 << 14,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t t = b; t < e; ++t) {
                const Tet& tv = mesh.tets[std::size_t(t)];
                Vec3d s{0, 0, 0};
                for (int k = 0; k < 4; ++k) {
                    if (tv[k] < 0 || std::size_t(tv[k]) >= np) {
                        bad = true;
                        continue;
                    }
                    s = s + mesh.points[std::size_t(tv[k])];
                }
                cs[std::size_t(t)] = {{float(s.x / 4), float(s.y / 4), float(s.z / 4)}, Index(t)};
            }
        },
        threads);
    if (bad) fail<ValueError>("partition: a tet has a vertex out of range");
    std::vector<int> owner(n, 0);
    bisect(cs.data(), cs.data() + n, pieces, 0, owner);
    return owner;
}

}  // namespace tetcast
