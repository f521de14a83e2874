#include <tetcast/render/detail/exact_side.h>

#include <tetcast/core/detail/exact_dyadic.h>

#include <tetcast/render/detail/tet_walk.h>

namespace tetcast::walk {

namespace {

using namespace exact;

// Sign of c0 + X c1 + Y c2 with the tie rule; 0 only if all three vanish.
int tieBroken(const Dyadic& c0, const Dyadic& c1, const Dyadic& c2, const Dyadic& X,
              const Dyadic& Y) {
    if (const int s = sign(c0 + X * c1 + Y * c2)) return s;
    if (const int s = sign(c1)) return s;
    return sign(c2);
}

}  // namespace

int exactEdgeSign(const View& V, const Vec3d& A, const Vec3d& B, float X, float Y) {
    const Vec a = toExact(A - V.O), b = toExact(B - V.O);
    const Vec f = toExact(V.f), r = toExact(V.r), u = toExact(V.u);
    const Dyadic x = dyadic(double(X)), y = dyadic(double(Y));
    const Vec ab = cross(a, b);
    const Vec e = b - a;
    if (!V.ortho) {
        if (const int s = tieBroken(dot(f, ab), dot(r, ab), dot(u, ab), x, y)) return s;
        const Vec w = cross(e, toExact(kEyeShift));
        const int s = tieBroken(dot(f, w), dot(r, w), dot(u, w), x, y);
        if (s == 0) return 1;
        return V.eyeShiftSign < 0 ? -s : s;
    }
    const Vec d = cross(f, e);
    if (const int s = tieBroken(dot(f, ab), dot(r, d), dot(u, d), x, y)) return s;
    const Vec q = toExact(V.r + V.u * kEyeShift.y);
    const Vec dq = cross(q, e);
    const int s = tieBroken(dot(q, ab), dot(r, dq), dot(u, dq), x, y);
    return s >= 0 ? 1 : -1;
}

}  // namespace tetcast::walk
