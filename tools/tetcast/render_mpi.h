#pragma once
/// @file render_mpi.h
/// @brief `tetcast render` under an MPI launcher (cmd_render_mpi.cpp, built with MPI only).
#include <string>

#include <tetcast/render/scene.h>

namespace tetcast::cli {

/// What cmd_render hands the MPI driver: the scene (overrides applied), the frames to render
/// and the output options.
struct MpiRenderJob {
    Scene scene;
    int first = 0, last = 0;
    std::string output, stats, preview;
    bool resume = false, quiet = false, json = false;
    /// --mpi-mode: auto, pieces (sort-last), image (sort-first) or frames (farming).
    std::string mode = "auto";
};

/// Whether an MPI launcher started this process.
bool underMpiLauncher();

/// How the ranks share the work (docs/mpi.md), by `job.mode`; auto: a .pvtu that every rank
/// can hold, and a still of any other grid, image (every rank the whole grid, the frame's tiles
/// dealt to the ranks as they ask); a .pvtu too large for that, pieces (each rank its pieces,
/// sort-last); a sequence of another grid, frames (dealt to the ranks round-robin).
/// Rank 0 writes the stats and reports; it throws on failure, the other ranks set gExitCode.
void runRenderUnderMpi(const MpiRenderJob& job);

}  // namespace tetcast::cli
