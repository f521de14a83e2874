#pragma once
/// @file keep_tets.h
/// @brief Cuts a generated grid down to a shape: the tets whose centroid passes a test.
#include <cstddef>
#include <functional>
#include <utility>
#include <vector>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast::test {

/// The tets of `m` for which keep(tet, centroid) holds, in order, the vertices no kept tet
/// uses dropped, every field kept (cut to the kept tets and vertices).
inline TetMesh keepTets(const TetMesh& m,
                        const std::function<bool(std::size_t tet, const Vec3d& centroid)>& keep) {
    TetMesh out;
    std::vector<Index> remap(m.points.size(), kNoIndex);
    std::vector<std::size_t> keptTets;
    for (std::size_t t = 0; t < m.tets.size(); ++t) {
        Vec3d c{};
        for (Index i : m.tets[t]) c += m.points[std::size_t(i)];
        if (!keep(t, c * 0.25)) continue;
        Tet tet = m.tets[t];
        for (Index& i : tet) {
            if (remap[std::size_t(i)] == kNoIndex) {
                remap[std::size_t(i)] = Index(out.points.size());
                out.points.push_back(m.points[std::size_t(i)]);
            }
            i = remap[std::size_t(i)];
        }
        out.tets.push_back(tet);
        keptTets.push_back(t);
    }
    for (const ScalarField& f : m.fields) {
        std::vector<double> v;
        if (f.association == FieldAssociation::Cell) {
            for (std::size_t t : keptTets) v.push_back(f.values[t]);
        } else {
            v.assign(out.points.size(), 0.0);
            for (std::size_t i = 0; i < m.points.size(); ++i)
                if (remap[i] != kNoIndex) v[std::size_t(remap[i])] = f.values[i];
        }
        out.addField(f.name, f.association, std::move(v));
    }
    return out;
}

}  // namespace tetcast::test
