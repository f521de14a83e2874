#pragma once
/// @file shared_window.h
/// @brief A buffer in memory shared by the ranks of one node (MPI_Win_allocate_shared).
///
/// Moving a large array between ranks of one node through MPI's shared-memory transport
/// copies it in fragments that each need both processes on a core: on a loaded node a 16 MB
/// image took 2.5 s that way. Through a shared buffer each rank copies its part at its own
/// pace and the ranks meet once, at sync().
#include <cstddef>

#include <mpi.h>

namespace tetcast::mpi {

/// The ranks of `comm` that share memory with this one (MPI_COMM_TYPE_SHARED), to be freed
/// with MPI_Comm_free.
MPI_Comm nodeComm(MPI_Comm comm);

/// Collective: whether all ranks of `comm` share one node's memory.
bool oneNode(MPI_Comm comm);

class SharedWindow {
  public:
    /// Collective over `node` (ranks sharing memory): `bytes` bytes (rank 0's value counts),
    /// uninitialised.
    SharedWindow(MPI_Comm node, std::size_t bytes);
    ~SharedWindow();
    SharedWindow(const SharedWindow&) = delete;
    SharedWindow& operator=(const SharedWindow&) = delete;

    unsigned char* data() const { return mData; }
    std::size_t size() const { return mSize; }
    /// Collective: every rank's writes so far are visible to every rank after it (the ranks
    /// wait for each other sleeping).
    void sync();

  private:
    MPI_Comm mNode;
    MPI_Win mWin = MPI_WIN_NULL;
    unsigned char* mData = nullptr;
    std::size_t mSize = 0;
};

}  // namespace tetcast::mpi
