#include <tetcast/mpi/collective.h>

#include <algorithm>
#include <ctime>
#include <vector>

namespace tetcast::mpi {

void waitForAll(MPI_Comm comm) {
    MPI_Request request;
    MPI_Ibarrier(comm, &request);
    int done = 0;
    // Naps from 0.05 ms, doubling to 1 ms: a short wait ends promptly, and a long one (a rank
    // loading the grid for all) costs few wake-ups on the cores the others work on.
    long nanoseconds = 50000;
    for (MPI_Test(&request, &done, MPI_STATUS_IGNORE); !done;
         MPI_Test(&request, &done, MPI_STATUS_IGNORE)) {
        const timespec nap{0, nanoseconds};
        nanosleep(&nap, nullptr);
        nanoseconds = std::min(2 * nanoseconds, 1000000L);
    }
}

void agree(MPI_Comm comm, const std::string& error) {
    waitForAll(comm);
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    int mine = error.empty() ? size : rank, first = size;
    MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm);
    if (first == size) return;
    long long length = rank == first ? (long long)error.size() : 0;
    MPI_Bcast(&length, 1, MPI_LONG_LONG, first, comm);
    std::string text(std::size_t(length), '\0');
    if (rank == first) text = error;
    if (length > 0) MPI_Bcast(text.data(), int(length), MPI_CHAR, first, comm);
    throw JobError(size > 1 ? "rank " + std::to_string(first) + ": " + text : text);
}

std::vector<std::string> gatherToRoot(MPI_Comm comm, const std::string& mine) {
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    int len = int(mine.size());
    std::vector<int> lens(std::size_t(size), 0), displs(std::size_t(size), 0);
    MPI_Gather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, 0, comm);
    std::string all;
    if (rank == 0) {
        for (int r = 1; r < size; ++r)
            displs[std::size_t(r)] = displs[std::size_t(r - 1)] + lens[std::size_t(r - 1)];
        all.resize(std::size_t(displs.back() + lens.back()));
    }
    MPI_Gatherv(mine.data(), len, MPI_CHAR, all.data(), lens.data(), displs.data(), MPI_CHAR, 0,
                comm);
    std::vector<std::string> out;
    if (rank == 0)
        for (int r = 0; r < size; ++r)
            out.push_back(
                all.substr(std::size_t(displs[std::size_t(r)]), std::size_t(lens[std::size_t(r)])));
    return out;
}

}  // namespace tetcast::mpi
