// The `tetcast` Python module: exceptions, shared helpers and the module definition.
#include <new>

#include <tetcast/core/error.h>
#include <tetcast/core/version.h>

#include "bindings.h"

namespace tetcast::py {

namespace {

// The exception classes live as long as the interpreter; they are created once and never
// released, so no destructor runs after Python has shut down.
struct ErrorClasses {
    PyObject* error = nullptr;
    PyObject* io = nullptr;
    PyObject* value = nullptr;
    PyObject* conversion = nullptr;
    PyObject* interrupted = nullptr;
};
ErrorClasses gErrors;

PyObject* newErrorClass(pyb::module_& m, const char* name, const char* doc, pyb::tuple bases) {
    const std::string qualified = std::string("tetcast.") + name;
    PyObject* cls = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
    if (!cls) throw pyb::error_already_set();
    m.add_object(name, pyb::reinterpret_borrow<pyb::object>(cls));
    return cls;
}

}  // namespace

void bindErrors(pyb::module_& m) {
    gErrors.error = newErrorClass(m, "Error", "Base of all errors raised by the tetcast library.",
                                  pyb::make_tuple(pyb::handle(PyExc_Exception)));
    const pyb::handle base(gErrors.error);
    gErrors.io = newErrorClass(
        m, "IoError",
        "A file could not be read or written, or its contents are malformed (an OSError).",
        pyb::make_tuple(base, pyb::handle(PyExc_OSError)));
    gErrors.value = newErrorClass(
        m, "ValueError", "An argument, a scene key or a mesh element is invalid (a ValueError).",
        pyb::make_tuple(base, pyb::handle(PyExc_ValueError)));
    gErrors.conversion =
        newErrorClass(m, "ConversionError", "A conversion (surface or volume to tets) failed.",
                      pyb::make_tuple(base, pyb::handle(PyExc_RuntimeError)));
    gErrors.interrupted =
        newErrorClass(m, "InterruptedError", "A long operation of the library was interrupted.",
                      pyb::make_tuple(base));

    // Most derived first: every library type derives from tetcast::Error.
    pyb::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const IoError& e) {
            PyErr_SetString(gErrors.io, e.what());
        } catch (const ValueError& e) {
            PyErr_SetString(gErrors.value, e.what());
        } catch (const ConversionError& e) {
            PyErr_SetString(gErrors.conversion, e.what());
        } catch (const InterruptedError& e) {
            PyErr_SetString(gErrors.interrupted, e.what());
        } catch (const Error& e) {
            PyErr_SetString(gErrors.error, e.what());
        }
    });
}

pyb::object jsonToPython(const nlohmann::json& j) {
    // Through Python's own parser: exact for doubles (shortest round-trip text both ways).
    static const pyb::handle loads =
        pyb::object(pyb::module_::import("json").attr("loads")).release();
    return loads(j.dump());
}

std::string pathArg(const pyb::handle& path) {
    static const pyb::handle fspath =
        pyb::object(pyb::module_::import("os").attr("fspath")).release();
    pyb::object p = fspath(path);
    if (!pyb::isinstance<pyb::str>(p)) throw pyb::type_error("expected a str path, not bytes");
    return p.cast<std::string>();
}

}  // namespace tetcast::py

PYBIND11_MODULE(tetcast, m) {
    m.doc() =
        "tetcast: volume rendering of tetrahedral grids.\n\n"
        "TetMesh holds a grid as numpy-visible arrays; render() renders a scene (a dict in the\n"
        "scene-file schema, or a file path) to a float RGBA image; write_exr/read_exr move\n"
        "images to and from OpenEXR; mesh2tet and vdb2tet convert surfaces and VDB volumes.\n"
        "Library errors arrive as tetcast.IoError (an OSError), tetcast.ValueError (a\n"
        "ValueError) and tetcast.ConversionError, all subclasses of tetcast.Error.";
    m.attr("__version__") = tetcast::kVersion;
    tetcast::py::bindErrors(m);
    tetcast::py::bindMesh(m);
    tetcast::py::bindRender(m);
    tetcast::py::bindImport(m);
}
