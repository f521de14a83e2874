// tetcast render under mpirun / srun: frames rendered by all ranks (image space: the tiles
// dealt; sort-last: each rank its pieces), or frames farmed out to the ranks.
#include "render_mpi.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <thread>

#include <sched.h>

#include <nlohmann/json.hpp>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/mpi/collective.h>
#include <tetcast/mpi/distributed_render.h>
#include <tetcast/mpi/image_space_render.h>
#include <tetcast/mpi/mesh_broadcast.h>
#include <tetcast/mpi/mpi_session.h>
#include <tetcast/render/exr_attributes.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/render/prepare_mesh.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/generators.h>

#include "commands.h"

namespace tetcast::cli {

namespace {

bool isPvtu(const std::string& path) {
    return path.size() >= 5 && path.compare(path.size() - 5, 5, ".pvtu") == 0;
}

std::string outputOf(const MpiRenderJob& job, int frame) {
    const bool sequence = job.scene.frameCount() > 1;
    return sequence || hasFramePattern(job.output) ? applyFramePattern(job.output, frame)
                                                   : job.output;
}

void writeFrame(const MpiRenderJob& job, const std::string& out, int frame, const Image& img,
                const RenderSettings& settings, const RenderStats& stats, int ranks) {
    std::map<std::string, std::string> attributes = exrAttributes(settings, stats);
    attributes["tetcast:ranks"] = std::to_string(ranks);
    writeExr(out, img, attributes);
    if (!job.preview.empty())
        writePngPreview(
            job.scene.frameCount() > 1 ? applyFramePattern(job.preview, frame) : job.preview, img);
}

void warnLost(const std::string& out, std::uint64_t lost, std::uint64_t nan) {
    if (lost > 0 || nan > 0)
        std::fprintf(stderr, "tetcast: %s: warning: %llu lost rays, %llu NaN pixels\n", out.c_str(),
                     (unsigned long long)lost, (unsigned long long)nan);
}

// Rank 0's end of the job: stats, summary, the failed-frame report.
void finish(const MpiRenderJob& job, const nlohmann::json& frameStats,
            const std::vector<std::pair<int, std::string>>& failures, int skipped, int ranks,
            const char* mode) {
    const bool sequence = job.scene.frameCount() > 1;
    nlohmann::json statsJson;
    if (!sequence && frameStats.size() == 1)
        statsJson = frameStats[0];
    else
        statsJson = {{"frames", frameStats}, {"failed", failures.size()}, {"skipped", skipped}};
    statsJson["mpi"] = {{"ranks", ranks}, {"mode", mode}};
    // Statistics of a run that rendered (or kept) nothing would be an output of a failure.
    if (!job.stats.empty() && (!frameStats.empty() || skipped > 0))
        writeBytesAtomically(job.stats, statsJson.dump(2) + "\n");
    if (job.json) std::printf("%s\n", statsJson.dump(2).c_str());
    if (!job.quiet && !job.json && !sequence && frameStats.size() == 1) {
        const auto& s = frameStats[0];
        std::printf("%s: %dx%d, %d ranks (%s), %llu crossings, %.3f s\n", job.output.c_str(),
                    job.scene.width, job.scene.height, ranks, mode,
                    (unsigned long long)s["crossings"].get<std::uint64_t>(),
                    s.contains("frame_seconds")
                        ? s["frame_seconds"].get<double>()
                        : s["setup_seconds"].get<double>() + s["cast_seconds"].get<double>());
    }
    if (!failures.empty()) {
        if (!sequence) throw Error(failures[0].second);
        std::string list;
        for (const auto& f : failures) list += (list.empty() ? "" : ", ") + std::to_string(f.first);
        fail<Error>(job.scene.sourcePath, ": ", failures.size(), " of ", job.last - job.first + 1,
                    " frames failed: ", list);
    }
}

// The whole grid on every rank, loaded once: rank 0 prepares it as a single process does (so
// every rank renders its bits) with `loadThreads` while the others wait, sleeping, then
// broadcasts the mesh and its adjacency, from which each rank builds its renderer.
struct SharedGrid {
    std::string path;
    TetMesh mesh;
    std::unique_ptr<Renderer> renderer;

