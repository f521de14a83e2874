#include <tetcast/tet/mesh_ops.h>

#include <utility>
#include <vector>

namespace tetcast {

void appendMesh(TetMesh& a, const TetMesh& b) {
    const Index base = Index(a.points.size());
    std::vector<ScalarField> kept;
    for (const auto& fa : a.fields) {
        const ScalarField* fb = b.findField(fa.name);
        if (!fb || fb->association != fa.association || fb->components != fa.components) continue;
        ScalarField f = fa;
        f.values.insert(f.values.end(), fb->values.begin(), fb->values.end());
        kept.push_back(std::move(f));
    }
    a.points.insert(a.points.end(), b.points.begin(), b.points.end());
    a.tets.reserve(a.tets.size() + b.tets.size());
    for (Tet t : b.tets) {
        for (Index& i : t) i += base;
        a.tets.push_back(t);
    }
    a.fields = std::move(kept);
}

void translateMesh(TetMesh& mesh, const Vec3d& offset) {
    for (auto& p : mesh.points) p += offset;
}

}  // namespace tetcast
