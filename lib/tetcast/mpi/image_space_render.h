#pragma once
/// @file image_space_render.h
/// @brief Image-space (sort-first) rendering over MPI ranks, for a grid every rank can hold.
///
/// Every rank has the whole grid and its own Renderer; the frame's tiles are dealt to the
/// ranks' render threads as they ask (TileDealer: a shared counter on each node), so R ranks of
/// T threads balance as one process of R T threads does. Each tile is rendered exactly as a
/// single process renders it, so the image is the single process's, bit for bit, with early
/// termination and the depth and crossings channels as in a normal render. Rank 0 gathers the
/// other ranks' tiles. Costs over one process: the grid loaded on every rank (memory R times),
/// each rank's per-frame setup, and the gather of the image (16 bytes a pixel).
#include <cstdint>

#include <mpi.h>
#include <nlohmann/json.hpp>

#include <tetcast/mpi/tile_dealer.h>
#include <tetcast/render/renderer.h>

namespace tetcast::mpi {

/// One rank's figures for one image-space frame.
struct ImageSpaceStats {
    RenderStats render;           ///< the rank's own tiles (rays, crossings: of those only)
    std::uint64_t tiles = 0;      ///< tiles this rank rendered
    std::uint64_t bytesSent = 0;  ///< of pixels to rank 0 (0 on rank 0)
    double renderSeconds = 0, gatherSeconds = 0, frameSeconds = 0;
    std::uint64_t peakRssBytes = 0;
    nlohmann::json toJson() const;
};

/// Collective: renders one frame, every rank with its own `renderer` of the same grid (loaded
/// the same way) and the same settings (`s.takeTiles` is replaced). Rank 0 gets the image, the
/// others an empty one. `perRank` and `summed` (rank 0) as renderDistributed's.
/// @throws JobError on every rank if any rank failed (a bad field, a bad setting).
Image renderImageSpace(MPI_Comm comm, Renderer& renderer, TileDealer& dealer,
                       const RenderSettings& s, ImageSpaceStats* mine = nullptr,
                       nlohmann::json* perRank = nullptr, nlohmann::json* summed = nullptr);

/// Peak bytes one process needs to load and render a grid of `tets` tets and `points`
/// vertices (measured: ~60 bytes a tet at the load's peak, 3.77M and 41.8M-tet grids).
std::uint64_t gridPeakBytes(std::uint64_t tets, std::uint64_t points);

/// The tets and vertices of a .vtu, or of all pieces of a .pvtu, from the files' headers
/// (NumberOfCells, NumberOfPoints) without reading their data; {0, 0} for what it cannot read.
std::pair<std::uint64_t, std::uint64_t> gridSizeFromHeaders(const std::string& path);

/// Collective: whether every rank can hold a grid of `gridBytes` (gridPeakBytes) beside the
/// other ranks of its node: ranks on the node x gridBytes at most a quarter of the node's
/// physical memory, on every node.
bool everyRankHolds(MPI_Comm comm, std::uint64_t gridBytes);

}  // namespace tetcast::mpi
