#pragma once
// Internal to tetcast::vdb (not installed): the voxel split's tets as the reference an adaptive
// tet's interpolation is compared with between the samples. The difference of two linear
// functions is linear on each piece (tet of the voxel split) it meets, so it is largest at a
// piece's corners: |tet's linear function, extended - sample| at the corners of every voxel-split
// tet whose interior meets the tet's interior bounds |tet - voxel split| everywhere in the tet.
// The corners inside the closed tet are the samples the sample measure visits already; this
// enumerates the others (outside it, in the cells its boundary cuts), exactly, in integers.
#include <algorithm>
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

/// Whether a face plane of tet a has every corner of tet b on its outer side or on it.
inline bool separatedByAFaceOf(const I3 (&a)[4], const I3 (&b)[4]) {
    static const int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
    for (int i = 0; i < 4; ++i) {
        const auto& f = kFace[i];
        const I3 nn = cross(sub(a[f[1]], a[f[0]]), sub(a[f[2]], a[f[0]]));
        const std::int64_t in = dot(nn, sub(a[i], a[f[0]]));
        bool all = true;
        for (int k = 0; k < 4 && all; ++k) {
            const std::int64_t v = dot(nn, sub(b[k], a[f[0]]));
            all = in > 0 ? v <= 0 : v >= 0;
        }
        if (all) return true;
    }
    return false;
}

/// Calls fn(corner) (index space) for each corner outside the closed tet t (integer lattice
/// corners, positively or negatively oriented) of every voxel-split tet whose interior meets
/// t's interior (or may: a tet separated from t only along an edge-edge axis counts too, so the
/// corners are a superset), a corner once per cell; stops and returns false as soon as fn does.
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
    if (hi[0] - lo[0] == 1 && hi[1] - lo[1] == 1 && hi[2] - lo[2] == 1) {
        // One of the cell's own 5 tets: the others meet it in faces at most.
        std::uint8_t mine = 0;
        for (const I3& p : t)
            mine |=
                std::uint8_t(1u << ((p[0] - lo[0]) | (p[1] - lo[1]) << 1 | (p[2] - lo[2]) << 2));
        for (const auto& v : fiveSplitOf(lo))
            if (mine == std::uint8_t((1u << v[0]) | (1u << v[1]) | (1u << v[2]) | (1u << v[3])))
                return true;
    }
    auto floorDiv = [](std::int64_t a, std::int64_t b) {
        const std::int64_t q = a / b;
        return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
    };
    auto ceilDiv = [&](std::int64_t a, std::int64_t b) { return -floorDiv(-a, b); };
    for (std::int64_t x = lo[0]; x < hi[0]; ++x)
        for (std::int64_t y = lo[1]; y < hi[1]; ++y) {
            // The row's cells that may meet the tet (every plane's largest corner value > 0)
            // and those inside it (every plane's smallest >= 0), each a run of z.
            std::int64_t zLo = lo[2], zHi = hi[2] - 1, inLo = lo[2], inHi = hi[2] - 1;
            for (int i = 0; i < 4; ++i) {
                std::int64_t aMax = 0, aMin = 0;
                for (int k = 0; k < 4; ++k) {
                    const std::int64_t v =
                        n[i][0] * (x + (k & 1)) + n[i][1] * (y + (k >> 1)) + d[i];
                    aMax = k == 0 || v > aMax ? v : aMax;
                    aMin = k == 0 || v < aMin ? v : aMin;
                }
                const std::int64_t nz = n[i][2];
                if (nz > 0) {
                    // aMax + nz (z + 1) > 0; aMin + nz z >= 0.
                    zLo = std::max(zLo, floorDiv(-aMax - nz, nz) + 1);
                    inLo = std::max(inLo, ceilDiv(-aMin, nz));
                } else if (nz < 0) {
                    // aMax + nz z > 0; aMin + nz (z + 1) >= 0.
                    zHi = std::min(zHi, ceilDiv(aMax, -nz) - 1);
                    inHi = std::min(inHi, floorDiv(aMin, -nz) - 1);
                } else {
                    if (aMax <= 0) zHi = zLo - 1;
                    if (aMin < 0) inHi = inLo - 1;
                }
            }
            for (std::int64_t z = zLo; z <= zHi; ++z) {
                if (z >= inLo && z <= inHi) {
                    z = inHi;
                    continue;
                }
                I3 c[8];
                for (int k = 0; k < 8; ++k)
                    c[k] = {x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1)};
                // Per plane, the corners strictly inside it (bit k), and the corners outside any.
                std::uint8_t above[4] = {0, 0, 0, 0}, outside = 0;
                for (int i = 0; i < 4; ++i)
                    for (int k = 0; k < 8; ++k) {
                        const std::int64_t v = plane(i, c[k]);
                        if (v > 0) above[i] |= std::uint8_t(1u << k);
                        if (v < 0) outside |= std::uint8_t(1u << k);
                    }
                // Every corner on the outer side of a plane (or on it): no interior in common.
                if (outside == 0 || !above[0] || !above[1] || !above[2] || !above[3]) continue;
                std::uint8_t done = 0;
                for (const auto& v : fiveSplitOf({x, y, z})) {
                    if ((outside & ~done) == 0) break;
                    const std::uint8_t corners =
                        std::uint8_t((1u << v[0]) | (1u << v[1]) | (1u << v[2]) | (1u << v[3]));
                    const std::uint8_t want = corners & outside & std::uint8_t(~done);
                    if (want == 0) continue;
                    if (!(above[0] & corners) || !(above[1] & corners) || !(above[2] & corners) ||
                        !(above[3] & corners))
                        continue;
                    const I3 q[4] = {c[v[0]], c[v[1]], c[v[2]], c[v[3]]};
                    // Separated by a face of this tet (its corners all on the outer side)? The
                    // edge-edge axes are left out: a superset of the tets, so still a bound.
                    if (separatedByAFaceOf(q, t)) continue;
                    for (int k = 0; k < 8; ++k)
                        if ((want >> k) & 1)
                            if (!fn(c[k])) return false;
                    done |= want;
                }
            }
        }
    return true;
}

}  // namespace tetcast::vdb_reference
