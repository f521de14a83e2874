#pragma once
/// @file tile_dealer.h
/// @brief Deals one frame's tiles to the ranks of a job as they ask (dynamic load balance for
/// the image-space render, image_space_render.h).
///
/// The ranks of one node share a counter in MPI shared memory (MPI_Win_allocate_shared); every
/// render thread of every rank there takes its next range of tiles from it with one atomic
/// compare-and-swap, so a rank that runs slower (a shared core, a costlier part of the view)
/// simply takes fewer tiles, as the threads of one process do. Across nodes the tiles are
/// dealt statically, in blocks of kBlockTiles, block k to node k mod nodes (nodes of one job
/// are alike; a counter on another node would need a message per take). Ranges shrink towards
/// the end of the frame (a share of what is left), so the ranks finish together.
#include <cstdint>
#include <mutex>
#include <utility>
#include <vector>

#include <mpi.h>

namespace tetcast::mpi {

class TileDealer {
  public:
    /// Tiles of a block dealt to one node.
    static constexpr std::int64_t kBlockTiles = 64;
    /// The largest range one take hands out.
    static constexpr std::int64_t kMaxTake = 32;

    /// Collective over `comm`: makes the node's shared counter. The ranks that share memory
    /// (MPI_COMM_TYPE_SHARED) form a node; or, with `nodeKey` >= 0, those of equal key (which
    /// must share memory: a test's stand-in for several nodes).
    explicit TileDealer(MPI_Comm comm, int nodeKey = -1);
    ~TileDealer();
    TileDealer(const TileDealer&) = delete;
    TileDealer& operator=(const TileDealer&) = delete;

    /// Collective: a new frame (the counter back to 0, the ranges taken forgotten).
    void reset();

    /// Thread-safe: the next range [begin, end) of tiles of a frame of `numTiles` tiles for
    /// this rank; false once the node's share is all dealt. Every tile is dealt to exactly one
    /// rank of the job. (Renderer's RenderSettings::takeTiles.)
    bool take(std::int64_t numTiles, std::int64_t& begin, std::int64_t& end);

    /// The ranges this rank took since reset(), in the order taken.
    std::vector<std::pair<std::int64_t, std::int64_t>> taken() const;

    int nodes() const { return mNodes; }
    /// The ranks of this one's node (as the dealer counts nodes).
    MPI_Comm nodeComm() const { return mNodeComm; }
    int node() const { return mNode; }

  private:
    MPI_Comm mNodeComm = MPI_COMM_NULL;
    MPI_Win mWin = MPI_WIN_NULL;
    std::int64_t* mCounter = nullptr;  // in the node's shared window
    int mNodes = 1, mNode = 0, mNodeRanks = 1;
    mutable std::mutex mMutex;
    std::vector<std::pair<std::int64_t, std::int64_t>> mTaken;
};

}  // namespace tetcast::mpi
