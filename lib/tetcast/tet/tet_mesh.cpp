#include <tetcast/tet/tet_mesh.h>

#include <cmath>

#include <tetcast/core/error.h>
#include <tetcast/core/detail/exact_dyadic.h>
#include <tetcast/tet/detail/orient3d_filter.h>

namespace tetcast {

const ScalarField* TetMesh::findField(std::string_view name) const {
    for (const auto& f : fields)
        if (f.name == name) return &f;
    return nullptr;
}

ScalarField* TetMesh::findField(std::string_view name) {
    for (auto& f : fields)
        if (f.name == name) return &f;
    return nullptr;
}

ScalarField& TetMesh::addField(std::string name, FieldAssociation association,
                               std::vector<double> values, int components) {
    if (components < 1 || components > kMaxFieldComponents)
        fail<ValueError>("field '", name, "': ", components, " components (1 to ",
                         kMaxFieldComponents, " allowed)");
    const std::size_t expected =
        (association == FieldAssociation::Point ? points.size() : tets.size()) *
        std::size_t(components);
    if (values.size() != expected)
        fail<ValueError>("field '", name, "': ", values.size(), " values, expected ", expected,
                         " (", components == 1 ? "one" : std::to_string(components),
                         association == FieldAssociation::Point ? " per vertex)" : " per tet)");
    if (ScalarField* f = findField(name)) {
        f->association = association;
        f->values = std::move(values);
        f->components = components;
        return *f;
    }
    fields.push_back({std::move(name), association, std::move(values), components});
    return fields.back();
}

std::vector<std::string> TetMesh::fieldNames() const {
    std::vector<std::string> names;
    for (const auto& f : fields) names.push_back(f.name);
    return names;
}

Bounds3d TetMesh::bounds() const {
    Bounds3d b;
    for (const auto& p : points) b.extend(p);
    return b;
}

std::size_t TetMesh::memoryBytes() const {
    std::size_t bytes = points.capacity() * sizeof(Vec3d) + tets.capacity() * sizeof(Tet);
    for (const auto& f : fields) bytes += f.values.capacity() * sizeof(double) + f.name.capacity();
    return bytes;
}

namespace {
int orient3dExact(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
    using namespace exact;
    const Vec A = toExact(a);
    return sign(dot(toExact(b) - A, cross(toExact(c) - A, toExact(d) - A)));
}
}  // namespace

int orient3dFiltered(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
    const Vec3d u = b - a, v = c - a, w = d - a;
    const double det = u.x * (v.y * w.z - v.z * w.y) - u.y * (v.x * w.z - v.z * w.x) +
                       u.z * (v.x * w.y - v.y * w.x);
    const double perm = std::fabs(u.x) * (std::fabs(v.y * w.z) + std::fabs(v.z * w.y)) +
                        std::fabs(u.y) * (std::fabs(v.x * w.z) + std::fabs(v.z * w.x)) +
                        std::fabs(u.z) * (std::fabs(v.x * w.y) + std::fabs(v.y * w.x));
    // Bound on the rounding error of det computed from the rounded differences u, v, w,
    // plus the error of forming the differences themselves (hence the generous constant).
    const double bound = 1.0e-14 * perm;
    if (det > bound) return 1;
    if (det < -bound) return -1;
    return 0;
}

int orient3dSign(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
    if (const int s = orient3dFiltered(a, b, c, d)) return s;
    if (!std::isfinite(orient3dFast(a, b, c, d))) return 0;
    return orient3dExact(a, b, c, d);
}

}  // namespace tetcast
