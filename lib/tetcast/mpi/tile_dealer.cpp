#include <tetcast/mpi/tile_dealer.h>

#include <algorithm>

#include <tetcast/core/error.h>
#include <tetcast/mpi/collective.h>

namespace tetcast::mpi {

TileDealer::TileDealer(MPI_Comm comm, int nodeKey) {
    if (nodeKey >= 0)
        MPI_Comm_split(comm, nodeKey, 0, &mNodeComm);
    else
        MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &mNodeComm);
    int nodeRank = 0;
    MPI_Comm_rank(mNodeComm, &nodeRank);
    MPI_Comm_size(mNodeComm, &mNodeRanks);
    // Nodes numbered by their first rank's order: the leaders' own communicator.
    MPI_Comm leaders = MPI_COMM_NULL;
    MPI_Comm_split(comm, nodeRank == 0 ? 0 : MPI_UNDEFINED, 0, &leaders);
    int ids[2] = {0, 1};
    if (leaders != MPI_COMM_NULL) {
        MPI_Comm_rank(leaders, &ids[0]);
        MPI_Comm_size(leaders, &ids[1]);
        MPI_Comm_free(&leaders);
    }
    MPI_Bcast(ids, 2, MPI_INT, 0, mNodeComm);
    mNode = ids[0];
    mNodes = ids[1];
    void* base = nullptr;
    if (MPI_Win_allocate_shared(nodeRank == 0 ? MPI_Aint(sizeof(std::int64_t)) : 0,
                                int(sizeof(std::int64_t)), MPI_INFO_NULL, mNodeComm, &base,
                                &mWin) != MPI_SUCCESS)
        fail<Error>("MPI_Win_allocate_shared failed");
    MPI_Aint bytes = 0;
    int unit = 0;
    MPI_Win_shared_query(mWin, 0, &bytes, &unit, &base);
    mCounter = static_cast<std::int64_t*>(base);
    // A passive epoch for the window's lifetime; the counter is then plain shared memory,
    // made consistent around reset() with MPI_Win_sync and a barrier.
    MPI_Win_lock_all(MPI_MODE_NOCHECK, mWin);
    if (nodeRank == 0) __atomic_store_n(mCounter, 0, __ATOMIC_SEQ_CST);
    MPI_Win_sync(mWin);
    MPI_Barrier(mNodeComm);
    MPI_Win_sync(mWin);
}

TileDealer::~TileDealer() {
    MPI_Win_unlock_all(mWin);
    MPI_Win_free(&mWin);
    MPI_Comm_free(&mNodeComm);
}

void TileDealer::reset() {
    // Nobody may still be taking from the last frame when the counter goes back to 0.
    waitForAll(mNodeComm);
    int nodeRank = 0;
    MPI_Comm_rank(mNodeComm, &nodeRank);
    if (nodeRank == 0) __atomic_store_n(mCounter, 0, __ATOMIC_SEQ_CST);
    MPI_Win_sync(mWin);
    MPI_Barrier(mNodeComm);
    MPI_Win_sync(mWin);
    std::lock_guard<std::mutex> lock(mMutex);
    mTaken.clear();
}

bool TileDealer::take(std::int64_t numTiles, std::int64_t& begin, std::int64_t& end) {
    // This node's tiles, numbered 0.. in order: its blocks node, node + nodes, ...
    const std::int64_t blocks = (numTiles + kBlockTiles - 1) / kBlockTiles;
    const std::int64_t myBlocks = mNode < blocks ? (blocks - mNode + mNodes - 1) / mNodes : 0;
    std::int64_t mine = myBlocks * kBlockTiles;
    if (myBlocks > 0 && (blocks - 1) % mNodes == mNode) mine -= blocks * kBlockTiles - numTiles;
    std::int64_t at = __atomic_load_n(mCounter, __ATOMIC_RELAXED), n = 0;
    do {
        if (at >= mine) return false;
        // A share of what is left, so that the last ranges are short and the ranks end together.
        n = std::clamp<std::int64_t>((mine - at) / (8 * std::int64_t(mNodeRanks)), 1, kMaxTake);
        // A range stays inside one block (the next block is another node's).
        n = std::min(n, kBlockTiles - at % kBlockTiles);
        n = std::min(n, mine - at);
    } while (!__atomic_compare_exchange_n(mCounter, &at, at + n, true, __ATOMIC_ACQ_REL,
                                          __ATOMIC_RELAXED));
    const std::int64_t block = (at / kBlockTiles) * mNodes + mNode;
    begin = block * kBlockTiles + at % kBlockTiles;
    end = begin + n;
    std::lock_guard<std::mutex> lock(mMutex);
    mTaken.emplace_back(begin, end);
    return true;
}

std::vector<std::pair<std::int64_t, std::int64_t>> TileDealer::taken() const {
    std::lock_guard<std::mutex> lock(mMutex);
    return mTaken;
}

}  // namespace tetcast::mpi
