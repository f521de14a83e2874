#pragma once
/// @file distributed_render.h
/// @brief Sort-last rendering of a partitioned grid (.pvtu) over MPI ranks.
///
/// Each rank loads only its pieces (a contiguous block of the .pvtu's, joined into one mesh by
/// global id), renders them in fragment mode (Renderer::renderFragments: one fragment per run
/// of a ray inside them, early termination off), and sends each fragment to the rank that owns
/// its pixel's row band (MPI_Alltoallv). Each rank composites its band in depth order
/// (compositeFragments: exact up to rounding), and rank 0 gathers the bands into the image.
/// Every step that can fail on one rank (a missing or bad piece, a bad setting) is agreed on
/// by all ranks before the next exchange, so a failure is one JobError on every rank, never a
/// hang.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <mpi.h>
#include <nlohmann/json.hpp>

#include <tetcast/render/renderer.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast::mpi {

/// The pieces rank `rank` of `ranks` renders: the block [rank P / R, (rank + 1) P / R) of the
/// P pieces (empty for some ranks when R > P).
std::vector<int> piecesOfRank(int numPieces, int rank, int ranks);

/// A rank's part of a partitioned grid, ready to render.
struct RankPieces {
    std::string path;         ///< the .pvtu
    std::vector<int> pieces;  ///< which of its pieces
    int numPieces = 0;        ///< how many it has
    TetMesh mesh;             ///< the pieces joined (empty when `pieces` is)
    std::unique_ptr<Renderer> renderer;
    double loadSeconds = 0;
};

/// Collective: every rank loads its pieces of `pvtu` (validated, in Morton order, as the
/// tool loads a grid); nothing is reloaded when `rp` already holds them.
/// @throws JobError on every rank if any rank failed (the message names rank and file).
void loadRankPieces(MPI_Comm comm, RankPieces& rp, const std::string& pvtu, int threads);

/// One rank's figures for one distributed frame.
struct DistributedStats {
    RenderStats render;  ///< the rank's own walk (rays: the whole screen; fragments' crossings)
    std::uint64_t fragments = 0;                     ///< made by this rank
    std::uint64_t bytesSent = 0, bytesReceived = 0;  ///< fragments to / from other ranks
    double renderSeconds = 0, exchangeSeconds = 0, compositeSeconds = 0, gatherSeconds = 0;
    double frameSeconds = 0;  ///< all of it, on this rank
    std::uint64_t peakRssBytes = 0;
    std::uint64_t nanPixels = 0;  ///< in this rank's band
    nlohmann::json toJson() const;
};

/// Collective: renders one frame of the grid `rp` is part of. Rank 0 gets the image, the
/// others an empty one. `perRank` (rank 0): every rank's DistributedStats::toJson, by rank;
/// `summed` (rank 0): the job's totals (rays and crossings summed, the slowest rank's
/// times, the largest rank's peak RSS).
/// @throws JobError on every rank if any rank failed.
Image renderDistributed(MPI_Comm comm, RankPieces& rp, const RenderSettings& settings,
                        DistributedStats* mine = nullptr, nlohmann::json* perRank = nullptr,
                        nlohmann::json* summed = nullptr);

}  // namespace tetcast::mpi
