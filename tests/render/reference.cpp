#include "reference.h"

#include <algorithm>
#include <cmath>

#include <boost/math/quadrature/gauss.hpp>

namespace tetcast::reftest {

namespace {

// Whether the ray o + s dir (s >= 0) surely misses the tet's bounding box (grown by far more than
// the rounding of the test): a cheap filter before the exact clipping.
bool missesBox(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d, const Vec3d& o,
               const Vec3d& dir) {
    double s0 = 0, s1 = INFINITY;
    for (std::size_t k = 0; k < 3; ++k) {
        double lo = std::min({a[k], b[k], c[k], d[k]}), hi = std::max({a[k], b[k], c[k], d[k]});
        const double grow = 1e-6 * (hi - lo) + 1e-12 * std::max(std::fabs(lo), std::fabs(hi));
        lo -= grow;
        hi += grow;
        if (dir[k] == 0) {
            if (o[k] < lo || o[k] > hi) return true;
            continue;
        }
        double t0 = (lo - o[k]) / dir[k], t1 = (hi - o[k]) / dir[k];
        if (t0 > t1) std::swap(t0, t1);
        s0 = std::max(s0, t0);
        s1 = std::min(s1, t1);
    }
    return s1 < s0 - 1e-9 * (std::fabs(s0) + std::fabs(s1));
}

}  // namespace

std::vector<RefInterval> clipRay(const TetMesh& mesh, const ScalarField& field, const Vec3d& o,
                                 const Vec3d& dir) {
    struct Piece {
        double s0, s1;
        std::size_t tet;
    };
    std::vector<Piece> pieces;
    const Vec3d* P = mesh.points.data();
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
        const Tet& tv = mesh.tets[t];
        if (missesBox(P[tv[0]], P[tv[1]], P[tv[2]], P[tv[3]], o, dir)) continue;
        const double vol = orient3dFast(P[tv[0]], P[tv[1]], P[tv[2]], P[tv[3]]);
        if (vol == 0) continue;
        double lo = 0, hi = INFINITY;
        bool empty = false;
        for (int k = 0; k < 4 && !empty; ++k) {
            const int* c = kTetFaceCorners[k];
            const Vec3d a = P[tv[c[0]]];
            Vec3d n = cross(P[tv[c[1]]] - a, P[tv[c[2]]] - a);
            if (vol < 0) n = -n;
            // inside: n.(o + s dir - a) <= 0
            const double nd = dot(n, dir), rhs = dot(n, a - o);
            if (nd == 0) {
                if (rhs < 0) empty = true;
            } else if (nd > 0) {
                hi = std::min(hi, rhs / nd);
            } else {
                lo = std::max(lo, rhs / nd);
            }
        }
        if (!empty && hi > lo) pieces.push_back({lo, hi, t});
    }
    std::sort(pieces.begin(), pieces.end(), [](const Piece& a, const Piece& b) {
        return a.s0 < b.s0 || (a.s0 == b.s0 && a.tet < b.tet);
    });
    auto valueAt = [&](std::size_t t, double s) {
        if (field.association == FieldAssociation::Cell) return field.values[t];
        const Tet& tv = mesh.tets[t];
        const Vec3d p = o + dir * s;
        const double vol = orient3dFast(P[tv[0]], P[tv[1]], P[tv[2]], P[tv[3]]);
        double v = 0, wsum = 0;
        for (int k = 0; k < 4; ++k) {
            Vec3d q[4] = {P[tv[0]], P[tv[1]], P[tv[2]], P[tv[3]]};
            q[k] = p;
            const double w = std::clamp(orient3dFast(q[0], q[1], q[2], q[3]) / vol, 0.0, 1.0);
            v += w * field.values[std::size_t(tv[k])];
            wsum += w;
        }
        return v / wsum;
    };
    std::vector<RefInterval> out;
    double covered = 0;
    for (const Piece& p : pieces) {
        const double s0 = std::max(p.s0, covered);
        if (p.s1 <= s0) continue;
        out.push_back({s0, p.s1, valueAt(p.tet, s0), valueAt(p.tet, p.s1)});
        covered = p.s1;
    }
    return out;
}

