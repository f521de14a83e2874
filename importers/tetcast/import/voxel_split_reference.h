#pragma once
// Internal to tetcast::vdb (not installed): the voxel split's tets as the reference an adaptive
// tet's interpolation is compared with between the samples. The difference of two linear
// functions is linear on each piece (tet of the voxel split) it meets, so it is largest at a
// piece's corners: |tet's linear function, extended - sample| at the corners of every voxel-split
// tet whose interior meets the tet's interior bounds |tet - voxel split| everywhere in the tet.
// The corners inside the closed tet are the samples the sample measure visits already; this
// enumerates the others (outside it, in the cells its boundary cuts), exactly, in integers.
#include <array>
#include <cstdint>

namespace tetcast::vdb_reference {

using I3 = std::array<std::int64_t, 3>;

/// The voxel split's 5 tets of the cell with lower corner v (index space): corner bits 1 = x,
/// 2 = y, 4 = z; the central tet on the odd corners where v's coordinates sum to an odd number
/// (voxel_split.cpp).
inline const int (&fiveSplitOf(const I3& v))[5][4] {
    static const int even5[5][4] = {
        {0, 1, 2, 4}, {1, 2, 3, 7}, {1, 4, 5, 7}, {2, 4, 6, 7}, {1, 2, 4, 7}};
    static const int odd5[5][4] = {
        {0, 1, 3, 5}, {0, 2, 3, 6}, {0, 4, 5, 6}, {3, 5, 6, 7}, {0, 3, 5, 6}};
    return ((v[0] + v[1] + v[2]) & 1) != 0 ? odd5 : even5;
}

inline I3 sub(const I3& a, const I3& b) {
    return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline I3 cross(const I3& a, const I3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline std::int64_t dot(const I3& a, const I3& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/// Whether the interiors of two non-degenerate tets meet: no separating axis among the face
/// normals and the edge-edge cross products (complete for convex polyhedra).
inline bool interiorsMeet(const I3 (&a)[4], const I3 (&b)[4]) {
    auto separates = [&](const I3& n) {
        if (n[0] == 0 && n[1] == 0 && n[2] == 0) return false;
        std::int64_t aLo = dot(n, a[0]), aHi = aLo, bLo = dot(n, b[0]), bHi = bLo;
        for (int k = 1; k < 4; ++k) {
            const std::int64_t da = dot(n, a[k]), db = dot(n, b[k]);
            aLo = da < aLo ? da : aLo;
            aHi = da > aHi ? da : aHi;
            bLo = db < bLo ? db : bLo;
            bHi = db > bHi ? db : bHi;
        }
        return aHi <= bLo || bHi <= aLo;
    };
    static const int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
    static const int kEdge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    for (const auto& f : kFace) {
        if (separates(cross(sub(a[f[1]], a[f[0]]), sub(a[f[2]], a[f[0]])))) return false;
        if (separates(cross(sub(b[f[1]], b[f[0]]), sub(b[f[2]], b[f[0]])))) return false;
    }
    for (const auto& ea : kEdge)
        for (const auto& eb : kEdge)
            if (separates(cross(sub(a[ea[1]], a[ea[0]]), sub(b[eb[1]], b[eb[0]])))) return false;
    return true;
}

/// Calls fn(corner) (index space) for each corner outside the closed tet t (integer lattice
/// corners, positively or negatively oriented) of every voxel-split tet whose interior meets
/// t's interior, a corner once per cell; stops and returns false as soon as fn does.
template <class Fn>
bool forEachOutsideReferenceCorner(const I3 (&t)[4], Fn&& fn) {
    // Face planes, >= 0 inside: plane i through the face opposite corner i.
    std::int64_t n[4][3], d[4];
    static const int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
    for (int i = 0; i < 4; ++i) {
        const auto& f = kFace[i];
        I3 nn = cross(sub(t[f[1]], t[f[0]]), sub(t[f[2]], t[f[0]]));
        std::int64_t dd = -dot(nn, t[f[0]]);
        if (dot(nn, t[i]) + dd < 0) {
            for (auto& c : nn) c = -c;
            dd = -dd;
        }
        for (int a = 0; a < 3; ++a) n[i][a] = nn[std::size_t(a)];
        d[i] = dd;
    }
    auto plane = [&](int i, const I3& p) {
        return n[i][0] * p[0] + n[i][1] * p[1] + n[i][2] * p[2] + d[i];
    };
    I3 lo = t[0], hi = t[0];
    for (const I3& p : t)
        for (std::size_t a = 0; a < 3; ++a) {
            lo[a] = p[a] < lo[a] ? p[a] : lo[a];
            hi[a] = p[a] > hi[a] ? p[a] : hi[a];
        }
    for (std::int64_t x = lo[0]; x < hi[0]; ++x)
        for (std::int64_t y = lo[1]; y < hi[1]; ++y)
            for (std::int64_t z = lo[2]; z < hi[2]; ++z) {
                I3 c[8];
                for (int k = 0; k < 8; ++k)
                    c[k] = {x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1)};
                std::uint8_t outside = 0;
                bool disjoint = false;
                for (int i = 0; i < 4 && !disjoint; ++i) {
                    // Every corner on the outer side or on the plane: no interior in common.
                    int nonPositive = 0;
                    for (int k = 0; k < 8; ++k) {
                        const std::int64_t v = plane(i, c[k]);
                        if (v < 0) outside |= std::uint8_t(1u << k);
                        nonPositive += v <= 0 ? 1 : 0;
                    }
                    disjoint = nonPositive == 8;
                }
                if (disjoint || outside == 0) continue;
                std::uint8_t done = 0;
                for (const auto& v : fiveSplitOf({x, y, z})) {
                    std::uint8_t want = 0;
                    for (int k = 0; k < 4; ++k)
                        if ((outside >> v[k]) & 1) want |= std::uint8_t(1u << v[k]);
                    want &= std::uint8_t(~done);
                    if (want == 0) continue;
                    const I3 q[4] = {c[v[0]], c[v[1]], c[v[2]], c[v[3]]};
                    if (!interiorsMeet(t, q)) continue;
                    for (int k = 0; k < 8; ++k)
                        if ((want >> k) & 1)
                            if (!fn(c[k])) return false;
                    done |= want;
                }
            }
    return true;
}

}  // namespace tetcast::vdb_reference
