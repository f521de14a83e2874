// The error measures of vdb2tet: at the VDB's lattice samples (the one the conversion keeps to)
// and, for the TetGen surface boundary, at random points against the trilinear field.
#include <tetcast/import/sample_error.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/import/vdb_volume.h>

#include "voxel_split_reference.h"

namespace tetcast {

double SampleTolerance::error(double interpolated, double v, double h) const {
    if (!tf) return std::abs(interpolated - v);
    const TfSample a = (*tf)(interpolated), b = (*tf)(v);
    if (a.sigma == b.sigma && a.r == b.r && a.g == b.g && a.b == b.b) return 0.0;
    const double alphaA = -std::expm1(-a.sigma * h), alphaB = -std::expm1(-b.sigma * h);
    return std::max({std::abs(alphaA - alphaB), std::abs(a.r * alphaA - b.r * alphaB),
                     std::abs(a.g * alphaA - b.g * alphaB), std::abs(a.b * alphaA - b.b * alphaB)});
}

double SampleTolerance::surelyWithin(std::size_t g, double h) const {
    if (!tf) return of(g);
    // |d alpha| <= h |d sigma| and |d(c alpha)| <= alpha |dc| + c |d alpha|, alpha <= sigma h.
    const auto& v = tf->values();
    const auto& s = tf->samples();
    double sigmaSlope = 0.0, colourSlope = 0.0;
    for (std::size_t k = 1; k < v.size(); ++k) {
        const double w = v[k] - v[k - 1];
        const double ds = std::abs(s[k].sigma - s[k - 1].sigma);
        const double dc = std::max({std::abs(s[k].r - s[k - 1].r), std::abs(s[k].g - s[k - 1].g),
                                    std::abs(s[k].b - s[k - 1].b)});
        if (ds == 0 && dc == 0) continue;
        if (!(w > 0)) return 0.0;
        sigmaSlope = std::max(sigmaSlope, ds / w);
        colourSlope = std::max(colourSlope, dc / w);
    }
    const double alphaMax = std::min(1.0, tf->maxSigma() * h);
    const double lipschitz =
        std::max(1.0, tf->maxColour()) * h * sigmaSlope + colourSlope * alphaMax;
    return lipschitz > 0 ? tfTolerance / lipschitz * (1.0 - 1e-9)
                         : std::numeric_limits<double>::infinity();
}

SampleTolerance SampleTolerance::scaled(double factor) const {
    SampleTolerance t = *this;
    for (double& a : t.absolute) a *= factor;
    t.tfTolerance *= factor;
    return t;
}

namespace {

/// Per chunk of tets: fixed chunk boundaries, so the serial sum is the same for any threads.
struct ChunkError {
    double max = 0.0, maxRatio = 0.0, sumSq = 0.0;
    std::size_t samples = 0, over = 0, tetsOver = 0;
};
constexpr std::int64_t kChunk = 2048;

}  // namespace

SampleError measureSampleError(const TetMesh& mesh, const std::vector<const VdbScalarGrid*>& grids,
                               const std::vector<const std::vector<double>*>& fields,
                               const SampleTolerance& tol, int threads) {
    if (grids.empty() || fields.size() != grids.size())
        fail<ValueError>("sample error: ", fields.size(), " fields for ", grids.size(), " grids");
    for (const auto* f : fields)
        if (f->size() != mesh.points.size())
            fail<ValueError>("sample error: ", f->size(), " values for ", mesh.points.size(),
                             " vertices");
    const VdbScalarGrid& lattice = *grids.front();
    std::vector<char> same(grids.size());
    for (std::size_t g = 0; g < grids.size(); ++g) same[g] = grids[g]->sameLattice(lattice);
    // Index-space positions, once per vertex.
    std::vector<Vec3d> ijk(mesh.points.size());
    parallelFor(
        0, std::int64_t(ijk.size()), 8192,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i)
                ijk[std::size_t(i)] = lattice.worldToIndex(mesh.points[std::size_t(i)]);
        },
        threads);
    const std::int64_t nTets = std::int64_t(mesh.tets.size());
    const std::int64_t nChunks = (nTets + kChunk - 1) / kChunk;
    std::vector<ChunkError> chunks(static_cast<std::size_t>(nChunks));
    parallelFor(
        0, nChunks, 1,
        [&](std::int64_t cb, std::int64_t ce) {
            std::vector<VdbSampler> samplers;
            for (const auto* g : grids) samplers.push_back(g->sampler());
            for (std::int64_t c = cb; c < ce; ++c) {
                ChunkError& out = chunks[std::size_t(c)];
                const std::int64_t tEnd = std::min(nTets, (c + 1) * kChunk);
                for (std::int64_t ti = c * kChunk; ti < tEnd; ++ti) {
                    const Tet& t = mesh.tets[std::size_t(ti)];
                    Vec3d p[4];
                    double h2 = 0.0;
                    for (int k = 0; k < 4; ++k) p[k] = ijk[std::size_t(t[std::size_t(k)])];
                    for (int a = 0; a < 4; ++a)
                        for (int b = a + 1; b < 4; ++b) {
                            const Vec3d d = mesh.points[std::size_t(t[std::size_t(a)])] -
                                            mesh.points[std::size_t(t[std::size_t(b)])];
                            h2 = std::max(h2, dot(d, d));
                        }
                    const double h = std::sqrt(h2);
                    // Barycentric coordinates by the inverse of the edge matrix (index space).
                    const Vec3d e1 = p[1] - p[0], e2 = p[2] - p[0], e3 = p[3] - p[0];
                    const double det = dot(e1, cross(e2, e3));
                    if (!(std::abs(det) > 0)) continue;  // flat: holds no volume to measure
                    const Vec3d r1 = cross(e2, e3) / det, r2 = cross(e3, e1) / det,
                                r3 = cross(e1, e2) / det;
                    Vec3d lo = p[0], hi = p[0];
                    for (const Vec3d& q : p) {
                        lo = {std::min(lo.x, q.x), std::min(lo.y, q.y), std::min(lo.z, q.z)};
                        hi = {std::max(hi.x, q.x), std::max(hi.y, q.y), std::max(hi.z, q.z)};
                    }
                    constexpr double eps = 1e-9;
                    const std::int64_t i0 = std::int64_t(std::ceil(lo.x - 1e-6)),
                                       i1 = std::int64_t(std::floor(hi.x + 1e-6));
                    const std::int64_t j0 = std::int64_t(std::ceil(lo.y - 1e-6)),
                                       j1 = std::int64_t(std::floor(hi.y + 1e-6));
                    const std::int64_t k0 = std::int64_t(std::ceil(lo.z - 1e-6)),
                                       k1 = std::int64_t(std::floor(hi.z + 1e-6));
                    bool tetOver = false;
                    // One lattice point: the linear function there (barycentric weights, outside
                    // the tet too) against the sample.
                    auto measure = [&](std::int64_t i, std::int64_t j, std::int64_t k,
                                       const double(&w)[4]) {
                        const VoxelCoord v{std::int32_t(i), std::int32_t(j), std::int32_t(k)};
                        for (std::size_t g = 0; g < grids.size(); ++g) {
                            if (!tol.measured(g)) continue;
                            const std::vector<double>& f = *fields[g];
                            double lin = 0.0;
                            for (int m = 0; m < 4; ++m)
                                lin += w[m] * f[std::size_t(t[std::size_t(m)])];
                            const double truth = same[g]
                                                     ? samplers[g].voxel(v)
                                                     : samplers[g].sample(lattice.indexToWorld(
                                                           Vec3d(double(i), double(j), double(k))));
                            const double err = tol.error(lin, truth, h);
                            const double ratio = err / tol.of(g);
                            ++out.samples;
                            out.sumSq += err * err;
                            out.max = std::max(out.max, err);
                            out.maxRatio = std::max(out.maxRatio, ratio);
                            if (ratio > 1.0) {
                                ++out.over;
                                tetOver = true;
                            }
                        }
                    };
                    auto weights = [&](std::int64_t i, std::int64_t j, std::int64_t k,
                                       double(&w)[4]) {
                        const Vec3d q = Vec3d(double(i), double(j), double(k)) - p[0];
                        w[1] = dot(r1, q);
                        w[2] = dot(r2, q);
                        w[3] = dot(r3, q);
                        w[0] = 1.0 - w[1] - w[2] - w[3];
                    };
                    for (std::int64_t i = i0; i <= i1; ++i)
                        for (std::int64_t j = j0; j <= j1; ++j)
                            for (std::int64_t k = k0; k <= k1; ++k) {
                                double w[4];
                                weights(i, j, k, w);
                                if (w[0] < -eps || w[1] < -eps || w[2] < -eps || w[3] < -eps)
                                    continue;
                                measure(i, j, k, w);
                            }
                    // Between the samples (lattice corners only): the voxel split's tets it cuts.
                    vdb_reference::I3 corner[4];
                    bool onLattice = tol.interpolant;
                    for (int ci = 0; ci < 4 && onLattice; ++ci)
                        for (std::size_t a = 0; a < 3; ++a) {
                            const double r = std::round(p[ci][a]);
                            onLattice = onLattice && std::abs(p[ci][a] - r) < 1e-6;
                            corner[ci][a] = std::int64_t(r);
                        }
                    if (onLattice)
                        vdb_reference::forEachOutsideReferenceCorner(
                            corner, [&](const vdb_reference::I3& q) {
                                double w[4];
                                weights(q[0], q[1], q[2], w);
                                measure(q[0], q[1], q[2], w);
                                return true;
                            });
                    if (tetOver) ++out.tetsOver;
                }
            }
        },
        threads);
    SampleError r;
    double sumSq = 0.0;
    for (const ChunkError& c : chunks) {
        r.max = std::max(r.max, c.max);
        r.maxRatio = std::max(r.maxRatio, c.maxRatio);
        sumSq += c.sumSq;
        r.samples += c.samples;
        r.samplesOver += c.over;
        r.tetsOver += c.tetsOver;
    }
    r.rms = r.samples ? std::sqrt(sumSq / double(r.samples)) : 0.0;
    return r;
}

