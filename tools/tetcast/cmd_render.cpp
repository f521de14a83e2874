// tetcast render SCENE.json -o OUT.exr: one frame, or every frame of a sequence.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <utility>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/render/exr_attributes.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/render/prepare_mesh.h>
#include <tetcast/render/renderer.h>
#include <tetcast/render/scene_limits.h>

#include "commands.h"
#ifdef TETCAST_HAVE_MPI
#include "render_mpi.h"
#endif

namespace tetcast::cli {

namespace {

struct RenderCmdOptions {
    std::string scene, output, stats, preview;
    std::optional<int> width, height, threads, slots, ways, tile;
    std::optional<bool> exitHints;
    std::optional<std::string> field, method, integrator, frames;
    std::optional<double> termination, fov, orthoHeight;
    std::vector<double> eye, target, up;
    std::vector<std::string> aovs;
    bool resume = false, quiet = false, json = false;
    std::string mpiMode = "auto";
};

// Parses "A-B" or "A" into an inclusive range of frame numbers.
std::pair<int, int> parseFrameRange(const std::string& text) {
    auto number = [&](const std::string& part) {
        std::size_t used = 0;
        int v = 0;
        try {
            v = std::stoi(part, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != part.size())
            fail<ValueError>("--frames: expected A-B or A, got '", text, "'");
        return v;
    };
    const auto dash = text.find('-', 1);
    if (dash == std::string::npos) {
        const int a = number(text);
        return {a, a};
    }
    return {number(text.substr(0, dash)), number(text.substr(dash + 1))};
}

Vec3d toVec(const std::vector<double>& v, const char* name) {
    if (v.size() != 3) fail<ValueError>("--", name, ": expected 3 numbers x,y,z");
    return {v[0], v[1], v[2]};
}

void applyOverrides(Scene& s, const RenderCmdOptions& o) {
    if (o.width) s.width = *o.width;
    if (o.height) s.height = *o.height;
    if (o.field) s.field = *o.field;
    if (o.threads) s.render.threads = *o.threads;
    if (o.slots) s.render.slots = *o.slots;
    if (o.ways) s.render.ways = *o.ways;
    if (o.exitHints) s.render.exitHints = *o.exitHints;
    if (o.tile) s.render.tile = *o.tile;
    if (o.method) s.render.method = parseMethod(*o.method);
    if (o.integrator) s.render.integrator = IntegratorSpec::parse(*o.integrator);
    if (o.termination) s.termination = *o.termination;
    for (const std::string& a : o.aovs) {
        if (a == "depth")
            s.render.aovDepth = true;
        else if (a == "crossings")
            s.render.aovCrossings = true;
        else
            fail<ValueError>("--aov: unknown channel '", a, "' (expected depth or crossings)");
    }
    const bool camOverride =
        !o.eye.empty() || !o.target.empty() || !o.up.empty() || o.fov || o.orthoHeight;
    if (camOverride) {
        if (!s.frames.empty() || s.orbit)
            fail<ValueError>("camera options cannot override a scene with several frames");
        Camera c = s.camera.value_or(Camera{});
        if (!o.eye.empty()) c.eye = toVec(o.eye, "eye");
        if (!o.target.empty()) c.target = toVec(o.target, "target");
        if (!o.up.empty()) c.up = toVec(o.up, "up");
        if (o.fov) {
            c.fovY = *o.fov;
            c.orthographic = false;
        }
        if (o.orthoHeight) {
            c.orthoHeight = *o.orthoHeight;
            c.orthographic = true;
        }
        s.camera = c;
    }
    s.validate();
}

// The mesh, validated, and its renderer; reloaded only when the path changes.
struct LoadedMesh {
    std::string path;
    TetMesh mesh;
    std::unique_ptr<Renderer> renderer;
    // Seconds of the last load's steps (all zero when the frame reused the mesh).
    double read = 0, validate = 0, topology = 0, reorder = 0, build = 0;
};

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void loadMesh(LoadedMesh& lm, const std::string& path, int threads) {
    lm.read = lm.validate = lm.topology = lm.reorder = lm.build = 0;
    if (lm.renderer && lm.path == path) return;
    lm.renderer.reset();
    lm.path.clear();
    auto t0 = std::chrono::steady_clock::now();
    MeshReadReport readReport;
    lm.mesh = readMesh(path, &readReport);
    lm.read = secondsSince(t0);
    for (const std::string& note : readReport.notes)
        std::fprintf(stderr, "tetcast: note: %s\n", note.c_str());
    PrepareOptions po;
    po.name = path;
    po.threads = threads;
    PreparedMesh prepared = prepareMesh(lm.mesh, po);
    lm.renderer = std::move(prepared.renderer);
    lm.validate = prepared.validateSeconds;
    lm.topology = prepared.topologySeconds;
    lm.reorder = prepared.reorderSeconds;
    lm.build = prepared.buildSeconds;
    lm.path = path;
}

// Ctrl-C (SIGINT) or SIGTERM: the render stops between tiles, a still's outputs are
// removed, and the tool exits 130 (main.cpp); writes are atomic, so no temp file stays. The
// handler only sets the flag; a second signal ends the process at once, as usual.
std::atomic<bool> gInterrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free);

void onInterrupt(int sig) {
    if (gInterrupted.exchange(true)) {
        std::signal(sig, SIG_DFL);
        std::raise(sig);
    }
}

void installInterruptHandler() {
    struct sigaction sa {};
    sa.sa_handler = onInterrupt;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

/// "out.exr: 42%" on a terminal while a still renders, at most four times a second, printed
/// by whichever worker thread finishes a tile then.
class StillProgress {
  public:
    explicit StillProgress(std::string label) : mLabel(std::move(label)) {}
    void operator()(double fraction) {
        using namespace std::chrono;
        const auto now = duration_cast<milliseconds>(steady_clock::now().time_since_epoch());
        long long last = mLastMs.load(std::memory_order_relaxed);
        if (now.count() - last < 250 || !mLastMs.compare_exchange_strong(last, now.count())) return;
        std::fprintf(stderr, "\r%s: %3.0f%%", mLabel.c_str(), 100.0 * fraction);
        mShown = true;
    }
    /// Clears the line once the render is over.
    ~StillProgress() {
        if (mShown) std::fprintf(stderr, "\r%*s\r", int(mLabel.size()) + 6, "");
    }
    StillProgress(const StillProgress&) = delete;
    StillProgress& operator=(const StillProgress&) = delete;

  private:
    std::string mLabel;
    std::atomic<long long> mLastMs{0};
    std::atomic<bool> mShown{false};
};

[[noreturn]] void failInterrupted(const std::string& scene, bool sequence) {
    fail<InterruptedError>(scene, ": interrupted; ",
                           sequence ? "the finished frames are kept (--resume goes on from there)"
                                    : "nothing written");
}

void removeOutputs(const std::vector<std::string>& paths) {
    for (const std::string& p : paths) std::remove(p.c_str());
}

void run(const RenderCmdOptions& o) {
    Scene scene = loadScene(o.scene);
    applyOverrides(scene, o);
    scene.render.threads = capThreadCount(scene.render.threads, "tetcast render");
    checkFrameMemory(scene);
    const int n = scene.frameCount();
    const bool sequence = n > 1;
    if (sequence && !hasFramePattern(o.output))
        fail<ValueError>("-o ", o.output, ": a scene with ", n,
                         " frames needs a frame pattern such as out.####.exr");
    if (sequence && !o.preview.empty() && !hasFramePattern(o.preview))
        fail<ValueError>("--preview ", o.preview,
                         ": a sequence needs a frame pattern such as out.####.png");
    int first = scene.firstFrame, last = scene.firstFrame + n - 1;
    if (o.frames) {
        const auto [a, b] = parseFrameRange(*o.frames);
        if (a > b || a < first || b > last)
            fail<ValueError>("--frames ", *o.frames, ": the scene has frames ", first, "-", last);
        first = a;
        last = b;
    }
    // Refused before rendering, not after: outputs onto a link, FIFO or directory.
    for (const std::string* p : {&o.stats, &o.preview})
        if (!p->empty() && !hasFramePattern(*p)) checkReplaceableOutput(*p);
    if (!hasFramePattern(o.output)) checkReplaceableOutput(o.output);
#ifdef TETCAST_HAVE_MPI
    // Under mpirun / srun: frames shared by the ranks, or farmed out to them (render_mpi.h).
    if (underMpiLauncher())
        return runRenderUnderMpi({scene, first, last, o.output, o.stats, o.preview, o.resume,
                                  o.quiet, o.json, o.mpiMode});
#endif
    const bool tty = isatty(STDERR_FILENO) && !o.quiet;
    installInterruptHandler();
    LoadedMesh lm;
    // A still's outputs (EXR, preview), removed again if a later one fails: all or none.
    std::vector<std::string> stillOutputs;
    std::vector<std::pair<int, std::string>> failures;
    nlohmann::json frameStats = nlohmann::json::array();
    const auto jobStart = std::chrono::steady_clock::now();
    int done = 0, skipped = 0;
    for (int frame = first; frame <= last; ++frame) {
        if (gInterrupted) failInterrupted(o.scene, sequence);
        const int k = frame - scene.firstFrame;
        const std::string out =
            sequence || hasFramePattern(o.output) ? applyFramePattern(o.output, frame) : o.output;
        if (o.resume) {
            removeStaleTempFiles(out);
            if (isCompleteExr(out, scene.width, scene.height)) {
                ++skipped;
                continue;
            }
        }
        try {
            try {
                loadMesh(lm, scene.meshPath(frame), scene.render.threads);
            } catch (const IoError& e) {
                // A still's one line names the scene too (a sequence's summary line does).
                if (sequence) throw;
                fail<IoError>(o.scene, ": ", e.what());
            } catch (const ValueError& e) {
                if (sequence) throw;
                fail<ValueError>(o.scene, ": ", e.what());
            }
            RenderSettings settings = RenderSettings::fromScene(scene, k);
            settings.interrupted = [] { return gInterrupted.load(std::memory_order_relaxed); };
            RenderStats stats;
            auto t0 = std::chrono::steady_clock::now();
            Image img;
            try {
                std::optional<StillProgress> progress;
                if (tty && !sequence) {
                    progress.emplace(out);
                    settings.progress = [&progress](double f) { (*progress)(f); };
                }
                img = lm.renderer->render(settings, &stats);
            } catch (const ValueError& e) {
                // A missing field or a bad camera: name the scene and the mesh.
                fail<ValueError>(o.scene, ": ", scene.meshPath(frame), ": ", e.what());
            }
            const double renderSeconds = secondsSince(t0);
            t0 = std::chrono::steady_clock::now();
            writeExr(out, img, exrAttributes(settings, stats));
            if (!sequence) stillOutputs.push_back(out);
            if (!o.preview.empty()) {
                const std::string preview =
                    sequence ? applyFramePattern(o.preview, frame) : o.preview;
                writePngPreview(preview, img);
                if (!sequence) stillOutputs.push_back(preview);
            }
            if (gInterrupted && !sequence) throw InterruptedError("interrupted while writing");
            const double writeSeconds = secondsSince(t0);
            nlohmann::json js = stats.toJson();
            // Where the frame's time went, the mesh's load included when this frame loaded it.
            js["time_split"] = {{"read_seconds", lm.read},
                                {"validate_seconds", lm.validate},
                                {"topology_seconds", lm.topology},
                                {"reorder_seconds", lm.reorder},
                                {"renderer_build_seconds", lm.build},
                                {"render_seconds", renderSeconds},
                                {"write_seconds", writeSeconds}};
            js["frame"] = frame;
            js["output"] = out;
            frameStats.push_back(js);
            if (stats.foldedTets > 0 && frameStats.size() == 1) {
                std::fprintf(stderr,
                             "tetcast: warning: %llu folded tets (overlapping a neighbour), "
                             "rendered as if cut along their folded faces: tets",
                             (unsigned long long)stats.foldedTets);
                for (Index t : stats.foldedTetIds) std::fprintf(stderr, " %lld", (long long)t);
                std::fprintf(stderr, "%s\n",
                             stats.foldedTets > stats.foldedTetIds.size() ? " ..." : "");
            }
            if (stats.lostRays > 0 || stats.nanPixels > 0)
                std::fprintf(stderr, "tetcast: %s: warning: %llu lost rays, %llu NaN pixels\n",
                             out.c_str(), (unsigned long long)stats.lostRays,
                             (unsigned long long)stats.nanPixels);
        } catch (const InterruptedError&) {
            removeOutputs(stillOutputs);
            failInterrupted(o.scene, sequence);
        } catch (const std::exception& e) {
            if (!sequence) {
                removeOutputs(stillOutputs);
                throw;
            }
            failures.emplace_back(frame, e.what());
            std::fprintf(stderr, "tetcast: frame %d: %s\n", frame, e.what());
        }
        ++done;
        if (tty && sequence) {
            const double el =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - jobStart).count();
            const int total = last - first + 1 - skipped;
            const double rate = done / std::max(el, 1e-9);
            std::fprintf(stderr, "\r[%d/%d] %.2f frames/s, %.0f s left   ", done, total, rate,
                         (total - done) / std::max(rate, 1e-9));
        }
    }
    if (tty && sequence) std::fprintf(stderr, "\n");
    nlohmann::json statsJson;
    if (!sequence && frameStats.size() == 1)
        statsJson = frameStats[0];
    else
        statsJson = {{"frames", frameStats}, {"failed", failures.size()}, {"skipped", skipped}};
    // Statistics of a run that rendered (or kept) nothing would be an output of a failure.
    const bool anyFrame = !frameStats.empty() || skipped > 0;
    if (!o.stats.empty() && anyFrame) {
        try {
            writeBytesAtomically(o.stats, statsJson.dump(2) + "\n");
        } catch (const std::exception&) {
            removeOutputs(stillOutputs);
            throw;
        }
    }
    if (o.json) std::printf("%s\n", statsJson.dump(2).c_str());
    if (!o.quiet && !o.json && !sequence && frameStats.size() == 1) {
        const auto& s = frameStats[0];
        std::printf(
            "%s: %dx%d, %llu rays, %llu crossings, setup %.3f s, cast %.3f s (%.1f M "
            "crossings/s)\n",
            o.output.c_str(), scene.width, scene.height,
            (unsigned long long)s["rays"].get<std::uint64_t>(),
            (unsigned long long)s["crossings"].get<std::uint64_t>(),
            s["setup_seconds"].get<double>(), s["cast_seconds"].get<double>(),
            s["crossings_per_second"].get<double>() / 1e6);
    }
    if (!failures.empty()) {
        std::string list;
        for (const auto& f : failures) list += (list.empty() ? "" : ", ") + std::to_string(f.first);
        fail<Error>(o.scene, ": ", failures.size(), " of ", last - first + 1,
                    " frames failed: ", list);
    }
}

}  // namespace

void addRenderCommand(CLI::App& app) {
    auto o = std::make_shared<RenderCmdOptions>();
    auto* cmd =
        app.add_subcommand("render", "Render a scene (or every frame of a sequence) to float EXR");
    cmd->add_option("scene", o->scene, "Scene file (JSON)")->required();
    cmd->add_option("-o,--output", o->output,
                    "Output EXR (a pattern like out.####.exr for sequences)")
        ->required();
    cmd->add_option("--width", o->width, "Image width");
    cmd->add_option("--height", o->height, "Image height");
    cmd->add_option("--field", o->field, "Point- or cell-data field to render");
    cmd->add_option("--threads", o->threads, "Threads (0 = all cores)");
    cmd->add_option("--method", o->method, "Traversal: bunyk, vf, index, group or lanes");
    cmd->add_option("--slots", o->slots, "VDFI buffer slots per thread (1..1024)");
    cmd->add_option("--ways", o->ways,
                    "Slots per set of the buffer (1 = direct-mapped, as in the paper)");
    cmd->add_option("--exit-hints", o->exitHints,
                    "Group traversal tests the last exit through a tet first (true/false)");
    cmd->add_option(
        "--tile", o->tile,
        "Tile (group) edge in pixels (0: auto: 8 for lanes, else about a tet edge on screen)");
    cmd->add_option("--integrator", o->integrator,
                    "exact, constant, preintegrated, sampled:N or reference");
    cmd->add_option("--termination", o->termination,
                    "Early ray termination threshold on transmittance");
    cmd->add_option("--eye", o->eye, "Camera eye x,y,z")->delimiter(',')->expected(3);
    cmd->add_option("--target", o->target, "Camera target x,y,z")->delimiter(',')->expected(3);
    cmd->add_option("--up", o->up, "Camera up x,y,z")->delimiter(',')->expected(3);
    cmd->add_option("--fov", o->fov, "Perspective vertical field of view (degrees)");
    cmd->add_option("--ortho-height", o->orthoHeight, "Orthographic view height (world units)");
    cmd->add_option("--aov", o->aovs, "Extra channels: depth, crossings")->delimiter(',');
    cmd->add_option("--stats", o->stats, "Write statistics (JSON) to this file");
    cmd->add_option("--preview", o->preview, "Also write a tone-mapped sRGB PNG");
    cmd->add_option("--frames", o->frames, "Render only frames A-B of a sequence");
    cmd->add_flag("--resume", o->resume, "Skip frames whose output is a complete EXR");
    cmd->add_flag("--quiet", o->quiet, "No summary, no progress");
    cmd->add_flag("--json", o->json, "Print the statistics as JSON");
    cmd->add_option("--mpi-mode", o->mpiMode,
                    "Under mpirun: auto, pieces (sort-last), image (sort-first) or frames")
        ->check(CLI::IsMember({"auto", "pieces", "image", "frames"}));
    cmd->callback([o] { run(*o); });
}

}  // namespace tetcast::cli
