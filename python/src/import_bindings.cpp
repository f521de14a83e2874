// tetcast.mesh2tet and tetcast.vdb2tet: the converters of the tools, for Python.
#include <cmath>
#include <optional>

#include <pybind11/stl.h>

#include <tetcast/core/error.h>
#include <tetcast/io/mesh_io.h>
#ifdef TETCAST_PY_HAVE_MESH2TET
#include <tetcast/import/surface_reader.h>
#include <tetcast/import/surface_to_tet.h>
#endif
#ifdef TETCAST_PY_HAVE_VDB2TET
#include <tetcast/import/vdb_example.h>
#include <tetcast/import/vdb_import.h>
#include <tetcast/render/scene.h>
#endif

#include "bindings.h"

namespace tetcast::py {

namespace {

[[maybe_unused]] std::optional<std::string> outArg(const pyb::object& out) {
    if (out.is_none()) return std::nullopt;
    return pathArg(out);
}

#ifdef TETCAST_PY_HAVE_MESH2TET

/// surfaceToTet (the tool's conversion) plus VDB sampling, with the tool's JSON report.
TetMesh convertSurface(const SurfaceMesh& surface, const std::string& what,
                       const SurfaceToTetOptions& o, const std::string& sampleVdb,
                       const std::vector<std::string>& grids, nlohmann::json& report) {
    if (!grids.empty() && sampleVdb.empty()) fail<ValueError>("grids needs sample=FILE.vdb");
#ifndef TETCAST_PY_HAVE_VDB2TET
    if (!sampleVdb.empty())
        fail<ValueError>("sample: this tetcast was built without the VDB importer");
#endif
    SurfaceToTetReport r;
    TetMesh mesh = surfaceToTet(surface, what, o, &r);
#ifdef TETCAST_PY_HAVE_VDB2TET
    if (!sampleVdb.empty()) sampleVdbGrids(mesh, sampleVdb, grids, o.threads);
#endif
    report = r.toJson(mesh, o);
    report["input"] = what;
    if (r.targetMissed) report["warning"] = "target_tets: " + r.targetMessage;
    return mesh;
}

SurfaceMesh surfaceFromArrays(const pyb::handle& points, const pyb::handle& triangles) {
    using DoubleArray = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>;
    using IntArray = pyb::array_t<std::int64_t, pyb::array::c_style | pyb::array::forcecast>;
    const auto p = DoubleArray::ensure(points);
    const auto t = IntArray::ensure(triangles);
    if (!p || p.ndim() != 2 || p.shape(1) != 3)
        fail<ValueError>("surface: points must have shape (N, 3)");
    if (!t || t.ndim() != 2 || t.shape(1) != 3)
        fail<ValueError>("surface: triangles must have shape (T, 3)");
    if (p.shape(0) > kMaxElements || t.shape(0) > kMaxElements)
        fail<ValueError>("surface: too many elements");
    SurfaceMesh s;
    s.points.resize(std::size_t(p.shape(0)));
    for (std::size_t i = 0; i < s.points.size(); ++i)
        s.points[i] = {p.data()[3 * i], p.data()[3 * i + 1], p.data()[3 * i + 2]};
    s.triangles.resize(std::size_t(t.shape(0)));
    for (std::size_t i = 0; i < s.triangles.size(); ++i)
        for (std::size_t k = 0; k < 3; ++k) {
            const std::int64_t v = t.data()[3 * i + k];
            if (v < 0 || v >= p.shape(0))
                fail<ValueError>("surface: triangle ", i, " has vertex ", v, " out of range [0, ",
                                 p.shape(0), ")");
            s.triangles[i][k] = Index(v);
        }
    return s;
}

#endif  // TETCAST_PY_HAVE_MESH2TET

#ifdef TETCAST_PY_HAVE_VDB2TET
nlohmann::json vdbReportJson(const VdbToTetReport& r, const std::string& input,
                             const std::string& mode) {
    nlohmann::json j = r.toJson();
    j["input"] = input;
    j["mode"] = mode;
    return j;
}
#endif

}  // namespace

void bindImport(pyb::module_& m) {
#ifdef TETCAST_PY_HAVE_MESH2TET
    m.attr("HAVE_MESH2TET") = true;
    m.def(
        "mesh2tet",
        [](const pyb::object& surfaceObj, const pyb::object& out, double quality, double maxVolume,
           std::int64_t targetTets, bool preserveSurface, const std::vector<std::string>& analytic,
           const pyb::object& fields, const pyb::object& sample,
           const std::vector<std::string>& grids, int threads) {
            SurfaceToTetOptions o;
            o.quality = quality;
            o.maxVolume = maxVolume;
            o.targetTets = targetTets;
            o.preserveSurface = preserveSurface;
            o.threads = threads;
            for (const auto& kind : analytic) o.analyticFields.emplace_back(kind, kind);
            if (!fields.is_none())
                for (const auto& kv : fields.cast<pyb::dict>())
                    o.analyticFields.emplace_back(kv.first.cast<std::string>(),
                                                  kv.second.cast<std::string>());
            const std::string sampleVdb = sample.is_none() ? "" : pathArg(sample);
            std::string input = "surface";
            std::optional<SurfaceMesh> given;
            if (pyb::isinstance<pyb::tuple>(surfaceObj) && pyb::len(surfaceObj) == 2)
                given = surfaceFromArrays(surfaceObj[pyb::int_(0)], surfaceObj[pyb::int_(1)]);
            else
                input = pathArg(surfaceObj);
            const std::optional<std::string> outPath = outArg(out);
            nlohmann::json report;
            TetMesh mesh;
            {
                pyb::gil_scoped_release release;
                const SurfaceMesh surface = given ? std::move(*given) : readSurface(input);
                mesh = convertSurface(surface, input, o, sampleVdb, grids, report);
                if (outPath) writeMesh(mesh, *outPath);
            }
            if (report.contains("warning"))
                PyErr_WarnEx(PyExc_UserWarning, report["warning"].get<std::string>().c_str(), 1);
            if (outPath) report["output"] = *outPath;
            return wrapMesh(std::move(mesh), std::move(report));
        },
        pyb::arg("surface"), pyb::arg("out") = pyb::none(), pyb::arg("quality") = 0.0,
        pyb::arg("max_volume") = 0.0, pyb::arg("target_tets") = 0,
        pyb::arg("preserve_surface") = true, pyb::arg("analytic") = std::vector<std::string>{},
        pyb::arg("fields") = pyb::none(), pyb::arg("sample") = pyb::none(),
        pyb::arg("grids") = std::vector<std::string>{}, pyb::arg("threads") = 0, R"doc(
Tetrahedralizes a closed triangle surface with TetGen, as `tetcast mesh2tet` does.

Args:
    surface: an OFF/OBJ/PLY/STL file, or a tuple (points (N, 3), triangles (T, 3)) wound
        counter-clockwise seen from outside.
    out: if given, the mesh is also written there (.vtu, .vtk, .node), atomically.
    quality: radius-edge ratio bound (>= 1, TetGen -q); 0 = no quality refinement.
    max_volume: maximum tet volume (TetGen -a); 0 = none.
    target_tets: aim for about this many tets (within ~20%) by choosing the volume bound; a
        UserWarning (and report["warning"]) says when TetGen cannot get there.
    preserve_surface: keep the input triangles as the boundary (TetGen -Y).
    analytic: demo point fields named after their kind: 'radial', 'linear', 'noise'.
    fields: dict name -> kind, demo point fields with chosen names.
    sample: a .vdb file whose grids are sampled at the vertices (needs the VDB importer).
    grids: the grids of `sample` to sample (default: the first).
    threads: threads for field sampling (0 = all cores).

Duplicate points, zero-area triangles and inconsistent or inward winding are repaired first,
as `tetcast mesh2tet` does; conversion_report["repairs"] says what was changed.

Returns:
    The TetMesh; its conversion_report holds the summary `tetcast mesh2tet --json` prints.

The GIL is released during the conversion (TetGen cannot be interrupted).

Raises:
    tetcast.IoError: unreadable surface. tetcast.ValueError: a surface that cannot be
    tetrahedralized (not closed, non-manifold, ... named), bad options.
    tetcast.ConversionError: TetGen failed (with its reason).
)doc");
#else
    m.attr("HAVE_MESH2TET") = false;
#endif

#ifdef TETCAST_PY_HAVE_VDB2TET
    m.attr("HAVE_VDB2TET") = true;
    m.def(
        "_vdb2tet_file",
        [](const pyb::object& path, const pyb::object& out, const std::string& grid,
           const std::optional<std::vector<std::string>>& sample, std::optional<double> iso,
           std::optional<double> cutoff, const pyb::object& tolerance, std::size_t maxTets,
           double adaptivity, const std::string& mode, int threads, const pyb::object& progress,
           const std::string& boundary, const pyb::object& transferFunction,
           const std::string& collapse) {
            if (mode != "adaptive" && mode != "voxels")
                fail<ValueError>("mode '", mode, "' (expected 'adaptive' or 'voxels')");
            if (boundary != "auto" && boundary != "cells" && boundary != "surface")
                fail<ValueError>("boundary '", boundary,
                                 "' (expected 'auto', 'cells' or 'surface')");
            if (collapse != "auto" && collapse != "on" && collapse != "off")
                fail<ValueError>("collapse '", collapse, "' (expected 'auto', 'on' or 'off')");
            if (!(adaptivity >= 0 && adaptivity <= 1))
                fail<ValueError>("adaptivity must be in [0, 1], got ", adaptivity);
            VdbToTetOptions o;
            o.grid = grid;
            if (sample) o.sampleGrids = *sample;
            if (iso) o.isoValue = *iso;
            o.cutoff = cutoff;
            // A number is absolute (value units), a string as the tool's "0.05" or "1%".
            if (pyb::isinstance<pyb::str>(tolerance)) {
                o.tolerance = parseVdbTolerance(tolerance.cast<std::string>());
            } else {
                o.tolerance.value = tolerance.cast<double>();
                o.tolerance.relative = false;
                if (!(o.tolerance.value > 0) || !std::isfinite(o.tolerance.value))
                    fail<ValueError>("tolerance must be positive, got ", o.tolerance.value);
            }
            if (!transferFunction.is_none()) {
                // A scene (dict or file) whose transfer function and field the error follows.
                const Scene scene = sceneArg(transferFunction, pyb::none(), true);
                o.transferFunction = scene.transferFunction;
                o.transferFunctionField = scene.field;
            }
            o.maxTets = maxTets;
            o.adaptivity = adaptivity;
            o.mode =
                mode == "voxels" ? VdbToTetOptions::Mode::Voxels : VdbToTetOptions::Mode::Adaptive;
            o.threads = threads;
            o.boundary = boundary == "cells"     ? VdbToTetOptions::Boundary::Cells
                         : boundary == "surface" ? VdbToTetOptions::Boundary::Surface
                                                 : VdbToTetOptions::Boundary::Auto;
            o.collapse = collapse == "on"    ? VdbToTetOptions::Collapse::On
                         : collapse == "off" ? VdbToTetOptions::Collapse::Off
                                             : VdbToTetOptions::Collapse::Auto;
            // Called from this thread; a Python error in the callback stops further calls and is
            // raised once the conversion is done.
            std::optional<pyb::error_already_set> progressError;
            if (!progress.is_none())
                o.progress = [&](double fraction) {
                    pyb::gil_scoped_acquire acquire;
                    if (progressError) return;
                    try {
                        progress(fraction);
                    } catch (pyb::error_already_set& e) {
                        progressError.emplace(std::move(e));
                    }
                };
            const std::string input = pathArg(path);
            const std::optional<std::string> outPath = outArg(out);
            VdbToTetReport r;
            TetMesh mesh;
            {
                pyb::gil_scoped_release release;
                mesh = vdbToTet(input, o, &r);
                if (outPath && !progressError) writeMesh(mesh, *outPath);
            }
            if (progressError) throw std::move(*progressError);
            nlohmann::json report = vdbReportJson(r, input, mode);
            if (outPath) report["output"] = *outPath;
            return wrapMesh(std::move(mesh), std::move(report));
        },
        pyb::arg("path"), pyb::arg("out") = pyb::none(), pyb::arg("grid") = "",
        pyb::arg("sample") = pyb::none(), pyb::arg("iso") = pyb::none(),
        pyb::arg("cutoff") = pyb::none(), pyb::arg("tolerance") = "1%",
        pyb::arg("max_tets") = 2000000, pyb::arg("adaptivity") = 0.0, pyb::arg("mode") = "adaptive",
        pyb::arg("threads") = 0, pyb::arg("progress") = pyb::none(), pyb::arg("boundary") = "auto",
        pyb::arg("transfer_function") = pyb::none(), pyb::arg("collapse") = "auto",
        "vdb2tet for a .vdb file path (tetcast.vdb2tet also takes pyopenvdb grids).");
    m.def(
        "example_vdb",
        [](const pyb::object& path, const std::string& kind, double radius, double voxelSize) {
            ExampleVdbOptions o;
            o.kind = parseExampleVdbKind(kind);
            o.radius = radius;
            o.voxelSize = voxelSize;
            const std::string p = pathArg(path);
            pyb::gil_scoped_release release;
            writeExampleVdb(p, o);
        },
        pyb::arg("path"), pyb::arg("kind") = "smoke", pyb::arg("radius") = 1.0,
        pyb::arg("voxel_size") = 0.05,
        R"doc(
Writes a procedural VDB volume, as `tetcast example-vdb`: 'smoke' (fog grids density and
temperature), 'cloud' (fog density with a soft edge), 'sphere' or 'torus' (level set sdf plus
fog density).

Raises:
    tetcast.ValueError: bad kind, radius or voxel size. tetcast.IoError: unwritable file.
)doc");
    m.def(
        "list_vdb_grids", [](const pyb::object& path) { return listVdbGrids(pathArg(path)); },
        pyb::arg("path"), "The grids of a .vdb file as 'name (type, class)' strings.");
#else
    m.attr("HAVE_VDB2TET") = false;
#endif
}

}  // namespace tetcast::py
