// tetcast.TetMesh: a tet grid whose arrays numpy sees without copies.
#include <cstring>
#include <limits>
#include <optional>

#include <pybind11/stl.h>

#include <tetcast/core/error.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/io/vtk_types.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_stats.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>

#include "bindings.h"

namespace tetcast::py {

// The views below reinterpret the vectors' storage as (N, 3) doubles and (M, 4) int32.
static_assert(sizeof(Vec3d) == 3 * sizeof(double), "Vec3d must be three packed doubles");
static_assert(sizeof(Tet) == 4 * sizeof(Index), "Tet must be four packed Index");

namespace {

using DoubleArray = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>;
using Int64Array = pyb::array_t<std::int64_t, pyb::array::c_style | pyb::array::forcecast>;

const char* associationName(FieldAssociation a) {
    return a == FieldAssociation::Point ? "point" : "cell";
}

std::optional<FieldAssociation> parseAssociation(const pyb::object& text,
                                                 const std::string& field) {
    if (text.is_none()) return std::nullopt;
    const auto s = text.cast<std::string>();
    if (s == "point") return FieldAssociation::Point;
    if (s == "cell") return FieldAssociation::Cell;
    fail<ValueError>("field '", field, "': association '", s, "' (expected 'point' or 'cell')");
}

std::vector<Vec3d> pointsFromArray(const pyb::handle& obj) {
    const auto a = DoubleArray::ensure(obj);
    if (!a) throw pyb::type_error("points: expected an (N, 3) array of numbers");
    if (a.ndim() != 2 || a.shape(1) != 3)
        fail<ValueError>("points: expected shape (N, 3), got ",
                         pyb::str(obj.attr("shape")).cast<std::string>());
    if (a.shape(0) > kMaxElements)
        fail<ValueError>("points: ", a.shape(0), " vertices is too many");
    std::vector<Vec3d> points(std::size_t(a.shape(0)));
    if (!points.empty())
        std::memcpy(static_cast<void*>(points.data()), a.data(), points.size() * sizeof(Vec3d));
    return points;
}

std::vector<Tet> tetsFromArray(const pyb::handle& obj) {
    const pyb::array raw = pyb::array::ensure(obj);
    if (!raw) throw pyb::type_error("tets: expected an (M, 4) array of integers");
    // A float array would be truncated silently by a cast; demand integers.
    const char kind = raw.dtype().kind();
    if (kind != 'i' && kind != 'u')
        fail<ValueError>("tets: expected an integer array, got dtype ",
                         pyb::str(raw.dtype()).cast<std::string>());
    const auto a = Int64Array::ensure(raw);
    if (a.ndim() != 2 || a.shape(1) != 4)
        fail<ValueError>("tets: expected shape (M, 4), got ",
                         pyb::str(raw.attr("shape")).cast<std::string>());
    if (a.shape(0) > kMaxElements) fail<ValueError>("tets: ", a.shape(0), " tets is too many");
    std::vector<Tet> tets(std::size_t(a.shape(0)));
    const std::int64_t* src = a.data();
    for (std::size_t t = 0; t < tets.size(); ++t)
        for (int k = 0; k < 4; ++k) {
            const std::int64_t v = src[4 * t + std::size_t(k)];
            if (v < std::numeric_limits<Index>::min() || v > std::numeric_limits<Index>::max())
                fail<ValueError>("tets: tet ", t, " has vertex id ", v,
                                 " outside the 32-bit range");
            tets[t][std::size_t(k)] = Index(v);
        }
    return tets;
}

// A 1-D array (a scalar) or an (n, c) array (a vector or tensor of c components).
struct FieldValues {
    std::vector<double> values;
    int components = 1;
};

FieldValues valuesFromArray(const pyb::handle& obj, const std::string& field) {
    const auto a = DoubleArray::ensure(obj);
    if (!a) throw pyb::type_error("field '" + field + "': expected a 1-D array of numbers");
    if (a.ndim() != 1 && !(a.ndim() == 2 && a.shape(1) >= 1 && a.shape(1) <= kMaxFieldComponents))
        fail<ValueError>("field '", field,
                         "': expected a 1-D array or an (n, components) array, got shape ",
                         pyb::str(a.attr("shape")).cast<std::string>());
    return {std::vector<double>(a.data(), a.data() + a.size()),
            a.ndim() == 2 ? int(a.shape(1)) : 1};
}

// Point if there is one value per vertex, cell if one per tet; ambiguous when both counts match.
FieldAssociation inferAssociation(const TetMesh& mesh, const std::string& field, std::size_t n,
                                  std::optional<FieldAssociation> given) {
    if (given) {
        const std::size_t expected =
            *given == FieldAssociation::Point ? mesh.numPoints() : mesh.numTets();
        if (n != expected)
            fail<ValueError>("field '", field, "': ", n, " values, expected ", expected, " for a ",
                             associationName(*given), " field");
        return *given;
    }
    const bool point = n == mesh.numPoints(), cell = n == mesh.numTets();
    if (point && cell)
        fail<ValueError>("field '", field, "': ", n,
                         " values fit both the vertices and the tets; pass association='point' or "
                         "'cell' (or a (values, 'point') tuple)");
    if (!point && !cell)
        fail<ValueError>("field '", field, "': ", n, " values, expected ", mesh.numPoints(),
                         " (one per vertex) or ", mesh.numTets(), " (one per tet)");
    return point ? FieldAssociation::Point : FieldAssociation::Cell;
}

// Adds or replaces a field without freeing a buffer a numpy view may still point at.
void setField(PyMesh& pm, const std::string& name, FieldValues v,
              std::optional<FieldAssociation> given) {
    if (name.empty()) fail<ValueError>("a field needs a non-empty name");
    const FieldAssociation a =
        inferAssociation(pm.mesh, name, v.values.size() / std::size_t(v.components), given);
    if (ScalarField* f = pm.mesh.findField(name)) {
        if (f->values.size() == v.values.size() && f->components == v.components) {
            std::copy(v.values.begin(), v.values.end(), f->values.begin());
            f->association = a;
            return;
        }
        pm.retired.push_back(std::move(f->values));
        f->values.clear();
    }
    pm.mesh.addField(name, a, std::move(v.values), v.components);
}

void setFieldFromPython(PyMesh& pm, const std::string& name, const pyb::handle& value,
                        const pyb::object& association) {
    // A (values, association) tuple names the association explicitly.
    if (pyb::isinstance<pyb::tuple>(value) && pyb::len(value) == 2 &&
        pyb::isinstance<pyb::str>(value[pyb::int_(1)])) {
        if (!association.is_none()) fail<ValueError>("field '", name, "': association given twice");
        const pyb::tuple t = pyb::reinterpret_borrow<pyb::tuple>(value);
        setField(pm, name, valuesFromArray(t[0], name), parseAssociation(t[1], name));
        return;
    }
    setField(pm, name, valuesFromArray(value, name), parseAssociation(association, name));
}

pyb::array pointsView(const pyb::object& self) {
    auto& p = self.cast<PyMesh&>().mesh.points;
    return pyb::array_t<double>({pyb::ssize_t(p.size()), pyb::ssize_t(3)},
                                {pyb::ssize_t(sizeof(Vec3d)), pyb::ssize_t(sizeof(double))},
                                reinterpret_cast<double*>(p.data()), self);
}

pyb::array tetsView(const pyb::object& self) {
    auto& t = self.cast<PyMesh&>().mesh.tets;
    return pyb::array_t<Index>({pyb::ssize_t(t.size()), pyb::ssize_t(4)},
                               {pyb::ssize_t(sizeof(Tet)), pyb::ssize_t(sizeof(Index))},
                               reinterpret_cast<Index*>(t.data()), self);
}

pyb::dict fieldsView(const pyb::object& self) {
    auto& pm = self.cast<PyMesh&>();
    pyb::dict d;
    for (auto& f : pm.mesh.fields) {
        if (f.components == 1)
            d[pyb::str(f.name)] =
                pyb::array_t<double>({pyb::ssize_t(f.values.size())},
                                     {pyb::ssize_t(sizeof(double))}, f.values.data(), self);
        else  // a vector or tensor: one row per vertex or tet
            d[pyb::str(f.name)] = pyb::array_t<double>(
                {pyb::ssize_t(f.tuples()), pyb::ssize_t(f.components)},
                {pyb::ssize_t(sizeof(double)) * f.components, pyb::ssize_t(sizeof(double))},
                f.values.data(), self);
    }
    return d;
}

pyb::dict reportToDict(const ValidationReport& r) {
    pyb::dict d;
    d["inverted_fixed"] = r.invertedFixed;
    d["zero_volume"] = r.zeroVolume;
    d["non_finite_points"] = r.nonFinitePoints;
    d["non_finite_values"] = r.nonFiniteValues;
    d["zero_volume_tets"] = r.zeroVolumeTets;
    return d;
}

pyb::tuple boundsTuple(const Bounds3d& b) {
    return pyb::make_tuple(pyb::make_tuple(b.lo.x, b.lo.y, b.lo.z),
                           pyb::make_tuple(b.hi.x, b.hi.y, b.hi.z));
}

pyb::dict statsToDict(const MeshStats& s) {
    pyb::dict d;
    d["vertices"] = s.vertices;
    d["tets"] = s.tets;
    d["faces"] = s.faces;
    d["boundary_faces"] = s.boundaryFaces;
    d["components"] = s.components;
    d["bounds"] = s.vertices ? pyb::object(boundsTuple(s.bounds)) : pyb::object(pyb::none());
    pyb::list fields;
    for (const auto& f : s.fields) {
        pyb::dict fd;
        fd["name"] = f.name;
        fd["association"] = associationName(f.association);
        fd["components"] = f.components;
        fd["min"] = f.min;
        fd["max"] = f.max;
        fd["non_finite"] = f.nonFinite;
        fields.append(fd);
    }
    d["fields"] = fields;
    d["min_volume"] = s.minVolume;
    d["max_volume"] = s.maxVolume;
    d["total_volume"] = s.totalVolume;
    d["min_dihedral_deg"] = s.minDihedralDeg;
    d["max_dihedral_deg"] = s.maxDihedralDeg;
    d["zero_volume_tets"] = s.zeroVolumeTets;
    d["inverted_tets"] = s.invertedTets;
    d["mesh_bytes"] = s.meshBytes;
    d["topology_bytes"] = s.topologyBytes;
    return d;
}

VtuEncoding parseEncoding(const std::string& s) {
    if (s == "ascii") return VtuEncoding::Ascii;
    if (s == "binary") return VtuEncoding::Binary;
    if (s == "appended") return VtuEncoding::Appended;
    fail<ValueError>("encoding '", s, "' (expected 'ascii', 'binary' or 'appended')");
}

Vec3d vec3Arg(const std::vector<double>& v, const char* name) {
    if (v.size() != 3) fail<ValueError>(name, ": expected 3 numbers");
    return {v[0], v[1], v[2]};
}

}  // namespace

pyb::object wrapMesh(TetMesh&& mesh, nlohmann::json report) {
    auto pm = std::make_shared<PyMesh>();
    pm->mesh = std::move(mesh);
    pm->report = std::move(report);
    return pyb::cast(pm);
}

void bindMesh(pyb::module_& m) {
    pyb::class_<PyMesh, std::shared_ptr<PyMesh>> cls(m, "TetMesh", R"doc(
An unstructured tetrahedral grid: vertices, tets and named scalar fields.

The constructor copies its arguments into the mesh. The properties ``points``, ``tets`` and
``fields`` are numpy views of the mesh's own storage (no copy): writing into them changes the
mesh, and each view keeps the mesh alive. Array sizes never change after construction; use
``add_field``/``remove_field`` for fields.

Args:
    points: (N, 3) array of vertex positions (converted to float64).
    tets: (M, 4) integer array of vertex ids (stored as int32).
    fields: dict name -> values; values is an (N,) array (point field, linear in each tet), an
        (M,) array (cell field, constant per tet), or a tuple (values, 'point'|'cell') when
        N == M makes the association ambiguous.
)doc");
    cls.def(pyb::init(
                [](const pyb::object& points, const pyb::object& tets, const pyb::object& fields) {
                    auto pm = std::make_shared<PyMesh>();
                    if (!points.is_none()) pm->mesh.points = pointsFromArray(points);
                    if (!tets.is_none()) pm->mesh.tets = tetsFromArray(tets);
                    if (!fields.is_none())
                        for (const auto& kv : fields.cast<pyb::dict>())
                            setFieldFromPython(*pm, kv.first.cast<std::string>(), kv.second,
                                               pyb::none());
                    return pm;
                }),
            pyb::arg("points") = pyb::none(), pyb::arg("tets") = pyb::none(),
            pyb::arg("fields") = pyb::none());

    cls.def_property_readonly("points", &pointsView,
                              "(N, 3) float64 view of the vertex positions (no copy; writable).");
    cls.def_property_readonly("tets", &tetsView,
                              "(M, 4) int32 view of the tets' vertex ids (no copy; writable).");
    cls.def_property_readonly(
        "fields", &fieldsView,
        "dict name -> float64 view of the field's values (no copy; writable). "
        "(N,) for point fields, (M,) for cell fields.");
    cls.def_property_readonly(
        "field_associations",
        [](const PyMesh& pm) {
            pyb::dict d;
            for (const auto& f : pm.mesh.fields)
                d[pyb::str(f.name)] = associationName(f.association);
            return d;
        },
        "dict name -> 'point' or 'cell'.");
    cls.def_property_readonly(
        "num_points", [](const PyMesh& pm) { return pm.mesh.numPoints(); }, "Number of vertices.");
    cls.def_property_readonly(
        "num_tets", [](const PyMesh& pm) { return pm.mesh.numTets(); }, "Number of tets.");
    cls.def_property_readonly(
        "bounds",
        [](const PyMesh& pm) -> pyb::object {
            if (pm.mesh.points.empty()) return pyb::none();
            return boundsTuple(pm.mesh.bounds());
        },
        "((xmin, ymin, zmin), (xmax, ymax, zmax)) of the vertices, or None for no vertices.");
    cls.def_property_readonly(
        "read_report", [](const PyMesh& pm) { return jsonToPython(pm.readReport); },
        "What TetMesh.load read (cells_read by VTK type, tets_made, steiner_points, notes), "
        "else None.");
    cls.def_property_readonly(
        "conversion_report", [](const PyMesh& pm) { return jsonToPython(pm.report); },
        "The report (a dict) of the mesh2tet or vdb2tet call that made this mesh, else None.");

    cls.def(
        "add_field",
        [](PyMesh& pm, const std::string& name, const pyb::object& values,
           const pyb::object& association) { setFieldFromPython(pm, name, values, association); },
        pyb::arg("name"), pyb::arg("values"), pyb::arg("association") = pyb::none(),
        R"doc(
Adds or replaces a field (the values are copied).

Args:
    name: field name.
    values: (N,) or (M,) array, an (N, C) or (M, C) array for a vector or tensor of C
        components (a scene's "field" then names "name", its magnitude, or "name:x", "name:K"),
        or a (values, association) tuple.
    association: 'point', 'cell' or None to infer it from the length.

Raises:
    tetcast.ValueError: if the length fits neither the vertices nor the tets, or both.
)doc");
    cls.def(
        "remove_field",
        [](PyMesh& pm, const std::string& name) {
            auto& fs = pm.mesh.fields;
            for (auto it = fs.begin(); it != fs.end(); ++it)
                if (it->name == name) {
                    pm.retired.push_back(std::move(it->values));
                    fs.erase(it);
                    return;
                }
            fail<ValueError>("no field '", name, "'");
        },
        pyb::arg("name"),
        "Removes a field. Raises tetcast.ValueError if there is none of that name.");

    cls.def_static(
        "load",
        [](const pyb::object& path) {
            const std::string p = pathArg(path);
            TetMesh mesh;
            MeshReadReport read;
            {
                pyb::gil_scoped_release release;
                mesh = readMesh(p, &read);
            }
            // What the reader left out is said, as the CLI says it.
            const pyb::object warn = pyb::module_::import("warnings").attr("warn");
            for (const std::string& note : read.notes) warn(note);
            pyb::object out = wrapMesh(std::move(mesh));
            nlohmann::json cells = nlohmann::json::object();
            for (std::size_t t = 0; t < read.cellsOfType.size(); ++t)
                if (read.cellsOfType[t] > 0)
                    cells[vtkCellTypeName(std::int64_t(t))] = read.cellsOfType[t];
            out.cast<PyMesh&>().readReport = {{"cells_read", cells},
                                              {"tets_made", read.tetsMade},
                                              {"steiner_points", read.steinerPoints},
                                              {"notes", read.notes}};
            return out;
        },
        pyb::arg("path"), R"doc(
Reads a grid: .vtu, .vts, .vtr, .vti (VTK XML), .vtk (legacy), or a TetGen .node/.ele pair
(by extension). Cells other than tets (hexahedra, wedges, pyramids, quadratic cells) become
tets; vector and tensor arrays are kept ((n, components) arrays in `fields`). What the reader
skipped is given as Python warnings and in `read_report`.

Raises:
    tetcast.IoError: naming the file and the problem.
)doc");
    cls.def(
        "save",
        [](const PyMesh& pm, const pyb::object& path, const std::string& encoding, bool compress,
           bool legacyBinary, bool float64Fields) {
            MeshWriteOptions o;
            o.vtuEncoding = parseEncoding(encoding);
            o.compress = compress;
            o.legacyBinary = legacyBinary;
            o.float64Fields = float64Fields;
            const std::string p = pathArg(path);
            pyb::gil_scoped_release release;
            writeMesh(pm.mesh, p, o);
        },
        pyb::arg("path"), pyb::arg("encoding") = "appended", pyb::arg("compress") = true,
        pyb::arg("legacy_binary") = true, pyb::arg("float64_fields") = true, R"doc(
Writes the mesh, the format chosen by the extension (.vtu, .vtk, .node/.ele). Atomic: the file
appears complete or not at all.

Args:
    path: output file.
    encoding: .vtu arrays as 'ascii', 'binary' (inline base64) or 'appended' (raw, fastest).
    compress: zlib-compress .vtu binary/appended data.
    legacy_binary: .vtk legacy as BINARY (else ASCII).
    float64_fields: fields as Float64 (else Float32, lossy).

Raises:
    tetcast.IoError: naming the file.
)doc");
    cls.def(
        "validate",
        [](PyMesh& pm, bool allowNonFinite, bool fixOrientation, bool checkFaces,
           const std::string& name, int threads) {
            ValidationOptions o;
            o.allowNonFinite = allowNonFinite;
            o.fixOrientation = fixOrientation;
            o.checkFaces = checkFaces;
            o.name = name;
            o.threads = threads;
            ValidationReport r;
            {
                pyb::gil_scoped_release release;
                r = validateMesh(pm.mesh, o);
            }
            return reportToDict(r);
        },
        pyb::arg("allow_non_finite") = false, pyb::arg("fix_orientation") = true,
        pyb::arg("check_faces") = true, pyb::arg("name") = "", pyb::arg("threads") = 0, R"doc(
Checks the mesh and fixes what can be fixed, in place (inverted tets get two corners swapped).

Returns:
    dict with inverted_fixed, zero_volume, non_finite_points, non_finite_values and
    zero_volume_tets (the first few ids).

Raises:
    tetcast.ValueError: naming the first bad element (a field of the wrong length, non-finite
        values, ids out of range, repeated vertices, duplicate tets, a face shared by more
        than two tets).
)doc");
    cls.def(
        "info",
        [](const PyMesh& pm, int threads) {
            MeshStats s;
            {
                pyb::gil_scoped_release release;
                const Topology topo = buildTopology(pm.mesh, threads);
                s = computeMeshStats(pm.mesh, topo, threads);
            }
            return statsToDict(s);
        },
        pyb::arg("threads") = 0, R"doc(
Summary figures, as printed by `tetcast info`: vertices, tets, faces, boundary_faces,
components, bounds, fields (name, association, min, max, non_finite), tet volumes and dihedral
angles, zero-volume and inverted tets, memory.

Raises:
    tetcast.ValueError: if the topology cannot be built (a face shared by more than two tets,
        ids out of range).
)doc");
    cls.def(
        "copy",
        [](const PyMesh& pm) {
            TetMesh copy = pm.mesh;
            return wrapMesh(std::move(copy), pm.report);
        },
        "A deep copy (new arrays).");
    cls.def_property_readonly(
        "memory_bytes", [](const PyMesh& pm) { return pm.mesh.memoryBytes(); },
        "Bytes held by the mesh's arrays.");
    cls.def("__repr__", [](const PyMesh& pm) {
        std::string fields;
        for (const auto& f : pm.mesh.fields)
            fields += (fields.empty() ? "" : ", ") + ("'" + f.name + "' (") +
                      associationName(f.association) + ")";
        return "<tetcast.TetMesh " + std::to_string(pm.mesh.numPoints()) + " points, " +
               std::to_string(pm.mesh.numTets()) + " tets, fields [" + fields + "]>";
    });

    cls.def_static(
        "box_grid",
        [](int nx, int ny, int nz, const std::vector<double>& lo, const std::vector<double>& hi,
           const std::string& split) {
            if (split != "five" && split != "six")
                fail<ValueError>("split '", split, "' (expected 'five' or 'six')");
            return wrapMesh(makeBoxGrid(nx, ny, nz, vec3Arg(lo, "lo"), vec3Arg(hi, "hi"),
                                        split == "five" ? CubeSplit::Five : CubeSplit::Six));
        },
        pyb::arg("nx"), pyb::arg("ny"), pyb::arg("nz"),
        pyb::arg("lo") = std::vector<double>{0, 0, 0},
        pyb::arg("hi") = std::vector<double>{1, 1, 1}, pyb::arg("split") = "six", R"doc(
An nx*ny*nz grid of cubes over the box [lo, hi], each cube split into 'five' or 'six' tets;
(nx+1)(ny+1)(nz+1) vertices in x-fastest order, no fields.
)doc");
    cls.def_static(
        "ball",
        [](int n, double radius, const std::vector<double>& center) {
            return wrapMesh(makeBall(n, radius, vec3Arg(center, "center")));
        },
        pyb::arg("n"), pyb::arg("radius") = 1.0, pyb::arg("center") = std::vector<double>{0, 0, 0},
        "A tetrahedralized ball made from the (2n)^3 Kuhn grid of a cube, no fields.");
}

}  // namespace tetcast::py
