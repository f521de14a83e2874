// tetcast.render, tetcast.Renderer and EXR input/output.
//
// A render runs on a worker thread with the GIL released, while the calling thread wakes every
// 50 ms, takes the GIL briefly and runs Python's signal handlers (PyErr_CheckSignals). When a
// handler raises (Ctrl-C: KeyboardInterrupt), the render's `interrupted` callback starts
// returning true, the render stops at its next tile, and the handler's exception is raised.
// Polling from the caller, not from the callback, works whichever threads run the tiles:
// signal handlers only ever run on Python's main thread.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include <pybind11/stl.h>

#include <tetcast/core/error.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/render/exr_attributes.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/render/prepare_mesh.h>
#include <tetcast/render/renderer.h>
#include <tetcast/render/scene.h>
#include <tetcast/tet/field_selector.h>

#include "bindings.h"

namespace tetcast::py {

namespace {

constexpr auto kSignalPollInterval = std::chrono::milliseconds(50);

/// Runs `work(interrupted)` on a worker thread with the GIL released, polling Python's signal
/// handlers meanwhile (see the file comment). Returns what `work` returns; rethrows what it
/// throws, or the exception a signal handler raised.
template <typename Work>
auto runInterruptible(Work&& work) -> decltype(work(std::function<bool()>())) {
    using Result = decltype(work(std::function<bool()>()));
    std::atomic<bool> cancel{false};
    std::optional<Result> result;
    std::exception_ptr error;
    std::mutex mutex;
    std::condition_variable finished;
    bool done = false;
    PyObject *sigType = nullptr, *sigValue = nullptr, *sigTrace = nullptr;
    {
        pyb::gil_scoped_release release;
        std::thread worker([&] {
            try {
                result.emplace(work([&cancel] { return cancel.load(std::memory_order_relaxed); }));
            } catch (...) {
                error = std::current_exception();
            }
            {
                std::lock_guard<std::mutex> lock(mutex);
                done = true;
            }
            finished.notify_one();
        });
        std::unique_lock<std::mutex> lock(mutex);
        while (!finished.wait_for(lock, kSignalPollInterval, [&] { return done; })) {
            if (cancel) continue;
            lock.unlock();
            {
                pyb::gil_scoped_acquire acquire;
                if (PyErr_CheckSignals() != 0) {
                    PyErr_Fetch(&sigType, &sigValue, &sigTrace);
                    cancel = true;
                }
            }
            lock.lock();
        }
        lock.unlock();
        worker.join();
    }
    if (sigType) {
        PyErr_Restore(sigType, sigValue, sigTrace);
        throw pyb::error_already_set();
    }
    if (error) std::rethrow_exception(error);
    return std::move(*result);
}

/// A validated copy of a mesh and its renderer. One render at a time.
struct RenderState {
    TetMesh mesh;
    std::unique_ptr<Renderer> renderer;
    std::mutex busy;
    /// The TetMesh the copy was made from (tetcast.Renderer), to name a field added to it later.
    std::weak_ptr<PyMesh> source;
};

// A field the copy lacks but the mesh it was made from has: added after the Renderer was built.
void checkFieldIsInCopy(const RenderState& st, const std::string& field) {
    ScalarField scratch;
    try {
        selectScalarField(st.mesh, field, scratch);
        return;
    } catch (const ValueError&) {
        const std::shared_ptr<PyMesh> src = st.source.lock();
        bool inSource = false;
        if (src) {
            try {
                selectScalarField(src->mesh, field, scratch);
                inSource = true;
            } catch (const ValueError&) {
            }
        }
        if (!inSource) throw;
    }
    fail<ValueError>("field '", field,
                     "' was added to the mesh after this Renderer was built; a Renderer renders "
                     "the copy made when it was built (it has: ",
                     describeFields(st.mesh), "): build a new tetcast.Renderer(mesh)");
}

std::shared_ptr<RenderState> prepareState(TetMesh mesh, const std::string& name, int threads) {
    auto st = std::make_shared<RenderState>();
    st->mesh = std::move(mesh);
    PrepareOptions po;
    po.name = name;
    po.threads = threads;
    st->renderer = prepareMesh(st->mesh, po).renderer;  // the copy, validated and reordered
    return st;
}

struct RenderOutput {
    Image image;
    RenderStats stats;
    int frame = 1;
    std::map<std::string, std::string> exrAttributes;  ///< what `tetcast render` writes
};

RenderOutput renderFrame(RenderState& st, const Scene& scene, int frame,
                         const std::function<bool()>& interrupted) {
    RenderSettings settings = RenderSettings::fromScene(scene, frame - scene.firstFrame);
    settings.interrupted = interrupted;
    if (interrupted()) throw InterruptedError("render interrupted");
    std::lock_guard<std::mutex> lock(st.busy);
    RenderOutput out;
    out.frame = frame;
    out.image = st.renderer->render(settings, &out.stats);
    out.exrAttributes = exrAttributes(settings, out.stats);
    return out;
}

// The `output` argument of render: the frame written as `tetcast render -o` writes it (header
// attributes included), atomically, before Python sees it.
void writeOutput(const RenderOutput& out, const std::string& path) {
    if (!path.empty()) writeExr(path, out.image, out.exrAttributes);
}

// Lets json.dumps take numpy arrays and scalars in a scene dict.
pyb::object jsonDefault(const pyb::object& o) {
    if (pyb::hasattr(o, "tolist")) return o.attr("tolist")();
    throw pyb::type_error("scene: object of type " +
                          pyb::str(o.get_type().attr("__name__")).cast<std::string>() +
                          " is not JSON serializable");
}

int frameArg(const Scene& scene, const std::optional<int>& frame) {
    if (!frame) return scene.firstFrame;
    const int last = scene.firstFrame + scene.frameCount() - 1;
    if (*frame < scene.firstFrame || *frame > last)
        fail<ValueError>("frame ", *frame, ": the scene has frames ", scene.firstFrame, "-", last);
    return *frame;
}

template <typename T>
pyb::array ownedArray(std::vector<T>&& data, std::vector<pyb::ssize_t> shape) {
    auto* heap = new std::vector<T>(std::move(data));
    pyb::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
    return pyb::array_t<T>(shape, heap->data(), owner);
}

pyb::tuple outputToPython(RenderOutput&& out) {
    const pyb::ssize_t h = out.image.height, w = out.image.width;
    pyb::dict stats = jsonToPython(out.stats.toJson());
    stats["frame"] = out.frame;
    pyb::dict channels;
    for (auto& [name, values] : out.image.extra)
        channels[pyb::str(name)] = ownedArray(std::move(values), {h, w});
    stats["channels"] = channels;
    return pyb::make_tuple(ownedArray(std::move(out.image.rgba), {h, w, 4}), stats);
}

Image imageArg(const pyb::handle& obj, const char* what) {
    using FloatArray = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>;
    const auto a = FloatArray::ensure(obj);
    if (!a) throw pyb::type_error(std::string(what) + ": expected an (H, W, 4) float array");
    if (a.ndim() != 3 || a.shape(2) != 4 || a.shape(0) < 1 || a.shape(1) < 1)
        fail<ValueError>(what, ": expected shape (H, W, 4) with H, W >= 1, got ",
                         pyb::str(a.attr("shape")).cast<std::string>());
    if (a.shape(0) > 65536 || a.shape(1) > 65536) fail<ValueError>(what, ": image too large");
    Image img(int(a.shape(1)), int(a.shape(0)));
    std::memcpy(img.rgba.data(), a.data(), img.rgba.size() * sizeof(float));
    return img;
}

}  // namespace

Scene sceneArg(const pyb::object& scene, const pyb::object& baseDir, bool meshGiven) {
    if (pyb::isinstance<pyb::dict>(scene)) {
        // A copy: the placeholder must not stay in the caller's dict.
        pyb::dict d = pyb::dict(scene).attr("copy")();
        if (meshGiven && !d.contains("mesh")) d["mesh"] = "<TetMesh>";
        if (!meshGiven && !d.contains("mesh"))
            fail<ValueError>(
                "the scene has no \"mesh\": give it a mesh file (\"mesh\": "
                "\"grid.vtu\") or pass one: tetcast.render(scene, mesh)");
        static const pyb::handle dumps =
            pyb::object(pyb::module_::import("json").attr("dumps")).release();
        const std::string text = dumps(d, pyb::arg("allow_nan") = false,
                                       pyb::arg("default") = pyb::cpp_function(&jsonDefault))
                                     .cast<std::string>();
        const std::string base =
            baseDir.is_none() ? pyb::module_::import("os").attr("getcwd")().cast<std::string>()
                              : pathArg(baseDir);
        return parseScene(text, "scene", base);
    }
    const std::string path = pathArg(scene);
    Scene s = loadScene(path);
    if (!baseDir.is_none()) s.baseDir = pathArg(baseDir);
    return s;
}

void bindRender(pyb::module_& m) {
    m.def(
        "render",
        [](const pyb::object& sceneObj, const pyb::object& meshObj, std::optional<int> frame,
           const pyb::object& baseDir, const pyb::object& output) {
            const bool meshGiven = !meshObj.is_none();
            std::shared_ptr<PyMesh> pm;
            if (meshGiven) pm = meshObj.cast<std::shared_ptr<PyMesh>>();
            const Scene scene = sceneArg(sceneObj, baseDir, meshGiven);
            if (!meshGiven && scene.mesh.empty())
                fail<ValueError>(
                    "the scene has no \"mesh\": give it a mesh file (\"mesh\": "
                    "\"grid.vtu\") or pass one: tetcast.render(scene, mesh)");
            const int f = frameArg(scene, frame);
            const std::string outPath = output.is_none() ? std::string() : pathArg(output);
            RenderOutput out = runInterruptible([&](const std::function<bool()>& interrupted) {
                const std::string name = meshGiven ? std::string("mesh") : scene.meshPath(f);
                TetMesh mesh = meshGiven ? pm->mesh : readMesh(name);
                const auto st = prepareState(std::move(mesh), name, scene.render.threads);
                RenderOutput o = renderFrame(*st, scene, f, interrupted);
                writeOutput(o, outPath);
                return o;
            });
            return outputToPython(std::move(out));
        },
        pyb::arg("scene"), pyb::arg("mesh") = pyb::none(), pyb::arg("frame") = pyb::none(),
        pyb::arg("base_dir") = pyb::none(), pyb::arg("output") = pyb::none(), R"doc(
Renders one frame of a scene, as `tetcast render` does.

Args:
    scene: a dict in the scene-file schema (docs/render-model.md section 5: mesh, field,
        camera, image, transfer_function, termination, render, frames, first_frame; numpy
        values are accepted) or the path of a scene file.
    mesh: a TetMesh to render instead of the scene's "mesh" (which may then be left out). It
        is copied and validated; the TetMesh itself is not changed.
    frame: frame number of a sequence (first_frame + k); default the first.
    base_dir: directory that a relative mesh path is resolved against (default: the scene
        file's directory, or the current directory for a dict).
    output: if given, an EXR path: the frame is also written there as `tetcast render -o`
        writes it (extra channels and header attributes: camera, method, isa, ...), atomically.

Returns:
    (image, stats): image is an (H, W, 4) float32 array of premultiplied R, G, B, A, row 0 at
    the top; stats is a dict with the keys of docs/render-model.md section 6 (rays, crossings,
    lost_rays, ...),
    "frame", and "channels" (extra channels requested under render.aov_depth /
    render.aov_crossings, each an (H, W) float32 array).

The GIL is released while rendering; Ctrl-C (any signal handler that raises) stops the render
within about 50 ms plus one tile and raises the handler's exception (KeyboardInterrupt).

Raises:
    tetcast.ValueError: bad scene keys (naming the key), a missing field, a bad mesh element.
    tetcast.IoError: a scene or mesh file that cannot be read.
)doc");

    pyb::class_<RenderState, std::shared_ptr<RenderState>>(m, "Renderer", R"doc(
A mesh prepared once for many renders: a validated copy of the mesh (in Morton order, which
the walk follows), its adjacency and the renderer's view-independent data. Later changes to
the TetMesh do not affect it.

Args:
    mesh: the TetMesh to render.
    threads: threads for validation and adjacency (0 = all cores).

Raises:
    tetcast.ValueError: if the mesh is invalid (naming the element) or empty.
)doc")
        .def(pyb::init([](const std::shared_ptr<PyMesh>& pm, int threads) {
                 TetMesh copy = pm->mesh;
                 std::shared_ptr<RenderState> st;
                 {
                     pyb::gil_scoped_release release;
                     st = prepareState(std::move(copy), "mesh", threads);
                 }
                 st->source = pm;
                 return st;
             }),
             pyb::arg("mesh"), pyb::arg("threads") = 0)
        .def(
            "render",
            [](const std::shared_ptr<RenderState>& st, const pyb::object& sceneObj,
               std::optional<int> frame, const pyb::object& baseDir, const pyb::object& output) {
                const Scene scene = sceneArg(sceneObj, baseDir, true);
                checkFieldIsInCopy(*st, scene.field);
                const int f = frameArg(scene, frame);
                const std::string outPath = output.is_none() ? std::string() : pathArg(output);
                return outputToPython(
                    runInterruptible([&](const std::function<bool()>& interrupted) {
                        RenderOutput o = renderFrame(*st, scene, f, interrupted);
                        writeOutput(o, outPath);
                        return o;
                    }));
            },
            pyb::arg("scene"), pyb::arg("frame") = pyb::none(), pyb::arg("base_dir") = pyb::none(),
            pyb::arg("output") = pyb::none(),
            "Renders one frame of `scene` (its \"mesh\" key is ignored); as tetcast.render "
            "(output: an EXR written as `tetcast render -o` writes it).")
        .def_property_readonly(
            "mesh", [](const RenderState& st) { return wrapMesh(TetMesh(st.mesh)); },
            "A copy of the validated mesh the renderer uses.")
        .def_property_readonly(
            "memory_bytes",
            [](const RenderState& st) {
                return st.mesh.memoryBytes() + st.renderer->memoryBytes();
            },
            "Bytes held: mesh copy and the renderer's own data.");

    m.def(
        "write_exr",
        [](const pyb::object& path, const pyb::object& image, const pyb::object& attributes,
           const pyb::object& channels) {
            Image img = imageArg(image, "image");
            std::map<std::string, std::string> attrs;
            if (!attributes.is_none())
                for (const auto& kv : attributes.cast<pyb::dict>())
                    attrs[pyb::str(kv.first).cast<std::string>()] =
                        pyb::str(kv.second).cast<std::string>();
            if (!channels.is_none())
                for (const auto& kv : channels.cast<pyb::dict>()) {
                    const auto name = kv.first.cast<std::string>();
                    if (name == "R" || name == "G" || name == "B" || name == "A" || name.empty())
                        fail<ValueError>("channels: '", name,
                                         "' is not a valid extra channel name");
                    using FloatArray =
                        pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>;
                    const auto a = FloatArray::ensure(kv.second);
                    if (!a || a.ndim() != 2 || a.shape(0) != img.height || a.shape(1) != img.width)
                        fail<ValueError>("channels: '", name, "' must be an (H, W) = (", img.height,
                                         ", ", img.width, ") float array");
                    img.extra[name].assign(a.data(), a.data() + a.size());
                }
            const std::string p = pathArg(path);
            pyb::gil_scoped_release release;
            writeExr(p, img, attrs);
        },
        pyb::arg("path"), pyb::arg("image"), pyb::arg("attributes") = pyb::none(),
        pyb::arg("channels") = pyb::none(), R"doc(
Writes an (H, W, 4) image as float32 R, G, B, A (ZIP compressed), atomically.

Args:
    path: output .exr file.
    image: (H, W, 4) array (converted to float32), row 0 at the top.
    attributes: dict of header attributes, written as strings.
    channels: dict name -> (H, W) array of extra float channels (e.g. "Z").

Raises:
    tetcast.IoError: naming the file. tetcast.ValueError: bad shapes or channel names.
)doc");
    m.def(
        "read_exr",
        [](const pyb::object& path) {
            const std::string p = pathArg(path);
            Image img;
            std::map<std::string, std::string> attrs;
            {
                pyb::gil_scoped_release release;
                img = readExr(p, &attrs);
            }
            const pyb::ssize_t h = img.height, w = img.width;
            pyb::dict channels;
            for (auto& [name, values] : img.extra)
                channels[pyb::str(name)] = ownedArray(std::move(values), {h, w});
            pyb::dict attributes;
            for (const auto& [k, v] : attrs)
                attributes[pyb::str(k)] = pyb::bytes(v).attr("decode")("utf-8", "replace");
            return pyb::make_tuple(ownedArray(std::move(img.rgba), {h, w, 4}), attributes,
                                   channels);
        },
        pyb::arg("path"), R"doc(
Reads an EXR (as written by write_exr or `tetcast render`, or any float/half RGBA EXR).

Returns:
    (image, attributes, channels): an (H, W, 4) float32 array, a dict of the string header
    attributes, and a dict name -> (H, W) float32 array of the extra channels.

Raises:
    tetcast.IoError: naming the file.
)doc");
    m.def(
        "is_complete_exr",
        [](const pyb::object& path) {
            const std::string p = pathArg(path);
            pyb::gil_scoped_release release;
            return isCompleteExr(p);
        },
        pyb::arg("path"), "True if the file is a complete, readable EXR (what --resume checks).");
    m.def(
        "write_png_preview",
        [](const pyb::object& path, const pyb::object& image, double exposure) {
            const Image img = imageArg(image, "image");
            const std::string p = pathArg(path);
            pyb::gil_scoped_release release;
            writePngPreview(p, img, exposure);
        },
        pyb::arg("path"), pyb::arg("image"), pyb::arg("exposure") = 1.0,
        "Writes an 8-bit sRGB PNG of the image over black, scaled by `exposure`.\n\n"
        "Raises:\n    tetcast.IoError: naming the file.");
    m.def(
        "frame_count",
        [](const pyb::object& sceneObj, const pyb::object& baseDir) {
            return sceneArg(sceneObj, baseDir, true).frameCount();
        },
        pyb::arg("scene"), pyb::arg("base_dir") = pyb::none(),
        "Number of frames of a scene (dict or file path): 1 for a still.");
    m.def("apply_frame_pattern", &applyFramePattern, pyb::arg("pattern"), pyb::arg("frame"),
          "Replaces each run of '#' in `pattern` by `frame`, zero-padded to the run's width.");
}

}  // namespace tetcast::py