namespace {

/// splitmix64: a tiny, well-mixed generator; seeded per tet so results never depend on threads.
struct SplitMix {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    /// Uniform in (0, 1].
    double uniform() { return (double(next() >> 11) + 1.0) * 0x1.0p-53; }
};

}  // namespace

InterpolationError measureInterpolationError(
    const TetMesh& mesh, const std::vector<double>& pointValues, int samplesPerTet,
    const std::function<double(int thread, const Vec3d& p)>& reference, int threads,
    std::uint64_t seed) {
    if (pointValues.size() != mesh.points.size())
        fail<ValueError>("interpolation error: ", pointValues.size(), " values for ",
                         mesh.points.size(), " vertices");
    const int k = std::max(1, samplesPerTet);
    const std::size_t n = mesh.tets.size();
    InterpolationError out;
    out.tetMax.assign(n, 0.0);
    out.tetWorst.assign(n, Vec3d{});
    std::vector<double> tetSumSq(n, 0.0);
    const int nThreads = resolveThreadCount(threads);
    parallelFor(
        0, std::int64_t(n), 1024,
        [&](std::int64_t b, std::int64_t e) {
            const int slot = nThreads == 1 ? 0 : currentThreadIndex();
            if (slot >= nThreads)
                fail<Error>("interpolation error: worker index ", slot, " outside the arena");
            for (std::int64_t ti = b; ti < e; ++ti) {
                const Tet& t = mesh.tets[std::size_t(ti)];
                SplitMix rng{seed * 0x2545F4914F6CDD1Dull + std::uint64_t(ti)};
                double worst = -1.0, sumSq = 0.0;
                Vec3d worstP{};
                for (int s = 0; s < k; ++s) {
                    // Uniform in the tet: normalized exponentials are Dirichlet(1,1,1,1).
                    double w[4], sum = 0.0;
                    for (double& wi : w) sum += (wi = -std::log(rng.uniform()));
                    Vec3d p{};
                    double lin = 0.0;
                    for (int c = 0; c < 4; ++c) {
                        const double wc = w[c] / sum;
                        p += mesh.points[std::size_t(t[std::size_t(c)])] * wc;
                        lin += pointValues[std::size_t(t[std::size_t(c)])] * wc;
                    }
                    const double err = std::abs(lin - reference(slot, p));
                    sumSq += err * err;
                    if (err > worst) {
                        worst = err;
                        worstP = p;
                    }
                }
                out.tetMax[std::size_t(ti)] = worst;
                out.tetWorst[std::size_t(ti)] = worstP;
                tetSumSq[std::size_t(ti)] = sumSq / k;
            }
        },
        threads);
    // Serial reduction in tet order: the same sums for any thread count.
    double volSum = 0.0, weighted = 0.0;
    for (std::size_t t = 0; t < n; ++t) {
        const Tet& q = mesh.tets[t];
        const double v =
            std::abs(orient3dFast(mesh.points[std::size_t(q[0])], mesh.points[std::size_t(q[1])],
                                  mesh.points[std::size_t(q[2])], mesh.points[std::size_t(q[3])])) /
            6.0;
        volSum += v;
        weighted += v * tetSumSq[t];
        out.max = std::max(out.max, out.tetMax[t]);
    }
    out.rms = volSum > 0 ? std::sqrt(weighted / volSum) : 0.0;
    out.samples = n * std::size_t(k);
    return out;
}

}  // namespace tetcast
