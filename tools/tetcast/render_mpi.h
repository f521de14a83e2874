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
};

/// Whether an MPI launcher started this process.
bool underMpiLauncher();

/// A scene whose grid is a .pvtu: every frame rendered by all ranks, each its pieces (sort-last);
/// any other grid: the frames dealt to the ranks round-robin, each rank loading the grid once.
/// Rank 0 writes the stats and reports; it throws on failure, the other ranks set gExitCode.
void runRenderUnderMpi(const MpiRenderJob& job);

}  // namespace tetcast::cli
