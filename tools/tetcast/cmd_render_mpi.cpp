// tetcast render under mpirun / srun: distributed (sort-last) frames of a partitioned grid,
// or frames farmed out to the ranks.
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
    if (!job.stats.empty()) writeBytesAtomically(job.stats, statsJson.dump(2) + "\n");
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
        fail<Error>(failures.size(), " of ", job.last - job.first + 1, " frames failed: ", list);
    }
}

void runDistributed(const MpiRenderJob& job, const mpi::Session& mpiSession) {
    const MPI_Comm comm = mpiSession.comm();
    const int rank = mpiSession.rank();
    const bool sequence = job.scene.frameCount() > 1;
    mpi::RankPieces rp;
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
            mpi::loadRankPieces(comm, rp, job.scene.meshPath(frame), job.scene.render.threads);
            const RenderSettings settings =
                RenderSettings::fromScene(job.scene, frame - job.scene.firstFrame);
            nlohmann::json perRank, summed;
            const Image img =
                mpi::renderDistributed(comm, rp, settings, nullptr, &perRank, &summed);
            mpi::together(comm, [&] {
                if (rank != 0) return;
                // The header's stats: what ran on the ranks, the slowest rank's frame time.
                RenderStats st;
                st.method = summed["method"].get<std::string>();
                st.integrator = summed["integrator"].get<std::string>();
                st.isa = perRank.empty() ? "" : perRank[0].value("isa", "");
                st.castSeconds = summed["frame_seconds"].get<double>();
                writeFrame(job, out, frame, img, settings, st, mpiSession.size());
                warnLost(out, summed["lost_rays"].get<std::uint64_t>(),
                         summed["nan_pixels"].get<std::uint64_t>());
            });
            if (rank == 0) {
                summed["frame"] = frame;
                summed["output"] = out;
                summed["per_rank"] = perRank;
                frameStats.push_back(summed);
            }
        } catch (const mpi::JobError& e) {
            if (!sequence) throw;
            failures.emplace_back(frame, e.what());
            if (rank == 0) std::fprintf(stderr, "tetcast: frame %d: %s\n", frame, e.what());
        }
    }
    if (rank == 0) finish(job, frameStats, failures, skipped, mpiSession.size(), "pieces");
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
        if (isPvtu(job.scene.meshPath(job.first)))
            runDistributed(job, session);
        else
            runFarm(job, session);
    } catch (const mpi::JobError&) {
        // Every rank has the agreed error: rank 0 reports it once, the others fail quietly.
        if (session.rank() == 0) throw;
        gExitCode = 1;
    }
}

}  // namespace tetcast::cli