std::array<double, 4> integrateIntervals(const std::vector<RefInterval>& iv,
                                         const TransferFunction& tf) {
    // Composite 20-point Gauss-Legendre on sub-intervals of optical depth <= 0.05: the integrand
    // is entire, so each sub-interval is exact to rounding. Beyond an optical depth of 60 the
    // remaining light is below 1e-26 and is dropped.
    using GL = boost::math::quadrature::gauss<double, 20>;
    double C[3] = {0, 0, 0};
    double od = 0;
    for (const RefInterval& I : iv) {
        std::vector<double> us = {0.0, 1.0};
        for (double vk : tf.values())
            if ((vk - I.v0) * (vk - I.v1) < 0) us.push_back((vk - I.v0) / (I.v1 - I.v0));
        std::sort(us.begin(), us.end());
        const double L = I.s1 - I.s0;
        for (std::size_t q = 0; q + 1 < us.size(); ++q) {
            const double len = (us[q + 1] - us[q]) * L;
            if (len <= 0) continue;
            const double va = I.v0 + (I.v1 - I.v0) * us[q], vb = I.v0 + (I.v1 - I.v0) * us[q + 1];
            const TfSample a = tf(va), b = tf(vb);
            auto sigma = [&](double x) { return a.sigma + (b.sigma - a.sigma) * x / len; };
            auto depth = [&](double x) {
                return a.sigma * x + (b.sigma - a.sigma) * x * x / (2 * len);
            };
            const double odStart = od;
            const double rgbA[3] = {a.r, a.g, a.b}, rgbB[3] = {b.r, b.g, b.b};
            const double total = depth(len);
            const int m = int(std::min(1e6, std::ceil(total / 0.05))) + 1;
            for (int k = 0; k < m; ++k) {
                const double x0 = len * k / m, x1 = len * (k + 1) / m;
                if (odStart + depth(x0) > 60) break;
                for (int ch = 0; ch < 3; ++ch) {
                    auto f = [&](double x) {
                        const double c = rgbA[ch] + (rgbB[ch] - rgbA[ch]) * x / len;
                        return c * sigma(x) * std::exp(-(odStart + depth(x)));
                    };
                    C[ch] += GL::integrate(f, x0, x1);
                }
            }
            od += total;
        }
    }
    return {C[0], C[1], C[2], -std::expm1(-od)};
}

Image referenceImage(const TetMesh& mesh, const RenderSettings& s) {
    const CameraFrame cam(s.camera, s.width, s.height);
    const ScalarField* field = mesh.findField(s.field);
    Image img(s.width, s.height);
    for (int j = 0; j < s.height; ++j)
        for (int i = 0; i < s.width; ++i) {
            const double X = cam.screenX(i), Y = cam.screenY(j);
            const Vec3d o = cam.origin(X, Y);
            const Vec3d d = normalize(cam.rawDirection(X, Y));
            const auto rgba = integrateIntervals(clipRay(mesh, *field, o, d), s.transferFunction);
            float* px = img.pixel(i, j);
            for (int c = 0; c < 4; ++c) px[c] = float(rgba[std::size_t(c)]);
        }
    return img;
}

double maxAbsDiff(const Image& a, const Image& b, const std::vector<bool>* skip) {
    double m = 0;
    for (std::size_t p = 0; p < std::size_t(a.width) * std::size_t(a.height); ++p) {
        if (skip && (*skip)[p]) continue;
        for (int c = 0; c < 4; ++c) {
            const double d =
                std::fabs(double(a.rgba[p * 4 + std::size_t(c)]) - b.rgba[p * 4 + std::size_t(c)]);
            if (std::isnan(d)) return INFINITY;
            m = std::max(m, d);
        }
    }
    return m;
}

}  // namespace tetcast::reftest