    void load(MPI_Comm comm, const std::string& p, int loadThreads) {
        if (renderer && path == p) return;
        int rank = 0;
        MPI_Comm_rank(comm, &rank);
        renderer.reset();
        path.clear();
        TetAdjacency adjacency;
        mpi::together(comm, [&] {
            if (rank != 0) return;
            mesh = readMesh(p);
            PrepareOptions po;
            po.name = p;
            po.threads = loadThreads;
            po.buildRenderer = false;
            adjacency = std::move(prepareMesh(mesh, po).adjacency);
        });
        mpi::broadcastMesh(comm, 0, mesh, adjacency);
        mpi::together(comm, [&] {
            try {
                renderer = std::make_unique<Renderer>(mesh, std::move(adjacency));
            } catch (const ValueError& e) {
                fail<ValueError>(p, ": ", e.what());  // "the mesh has no tets" names the mesh
            }
        });
        path = p;
    }
};

// Threads for a load that the node's other ranks wait for: theirs too, within this rank's cores.
int loadThreadsOf(const mpi::Session& session, int threads) {
    cpu_set_t set;
    CPU_ZERO(&set);
    const int cores = sched_getaffinity(0, sizeof set, &set) == 0
                          ? CPU_COUNT(&set)
                          : int(std::thread::hardware_concurrency());
    return std::max(1, std::min(cores, threads * session.localSize()));
}

// What one frame of a whole-communicator mode (image or pieces) gives back.
struct FrameResult {
    Image image;
    nlohmann::json perRank, summed;
};

// The frame loop the image and pieces modes share: every rank takes part in every frame; rank 0
// decides --resume skips, writes each EXR and the stats. `castKey` names the summed seconds the
// EXR header reports as the cast time.
template <class RenderFrame>
void runFrames(const MpiRenderJob& job, const mpi::Session& mpiSession, const char* mode,
               const char* castKey, RenderFrame&& renderFrame) {
    const MPI_Comm comm = mpiSession.comm();
    const int rank = mpiSession.rank();
    const bool sequence = job.scene.frameCount() > 1;
    std::vector<std::pair<int, std::string>> failures;
    nlohmann::json frameStats = nlohmann::json::array();
    int skipped = 0;
    for (int frame = job.first; frame <= job.last; ++frame) {
        const std::string out = outputOf(job, frame);
        int skip = 0;
        if (rank == 0 && job.resume) {
            removeStaleTempFiles(out);
            skip = isCompleteExr(out, job.scene.width, job.scene.height);
        }
        MPI_Bcast(&skip, 1, MPI_INT, 0, comm);
        if (skip) {
            ++skipped;
            continue;
        }
        try {
            const RenderSettings settings =
                RenderSettings::fromScene(job.scene, frame - job.scene.firstFrame);
            FrameResult r = renderFrame(frame, settings);
            mpi::together(comm, [&] {
                if (rank != 0) return;
                // The header's stats: what ran on the ranks and the mode's cast time.
                RenderStats st;
                st.method = r.summed["method"].get<std::string>();
                st.integrator = r.summed["integrator"].get<std::string>();
                st.isa = r.perRank.empty() ? "" : r.perRank[0].value("isa", "");
                st.setupSeconds = r.summed["setup_seconds"].get<double>();
                st.castSeconds = r.summed[castKey].get<double>();
                writeFrame(job, out, frame, r.image, settings, st, mpiSession.size());
                warnLost(out, r.summed["lost_rays"].get<std::uint64_t>(),
                         r.summed["nan_pixels"].get<std::uint64_t>());
            });
            if (rank == 0) {
                r.summed["frame"] = frame;
                r.summed["output"] = out;
                r.summed["per_rank"] = r.perRank;
                frameStats.push_back(r.summed);
            }
        } catch (const mpi::JobError& e) {
            if (!sequence) throw;
            failures.emplace_back(frame, e.what());
            if (rank == 0) std::fprintf(stderr, "tetcast: frame %d: %s\n", frame, e.what());
        }
    }
    if (rank == 0) finish(job, frameStats, failures, skipped, mpiSession.size(), mode);
}

void runImageSpace(const MpiRenderJob& job, const mpi::Session& mpiSession) {
    const MPI_Comm comm = mpiSession.comm();
    mpi::TileDealer dealer(comm);
    const int loadThreads = loadThreadsOf(mpiSession, job.scene.render.threads);
    SharedGrid grid;
    runFrames(job, mpiSession, "image", "cast_seconds",
              [&](int frame, const RenderSettings& settings) {
                  grid.load(comm, job.scene.meshPath(frame), loadThreads);
                  FrameResult r;
                  r.image = mpi::renderImageSpace(comm, *grid.renderer, dealer, settings, nullptr,
                                                  &r.perRank, &r.summed);
                  return r;
              });
}

void runDistributed(const MpiRenderJob& job, const mpi::Session& mpiSession) {
    const MPI_Comm comm = mpiSession.comm();
    mpi::RankPieces rp;
    // The slowest rank's frame time is the pieces mode's cast time.
    runFrames(
        job, mpiSession, "pieces", "frame_seconds", [&](int frame, const RenderSettings& settings) {
            mpi::loadRankPieces(comm, rp, job.scene.meshPath(frame), job.scene.render.threads);
            FrameResult r;
            r.image = mpi::renderDistributed(comm, rp, settings, nullptr, &r.perRank, &r.summed);
            return r;
        });
}

void runFarm(const MpiRenderJob& job, const mpi::Session& mpiSession) {
    const int rank = mpiSession.rank(), size = mpiSession.size();
    std::string loadedPath;
    TetMesh mesh;
    std::unique_ptr<Renderer> renderer;
    nlohmann::json mine = {
        {"frames", nlohmann::json::array()}, {"failures", nlohmann::json::array()}, {"skipped", 0}};
    for (int frame = job.first; frame <= job.last; ++frame) {
        if ((frame - job.first) % size != rank) continue;
        const std::string out = outputOf(job, frame);
        if (job.resume) removeStaleTempFiles(out);
        if (job.resume && isCompleteExr(out, job.scene.width, job.scene.height)) {
            mine["skipped"] = mine["skipped"].get<int>() + 1;
            continue;
        }
        try {
            const std::string path = job.scene.meshPath(frame);
            if (!renderer || loadedPath != path) {
                renderer.reset();
                loadedPath.clear();
                mesh = readMesh(path);
                PrepareOptions po;
                po.name = path;
                po.threads = job.scene.render.threads;
                renderer = prepareMesh(mesh, po).renderer;
                loadedPath = path;
            }
            const RenderSettings settings =
                RenderSettings::fromScene(job.scene, frame - job.scene.firstFrame);
            RenderStats stats;
            const Image img = renderer->render(settings, &stats);
            writeFrame(job, out, frame, img, settings, stats, size);
            warnLost(out, stats.lostRays, stats.nanPixels);
            nlohmann::json js = stats.toJson();
            js["frame"] = frame;
            js["output"] = out;
            js["rank"] = rank;
            mine["frames"].push_back(js);
        } catch (const std::exception& e) {
            mine["failures"].push_back({frame, e.what()});
            if (job.scene.frameCount() > 1)
                std::fprintf(stderr, "tetcast: frame %d: %s\n", frame, e.what());
        }
    }
    const std::vector<std::string> all = mpi::gatherToRoot(mpiSession.comm(), mine.dump());
    int failed = int(mine["failures"].size());
    int anyFailed = 0;
    MPI_Allreduce(&failed, &anyFailed, 1, MPI_INT, MPI_SUM, mpiSession.comm());
    if (rank != 0) {
        if (anyFailed) gExitCode = 1;
        return;
    }
    nlohmann::json frameStats = nlohmann::json::array();
    std::vector<std::pair<int, std::string>> failures;
    int skipped = 0;
    for (const std::string& text : all) {
        const nlohmann::json j = nlohmann::json::parse(text);
        for (const auto& f : j["frames"]) frameStats.push_back(f);
        for (const auto& f : j["failures"])
            failures.emplace_back(f[0].get<int>(), f[1].get<std::string>());
        skipped += j["skipped"].get<int>();
    }
    std::sort(frameStats.begin(), frameStats.end(),
              [](const nlohmann::json& a, const nlohmann::json& b) {
                  return a["frame"].get<int>() < b["frame"].get<int>();
              });
    std::sort(failures.begin(), failures.end());
    finish(job, frameStats, failures, skipped, size, "frames");
}

}  // namespace

bool underMpiLauncher() {
    return mpi::launchedByMpi();
}

void runRenderUnderMpi(const MpiRenderJob& jobIn) {
    mpi::Session session;
    MpiRenderJob job = jobIn;
    // A rank's threads default to the cores it is bound to (mpirun binds a rank to one core
    // unless told --bind-to none or --map-by ...:PE=n: more threads there only share it), or
    // unbound, to its share of the node's cores.
    if (job.scene.render.threads == 0) {
        const int cores = int(std::thread::hardware_concurrency());
        cpu_set_t set;
        CPU_ZERO(&set);
        const int bound = sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : cores;
        job.scene.render.threads =
            bound < cores ? std::max(1, bound) : std::max(1, cores / session.localSize());
    }
    try {
        const std::string first = job.scene.meshPath(job.first);
        std::string mode = job.mode;
        if (mode == "pieces" && !isPvtu(first))
            fail<mpi::JobError>("--mpi-mode pieces: ", first, " is not a partitioned grid (.pvtu)");
        if (mode == "auto") {
            if (isPvtu(first)) {
                // Image space where every rank can hold the whole grid: it balances as threads
                // do and is the single process's image bit for bit; else the pieces.
                std::uint64_t sizes[2] = {0, 0};
                if (session.rank() == 0) {
                    const auto [tets, points] = mpi::gridSizeFromHeaders(first);
                    sizes[0] = tets;
                    sizes[1] = points;
                }
                MPI_Bcast(sizes, 2, MPI_UINT64_T, 0, session.comm());
                mode = mpi::everyRankHolds(session.comm(), mpi::gridPeakBytes(sizes[0], sizes[1]))
                           ? "image"
                           : "pieces";
            } else {
                mode = job.last > job.first ? "frames" : "image";
            }
        }
        if (mode == "pieces")
            runDistributed(job, session);
        else if (mode == "image")
            runImageSpace(job, session);
        else
            runFarm(job, session);
    } catch (const mpi::JobError&) {
        // Every rank has the agreed error: rank 0 reports it once, the others fail quietly.
        if (session.rank() == 0) throw;
        gExitCode = 1;
    }
}

}  // namespace tetcast::cli
