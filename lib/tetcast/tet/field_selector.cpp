#include <tetcast/tet/field_selector.h>

#include <charconv>
#include <cmath>

#include <tetcast/core/error.h>

namespace tetcast {

namespace {
constexpr int kMagnitude = -1;

int parseComponent(std::string_view part, std::string_view selector, const ScalarField& f,
                   const TetMesh& mesh) {
    if (part == "magnitude" || part == "mag") return kMagnitude;
    int k = -1;
    if (part == "x" || part == "X") k = 0;
    if (part == "y" || part == "Y") k = 1;
    if (part == "z" || part == "Z") k = 2;
    if (k < 0) {
        const auto r = std::from_chars(part.data(), part.data() + part.size(), k);
        if (part.empty() || r.ec != std::errc() || r.ptr != part.data() + part.size() || k < 0)
            fail<ValueError>("field '", selector, "': unknown component '", part,
                             "' (expected magnitude, x, y, z or a component number; the mesh has: ",
                             describeFields(mesh), ")");
    }
    if (k >= f.components)
        fail<ValueError>("field '", selector, "': component ", k, " of '", f.name, "', which has ",
                         f.components, f.components == 1 ? " component" : " components", " (0 to ",
                         f.components - 1, ")");
    return k;
}
}  // namespace

std::string describeFields(const TetMesh& mesh) {
    std::string names;
    for (const auto& f : mesh.fields) {
        if (!names.empty()) names += ", ";
        names += f.name;
        if (f.components != 1) names += " (" + std::to_string(f.components) + " components)";
    }
    return names.empty() ? "no fields" : names;
}

const ScalarField& selectScalarField(const TetMesh& mesh, std::string_view selector,
                                     ScalarField& storage) {
    const ScalarField* f = mesh.findField(selector);
    int component = kMagnitude;
    bool asked = false;
    if (!f) {
        asked = true;
        const std::size_t colon = selector.rfind(':');
        if (colon != std::string_view::npos) f = mesh.findField(selector.substr(0, colon));
        if (!f)
            fail<ValueError>("field '", selector,
                             "' is not in the mesh (it has: ", describeFields(mesh), ")");
        component = parseComponent(selector.substr(colon + 1), selector, *f, mesh);
    }
    const std::size_t c = std::size_t(f->components);
    if (c == 1 && (!asked || component == 0)) return *f;
    const std::size_t n = f->tuples();
    storage.name = std::string(selector);
    storage.association = f->association;
    storage.components = 1;
    storage.values.resize(n);
    const double* v = f->values.data();
    if (component == kMagnitude) {
        for (std::size_t i = 0; i < n; ++i) {
            double s = 0;
            for (std::size_t k = 0; k < c; ++k) s += v[i * c + k] * v[i * c + k];
            storage.values[i] = c == 1 ? std::fabs(v[i]) : std::sqrt(s);
        }
    } else {
        for (std::size_t i = 0; i < n; ++i) storage.values[i] = v[i * c + std::size_t(component)];
    }
    return storage;
}

}  // namespace tetcast
