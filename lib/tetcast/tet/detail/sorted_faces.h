#pragma once
/// @file sorted_faces.h
/// @brief Internal: a tet's faces as ascending vertex triples, the key that matches them.
#include <utility>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast::detail {

/// The tet's vertex ids, ascending (a sorting network).
inline Tet sortedTet(Tet t) {
    auto order = [&](int i, int j) {
        if (t[std::size_t(j)] < t[std::size_t(i)]) std::swap(t[std::size_t(i)], t[std::size_t(j)]);
    };
    order(0, 1);
    order(2, 3);
    order(0, 2);
    order(1, 3);
    order(1, 2);
    return t;
}

/// The face opposite corner k, ascending: the sorted tet without t[k].
inline Triangle sortedFace(const Tet& t, const Tet& sorted, int k) {
    const Index skip = t[std::size_t(k)];
    Triangle f{};
    int n = 0;
    bool skipped = false;  // with a repeated vertex, drop one copy only
    for (Index v : sorted) {
        if (v == skip && !skipped) {
            skipped = true;
            continue;
        }
        if (n < 3) f[std::size_t(n++)] = v;
    }
    return f;
}

inline Triangle sortedFace(const Tet& t, int k) {
    return sortedFace(t, sortedTet(t), k);
}

}  // namespace tetcast::detail
