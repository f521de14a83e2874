#include <tetcast/mpi/shared_window.h>

#include <cstdint>

#include <tetcast/core/error.h>
#include <tetcast/mpi/collective.h>

namespace tetcast::mpi {

MPI_Comm nodeComm(MPI_Comm comm) {
    MPI_Comm node = MPI_COMM_NULL;
    MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
    return node;
}

bool oneNode(MPI_Comm comm) {
    MPI_Comm node = nodeComm(comm);
    int nodeSize = 0, size = 0;
    MPI_Comm_size(node, &nodeSize);
    MPI_Comm_size(comm, &size);
    MPI_Comm_free(&node);
    int same = nodeSize == size ? 1 : 0, all = 0;
    MPI_Allreduce(&same, &all, 1, MPI_INT, MPI_MIN, comm);
    return all == 1;
}

SharedWindow::SharedWindow(MPI_Comm node, std::size_t bytes) : mNode(node) {
    int rank = 0;
    MPI_Comm_rank(node, &rank);
    std::uint64_t size = bytes;
    MPI_Bcast(&size, 1, MPI_UINT64_T, 0, node);
    mSize = std::size_t(size);
    void* base = nullptr;
    // At least one byte: a zero-size window may have no address to query.
    if (MPI_Win_allocate_shared(rank == 0 ? MPI_Aint(mSize + 1) : 0, 1, MPI_INFO_NULL, node, &base,
                                &mWin) != MPI_SUCCESS)
        fail<Error>("MPI_Win_allocate_shared of ", mSize, " bytes failed");
    MPI_Aint got = 0;
    int unit = 0;
    MPI_Win_shared_query(mWin, 0, &got, &unit, &base);
    mData = static_cast<unsigned char*>(base);
    MPI_Win_lock_all(MPI_MODE_NOCHECK, mWin);
}

SharedWindow::~SharedWindow() {
    MPI_Win_unlock_all(mWin);
    MPI_Win_free(&mWin);
}

void SharedWindow::sync() {
    MPI_Win_sync(mWin);
    waitForAll(mNode);
    MPI_Win_sync(mWin);
}

}  // namespace tetcast::mpi
