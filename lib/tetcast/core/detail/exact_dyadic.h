#pragma once
/// @file exact_dyadic.h
/// @brief Exact arithmetic on doubles for predicates: a value m * 2^e with an integer m.
///
/// Every finite double is one; sums, differences and products of them stay exact, so the sign
/// of any polynomial in doubles is computed without rounding. Slow (big integers): for the rare
/// cases a floating-point filter cannot decide. Include only from .cpp files (boost cpp_int).
#include <cmath>

#include <boost/multiprecision/cpp_int.hpp>

#include <tetcast/core/vec3.h>

namespace tetcast::exact {

struct Dyadic {
    boost::multiprecision::cpp_int m;
    int e = 0;
};

inline Dyadic dyadic(double x) {
    Dyadic d;
    if (x == 0.0) return d;
    int e;
    const double frac = std::frexp(x, &e);
    d.m = boost::multiprecision::cpp_int(static_cast<long long>(std::ldexp(frac, 53)));  // exact
    d.e = e - 53;
    return d;
}

inline Dyadic operator*(const Dyadic& a, const Dyadic& b) {
    Dyadic d;
    if (a.m.is_zero() || b.m.is_zero()) return d;
    d.m = a.m * b.m;
    d.e = a.e + b.e;
    return d;
}

inline Dyadic operator+(const Dyadic& a, const Dyadic& b) {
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

inline Dyadic operator-(const Dyadic& a) {
    Dyadic d = a;
    d.m = -d.m;
    return d;
}

inline Dyadic operator-(const Dyadic& a, const Dyadic& b) {
    return a + (-b);
}

/// -1, 0 or +1.
inline int sign(const Dyadic& d) {
    return d.m.sign();
}

struct Vec {
    Dyadic x, y, z;
};

inline Vec toExact(const Vec3d& v) {
    return {dyadic(v.x), dyadic(v.y), dyadic(v.z)};
}

inline Vec operator-(const Vec& a, const Vec& b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}

inline Vec cross(const Vec& a, const Vec& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

inline Dyadic dot(const Vec& a, const Vec& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

}  // namespace tetcast::exact
