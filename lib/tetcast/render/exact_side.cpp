#include "exact_side.h"

#include <cmath>

#include <boost/multiprecision/cpp_int.hpp>

#include "tet_walk.h"

namespace tetcast::walk {

namespace {

using boost::multiprecision::cpp_int;

// m * 2^e: every double is one, and sums and products of them stay exact.
struct Dyadic {
    cpp_int m;
    int e = 0;
};

Dyadic dyadic(double x) {
    Dyadic d;
    if (x == 0.0) return d;
    int e;
    const double frac = std::frexp(x, &e);
    d.m = cpp_int(static_cast<long long>(std::ldexp(frac, 53)));  // exact
    d.e = e - 53;
    return d;
}

Dyadic operator*(const Dyadic& a, const Dyadic& b) {
    Dyadic d;
    if (a.m.is_zero() || b.m.is_zero()) return d;
    d.m = a.m * b.m;
    d.e = a.e + b.e;
    return d;
}

Dyadic operator+(const Dyadic& a, const Dyadic& b) {
    if (a.m.is_zero()) return b;
    if (b.m.is_zero()) return a;
    Dyadic d;
    if (a.e >= b.e) {
        d.m = (a.m << (a.e - b.e)) + b.m;
        d.e = b.e;
    } else {
        d.m = a.m + (b.m << (b.e - a.e));
        d.e = a.e;
    }
    return d;
}

Dyadic operator-(const Dyadic& a) {
    Dyadic d = a;
    d.m = -d.m;
    return d;
}

Dyadic operator-(const Dyadic& a, const Dyadic& b) {
    return a + (-b);
}

int sign(const Dyadic& d) {
    return d.m.sign();
}

struct V3 {
    Dyadic x, y, z;
};

V3 exact(const Vec3d& v) {
    return {dyadic(v.x), dyadic(v.y), dyadic(v.z)};
}

V3 cross(const V3& a, const V3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

V3 operator-(const V3& a, const V3& b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}

Dyadic dot(const V3& a, const V3& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

// Sign of c0 + X c1 + Y c2 with the tie rule; 0 only if all three vanish.
int tieBroken(const Dyadic& c0, const Dyadic& c1, const Dyadic& c2, const Dyadic& X,
              const Dyadic& Y) {
    if (const int s = sign(c0 + X * c1 + Y * c2)) return s;
    if (const int s = sign(c1)) return s;
    return sign(c2);
}

// The shifted eye / tilted view of View::computeVdfi (kept in step with it).
const Vec3d kEyeShift{1.0, 0.3183098861837907, 0.1591549430918953};

}  // namespace

int exactEdgeSign(const View& V, const Vec3d& A, const Vec3d& B, float X, float Y) {
    const V3 a = exact(A - V.O), b = exact(B - V.O);
    const V3 f = exact(V.f), r = exact(V.r), u = exact(V.u);
    const Dyadic x = dyadic(double(X)), y = dyadic(double(Y));
    const V3 ab = cross(a, b);
    const V3 e = b - a;
    if (!V.ortho) {
        if (const int s = tieBroken(dot(f, ab), dot(r, ab), dot(u, ab), x, y)) return s;
        const V3 w = cross(e, exact(kEyeShift));
        const int s = tieBroken(dot(f, w), dot(r, w), dot(u, w), x, y);
        if (s == 0) return 1;
        return V.eyeShiftSign < 0 ? -s : s;
    }
    const V3 d = cross(f, e);
    if (const int s = tieBroken(dot(f, ab), dot(r, d), dot(u, d), x, y)) return s;
    const V3 q = exact(V.r + V.u * kEyeShift.y);
    const V3 dq = cross(q, e);
    const int s = tieBroken(dot(q, ab), dot(r, dq), dot(u, dq), x, y);
    return s >= 0 ? 1 : -1;
}

}  // namespace tetcast::walk
