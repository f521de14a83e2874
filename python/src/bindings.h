#pragma once
/// @file bindings.h
/// @brief What the binding files of the `tetcast` Python module share: the Python-side mesh
/// object, the exception classes and the helpers that move data across the boundary.
#include <memory>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast {
struct Scene;
}

namespace tetcast::py {

namespace pyb = pybind11;

/// The object behind a Python `tetcast.TetMesh`.
///
/// numpy views of `points`, `tets` and field values point straight into the mesh's vectors and
/// keep this object alive. So that no view can ever dangle, point and tet arrays are never
/// resized after construction, and a field buffer that is replaced by one of another length
/// or removed is moved to `retired` (freed with the mesh) instead of being freed.
struct PyMesh {
    TetMesh mesh;
    std::vector<std::vector<double>> retired;
    /// Report of the conversion (mesh2tet, vdb2tet) that made this mesh; null if none.
    nlohmann::json report;
    /// What TetMesh.load's reader found (cells, tets made, notes); null otherwise.
    nlohmann::json readReport;
};

/// Registers tetcast.Error and its subclasses and the translator of library exceptions.
void bindErrors(pyb::module_& m);
/// tetcast.TetMesh, load, box_grid, ball.
void bindMesh(pyb::module_& m);
/// render, Renderer, write_exr, read_exr, is_complete_exr, write_png_preview.
void bindRender(pyb::module_& m);
/// mesh2tet and vdb2tet (when the importers are built), HAVE_MESH2TET, HAVE_VDB2TET.
void bindImport(pyb::module_& m);

/// A JSON value as the equivalent Python object (dict, list, str, int, float, bool, None).
pyb::object jsonToPython(const nlohmann::json& j);

/// Wraps a mesh made in C++ into a new Python TetMesh.
pyb::object wrapMesh(TetMesh&& mesh, nlohmann::json report = nullptr);

/// A scene from a dict in the scene-file schema or from a scene file path. A dict without
/// "mesh" gets a placeholder when the mesh comes separately.
Scene sceneArg(const pyb::object& scene, const pyb::object& baseDir, bool meshGiven);

/// The path of a str or os.PathLike argument. @throws TypeError (pybind11) otherwise.
std::string pathArg(const pyb::handle& path);

}  // namespace tetcast::py
