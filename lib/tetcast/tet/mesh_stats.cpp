#include <tetcast/tet/mesh_stats.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/tet/field_selector.h>

namespace tetcast {

std::array<double, 6> dihedralAngles(const Vec3d& a, const Vec3d& b, const Vec3d& c,
                                     const Vec3d& d) {
    // Face k is opposite corner k; the dihedral angle at the edge shared by faces k and l is
    // pi minus the angle between their outward normals.
    const Vec3d p[4] = {a, b, c, d};
    Vec3d n[4];
    const double sign = orient3dFast(a, b, c, d) < 0 ? -1.0 : 1.0;
    for (int k = 0; k < 4; ++k) {
        const Vec3d& u = p[kTetFaceCorners[k][0]];
        const Vec3d& v = p[kTetFaceCorners[k][1]];
        const Vec3d& w = p[kTetFaceCorners[k][2]];
        n[k] = cross(v - u, w - u) * sign;
    }
    constexpr double kPi = 3.14159265358979323846;
    std::array<double, 6> out{};
    int i = 0;
    for (int k = 0; k < 4; ++k)
        for (int l = k + 1; l < 4; ++l) {
            const double len = length(n[k]) * length(n[l]);
            const double cosine = len > 0 ? std::clamp(dot(n[k], n[l]) / len, -1.0, 1.0)
                                          : std::numeric_limits<double>::quiet_NaN();
            out[std::size_t(i++)] = kPi - std::acos(cosine);
        }
    return out;
}

MeshStats computeMeshStats(const TetMesh& mesh, const Topology& topo, int threads) {
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    const std::int64_t nv = std::int64_t(mesh.points.size());
    if (topo.tetFaces.size() != mesh.tets.size())
        fail<ValueError>("mesh statistics: topology has ", topo.tetFaces.size(), " tets, mesh has ",
                         nt);
    MeshStats s;
    s.vertices = mesh.points.size();
    s.tets = mesh.tets.size();
    s.faces = topo.numFaces();
    s.boundaryFaces = topo.boundaryFaces.size();
    s.components = countComponents(mesh, topo);
    s.meshBytes = mesh.memoryBytes();
    s.topologyBytes = topo.memoryBytes();
    s.bounds = mesh.bounds();

    for (const auto& f : mesh.fields) {
        FieldRange r{f.name, f.association};
        r.components = f.components;
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        ScalarField magnitude;
        const std::vector<double>& values =
            f.components == 1 ? f.values : selectScalarField(mesh, f.name, magnitude).values;
        for (double v : values) {
            if (!std::isfinite(v)) {
                ++r.nonFinite;
                continue;
            }
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
        if (lo <= hi) {
            r.min = lo;
            r.max = hi;
        }
        s.fields.push_back(std::move(r));
    }

    // Fixed blocks (not threads) carry the partial sums, so the total is thread-independent.
    constexpr std::int64_t kBlock = 1 << 14;
    struct Partial {
        double minVol = std::numeric_limits<double>::infinity();
        double maxVol = -std::numeric_limits<double>::infinity();
        double sumVol = 0;
        double minAngle = std::numeric_limits<double>::infinity();
        double maxAngle = -std::numeric_limits<double>::infinity();
        std::size_t zero = 0, inverted = 0;
        std::int64_t badTet = -1;
    };
    std::vector<Partial> parts(static_cast<std::size_t>(blockCount(nt, kBlock)));
    parallelForBlocks(
        nt, kBlock,
        [&](std::int64_t blk, std::int64_t tb, std::int64_t te) {
            Partial& p = parts[std::size_t(blk)];
            for (std::int64_t t = tb; t < te; ++t) {
                const Tet& q = mesh.tets[std::size_t(t)];
                bool inRange = true;
                for (Index v : q) inRange = inRange && v >= 0 && v < nv;
                if (!inRange) {
                    if (p.badTet < 0) p.badTet = t;
                    continue;
                }
                const Vec3d& a = mesh.points[std::size_t(q[0])];
                const Vec3d& b = mesh.points[std::size_t(q[1])];
                const Vec3d& c = mesh.points[std::size_t(q[2])];
                const Vec3d& d = mesh.points[std::size_t(q[3])];
                if (!(isFinite(a) && isFinite(b) && isFinite(c) && isFinite(d))) continue;
                const double vol = orient3dFast(a, b, c, d) / 6.0;
                p.minVol = std::min(p.minVol, vol);
                p.maxVol = std::max(p.maxVol, vol);
                p.sumVol += vol;
                const int sign = orient3dSign(a, b, c, d);
                if (sign == 0) {
                    ++p.zero;
                    continue;
                }
                if (sign < 0) ++p.inverted;
                for (double angle : dihedralAngles(a, b, c, d)) {
                    if (std::isnan(angle)) continue;
                    p.minAngle = std::min(p.minAngle, angle);
                    p.maxAngle = std::max(p.maxAngle, angle);
                }
            }
        },
        threads);
    Partial all;
    for (const auto& p : parts) {
        if (p.badTet >= 0)
            fail<ValueError>("mesh statistics: tet ", p.badTet, " has a vertex out of range [0, ",
                             nv, ")");
        all.minVol = std::min(all.minVol, p.minVol);
        all.maxVol = std::max(all.maxVol, p.maxVol);
        all.sumVol += p.sumVol;
        all.minAngle = std::min(all.minAngle, p.minAngle);
        all.maxAngle = std::max(all.maxAngle, p.maxAngle);
        all.zero += p.zero;
        all.inverted += p.inverted;
    }
    constexpr double kDeg = 180.0 / 3.14159265358979323846;
    if (all.minVol <= all.maxVol) {
        s.minVolume = all.minVol;
        s.maxVolume = all.maxVol;
    }
    s.totalVolume = all.sumVol;
    if (all.minAngle <= all.maxAngle) {
        s.minDihedralDeg = all.minAngle * kDeg;
        s.maxDihedralDeg = all.maxAngle * kDeg;
    }
    s.zeroVolumeTets = all.zero;
    s.invertedTets = all.inverted;
    return s;
}

}  // namespace tetcast
