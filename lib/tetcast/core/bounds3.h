#pragma once
/// @file bounds3.h
/// @brief Axis-aligned box; default-constructed empty (inverted), so `extend` needs no case.
#include <limits>

#include <tetcast/core/vec3.h>

namespace tetcast {

template <typename T>
struct Bounds3 {
    Vec3<T> lo{std::numeric_limits<T>::max(), std::numeric_limits<T>::max(),
               std::numeric_limits<T>::max()};
    Vec3<T> hi{std::numeric_limits<T>::lowest(), std::numeric_limits<T>::lowest(),
               std::numeric_limits<T>::lowest()};

    bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
    void extend(const Vec3<T>& p) {
        lo = min(lo, p);
        hi = max(hi, p);
    }
    void extend(const Bounds3& b) {
        lo = min(lo, b.lo);
        hi = max(hi, b.hi);
    }
    Vec3<T> diagonal() const { return hi - lo; }
    Vec3<T> center() const { return (lo + hi) * T(0.5); }
};

using Bounds3d = Bounds3<double>;

}  // namespace tetcast
